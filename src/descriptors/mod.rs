//! Shape descriptors of a grain (thesis chapter 3) for both representations: a closed
//! triangle mesh (the thesis's STM form) and an SH series `r(θ, φ)`.
//!
//! | descriptor | mesh | SH form |
//! | --- | --- | --- |
//! | volume, centroid, inertia (eqs. 3.5–3.8) | exact, divergence theorem ([`crate::mesh::mass`]) | exact Gauss–Legendre quadrature of `r³, r⁴u, r⁵uuᵀ` ([`sh_integrals`]) |
//! | area (eqs. 3.2, 3.3) | sum of triangle areas | oversampled Gauss–Legendre quadrature |
//! | principal inertias, a ≤ b ≤ c, EI, FI (eq. 3.16) | [`ellipsoid`] | [`ellipsoid`] |
//! | sphericity (eq. 3.18) | [`sphericity`] | [`sphericity`] |
//! | convexity (eq. 3.21) | exact hull of the vertices / V ([`hull`]) | hull of the grid nodes / volume of the grid mesh ([`hull`]) |
//! | κ1, κ2, H, K, ⟨H⟩, ⟨K⟩, ∫K dA/4π | Meyer et al. 2003 ([`curvature_mesh`]) | analytic (appendix B, [`curvature_sh`]) |
//! | largest inscribed sphere | [`inscribed`] (Nelder–Mead on the exact distance) | [`inscribed_sh`] (bundle ascent on the series) |
//! | roundness (eqs. 3.19–3.20) | [`roundness`] on vertex values | [`roundness`] on grid-node values |
//!
//! Everything here is pure computation on in-memory values (no I/O). Units are those of
//! the input; inertias are for density 1.

pub mod columns;
pub mod curvature_mesh;
pub mod curvature_sh;
pub mod ellipsoid;
pub mod hull;
pub mod inscribed;
pub mod inscribed_sh;
pub mod roundness;
pub mod sh_integrals;
pub mod sphericity;

use crate::error::{Error, Result};
use crate::mesh::mass::{mass_properties, surface_area};
use crate::mesh::Mesh;
use crate::sh::Coeffs;
pub use columns::{Column, COLUMNS, COLUMN_COUNT};
use std::cell::RefCell;
use std::f64::consts::PI;
use std::rc::Rc;

/// Which representation a row of descriptors was computed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Repr {
    /// The triangle mesh.
    Mesh,
    /// The SH series.
    Sh,
}

impl Repr {
    /// `"mesh"` or `"sh"` (the `repr` column of `shgrain describe`).
    pub fn as_str(&self) -> &'static str {
        match self {
            Repr::Mesh => "mesh",
            Repr::Sh => "sh",
        }
    }
}

/// All descriptors of one grain in one representation.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptors {
    /// Representation.
    pub repr: Repr,
    /// Volume (length³).
    pub volume: f64,
    /// Surface area (length²).
    pub area: f64,
    /// Centre of mass (input coordinates: mesh world axes, or the coefficients' frame).
    pub centroid: [f64; 3],
    /// Inertia tensor about the centroid, density 1 (eq. 3.7), input axes.
    pub inertia: [[f64; 3]; 3],
    /// Principal inertias, descending `I1 ≥ I2 ≥ I3` (length⁵).
    pub moments: [f64; 3],
    /// Principal axes: `axes[i]` is the unit axis of `moments[i]` (right-handed).
    pub axes: [[f64; 3]; 3],
    /// Equivalent-ellipsoid semi-axes `a ≤ b ≤ c` (length).
    pub semi_axes: [f64; 3],
    /// Elongation index `b/c`.
    pub ei: f64,
    /// Flatness index `a/b`.
    pub fi: f64,
    /// Sphericity `∛(36πV²)/S`.
    pub sphericity: f64,
    /// Convex-hull volume (length³).
    pub hull_volume: f64,
    /// Convexity `V_hull/V` (≥ 1; 1 for a convex grain).
    pub convexity: f64,
    /// Largest inscribed sphere centre.
    pub inscribed_center: [f64; 3],
    /// Largest inscribed sphere radius.
    pub inscribed_radius: f64,
    /// Roundness (eq. 3.20).
    pub roundness: f64,
    /// Area-weighted mean of the mean curvature `⟨H⟩ = ∫H dA / S` (1/length).
    pub mean_h: f64,
    /// `⟨K⟩ = ∫K dA / S` (1/length²).
    pub mean_k: f64,
    /// `∫K dA / 4π` (1 for a closed surface of genus 0, by Gauss–Bonnet).
    pub gauss_bonnet: f64,
    /// Fraction of the area where `|κ2| ≥ κ_is` (the corner set of eq. 3.19).
    pub corner_fraction: f64,
}

