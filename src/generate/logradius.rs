//! The log-radius representation: SH coefficients `g` of `ln r(θ, φ)`, and the way back to
//! the radius coefficients `c` of this library's conventions.
//!
//! Any real `g` gives `r = exp(Σ g_i Y_i) > 0` everywhere, so a density of `g` cannot produce
//! a grain with `r ≤ 0` *before* the radius series is truncated to `lmax`; the truncated series
//! `c = P_lmax exp(g·Y)` is then checked on a grid at least as fine as the one `describe
//! --repr sh` integrates on ([`LogRadius::check`]). Scaling a grain by `s` adds
//! `√(4π) ln s` to `g_0` and changes nothing else, so the shape is scale-free by construction.
//!
//! # Grids and accuracy
//! Both directions and the check use one Gauss–Legendre grid of [`GRID_OVERSAMPLING`] ×
//! (lmax + 1) latitudes and the smallest 2^a·3^b ≥ 2·nlat azimuths (a fast FFT length; this
//! is what makes sampling cheap: the `2·nlat − 1` azimuths of `describe`'s grid have large prime
//! factors). Analysis of `ln r` and of `exp(g·Y)` is a quadrature of a function that is not
//! band-limited, so the coefficients carry the aliasing of degrees above
//! `2·nlat − 1 − lmax = 3 lmax + 3`; the round trip `c → g → c` changes a rough grain by
//! less than 2e-3 of `c_0` (unit test `round_trip_is_close_for_a_rough_grain`). The check
//! runs on the grid of `describe --repr sh` itself (oversampling 3), with a margin
//! ([`MIN_RELATIVE_RADIUS`]): on the fast grid alone, 6 of 100,000 Nataf draws of FDOT-57
//! passed and still had r ≤ 0 at one of describe's nodes (test `gen::validity`).

use crate::error::{Error, Result};
use crate::sh::grid::Grid;
use crate::sh::transform::Transform;

/// Latitudes per degree of the grid both directions and the validity check use.
pub const GRID_OVERSAMPLING: usize = 2;

/// The smallest radius a valid grain may have on the check grid, as a fraction of its mean
/// radius `c_0/√(4π)`.
pub const MIN_RELATIVE_RADIUS: f64 = 1e-3;

/// A plan for one degree: the transform on the shared grid.
#[derive(Debug)]
pub struct LogRadius {
    transform: Transform,
    /// The grid `describe --repr sh` integrates on (oversampling 3, `2·nlat − 1` azimuths):
    /// a grain that passes [`LogRadius::check`] has `r > 0` at every node `describe` samples.
    check: Transform,
}

impl LogRadius {
    /// A plan for degree `lmax`.
    ///
    /// # Errors
    /// As [`Transform::for_lmax`].
    pub fn new(lmax: usize) -> Result<LogRadius> {
        let nlat = GRID_OVERSAMPLING * (lmax + 1);
        let mut nlon = 1;
        for a in 0..40 {
            for b in 0..26 {
                let v = (1usize << a) * 3usize.pow(b);
                if v >= 2 * nlat && (nlon == 1 || v < nlon) {
                    nlon = v;
                }
                if v > 4 * nlat {
                    break;
                }
            }
        }
        Ok(LogRadius { transform: Transform::new(lmax, Grid::new(nlat, nlon)?)?, check: Transform::for_lmax(lmax, 3.0)? })
    }

    /// Degree of the plan.
    pub fn lmax(&self) -> usize {
        self.transform.lmax()
    }

    /// Log-radius coefficients of radius coefficients `c`.
    ///
    /// # Errors
    /// [`Error::Numeric`] when `r ≤ 0` at a grid node (the series is not a star-shaped
    /// surface there), naming the node's angles; [`Error::Mismatch`] for a wrong length.
    pub fn to_log(&self, c: &[f64]) -> Result<Vec<f64>> {
        let mut r = self.transform.synthesize(c)?;
        let g = self.transform.grid();
        for (i, v) in r.iter_mut().enumerate() {
            if !(*v > 0.0) {
                let (j, k) = (i / g.nlon, i % g.nlon);
                return Err(Error::Numeric(format!(
                    "r(theta={:.4}, phi={:.4}) = {v:e}: the series is not a star-shaped surface, so it has no log-radius",
                    g.theta(k),
                    g.phi(j)
                )));
            }
            *v = v.ln();
        }
        self.transform.analyze(&r)
    }

