//! Resource limits: what a request costs in memory and time, and the one check that refuses
//! a request whose cost exceeds the limit before anything is allocated.
//!
//! A size that a user or a file gives (a degree, an oversampling, a grain count, a voxel
//! resolution, an assembly size) can ask for more memory than any machine has. Rust aborts
//! the process when an allocation fails, and a C host (Blender, MeshLab) would lose its
//! unsaved work, so every such size goes through [`check`] first: [`cost`] turns the
//! [`Request`] into an estimate of its peak memory (bytes) and work (elementary operations,
//! about 10⁹ per second and core), and [`check`] refuses with [`Error::Param`] what exceeds
//! the process-wide [`Limits`]. The estimates are upper bounds of the main arrays with
//! generous constant factors (docs/reliability.md lists them); they are not predictions.
//!
//! The defaults ([`DEFAULT_MAX_BYTES`] = 8 GiB, [`DEFAULT_MAX_WORK`] = 10¹³ operations, a few
//! minutes on a workstation) admit every default setting and every realistic study (lmax 200
//! at oversampling 8, a million virtual grains, 512³ clump voxels) and refuse the sizes that
//! would exhaust a workstation. They are raised or lowered for the whole process with
//! [`set_limits`]: `shgrain --max-memory GB --max-work OPS` on the command line,
//! `shg_set_resource_limits` in the C ABI.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicU64, Ordering};

/// Default memory limit of one request: 8 GiB.
pub const DEFAULT_MAX_BYTES: u64 = 8 << 30;
/// Default work limit of one request: 10¹³ elementary operations (minutes on one core).
pub const DEFAULT_MAX_WORK: f64 = 1e13;

/// Limits one request must stay within.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Peak memory in bytes.
    pub max_bytes: u64,
    /// Elementary operations (about 10⁹ per second and core).
    pub max_work: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_bytes: DEFAULT_MAX_BYTES, max_work: DEFAULT_MAX_WORK }
    }
}

static MAX_BYTES: AtomicU64 = AtomicU64::new(DEFAULT_MAX_BYTES);
static MAX_WORK_BITS: AtomicU64 = AtomicU64::new(DEFAULT_MAX_WORK.to_bits());

/// The limits [`check`] applies now (process-wide).
pub fn limits() -> Limits {
    Limits { max_bytes: MAX_BYTES.load(Ordering::Relaxed), max_work: f64::from_bits(MAX_WORK_BITS.load(Ordering::Relaxed)) }
}

/// Sets the process-wide limits (every thread; later checks only).
///
/// # Errors
/// [`Error::Param`] for a zero memory limit or a work limit that is not positive
/// (`f64::INFINITY` is allowed: no work limit).
pub fn set_limits(l: Limits) -> Result<()> {
    if l.max_bytes == 0 {
        return Err(Error::Param("memory limit 0 bytes: nothing could run".into()));
    }
    if !(l.max_work > 0.0) {
        return Err(Error::Param(format!("work limit {} must be positive", l.max_work)));
    }
    MAX_BYTES.store(l.max_bytes, Ordering::Relaxed);
    MAX_WORK_BITS.store(l.max_work.to_bits(), Ordering::Relaxed);
    Ok(())
}

/// A request whose size comes from the user or a file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Request {
    /// A Gauss–Legendre × uniform grid of `nlat × nlon` nodes (nodes, directions, samples
    /// and their derivatives, curvature per node; the Gauss–Legendre roots cost `nlat²`).
    Grid {
        /// Latitudes.
        nlat: usize,
        /// Azimuths.
        nlon: usize,
    },
    /// The normalised Legendre table of a degree-`lmax` transform on `nlat` latitudes
    /// (`nlat · (lmax+1)(lmax+2)/2` values).
    LegendreTable {
        /// Degree.
        lmax: usize,
        /// Latitudes.
        nlat: usize,
    },
    /// `points` quadrature points (or rays) of a fit at degree `lmax` (basis values per point).
    Points {
        /// Number of points.
        points: usize,
        /// Degree.
        lmax: usize,
    },
    /// A geodesic sphere of subdivision `n` (`10n² + 2` vertices, `20n²` triangles) carrying
    /// a degree-`lmax` series (evaluated at every vertex).
    GeodesicSphere {
        /// Subdivision.
        n: usize,
        /// Degree of the series evaluated on it (0 for a bare sphere).
        lmax: usize,
    },
    /// `n` virtual grains of `coeffs` coefficients each, held in memory and written as CSV.
    Sample {
        /// Number of grains.
        n: usize,
        /// Coefficients per grain.
        coeffs: usize,
    },
    /// A clump's voxel grid of `per_axis` voxels along each axis (bounded by the cube).
    Voxels {
        /// Voxels along the longest axis.
        per_axis: usize,
    },
    /// A DEM assembly of `grains` placed grains (placements, script lines).
    Assembly {
        /// Number of grains.
        grains: usize,
    },
}

