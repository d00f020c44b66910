//! Mesh → SH coefficients: principal frame, r(θ, φ) by ray casting, transform, filter.
//!
//! The input must be the grain's closed, outward outer shell (see `mesh::triage`). Steps:
//! 1. [`crate::frame::principal_frame`]: centroid and axes (a < b < c on x, y, z);
//! 2. the mesh is moved into that frame and rays are cast from the centroid along the
//!    directions of the [`RaySampling`] ([`crate::raycast`], outermost crossing; on the
//!    Gauss–Legendre grid by rasterising triangle footprints, [`crate::raycast::cast_grid`]);
//! 3. coefficients by the integration rule of those directions: the Gauss–Legendre × FFT
//!    transform (default, exact for band-limited r) or the thesis's element rule (eq. 2.23);
//! 4. optionally the Lanczos σ filter (eq. 2.24).

use crate::error::{Error, Result};
use crate::frame::{principal_frame, Frame};
use crate::mesh::Mesh;
use crate::raycast::{cast, cast_grid, RadialSamples};
use crate::sh::elements::{analyze_rule, element_rule, rule_directions, ElementLayout, ElementRule};
use crate::sh::transform::Transform;
use crate::sh::{filter, Coeffs, Conventions, FrameKind};

/// Where a fit casts its rays and how it integrates the radii into the projections
/// `⟨r, Y_i⟩` (the user's `--quadrature` choice): the directions and the weights come together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RaySampling {
    /// Gauss–Legendre in cos φ × uniform θ with an FFT; `nlat = ⌈oversampling·(lmax+1)⌉`,
    /// `nlon = 2·nlat − 1` (oversampling ≥ 1; 2 gives 42 × 83 rays at lmax 20).
    GaussLegendre {
        /// Oversampling factor.
        oversampling: f64,
    },
    /// The Gauss points of the thesis's element mesh ([`crate::sh::elements`], eq. 2.23) with
    /// `ng × ng` points per element.
    Elements {
        /// Layout of the elements.
        layout: ElementLayout,
        /// About how many elements.
        n_elements: usize,
        /// Gauss points per element and direction.
        ng: usize,
    },
}

/// Options of [`fit_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Highest degree (thesis default 20).
    pub lmax: usize,
    /// Ray directions and integration rule.
    pub sampling: RaySampling,
    /// Lanczos filter from this degree (none when `None`).
    pub lanczos: Option<usize>,
}

/// The highest SH degree a fit accepts (`--lmax`, [`FitOptions::validate`], `shg_fit_lmax_max`).
pub const LMAX_MAX: usize = 200;

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions { lmax: 20, sampling: RaySampling::GaussLegendre { oversampling: 2.0 }, lanczos: None }
    }
}

/// The degree range of a fit: `lmax ≤` [`LMAX_MAX`] (the one check behind
/// [`FitOptions::validate`] and `shg_fit_options_set_lmax`).
///
/// # Errors
/// [`Error::Param`] naming the degree.
pub fn check_lmax(lmax: usize) -> Result<()> {
    if lmax > LMAX_MAX {
        return Err(Error::Param(format!("lmax {lmax} is out of range (0..={LMAX_MAX})")));
    }
    Ok(())
}

/// The Gauss–Legendre oversampling range of a fit: finite, in [1, 64].
///
/// # Errors
/// [`Error::Param`] naming the value.
pub fn check_oversampling(oversampling: f64) -> Result<()> {
    if !(oversampling.is_finite() && (1.0..=64.0).contains(&oversampling)) {
        return Err(Error::Param(format!("oversampling {oversampling} must be in [1, 64]")));
    }
    Ok(())
}

impl FitOptions {
    /// Checks the ranges (lmax ≤ [`LMAX_MAX`], oversampling in [1, 64], Lanczos l0 ≤ lmax).
    ///
    /// # Errors
    /// [`Error::Param`] naming the bad option.
    pub fn validate(&self) -> Result<()> {
        check_lmax(self.lmax)?;
        if let Some(l0) = self.lanczos {
            if l0 > self.lmax {
                return Err(Error::Param(format!("Lanczos l0 = {l0} is above lmax = {}", self.lmax)));
            }
        }
        if let RaySampling::GaussLegendre { oversampling } = self.sampling {
            check_oversampling(oversampling)?;
        }
        Ok(())
    }
}