    /// Radius coefficients of log-radius coefficients `g` (truncated to the plan's degree).
    ///
    /// # Errors
    /// [`Error::Numeric`] when `exp` overflows (an absurd `g`); [`Error::Mismatch`] for a
    /// wrong length.
    pub fn from_log(&self, g: &[f64]) -> Result<Vec<f64>> {
        let mut r = self.transform.synthesize(g)?;
        r.iter_mut().for_each(|v| *v = v.exp());
        self.transform.analyze(&r)
    }

    /// Whether radius coefficients `c` give `r > MIN_RELATIVE_RADIUS · c_0/√(4π)` at every
    /// node of `describe --repr sh`'s grid, and the volume `(1/3)∫r³dΩ` of the series (exact
    /// on that grid).
    ///
    /// # Errors
    /// As [`Transform::synthesize`].
    pub fn check(&self, c: &[f64]) -> Result<(bool, f64)> {
        let r = self.check.synthesize(c)?;
        let floor = MIN_RELATIVE_RADIUS * c[0] / (4.0 * std::f64::consts::PI).sqrt();
        let ok = c[0] > 0.0 && r.iter().all(|&v| v > floor);
        let cubes: Vec<f64> = r.iter().map(|v| v * v * v / 3.0).collect();
        Ok((ok, self.check.grid().integrate(&cubes)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A rough star-shaped grain: c0 = √(4π)·2, c_lm ~ N(0, (0.1 c0/(l+1)^1.5)²).
    fn rough(lmax: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let c0 = (4.0 * std::f64::consts::PI).sqrt() * 2.0;
        let mut c = vec![0.0; (lmax + 1) * (lmax + 1)];
        c[0] = c0;
        for l in 1..=lmax {
            for m in 0..2 * l + 1 {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                c[l * l + m] = z * 0.1 * c0 / ((l + 1) as f64).powf(1.5);
            }
        }
        c
    }

    #[test]
    fn a_sphere_maps_to_its_log_radius_exactly() {
        let p = LogRadius::new(12).unwrap();
        let mut c = vec![0.0; 169];
        let s4 = (4.0 * std::f64::consts::PI).sqrt();
        c[0] = s4 * 3.0;
        let g = p.to_log(&c).unwrap();
        assert!((g[0] - s4 * 3f64.ln()).abs() < 1e-12, "{}", g[0]);
        assert!(g[1..].iter().all(|v| v.abs() < 1e-13));
        let back = p.from_log(&g).unwrap();
        assert!((back[0] - c[0]).abs() < 1e-12 && back[1..].iter().all(|v| v.abs() < 1e-13));
        let (ok, vol) = p.check(&c).unwrap();
        assert!(ok && (vol - 4.0 / 3.0 * std::f64::consts::PI * 27.0).abs() < 1e-10, "{vol}");
    }

    #[test]
    fn round_trip_is_close_for_a_rough_grain() {
        // c → g → c is not the identity (ln and exp leave the band), but the loss is the
        // aliasing/truncation of degrees above lmax: small against c0
        for lmax in [20, 30] {
            let p = LogRadius::new(lmax).unwrap();
            let c = rough(lmax, 7);
            let back = p.from_log(&p.to_log(&c).unwrap()).unwrap();
            let err = c.iter().zip(&back).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt() / c[0];
            assert!(err < 2e-3, "lmax {lmax}: relative L2 change {err}");
            // the low degrees (form) survive to much better than that
            let low = (1..25).map(|i| (c[i] - back[i]).powi(2)).sum::<f64>().sqrt() / c[0];
            assert!(low < 5e-4, "lmax {lmax}: {low}");
        }
    }

    #[test]
    fn non_star_shaped_series_are_refused_and_flagged() {
        let p = LogRadius::new(4).unwrap();
        let mut c = vec![0.0; 25];
        c[0] = 1.0;
        c[2] = 3.0; // r = 0.28 + 1.46 z: negative on the southern cap
        let e = p.to_log(&c).unwrap_err();
        assert!(matches!(&e, Error::Numeric(s) if s.contains("not a star-shaped")), "{e}");
        assert!(!p.check(&c).unwrap().0);
    }
}