/// The estimated cost of a request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Peak memory, bytes.
    pub bytes: f64,
    /// Elementary operations.
    pub work: f64,
}

fn tri(lmax: usize) -> f64 {
    let l = lmax as f64;
    (l + 1.0) * (l + 2.0) / 2.0
}

/// The cost of a request (see the module docs; all in `f64`, so no size overflows).
pub fn cost(r: &Request) -> Cost {
    match *r {
        Request::Grid { nlat, nlon } => {
            let (a, b) = (nlat as f64, nlon as f64);
            let nodes = a * b;
            // per node: direction 24, r and five derivatives 48, curvature record ~80, weights 16
            Cost { bytes: 200.0 * nodes + 32.0 * a, work: a * a * 8.0 + nodes * (b.max(2.0).log2() * 5.0 + 50.0) }
        }
        Request::LegendreTable { lmax, nlat } => {
            let v = tri(lmax) * nlat as f64;
            // P, dP/dφ and d²P/dφ² tables at most
            Cost { bytes: 24.0 * v, work: 10.0 * v }
        }
        Request::Points { points, lmax } => {
            let p = points as f64;
            let nc = (lmax as f64 + 1.0).powi(2);
            Cost { bytes: p * 64.0, work: p * nc * 4.0 }
        }
        Request::GeodesicSphere { n, lmax } => {
            let n2 = (n as f64).powi(2);
            let (v, f) = (10.0 * n2 + 2.0, 20.0 * n2);
            // positions 24 and a weld/normal record 40 per vertex, 12 per triangle (+ edges 24)
            Cost { bytes: 64.0 * v + 36.0 * f, work: v * (tri(lmax) * 4.0 + 20.0) + f * 10.0 }
        }
        Request::Sample { n, coeffs } => {
            let (n, d) = (n as f64, coeffs as f64);
            // rows in memory (8 per number + a Vec header) and one batch of 2048 CSV rows being
            // formatted (≤ 26 bytes a number; `io::coeffs` writes in such batches)
            Cost { bytes: n * (8.0 * d + 48.0) + 2048.0 * 26.0 * (d + 1.0), work: n * d * (d + 50.0) }
        }
        Request::Voxels { per_axis } => {
            let v = (per_axis as f64).powi(3);
            // inside flag, squared distance (f64), cover prefix counts and index lists
            Cost { bytes: 40.0 * v, work: 200.0 * v }
        }
        Request::Assembly { grains } => {
            let g = grains as f64;
            Cost { bytes: 512.0 * g, work: 2000.0 * g }
        }
    }
}

fn describe(r: &Request) -> String {
    match *r {
        Request::Grid { nlat, nlon } => format!("a {nlat} × {nlon} grid"),
        Request::LegendreTable { lmax, nlat } => format!("the degree-{lmax} Legendre table on {nlat} latitudes"),
        Request::Points { points, lmax } => format!("{points} quadrature points at lmax {lmax}"),
        Request::GeodesicSphere { n, .. } => format!("a geodesic mesh of subdivision {n} ({} triangles)", 20u128 * (n as u128).pow(2)),
        Request::Sample { n, coeffs } => format!("{n} virtual grains of {coeffs} coefficients"),
        Request::Voxels { per_axis } => format!("a clump voxel grid of {per_axis}³ voxels"),
        Request::Assembly { grains } => format!("a DEM assembly of {grains} grains"),
    }
}

fn gb(b: f64) -> String {
    format!("{:.3} GB", b / 1e9)
}

/// Refuses `r` when its [`cost`] exceeds the current [`limits`].
///
/// # Errors
/// [`Error::Param`] saying what was asked, what it would need, the limit, and how to raise
/// it.
pub fn check(r: &Request) -> Result<()> {
    check_with(r, &limits())
}

