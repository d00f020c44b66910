//! An SH grain moved into its principal frame: the same frame, axis order and sign rule as
//! `shgrain fit` ([`crate::frame::frame_from_moments`]), computed from the series itself.
//!
//! # Method
//! 1. Volume, centroid and inertia of the series are integrated exactly on a Gauss–Legendre
//!    grid ([`ShSurface::mass_properties`]), the third central moments likewise
//!    ([`ShSurface::third_moments`], exact with the grid used here: `nlat = 3L+3`).
//! 2. **Centroid.** A translation is not a rotation of the series: when the centroid `x̄` is
//!    farther than [`CENTROID_TOLERANCE`]`·R_eq` from the origin (`R_eq = (3V/4π)^{1/3}`), the
//!    surface is re-expanded about `x̄` ([`recentre`]): rays from `x̄` along the directions of an
//!    oversampled Gauss–Legendre grid are intersected with the surface ([`ray_radius`], a root
//!    of the band-limited `r`), and the radii are analysed to the same `lmax`. Truncation leaves
//!    the new series' centroid a little off, so the **input** is re-expanded again about the
//!    centre corrected by that residual (at most [`MAX_RECENTRING_PASSES`] times, never
//!    compounding truncations) until the residual is below the tolerance. Below the
//!    tolerance nothing is re-expanded (the pose says so: `recentring_passes == 0`). Before each
//!    pass the grain must be star-shaped about `x̄`: `(x − x̄)·n > 0` at every node of the
//!    integration grid, else [`Error::Numeric`] (the ray from the centroid would cross the
//!    surface more than once).
//! 3. **Rotation.** The axes come from the inertia tensor and third moments of the recentred
//!    series by [`crate::frame::frame_from_moments`] (largest inertia on x, smallest on z,
//!    third moments ≥ 0, right-handed), and the series is rotated exactly by its Wigner-D
//!    matrices ([`super::rotate`]).
//!
//! # Accuracy
//! The rotation is exact to rounding; the re-expansion is not (the translated radius is not
//! band-limited): its error is the part of the translated surface above `lmax` aliased by the
//! grid, measured in docs/frame.md. The output's inertia tensor is diagonal to rounding and
//! its volume equals the input's up to that truncation.

use super::grid::GaussLegendreGrid;
use super::rotate::WignerD;
use super::transform::{PointEval, Transform};
use super::{Coeffs, Conventions, FrameKind};
use crate::descriptors::sh_integrals::{ShSurface, SurfaceGrid};
use crate::error::{Error, Result};
use crate::frame::{frame_from_moments, Frame};
use crate::mesh::mass::{dot, MassProperties};
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::borrow::Cow;
use std::f64::consts::PI;

/// A centroid closer to the origin than this many `R_eq` is left in place (no re-expansion).
/// At `1e-6` the skipped translation changes the coefficients by ≲ 1e-6 relative, a thousand
/// times below a fit's discretisation error (~1e-3); the re-expansions stop at the same bound.
pub const CENTROID_TOLERANCE: f64 = 1e-6;

/// The most re-expansion passes about the (corrected) centroid. Each pass re-expands the input
/// about the centre corrected by the previous result's residual centroid; measured on THAMES
/// sika-cement07 the residual falls by ≈ 50× per pass (docs/frame.md).
pub const MAX_RECENTRING_PASSES: usize = 6;

/// Default oversampling of the re-expansion grid: `nlat = ⌈2(L+1)⌉`, `nlon = 2·nlat − 1`.
pub const DEFAULT_OVERSAMPLING: f64 = 2.0;

/// Where an input set was relative to its principal frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalPose {
    /// The principal frame in the input's coordinates ([`Frame::rotation`] rows are the local
    /// axes, local = `R·(p − centroid)`), with the volume, principal inertias, semi-axes and
    /// third moments of the output series.
    pub frame: Frame,
    /// Distance of the input's centroid from its origin, in units of `R_eq`.
    pub offset: f64,
    /// Rotation angle of [`Frame::rotation`] (radians, in `[0, π]`).
    pub angle: f64,
    /// Re-expansions about the centroid (0 when the offset was below [`CENTROID_TOLERANCE`]).
    pub recentring_passes: usize,
    /// Centroid offset of the output series (units of `R_eq`).
    pub residual_offset: f64,
}