/// A fitted grain.
#[derive(Debug, Clone)]
pub struct Fit {
    /// Coefficients in the principal frame.
    pub coeffs: Coeffs,
    /// The principal frame (world ↔ local).
    pub frame: Frame,
    /// Fraction of ray directions with more than one crossing (not star-shaped).
    pub multi_fraction: f64,
    /// Fraction of ray directions with no crossing (always 0 for a successful fit).
    pub miss_fraction: f64,
    /// Number of rays cast.
    pub n_rays: usize,
}

/// How a [`Fitter`] turns radii into coefficients, built once from its [`RaySampling`]: each
/// variant carries the one rule it needs, so a fitter cannot exist without one.
#[derive(Debug)]
enum Projection {
    /// The Gauss–Legendre × FFT transform plan; rays go along its grid's nodes.
    GaussLegendre(Transform),
    /// The element rule of eq. 2.23; rays go along its nodes.
    Elements(ElementRule),
}

/// A reusable fitter: the transform plan (or element rule) is built once and shared by every
/// grain (`Sync`).
#[derive(Debug)]
pub struct Fitter {
    opts: FitOptions,
    projection: Projection,
    /// The ray directions of `projection`, in the principal frame.
    dirs: Vec<[f64; 3]>,
}

impl Fitter {
    /// A fitter for `opts`.
    ///
    /// # Errors
    /// [`Error::Param`] for invalid options.
    pub fn new(opts: FitOptions) -> Result<Self> {
        opts.validate()?;
        let (projection, dirs) = match opts.sampling {
            RaySampling::GaussLegendre { oversampling } => {
                let plan = Transform::for_lmax(opts.lmax, oversampling)?;
                let dirs = plan.grid().directions();
                (Projection::GaussLegendre(plan), dirs)
            }
            RaySampling::Elements { layout, n_elements, ng } => {
                let rule = element_rule(layout, n_elements, ng)?;
                let dirs = rule_directions(&rule);
                (Projection::Elements(rule), dirs)
            }
        };
        Ok(Fitter { opts, projection, dirs })
    }

    /// The options.
    pub fn options(&self) -> &FitOptions {
        &self.opts
    }

    /// The ray directions (in the principal frame).
    pub fn directions(&self) -> &[[f64; 3]] {
        &self.dirs
    }

    /// Coefficients of radial samples taken along [`Fitter::directions`].
    ///
    /// # Errors
    /// [`Error::Numeric`] for NaN samples, as the transform otherwise.
    pub fn transform(&self, r: &[f64]) -> Result<Vec<f64>> {
        match &self.projection {
            Projection::GaussLegendre(plan) => plan.analyze(r),
            Projection::Elements(rule) => analyze_rule(rule, r, self.opts.lmax),
        }
    }

    /// Fits one closed, outward mesh.
    ///
    /// # Errors
    /// [`Error::Mesh`] when the frame cannot be computed (open/inside-out/flat mesh) or some
    /// rays escape (a hole), with the fraction.
    pub fn fit(&self, mesh: &Mesh) -> Result<Fit> {
        let frame = principal_frame(mesh)?;
        let local = frame.apply(mesh);
        let samples: RadialSamples = match &self.projection {
            Projection::GaussLegendre(plan) => cast_grid(&local, plan.grid())?,
            Projection::Elements(_) => cast(&local, &self.dirs)?,
        };
        let miss = samples.miss_fraction();
        if miss > 0.0 {
            return Err(Error::Mesh(format!(
                "{:.3}% of the {} rays from the centroid escape without crossing the surface: the mesh is open \
                 (or the centroid lies outside it)",
                100.0 * miss,
                self.dirs.len()
            )));
        }
        let values = self.transform(&samples.r)?;
        let mut coeffs = Coeffs::new(values, Conventions::new(self.opts.lmax, FrameKind::Principal))?;
        if let Some(l0) = self.opts.lanczos {
            coeffs = filter::lanczos(&coeffs, l0)?;
        }
        Ok(Fit { coeffs, frame, multi_fraction: samples.multi_fraction(), miss_fraction: miss, n_rays: self.dirs.len() })
    }
}