/// Options of [`describe_sh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShOptions {
    /// Grid oversampling for the area and curvature integrals and the hull (≥ 1; default 3).
    /// Volume and inertia are exact on every grid this gives.
    pub oversampling: f64,
}

impl Default for ShOptions {
    fn default() -> Self {
        ShOptions { oversampling: 3.0 }
    }
}

/// Descriptors of a closed, outward-oriented triangle mesh.
///
/// # Errors
/// [`Error::Mesh`] for an invalid, open or non-manifold mesh (an edge not shared by exactly
/// two triangles of opposite orientation: the message names the edge), a zero or negative
/// signed volume (inside-out: flip it), a self-intersecting surface (two faces that cross
/// or touch away from their shared edges: the message names one pair, see
/// [`crate::mesh::selfintersect`]); errors of the hull and inscribed sphere.
///
/// # Performance
/// O(#F log #F); about 0.1 s for a 78k-triangle stone (docs/desc.md).
pub fn describe_mesh(mesh: &Mesh) -> Result<Descriptors> {
    mesh.validate()?;
    check_closed(mesh)?;
    let mp = mass_properties(mesh);
    if !mp.volume.is_finite() {
        let span = mesh.positions.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        return Err(Error::Mesh(format!(
            "the volume is {} (not a finite number): coordinates up to {span:e} overflow double-precision arithmetic; \
             rescale the mesh (e.g. to mm or m)",
            mp.volume
        )));
    }
    if !(mp.volume > 0.0) {
        return Err(Error::Mesh(if mp.volume < 0.0 {
            format!("signed volume {:.6e} < 0: the mesh is inside-out (flip its triangles)", mp.volume)
        } else {
            format!("signed volume {:e}: the mesh encloses no volume", mp.volume)
        }));
    }
    check_no_self_intersection(mesh)?;
    let area = surface_area(mesh);
    let hull = hull::convex_hull(&mesh.positions)?;
    let vc = curvature_mesh::vertex_curvature(mesh);
    let ins = inscribed::inscribed_sphere(mesh, mp.centroid)?;
    let sa: f64 = vc.area.iter().sum();
    let ih: f64 = vc.h.iter().zip(&vc.area).map(|(h, a)| h * a).sum();
    let ik: f64 = vc.k.iter().zip(&vc.area).map(|(k, a)| k * a).sum();
    finish(Repr::Mesh, mp, area, hull.volume / mp.volume, hull.volume, ins, &vc.k2, &vc.area, ih / sa, ik / sa, ik / (4.0 * PI))
}

/// Descriptors of the SH surface `r(θ, φ) = Σ c_i Y_i(θ, φ)` in the coefficients' frame.
///
/// Convexity is [`sh_integrals::ShSurface::convexity`]: `V_hull(nodes) / V(grid mesh)` on the
/// grid and on its every-second-node sub-grid, Richardson-extrapolated (a convex series gives 1
/// to rounding); `hull_volume` is that convexity times the exact volume. The inscribed sphere is
/// [`inscribed_sh::inscribed_sphere_sh`] on the series, its centre located to `1e-9·max r` (the
/// radius is the distance at that centre).
///
/// # Errors
/// [`Error::Numeric`] when `r ≤ 0` somewhere on the grid (not star-shaped); errors of
/// [`sh_integrals::SurfaceGrid::for_lmax`], the hull and the inscribed sphere.
pub fn describe_sh(c: &Coeffs, opt: &ShOptions) -> Result<Descriptors> {
    let q = sh_integrals::SurfaceGrid::for_lmax(c.lmax(), opt.oversampling)?;
    // a plan's tables are kept per thread for the next grain on the same grid (up to
    // `PLAN_CACHE_ENTRIES` Legendre values: about 30 MB with their derivatives)
    if q.nlat * crate::sh::legendre::n_tri(q.lmax) > PLAN_CACHE_ENTRIES {
        return describe_sh_with(c, &sh_integrals::SurfacePlan::new(q)?);
    }
    let plan = LAST_PLAN.with(|last| -> Result<Rc<sh_integrals::SurfacePlan>> {
        let mut last = last.borrow_mut();
        match &*last {
            Some(p) if p.surface_grid() == q => Ok(p.clone()),
            _ => {
                let p = Rc::new(sh_integrals::SurfacePlan::new(q)?);
                *last = Some(p.clone());
                Ok(p)
            }
        }
    })?;
    describe_sh_with(c, &plan)
}

/// The largest plan (latitudes × Legendre values per latitude) [`describe_sh`] keeps per thread.
const PLAN_CACHE_ENTRIES: usize = 1 << 20;