/// The exact mass properties and surface samples of a series (star-shaped about the origin).
fn surface(c: &Coeffs) -> Result<ShSurface> {
    ShSurface::new(c, SurfaceGrid::for_lmax(c.lmax(), 3.0)?)
}

fn r_eq(mp: &MassProperties) -> f64 {
    (3.0 * mp.volume / (4.0 * PI)).cbrt()
}

/// Checks that every node of `s` sees `centre` on its inner side: `(x − centre)·n > 0`.
fn check_star_shaped_about(s: &ShSurface, centre: [f64; 3]) -> Result<()> {
    let g = &s.grid;
    for (i, c) in s.curv.iter().enumerate() {
        let d = [c.point[0] - centre[0], c.point[1] - centre[1], c.point[2] - centre[2]];
        let q = dot(d, c.normal) / dot(d, d).sqrt();
        if !(q > 0.0) {
            let (j, k) = (i / g.nlon, i % g.nlon);
            return Err(Error::Numeric(format!(
                "the grain is not star-shaped about its centroid ({:.4e}, {:.4e}, {:.4e}): at θ = {:.4}, φ = {:.4} the surface faces \
                 away from it (cos = {q:.3e}), so a ray from the centroid crosses the surface more than once",
                centre[0],
                centre[1],
                centre[2],
                g.theta(k),
                g.phi(j)
            )));
        }
    }
    Ok(())
}

fn angles_of(p: [f64; 3]) -> (f64, f64, f64) {
    let n = dot(p, p).sqrt();
    (p[1].atan2(p[0]), (p[2] / n).clamp(-1.0, 1.0).acos(), n)
}

/// Distance `t > 0` from `centre` to the surface `r = Σ c_i Y_i` along the unit direction `u`:
/// the root of `F(t) = |p| − r(p/|p|)`, `p = centre + t·u`. Secant iterations start from the
/// first-order guess `t₀ = r(u) − centre·u` and one fixed-point step (for a small offset they
/// converge in 3–4 evaluations); if they leave `t > 0` or do not settle to 1e-14 relative in 12
/// steps, the root is bracketed around `t₀` (`F(0) < 0` as the centre is inside, `F > 0` beyond
/// the surface) and refined by the Illinois variant of regula falsi. For a grain star-shaped
/// about `centre` the root is unique.
///
/// # Errors
/// [`Error::Numeric`] when the centre is not inside the surface or no crossing is found
/// within `100·r_max` (not a closed star-shaped surface).
pub fn ray_radius(pe: &mut PointEval, c: &[f64], centre: [f64; 3], u: [f64; 3]) -> Result<f64> {
    let f = |pe: &mut PointEval, t: f64| {
        let p = [centre[0] + t * u[0], centre[1] + t * u[1], centre[2] + t * u[2]];
        let (th, ph, n) = angles_of(p);
        if n == 0.0 {
            return -pe.eval(c, 0.0, 0.0);
        }
        n - pe.eval(c, th, ph)
    };
    let (th, ph, _) = angles_of(u);
    let r_u = pe.eval(c, th, ph);
    let (cu, cc) = (dot(centre, u), dot(centre, centre));
    let t0 = (r_u - cu).max(0.0);
    let f0 = f(pe, t0);
    // one fixed-point step: the surface radius ρ = |p0| − F(t0) seen at t0, reached along the ray
    let p0 = [centre[0] + t0 * u[0], centre[1] + t0 * u[1], centre[2] + t0 * u[2]];
    let rho = dot(p0, p0).sqrt() - f0;
    let disc = cu * cu - cc + rho * rho;
    if disc >= 0.0 && rho > 0.0 {
        let (mut a, mut fa) = (t0, f0);
        let mut b = -cu + disc.sqrt();
        let mut fb = f(pe, b);
        for _ in 0..12 {
            if fb == 0.0 {
                return Ok(b);
            }
            if fb == fa || !(b > 0.0) || !fb.is_finite() {
                break;
            }
            let t = b - fb * (b - a) / (fb - fa);
            if !(t > 0.0) || !t.is_finite() {
                break;
            }
            if (t - b).abs() <= 1e-14 * t {
                return Ok(t);
            }
            (a, fa) = (b, fb);
            b = t;
            fb = f(pe, b);
        }
    }
    bracketed_root(pe, &f, centre, u, t0, f0, r_u)
}