/// [`check`] against given limits.
///
/// # Errors
/// As [`check`].
pub fn check_with(r: &Request, l: &Limits) -> Result<()> {
    let c = cost(r);
    let how = "lower the size, or raise the limit (command line: --max-memory GB / --max-work OPS; \
               C ABI: shg_set_resource_limits)";
    if !(c.bytes <= l.max_bytes as f64) {
        return Err(Error::Param(format!(
            "{} needs about {} of memory, more than the limit of {}; {how}",
            describe(r),
            gb(c.bytes),
            gb(l.max_bytes as f64)
        )));
    }
    if !(c.work <= l.max_work) {
        return Err(Error::Param(format!(
            "{} needs about {:.2e} operations (minutes to hours), more than the limit of {:.2e}; {how}",
            describe(r),
            c.work,
            l.max_work
        )));
    }
    Ok(())
}

/// Memory of a container of `n` items of `size` bytes, refused when above the memory limit
/// (for readers: a declared count that would need more than the limit).
///
/// # Errors
/// [`Error::Param`] naming `what`.
pub fn check_bytes(what: &str, n: u64, size: u64) -> Result<()> {
    let b = n as f64 * size as f64;
    let l = limits();
    if !(b <= l.max_bytes as f64) {
        return Err(Error::Param(format!(
            "{what} needs about {} of memory, more than the limit of {}; raise the limit with --max-memory GB \
             (C ABI: shg_set_resource_limits)",
            gb(b),
            gb(l.max_bytes as f64)
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Legendre table and grid sizes are exact counts; the byte factors are the module's.
    #[test]
    fn costs_count_what_they_say() {
        let c = cost(&Request::LegendreTable { lmax: 20, nlat: 42 });
        assert_eq!(c.bytes, 24.0 * 231.0 * 42.0);
        let c = cost(&Request::Grid { nlat: 42, nlon: 83 });
        assert_eq!(c.bytes, 200.0 * 42.0 * 83.0 + 32.0 * 42.0);
        let c = cost(&Request::GeodesicSphere { n: 40, lmax: 0 });
        assert_eq!(c.bytes, 64.0 * 16002.0 + 36.0 * 32000.0);
        let c = cost(&Request::Voxels { per_axis: 1024 });
        assert_eq!(c.bytes, 40.0 * 1024f64.powi(3));
    }

    /// The issue's oversized requests are refused with the defaults; the defaults of every
    /// command pass.
    #[test]
    fn defaults_admit_defaults_and_refuse_the_issue_cases() {
        let l = Limits::default();
        let ok = [
            Request::Grid { nlat: 42, nlon: 83 },
            Request::LegendreTable { lmax: 200, nlat: 1608 },
            Request::Grid { nlat: 1608, nlon: 3215 },
            Request::GeodesicSphere { n: 40, lmax: 20 },
            Request::GeodesicSphere { n: 200, lmax: 50 },
            Request::Sample { n: 1_000_000, coeffs: 441 },
            Request::Voxels { per_axis: 512 },
            Request::Assembly { grains: 1_000_000 },
        ];
        for r in ok {
            assert!(check_with(&r, &l).is_ok(), "{r:?}: {:?}", check_with(&r, &l));
        }
        let refused = [
            // shg_fitter_new lmax 200 × oversampling 64
            Request::Grid { nlat: 12864, nlon: 25727 },
            // shg_mesh_new_geodesic_sphere(4096)
            Request::GeodesicSphere { n: 4096, lmax: 0 },
            // sample -n 10000000000
            Request::Sample { n: 10_000_000_000, coeffs: 9 },
            // shg_model_sample(2^40)
            Request::Sample { n: 1 << 40, coeffs: 9 },
            // clump with 1024 voxels
            Request::Voxels { per_axis: 1024 },
            // DEM assembly 10^8
            Request::Assembly { grains: 100_000_000 },
            // shg_coeffs_descriptors oversampling 50 000 at lmax 1: nlat 100 000
            Request::Grid { nlat: 100_000, nlon: 199_999 },
        ];
        for r in refused {
            let e = check_with(&r, &l).unwrap_err().to_string();
            assert!(e.contains("limit") && e.contains("--max-memory"), "{r:?}: {e}");
        }
        // lmax 1000 describe: the Legendre table alone
        assert!(check_with(&Request::LegendreTable { lmax: 1000, nlat: 3003 }, &l).is_err());
    }

    #[test]
    fn limits_are_raised_and_refused_when_absurd() {
        let big = Limits { max_bytes: u64::MAX, max_work: f64::INFINITY };
        assert!(check_with(&Request::Voxels { per_axis: 1024 }, &big).is_ok());
        assert!(set_limits(Limits { max_bytes: 0, max_work: 1.0 }).is_err());
        assert!(set_limits(Limits { max_bytes: 1, max_work: f64::NAN }).is_err());
        assert_eq!(limits(), Limits::default(), "a refused setting changes nothing");
    }
}