thread_local! {
    /// The plan of the grid [`describe_sh`] used last on this thread (the same plan
    /// [`sh_plan`] builds: the same numbers; a `describe` run of many grains of one degree
    /// builds it once per thread instead of once per grain).
    static LAST_PLAN: RefCell<Option<Rc<sh_integrals::SurfacePlan>>> = const { RefCell::new(None) };
}

/// The grid plan [`describe_sh`] uses for degree `lmax` with `opt`: build it once for many
/// grains of one degree and call [`describe_sh_with`].
///
/// # Errors
/// As [`sh_integrals::SurfaceGrid::for_lmax`] and [`sh_integrals::SurfacePlan::new`].
pub fn sh_plan(lmax: usize, opt: &ShOptions) -> Result<sh_integrals::SurfacePlan> {
    sh_integrals::SurfacePlan::new(sh_integrals::SurfaceGrid::for_lmax(lmax, opt.oversampling)?)
}

/// [`describe_sh`] on a prepared plan: the same descriptors, bit for bit, when `plan` is
/// [`sh_plan`]`(c.lmax(), opt)`.
///
/// # Errors
/// As [`describe_sh`]; [`Error::Mismatch`] when `c` has a higher degree than the plan.
pub fn describe_sh_with(c: &Coeffs, plan: &sh_integrals::SurfacePlan) -> Result<Descriptors> {
    let s = sh_integrals::ShSurface::with_plan(c, plan)?;
    let mp = s.mass_properties();
    if !(mp.volume > 0.0) {
        return Err(Error::Numeric(format!("SH volume {:e} is not positive", mp.volume)));
    }
    let area = s.area();
    let (convexity, _) = s.convexity()?;
    let scale = s.r.iter().fold(0.0f64, |a, &b| a.max(b));
    let ins = inscribed_sh::inscribed_sphere_sh(c, &s, mp.centroid, 1e-9 * scale)?;
    let k2: Vec<f64> = s.curv.iter().map(|v| v.k2).collect();
    let ih: f64 = s.curv.iter().zip(&s.area_weight).map(|(v, a)| v.h * a).sum();
    let ik: f64 = s.curv.iter().zip(&s.area_weight).map(|(v, a)| v.k * a).sum();
    finish(Repr::Sh, mp, area, convexity, convexity * mp.volume, ins, &k2, &s.area_weight, ih / area, ik / area, ik / (4.0 * PI))
}

#[allow(clippy::too_many_arguments)]
fn finish(
    repr: Repr,
    mp: crate::mesh::mass::MassProperties,
    area: f64,
    convexity: f64,
    hull_volume: f64,
    ins: inscribed::InscribedSphere,
    k2: &[f64],
    w: &[f64],
    mean_h: f64,
    mean_k: f64,
    gauss_bonnet: f64,
) -> Result<Descriptors> {
    let (moments, axes) = ellipsoid::principal_moments(&mp.inertia)?;
    let semi_axes = crate::frame::equivalent_ellipsoid(mp.volume, moments)?;
    let kis = 1.0 / ins.radius;
    let total: f64 = w.iter().sum();
    let corner: f64 = k2.iter().zip(w).filter(|(k, _)| k.abs() >= kis).map(|(_, a)| a).sum();
    Ok(Descriptors {
        repr,
        volume: mp.volume,
        area,
        centroid: mp.centroid,
        inertia: mp.inertia,
        moments,
        axes,
        semi_axes,
        ei: semi_axes[1] / semi_axes[2],
        fi: semi_axes[0] / semi_axes[1],
        sphericity: sphericity::sphericity(mp.volume, area),
        hull_volume,
        convexity,
        inscribed_center: ins.center,
        inscribed_radius: ins.radius,
        roundness: roundness::roundness(k2, w, kis),
        mean_h,
        mean_k,
        gauss_bonnet,
        corner_fraction: corner / total,
    })
}

/// Checks that no two faces of the mesh cross or touch away from their shared edges (volume,
/// inertia and curvature of such a surface are not those of a solid).
///
/// # Errors
/// [`Error::Mesh`] naming the first intersecting pair of faces (0-based indices).
pub fn check_no_self_intersection(mesh: &Mesh) -> Result<()> {
    match crate::mesh::selfintersect::self_intersections(mesh, 1).first() {
        None => Ok(()),
        Some(&(f, g)) => Err(Error::Mesh(format!(
            "faces {f} {:?} and {g} {:?} intersect: the mesh is self-intersecting (repair it, e.g. remove the intersecting faces and fill the holes)",
            mesh.triangles[f as usize], mesh.triangles[g as usize]
        ))),
    }
}

pub use crate::mesh::topology::check_closed;