/// Fits one closed, outward mesh with `opts` (builds a [`Fitter`]; reuse one for batches).
///
/// # Errors
/// As [`Fitter::new`] and [`Fitter::fit`].
pub fn fit_mesh(mesh: &Mesh, opts: &FitOptions) -> Result<Fit> {
    Fitter::new(*opts)?.fit(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::analytic::Shape;

    fn scaled_sphere(n: usize, s: [f64; 3]) -> Mesh {
        crate::testing::ellipsoid(s[0], s[1], s[2], n)
    }

    #[test]
    fn icosphere_fits_converge_to_the_analytic_coefficients() {
        // ellipsoid a=1, b=1.5, c=2 meshed at increasing resolution vs the analytic coefficients
        let exact = Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 }.coefficients(20, 4.0).unwrap();
        let mut errs = Vec::new();
        for n in [8, 16, 32, 64] {
            let f = fit_mesh(&scaled_sphere(n, [1.0, 1.5, 2.0]), &FitOptions::default()).unwrap();
            // the mesh's principal frame may flip axes: compare the rotation-invariant E(l) and |c_i|
            let e: f64 = f.coeffs.values.iter().zip(&exact.values).map(|(a, b)| (a.abs() - b.abs()).abs()).fold(0.0, f64::max);
            errs.push(e);
            assert_eq!(f.multi_fraction, 0.0);
        }
        assert!(errs.windows(2).all(|w| w[1] < w[0] / 3.0), "O(h^2) convergence expected: {errs:?}");
        assert!(errs[3] < 2e-3, "{errs:?}");
    }

    #[test]
    fn sphere_mesh_gives_c0_and_nothing_else() {
        let r = 2.0;
        let f = fit_mesh(&scaled_sphere(48, [r, r, r]), &FitOptions::default()).unwrap();
        let c0 = (4.0 * std::f64::consts::PI).sqrt() * r;
        assert!((f.coeffs.values[0] / c0 - 1.0).abs() < 1e-3); // inscribed polyhedron
        assert!(f.coeffs.values[1..].iter().all(|v| v.abs() < 1e-3 * c0));
    }

    #[test]
    fn rigid_motion_leaves_coefficients_unchanged() {
        let mut m = scaled_sphere(16, [1.0, 1.6, 2.3]);
        for p in &mut m.positions {
            let bump = 1.0 + 0.2 * (p[0] - 0.3 * p[1] + 0.4 * p[2]).max(0.0);
            *p = p.map(|v| v * bump);
        }
        let f0 = fit_mesh(&m, &FitOptions::default()).unwrap();
        let mut m2 = m.clone();
        m2.transform(&crate::testing::rotation(0.7, 2.1, -0.4), [10.0, -4.0, 3.0]);
        let f1 = fit_mesh(&m2, &FitOptions::default()).unwrap();
        let d = f0.coeffs.values.iter().zip(&f1.coeffs.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(d < 1e-9 * f0.coeffs.values[0], "max |dc| = {d:e}");
    }

    #[test]
    fn element_quadrature_agrees_with_gauss_legendre_on_a_smooth_grain() {
        let m = scaled_sphere(40, [1.0, 1.2, 1.5]);
        let a = fit_mesh(&m, &FitOptions { lmax: 8, ..Default::default() }).unwrap();
        let q = RaySampling::Elements { layout: ElementLayout::Uniform, n_elements: 5000, ng: 3 };
        let b = fit_mesh(&m, &FitOptions { lmax: 8, sampling: q, lanczos: None }).unwrap();
        let d = a.coeffs.values.iter().zip(&b.coeffs.values).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(d < 2e-3 * a.coeffs.values[0], "{d:e}");
    }

    #[test]
    fn bad_options_and_open_meshes_are_refused() {
        assert!(Fitter::new(FitOptions { lmax: 500, ..Default::default() }).is_err());
        assert!(Fitter::new(FitOptions { lanczos: Some(30), ..Default::default() }).is_err());
        let open = crate::testing::open_sphere(8, 10);
        assert!(fit_mesh(&open, &FitOptions::default()).is_err());
    }
}