/// The bracketed fallback of [`ray_radius`]: widen `[lo, hi]` around `t0` until `F` changes sign,
/// then Illinois regula falsi.
fn bracketed_root(
    pe: &mut PointEval,
    f: &impl Fn(&mut PointEval, f64) -> f64,
    centre: [f64; 3],
    u: [f64; 3],
    t0: f64,
    f0: f64,
    r_u: f64,
) -> Result<f64> {
    let off = dot(centre, centre).sqrt();
    let scale = r_u.abs().max(off).max(f64::MIN_POSITIVE);
    // bracket [lo, hi] with F(lo) < 0 < F(hi), starting at the guess and widening
    let (mut lo, mut flo, mut hi, mut fhi);
    let mut step = 2.0 * off + 1e-6 * scale;
    if f0 < 0.0 {
        (lo, flo) = (t0, f0);
        hi = t0 + step;
        fhi = f(pe, hi);
        while !(fhi > 0.0) {
            (lo, flo) = (hi, fhi);
            step *= 2.0;
            hi += step;
            if hi > 100.0 * scale || !fhi.is_finite() {
                return Err(Error::Numeric(format!(
                    "no surface crossing from ({:.4e}, {:.4e}, {:.4e}) along ({:.4}, {:.4}, {:.4}): the series is not a closed star-shaped surface",
                    centre[0], centre[1], centre[2], u[0], u[1], u[2]
                )));
            }
            fhi = f(pe, hi);
        }
    } else {
        (hi, fhi) = (t0, f0);
        lo = (t0 - step).max(0.0);
        flo = f(pe, lo);
        while !(flo < 0.0) {
            if lo == 0.0 {
                return Err(Error::Numeric(format!(
                    "the point ({:.4e}, {:.4e}, {:.4e}) is not inside the series' surface",
                    centre[0], centre[1], centre[2]
                )));
            }
            (hi, fhi) = (lo, flo);
            step *= 2.0;
            lo = (lo - step).max(0.0);
            flo = f(pe, lo);
        }
    }
    // Illinois: regula falsi that halves the stale end's value, superlinear
    let mut side = 0i8;
    for _ in 0..100 {
        let t = (lo * fhi - hi * flo) / (fhi - flo);
        if hi - lo <= 1e-14 * hi {
            break;
        }
        let ft = f(pe, t);
        if ft == 0.0 {
            return Ok(t);
        }
        if ft < 0.0 {
            (lo, flo) = (t, ft);
            if side == -1 {
                fhi *= 0.5;
            }
            side = -1;
        } else {
            (hi, fhi) = (t, ft);
            if side == 1 {
                flo *= 0.5;
            }
            side = 1;
        }
        if ft.abs() <= 1e-15 * scale {
            return Ok(t);
        }
    }
    Ok((lo * fhi - hi * flo) / (fhi - flo))
}

/// The same surface expanded about `centre` (a point inside it about which it is star-shaped):
/// radii from `centre` along the directions of `GaussLegendreGrid::for_lmax(L, oversampling)` by
/// [`ray_radius`], analysed to the same degree. Conventions are kept.
///
/// # Errors
/// As [`ray_radius`] and [`GaussLegendreGrid::for_lmax`].
///
/// # Performance
/// `nlat·nlon` rays of ≈ 10 point evaluations of `O(L²)` each (≈ 0.1 s at L = 30 with the
/// default oversampling), in parallel over latitudes.
pub fn recentre(c: &Coeffs, centre: [f64; 3], oversampling: f64) -> Result<Coeffs> {
    let l = c.lmax();
    let grid = GaussLegendreGrid::for_lmax(l, oversampling)?;
    let dirs = grid.directions();
    let nlon = grid.nlon;
    let rows: Vec<Result<Vec<f64>>> = dirs
        .par_chunks(nlon)
        .map_init(|| PointEval::new(l), |pe, row| row.iter().map(|&u| ray_radius(pe, &c.values, centre, u)).collect())
        .collect();
    let mut r = Vec::with_capacity(dirs.len());
    for row in rows {
        r.extend(row?);
    }
    let values = Transform::new(l, grid)?.analyze(&r)?;
    Coeffs::new(values, c.conventions.clone())
}

/// Rotation angle of a rotation matrix, `acos((tr R − 1)/2)` in `[0, π]`.
pub fn rotation_angle(r: &[[f64; 3]; 3]) -> f64 {
    ((r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

/// `c` expressed in its principal frame (the frame and sign rule of `shgrain fit`), with the
/// pose of the input; the output is labelled [`FrameKind::Principal`]. Uses
/// [`DEFAULT_OVERSAMPLING`] for a re-expansion about the centroid.
///
/// # Errors
/// [`Error::Mismatch`] for an unsupported convention; [`Error::Numeric`] when `r ≤ 0`
/// somewhere (not star-shaped about the origin) or the grain is not star-shaped about its
/// centroid; as [`frame_from_moments`].
///
/// # Example
/// ```
/// use shgrain::sh::{analytic::Shape, principal::to_principal_frame, rotate::rotate};
/// let c = Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 }.coefficients(8, 4.0).unwrap();
/// let turned = rotate(&c, &[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
/// let (back, pose) = to_principal_frame(&turned).unwrap();
/// // the ellipsoid's axes are back on x, y, z (their signs are free: its third moments vanish)
/// assert_eq!(pose.recentring_passes, 0);
/// assert!((back.get(2, 0) - c.get(2, 0)).abs() < 1e-12 && (back.get(2, 2) - c.get(2, 2)).abs() < 1e-12);
/// ```
pub fn to_principal_frame(c: &Coeffs) -> Result<(Coeffs, PrincipalPose)> {
    to_principal_frame_with(c, DEFAULT_OVERSAMPLING)
}

/// [`to_principal_frame`] with the re-expansion grid's oversampling (≥ 1).
///
/// # Errors
/// As [`to_principal_frame`]; [`Error::Param`] for a bad oversampling.
pub fn to_principal_frame_with(c: &Coeffs, oversampling: f64) -> Result<(Coeffs, PrincipalPose)> {
    c.conventions.check_supported()?;
    GaussLegendreGrid::for_lmax(0, oversampling)?; // validates the oversampling before any work
    let s0 = surface(c)?;
    let mut mp = s0.mass_properties();
    let req = r_eq(&mp);
    let offset = dot(mp.centroid, mp.centroid).sqrt() / req;
    // re-expand the input about `centre`, corrected by the residual centroid of each result
    let (mut cur, mut s_cur) = (c.clone(), None);
    let mut centre = [0.0; 3];
    let mut passes = 0;
    while dot(mp.centroid, mp.centroid).sqrt() > CENTROID_TOLERANCE * req && passes < MAX_RECENTRING_PASSES {
        for k in 0..3 {
            centre[k] += mp.centroid[k];
        }
        check_star_shaped_about(&s0, centre)?;
        cur = recentre(c, centre, oversampling)?;
        passes += 1;
        let s = surface(&cur)?;
        mp = s.mass_properties();
        s_cur = Some(s);
    }
    let s = s_cur.as_ref().unwrap_or(&s0);
    let shift = centre;
    let residual_offset = dot(mp.centroid, mp.centroid).sqrt() / req;
    let t = s.third_moments(mp.centroid);
    let third = |axes: &[[f64; 3]; 3]| axes.map(|u| third_moment_along(&t, u));
    let centroid = [0, 1, 2].map(|k| shift[k] + mp.centroid[k]);
    let frame = frame_from_moments(mp.volume, centroid, &mp.inertia, third).map_err(|e| match e {
        Error::Mesh(m) => Error::Numeric(m),
        e => e,
    })?;
    let values = WignerD::new(&frame.rotation, cur.lmax())?.apply(&cur.values)?;
    let mut conventions = cur.conventions.clone();
    conventions.frame = FrameKind::Principal;
    let angle = rotation_angle(&frame.rotation);
    Ok((Coeffs::new(values, conventions)?, PrincipalPose { frame, offset, angle, recentring_passes: passes, residual_offset }))
}

/// `Σ T_abc u_a u_b u_c`: the third central moment along the unit axis `u`.
pub fn third_moment_along(t: &[[[f64; 3]; 3]; 3], u: [f64; 3]) -> f64 {
    let mut s = 0.0;
    for a in 0..3 {
        for b in 0..3 {
            for c in 0..3 {
                s += t[a][b][c] * u[a] * u[b] * u[c];
            }
        }
    }
    s
}

/// [`to_principal_frame`] for every set of a population (each `(lmax+1)²` values in
/// `conventions`), in parallel; sets and poses keep the input order and do not depend on the
/// thread count.
///
/// # Errors
/// The first failing grain's error (in input order), naming the grain: `names[i]` when given
/// (e.g. its file), else its 1-based number.
pub fn sets_to_principal_frame(
    sets: &[Vec<f64>],
    conventions: &Conventions,
    names: Option<&[String]>,
) -> Result<(Vec<Vec<f64>>, Vec<PrincipalPose>)> {
    conventions.check_supported()?;
    let res: Vec<Result<(Coeffs, PrincipalPose)>> =
        sets.par_iter().map(|v| to_principal_frame(&Coeffs::new(v.clone(), conventions.clone())?)).collect();
    let mut out = Vec::with_capacity(sets.len());
    let mut poses = Vec::with_capacity(sets.len());
    for (i, r) in res.into_iter().enumerate() {
        let (g, pose) = r.map_err(|e| {
            let name = names.and_then(|n| n.get(i)).map_or_else(|| format!("grain {}", i + 1), |n| format!("grain {n}"));
            for_grain(e, &name)
        })?;
        out.push(g.values);
        poses.push(pose);
    }
    Ok((out, poses))
}

/// [`sets_to_principal_frame`] for a coefficient matrix (one grain per row).
///
/// # Errors
/// [`Error::Mismatch`] when the column count does not match `conventions.lmax`; as
/// [`sets_to_principal_frame`].
pub fn rows_to_principal_frame(c: &DMatrix<f64>, conventions: &Conventions) -> Result<(DMatrix<f64>, Vec<PrincipalPose>)> {
    let d = super::n_coeffs(conventions.lmax);
    if c.ncols() != d {
        return Err(Error::Mismatch(format!("{} coefficients per grain, lmax {} needs {d}", c.ncols(), conventions.lmax)));
    }
    let sets: Vec<Vec<f64>> = (0..c.nrows()).map(|i| c.row(i).iter().copied().collect()).collect();
    let (out, poses) = sets_to_principal_frame(&sets, conventions, None)?;
    Ok((DMatrix::from_fn(c.nrows(), d, |i, j| out[i][j]), poses))
}

/// The error `e` with the grain named at the start of its message.
fn for_grain(e: Error, name: &str) -> Error {
    let p = |m: String| format!("{name}: {m}");
    match e {
        Error::Io(m) => Error::Io(p(m)),
        Error::Parse(m) => Error::Parse(p(m)),
        Error::Mesh(m) => Error::Mesh(p(m)),
        Error::Param(m) => Error::Param(p(m)),
        Error::Numeric(m) => Error::Numeric(p(m)),
        Error::Mismatch(m) => Error::Mismatch(p(m)),
        Error::Empty(m) => Error::Empty(p(m)),
    }
}

/// A population in the principal frame: borrowed unchanged when `conventions.frame` is already
/// [`FrameKind::Principal`], else every row moved by [`to_principal_frame`] (in parallel, input
/// order) and the conventions relabelled. Rows that are not star-shaped about their centroid
/// ([`Error::Numeric`]) are left out; the third value lists the rows kept. `Model::fit` starts
/// with this.
///
/// # Errors
/// Errors of [`to_principal_frame`] other than a grain that is not star-shaped, naming the row.
#[allow(clippy::type_complexity)] // (table, conventions, rows kept): each part named in the doc
pub fn population_in_principal_frame<'a>(
    c: &'a DMatrix<f64>,
    conventions: &'a Conventions,
) -> Result<(Cow<'a, DMatrix<f64>>, Cow<'a, Conventions>, Vec<usize>)> {
    if conventions.frame == FrameKind::Principal {
        return Ok((Cow::Borrowed(c), Cow::Borrowed(conventions), (0..c.nrows()).collect()));
    }
    let res: Vec<Result<Vec<f64>>> = (0..c.nrows())
        .into_par_iter()
        .map(|i| Ok(to_principal_frame(&Coeffs::new(c.row(i).iter().copied().collect(), conventions.clone())?)?.0.values))
        .collect();
    let mut rows = Vec::new();
    let mut kept = Vec::new();
    for (i, r) in res.into_iter().enumerate() {
        match r {
            Ok(v) => {
                rows.push(v);
                kept.push(i);
            }
            Err(Error::Numeric(_)) => {}
            Err(e) => return Err(for_grain(e, &format!("grain {}", i + 1))),
        }
    }
    let m = DMatrix::from_fn(rows.len(), c.ncols(), |i, j| rows[i][j]);
    let mut cv = conventions.clone();
    cv.frame = FrameKind::Principal;
    Ok((Cow::Owned(m), Cow::Owned(cv), kept))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::descriptors::sh_integrals::tests::bumpy_grain;
    use crate::sh::rotate::rotate;
    use crate::testing::{bumped_ellipsoid, rotation as rot};

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    /// Checks the output rule: centroid at 0, inertia diagonal and ordered, third moments ≥ 0
    /// (but for at most one reversed for handedness).
    fn assert_principal(c: &Coeffs, tol: f64) {
        let s = surface(c).unwrap();
        let mp = s.mass_properties();
        let req = r_eq(&mp);
        assert!(dot(mp.centroid, mp.centroid).sqrt() <= CENTROID_TOLERANCE * req, "centroid {:?}", mp.centroid);
        let i = mp.inertia;
        let scale = i[0][0];
        for a in 0..3 {
            for b in 0..3 {
                if a != b {
                    assert!(i[a][b].abs() < tol * scale, "I[{a}][{b}] = {:e} of {scale:e}", i[a][b]);
                }
            }
        }
        assert!(i[0][0] >= i[1][1] && i[1][1] >= i[2][2], "{i:?}");
        let t = s.third_moments(mp.centroid);
        let neg = (0..3).filter(|&k| t[k][k][k] < 0.0).count();
        assert!(neg <= 1, "third moments {:?}", [t[0][0][0], t[1][1][1], t[2][2][2]]);
    }

    #[test]
    fn third_moments_of_a_shifted_sphere_vanish_and_of_a_grain_match_the_mesh() {
        // the grid polyhedron of the series is an independent reference (O(h²) close)
        let c = bumpy_grain();
        let s = ShSurface::new(&c, SurfaceGrid::for_lmax(12, 3.0).unwrap()).unwrap();
        let mp = s.mass_properties();
        let t = s.third_moments(mp.centroid);
        let fine = ShSurface::new(&c, SurfaceGrid { lmax: 12, nlat: 400, nlon: 799 }).unwrap();
        let m = fine.grid_mesh();
        let f = crate::frame::principal_frame(&m).unwrap();
        let along: Vec<f64> = f.rotation.iter().map(|&u| third_moment_along(&t, u)).collect();
        // scale: V·R_eq³ (the size of ∫|x − x̄|³dV); the polyhedron's error is O(h²) ≈ 1e-4 of it
        let scale = f.volume * 3.0 * f.volume / (4.0 * PI);
        for k in 0..3 {
            assert!((along[k] - f.third_moments[k]).abs() < 1e-3 * scale, "{along:?} vs {:?}", f.third_moments);
        }
        // exactness: a finer grid gives the same tensor to rounding
        let t2 = fine.third_moments(fine.mass_properties().centroid);
        for a in 0..3 {
            for b in 0..3 {
                for cc in 0..3 {
                    assert!((t[a][b][cc] - t2[a][b][cc]).abs() < 1e-12, "{} vs {}", t[a][b][cc], t2[a][b][cc]);
                }
            }
        }
    }

    #[test]
    fn a_rotated_principal_set_comes_back_exactly() {
        let (p, pose0) = to_principal_frame(&bumpy_grain()).unwrap();
        assert!(pose0.recentring_passes >= 1 && pose0.offset > 1e-3, "{pose0:?}");
        assert_principal(&p, 1e-12);
        // fixed point
        let (p2, pose) = to_principal_frame(&p).unwrap();
        assert_eq!(pose.recentring_passes, 0);
        assert!(max_abs_diff(&p.values, &p2.values) < 1e-10 * p.values[0], "{:e}", max_abs_diff(&p.values, &p2.values));
        assert!(pose.angle < 1e-10, "{}", pose.angle);
        // any rotation of it comes back, with the pose's rotation the inverse
        for q in [rot(0.3, -1.1, 2.0), rot(2.9, 0.4, -0.7), rot(0.0, 0.0, std::f64::consts::PI)] {
            let turned = rotate(&p, &q).unwrap();
            let (back, pose) = to_principal_frame(&turned).unwrap();
            assert!(max_abs_diff(&back.values, &p.values) < 1e-10 * p.values[0], "{:e}", max_abs_diff(&back.values, &p.values));
            for i in 0..3 {
                for j in 0..3 {
                    assert!((pose.frame.rotation[i][j] - q[j][i]).abs() < 1e-10, "{:?} vs {q:?}", pose.frame.rotation);
                }
            }
        }
    }

    /// A smooth asymmetric grain at lmax 30: an ellipsoid 1 × 1.1 × 1.25 (its spectrum falls
    /// ~10× per two degrees) plus low-degree terms, its centroid 0.014 off the origin.
    fn smooth_grain() -> Coeffs {
        let mut c = crate::sh::analytic::Shape::Ellipsoid { a: 1.0, b: 1.1, c: 1.25 }.coefficients(30, 2.0).unwrap();
        for (l, m, v) in [(1, 0, 0.05), (2, 1, 0.03), (3, 1, 0.04), (3, -2, 0.02)] {
            c.values[crate::sh::index(l, m)] += v;
        }
        c
    }

    #[test]
    fn recentring_moves_the_surface_and_keeps_volume() {
        let (p, pose0) = to_principal_frame(&smooth_grain()).unwrap();
        assert!(pose0.recentring_passes >= 1, "{pose0:?}");
        let v0 = surface(&p).unwrap().mass_properties().volume;
        // expand about a point off the centroid: the new series' centroid is minus that point
        let d = [0.05, -0.03, 0.02];
        let moved = recentre(&p, d, 4.0).unwrap();
        let mp = surface(&moved).unwrap().mass_properties();
        assert!((mp.volume / v0 - 1.0).abs() < 1e-9, "{} vs {v0}", mp.volume);
        for k in 0..3 {
            assert!((mp.centroid[k] + d[k]).abs() < 1e-9, "{:?}", mp.centroid);
        }
        // and back to the principal frame: the original set (to the series' own tail, ~1e-13)
        let (back, pose) = to_principal_frame(&moved).unwrap();
        assert!((pose.offset - 0.0616441 / r_eq(&mp)).abs() < 1e-6, "{pose:?}");
        let e = max_abs_diff(&back.values, &p.values) / p.values[0];
        assert!(e < 1e-8, "{e:e}");
    }

    #[test]
    fn matches_fit_of_a_randomly_posed_mesh() {
        // fit (mesh → principal frame → rays) vs input-frame rays → to_principal_frame
        use crate::fit::{fit_mesh, FitOptions};
        let lmax = 16;
        let mut mesh = bumped_ellipsoid(48);
        mesh.transform(&rot(0.9, -0.4, 2.3), [0.12, -0.08, 0.05]);
        let fitted = fit_mesh(&mesh, &FitOptions { lmax, ..Default::default() }).unwrap();
        let input = crate::sh::rotate::tests::sample_about_origin(&mesh, lmax);
        let (p, pose) = to_principal_frame(&input).unwrap();
        let e = max_abs_diff(&p.values, &fitted.coeffs.values) / p.values[0];
        // the two differ by the mesh's discretisation (h ≈ 0.03) and the truncation at lmax 16
        assert!(e < 2e-3, "max |Δc|/c0 = {e:e}");
        for i in 0..3 {
            for j in 0..3 {
                assert!((pose.frame.rotation[i][j] - fitted.frame.rotation[i][j]).abs() < 5e-3, "{pose:?} vs {:?}", fitted.frame);
            }
            assert!((pose.frame.centroid[i] - fitted.frame.centroid[i]).abs() < 1e-3, "{pose:?} vs {:?}", fitted.frame);
        }
    }

    #[test]
    fn non_star_shaped_about_the_centroid_is_refused() {
        // a peanut r = 1 + 1.26 P2(cos φ) + 0.49 cos φ (c0 = √4π, c_1^0 = 1, c_2^0 = 2): star-shaped
        // about the origin (min (x·n)/|x| ≈ 0.2 by a 20,000-point profile), not about its centroid
        // z ≈ 0.95, where the waist below it faces away (min ≈ −0.41)
        let mut c = Coeffs::zeros(4, FrameKind::Input);
        c.values[0] = (4.0 * PI).sqrt();
        c.values[crate::sh::index(1, 0)] = 1.0;
        c.values[crate::sh::index(2, 0)] = 2.0;
        check_star_shaped_about(&surface(&c).unwrap(), [0.0; 3]).unwrap();
        match to_principal_frame(&c) {
            Err(e) => assert!(e.to_string().contains("not star-shaped about its centroid"), "{e}"),
            Ok((_, pose)) => panic!("accepted: {pose:?}"),
        }
        let bad = Coeffs::zeros(3, FrameKind::Input);
        assert!(to_principal_frame(&bad).unwrap_err().to_string().contains("star-shaped"));
        assert!(to_principal_frame_with(&bumpy_grain(), 0.5).is_err());
    }

    #[test]
    fn batches_keep_order_and_name_the_bad_grain() {
        // a principal set and a rotation of it (no re-expansion: both come back exactly)
        let (g, _) = to_principal_frame(&bumpy_grain()).unwrap();
        let sets = vec![g.values.clone(), rotate(&g, &rot(0.2, 0.3, 0.4)).unwrap().values];
        let (out, poses) = sets_to_principal_frame(&sets, &g.conventions, None).unwrap();
        assert_eq!(poses.len(), 2);
        assert!(max_abs_diff(&out[0], &out[1]) < 1e-10 * out[0][0]);
        assert_eq!(out[0], to_principal_frame(&g).unwrap().0.values);
        let bad = vec![g.values.clone(), vec![0.0; g.values.len()]];
        let e = sets_to_principal_frame(&bad, &g.conventions, None).unwrap_err();
        assert!(e.to_string().contains("grain 2:"), "{e}");
        let names = vec!["a.anm".to_string(), "b.anm".to_string()];
        let e = sets_to_principal_frame(&bad, &g.conventions, Some(&names)).unwrap_err();
        assert!(e.to_string().contains("grain b.anm: ") && e.to_string().contains("star-shaped"), "{e}");
        let m = DMatrix::from_fn(2, sets[0].len(), |i, j| sets[i][j]);
        let mut input = g.conventions.clone();
        input.frame = FrameKind::Input;
        let (pm, cv, kept) = population_in_principal_frame(&m, &input).unwrap();
        assert_eq!(cv.frame, FrameKind::Principal);
        assert_eq!(kept, vec![0, 1]);
        assert_eq!(pm.row(1).iter().copied().collect::<Vec<f64>>(), out[1]);
        let (same, _, all) = population_in_principal_frame(&pm, &cv).unwrap();
        assert!(matches!(same, Cow::Borrowed(_)));
        assert_eq!(all, vec![0, 1]);
    }
}
