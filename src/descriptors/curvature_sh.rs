//! Curvature of a radial surface `x(θ, φ) = r(θ, φ)·u(θ, φ)` (thesis appendix B.3,
//! eqs. B.9–B.20), from `r` and its first and second derivatives.
//!
//! The thesis's appendix (corrected from Garboczi 2002) differentiates the unit normal; the
//! printed B.16 still carries typos (e.g. `sin²θ` for `sin²φ` in `d1`, a lost `φ` in `d2`).
//! We use the equivalent and shorter route through the second derivatives of the position,
//! which needs no normal derivative: with `u = (cosθ sinφ, sinθ sinφ, cosφ)`,
//!
//! * `x_θ = r_θ u + r u_θ`, `x_φ = r_φ u + r u_φ` (B.10, B.11);
//! * `x_θθ = r_θθ u + 2 r_θ u_θ + r u_θθ`, `x_θφ = r_θφ u + r_θ u_φ + r_φ u_θ + r u_θφ`,
//!   `x_φφ = r_φφ u + 2 r_φ u_φ − r u`;
//! * outward normal `n = x_φ × x_θ / |x_φ × x_θ|` (B.12), `|x_φ × x_θ| = r √(r_θ² + (r² +
//!   r_φ²) sin²φ)` (the area element of eq. 3.3);
//! * first fundamental form `E = x_φ·x_φ, F = x_φ·x_θ, G = x_θ·x_θ` (B.17), second
//!   fundamental form `L = −x_φφ·n, M = −x_θφ·n, N = −x_θθ·n` (B.18 since `x_φ·n = 0`
//!   gives `−x_φ·n_φ = x_φφ·n`; the sign is chosen so that curvatures are **positive on
//!   convex parts**: a sphere of radius R has `κ1 = κ2 = H = 1/R`, `K = 1/R²`);
//! * `H = (LG − 2MF + NE) / 2(EG − F²)`, `K = (LN − M²)/(EG − F²)` (B.20), and `κ1 ≤ κ2`
//!   the eigenvalues of the Weingarten matrix B.19. They are computed from the shape operator
//!   written in an orthonormal tangent basis (`e1 = x_φ/√E`), a symmetric 2×2 matrix, so
//!   that `κ2 − κ1 = 2√(((s11 − s22)/2)² + s12²)` has no cancellation at umbilics (a naive
//!   `√(H² − K)` is ~1e-8 wrong on a sphere).

use crate::mesh::mass::{cross, dot};
use crate::sh::transform::PointDerivs;

/// Curvatures and geometry of a radial surface at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialCurvature {
    /// Smaller principal curvature (1/length; positive = convex).
    pub k1: f64,
    /// Larger principal curvature.
    pub k2: f64,
    /// Mean curvature `(κ1+κ2)/2`.
    pub h: f64,
    /// Gaussian curvature `κ1κ2`.
    pub k: f64,
    /// Surface point `r·u`.
    pub point: [f64; 3],
    /// Unit outward normal.
    pub normal: [f64; 3],
    /// `|x_φ × x_θ|`: area per unit `dφ dθ` (divide by `sin φ` for area per steradian).
    pub jacobian: f64,
}

/// Curvature at `(θ, φ)` from the value and derivatives of `r` there.
///
/// At a point where the surface is singular (`r ≤ 0` or a vanishing Jacobian) every field is
/// NaN; callers flag that (a non-star-shaped series).
pub fn radial_curvature(d: &PointDerivs, theta: f64, phi: f64) -> RadialCurvature {
    radial_curvature_trig(d, &Trig::new(theta, phi))
}

/// `sin`/`cos` of a direction `(θ, φ)` (what [`radial_curvature`] and [`radial_point`] need of
/// it; a grid computes them once per node for every grain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    /// `(sin θ, cos θ)`.
    pub theta: (f64, f64),
    /// `(sin φ, cos φ)`.
    pub phi: (f64, f64),
}

impl Trig {
    /// `θ.sin_cos()` and `φ.sin_cos()`.
    pub fn new(theta: f64, phi: f64) -> Self {
        Trig { theta: theta.sin_cos(), phi: phi.sin_cos() }
    }

    /// `u`, `u_θ`, `u_φ` of `u = (cosθ sinφ, sinθ sinφ, cosφ)`.
    fn frame(&self) -> [[f64; 3]; 3] {
        let ((st, ct), (sp, cp)) = (self.theta, self.phi);
        [[ct * sp, st * sp, cp], [-st * sp, ct * sp, 0.0], [ct * cp, st * cp, -sp]]
    }
}

/// `x_θ`, `x_φ` and `x_φ × x_θ` from `r`, `r_θ`, `r_φ` and the frame `u, u_θ, u_φ`.
fn tangents(r: f64, r_t: f64, r_p: f64, [u, ut, up]: &[[f64; 3]; 3]) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let mut xt = [0.0; 3];
    let mut xp = [0.0; 3];
    for i in 0..3 {
        xt[i] = r_t * u[i] + r * ut[i];
        xp[i] = r_p * u[i] + r * up[i];
    }
    (xt, xp, cross(xp, xt))
}

/// The surface point `r·u` and the Jacobian `|x_φ × x_θ|` from `r` and its first derivatives:
/// the `point` and `jacobian` of [`radial_curvature_trig`], bit for bit (both NaN where that
/// gives NaN), without the second derivatives.
pub fn radial_point(r: f64, r_t: f64, r_p: f64, t: &Trig) -> ([f64; 3], f64) {
    let f = t.frame();
    let (_, _, c) = tangents(r, r_t, r_p, &f);
    let jac = dot(c, c).sqrt();
    if !(r > 0.0) || !(jac > 0.0) || !jac.is_finite() {
        return ([f64::NAN; 3], f64::NAN);
    }
    let u = f[0];
    ([r * u[0], r * u[1], r * u[2]], jac)
}

/// [`radial_curvature`] from the direction's `sin`/`cos`.
pub fn radial_curvature_trig(d: &PointDerivs, t: &Trig) -> RadialCurvature {
    let f = t.frame();
    let [u, ut, up] = f;
    let ((st, ct), (sp, cp)) = (t.theta, t.phi);
    let utt = [-ct * sp, -st * sp, 0.0];
    let utp = [-st * cp, ct * cp, 0.0];
    let r = d.r;
    let (xt, xp, c) = tangents(r, d.r_t, d.r_p, &f);
    let mut xtt = [0.0; 3];
    let mut xtp = [0.0; 3];
    let mut xpp = [0.0; 3];
    for i in 0..3 {
        xtt[i] = d.r_tt * u[i] + 2.0 * d.r_t * ut[i] + r * utt[i];
        xtp[i] = d.r_tp * u[i] + d.r_t * up[i] + d.r_p * ut[i] + r * utp[i];
        xpp[i] = d.r_pp * u[i] + 2.0 * d.r_p * up[i] - r * u[i];
    }
    let jac = dot(c, c).sqrt();
    let nan = RadialCurvature {
        k1: f64::NAN,
        k2: f64::NAN,
        h: f64::NAN,
        k: f64::NAN,
        point: [f64::NAN; 3],
        normal: [f64::NAN; 3],
        jacobian: f64::NAN,
    };
    if !(r > 0.0) || !(jac > 0.0) || !jac.is_finite() {
        return nan;
    }
    let n = [c[0] / jac, c[1] / jac, c[2] / jac];
    let (e, f, g) = (dot(xp, xp), dot(xp, xt), dot(xt, xt));
    let (l, m, nn) = (-dot(xpp, n), -dot(xtp, n), -dot(xtt, n));
    // the shape operator in the orthonormal tangent basis e1 = x_φ/√E, e2 ⟂ e1: symmetric
    // [[sa, sb], [sb, sc]], whose eigenvalues need no cancelling √(H² − K)
    let det = e * g - f * f;
    let sa = l / e;
    let sb = (m - l * f / e) / det.sqrt();
    let sc = (l * f * f / e - 2.0 * m * f + nn * e) / det;
    let h = 0.5 * (sa + sc);
    let k = sa * sc - sb * sb;
    let disc = (0.25 * (sa - sc) * (sa - sc) + sb * sb).sqrt();
    RadialCurvature { k1: h - disc, k2: h + disc, h, k, point: [r * u[0], r * u[1], r * u[2]], normal: n, jacobian: jac }
}

/// Mean and Gaussian curvature of the ellipsoid `x²/a² + y²/b² + z²/c² = 1` at a surface
/// point (positive on a convex surface): with `q = x²/a⁴ + y²/b⁴ + z²/c⁴`,
/// `K = 1/(a²b²c² q²)` and `H = (a² + b² + c² − |x|²) / (2 a²b²c² q^{3/2})` (the general form
/// of thesis eq. 3.24; Weisstein, *Ellipsoid*, MathWorld).
pub fn ellipsoid_curvature(a: f64, b: f64, c: f64, p: [f64; 3]) -> (f64, f64) {
    let q = (p[0] / (a * a)).powi(2) + (p[1] / (b * b)).powi(2) + (p[2] / (c * c)).powi(2);
    let abc2 = (a * b * c).powi(2);
    let h = (a * a + b * b + c * c - dot(p, p)) / (2.0 * abc2 * q.powf(1.5));
    (h, 1.0 / (abc2 * q * q))
}

/// Mean and Gaussian curvature (positive on convex parts) of the level set `F = 1` of
/// `F(x) = Σ |x_i|^q` at a surface point `p` (the smooth cube of thesis eq. 3.26, `q = 2/ε`),
/// by the implicit-surface formulas of Goldman (2005), *Curvature formulas for implicit curves
/// and surfaces*: `K = ∇Fᵀ adj(∇²F) ∇F / |∇F|⁴`, `H = (|∇F|² tr ∇²F − ∇Fᵀ ∇²F ∇F) / 2|∇F|³`
/// (∇²F is diagonal here). Independent of the radial formulas above; used as their check.
pub fn power_surface_curvature(q: f64, p: [f64; 3]) -> (f64, f64) {
    let g: Vec<f64> = p.iter().map(|&x| q * x.abs().powf(q - 1.0) * x.signum()).collect();
    let hd: Vec<f64> = p.iter().map(|&x| q * (q - 1.0) * x.abs().powf(q - 2.0)).collect();
    let g2: f64 = g.iter().map(|v| v * v).sum();
    let gn = g2.sqrt();
    let tr = hd[0] + hd[1] + hd[2];
    let ghg: f64 = (0..3).map(|i| g[i] * g[i] * hd[i]).sum();
    let h = (g2 * tr - ghg) / (2.0 * gn * g2);
    // adjugate of a diagonal matrix: diag(h1h2h3 / hi)
    let adj = [hd[1] * hd[2], hd[0] * hd[2], hd[0] * hd[1]];
    let k = (0..3).map(|i| g[i] * g[i] * adj[i]).sum::<f64>() / (g2 * g2);
    (h, k)
}

/// Principal curvatures `(κ1, κ2)`, `κ1 ≤ κ2`, of the level set of `F(x) = Σ |x_i|^q` at `p`:
/// the eigenvalues of the Hessian restricted to the tangent plane and divided by `|∇F|`
/// (a symmetric 2×2 matrix; no cancelling `√(H² − K)`).
pub fn power_surface_principal(q: f64, p: [f64; 3]) -> (f64, f64) {
    let g = p.map(|x| q * x.abs().powf(q - 1.0) * x.signum());
    let hd = p.map(|x| q * (q - 1.0) * x.abs().powf(q - 2.0));
    let gn = dot(g, g).sqrt();
    let n = g.map(|v| v / gn);
    let e = if n[0].abs() <= n[1].abs() && n[0].abs() <= n[2].abs() {
        [1.0, 0.0, 0.0]
    } else if n[1].abs() <= n[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let t1 = cross(n, e);
    let l = dot(t1, t1).sqrt();
    let t1 = t1.map(|v| v / l);
    let t2 = cross(n, t1);
    let form = |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| a[i] * hd[i] * b[i]).sum::<f64>() / gn;
    let (sa, sb, sc) = (form(t1, t1), form(t1, t2), form(t2, t2));
    let h = 0.5 * (sa + sc);
    let d = (0.25 * (sa - sc) * (sa - sc) + sb * sb).sqrt();
    (h - d, h + d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::analytic::Shape;
    use crate::sh::transform::PointEval;

    #[test]
    fn sphere_curvature_is_one_over_r() {
        let d = PointDerivs { r: 2.0, ..Default::default() };
        for (t, p) in [(0.3, 0.2), (2.0, 1.5), (5.0, 3.0)] {
            let c = radial_curvature(&d, t, p);
            for v in [c.k1, c.k2, c.h] {
                assert!((v - 0.5).abs() < 1e-14, "{c:?}");
            }
            assert!((c.k - 0.25).abs() < 1e-14);
            assert!((c.jacobian - 4.0 * p.sin()).abs() < 1e-14);
        }
    }

    #[test]
    #[allow(clippy::approx_constant)] // 1.5707963 is a test direction near the equator, not π/2
    fn ellipsoid_series_curvature_matches_the_closed_form() {
        // a triaxial ellipsoid: its series converges geometrically, lmax 48 is near rounding
        let (a, b, c) = (1.0, 1.3, 2.0);
        let co = Shape::Ellipsoid { a, b, c }.coefficients(48, 2.0).unwrap();
        let mut pe = PointEval::new(48);
        for (t, p) in [(0.3, 0.4), (1.9, 1.2), (4.0, 2.5), (0.0, 1.5707963), (3.0, 0.05)] {
            let rc = radial_curvature(&pe.eval_d2(&co.values, t, p), t, p);
            let (h, k) = ellipsoid_curvature(a, b, c, rc.point);
            assert!((rc.h - h).abs() < 1e-7 * h && (rc.k - k).abs() < 1e-7 * k, "({t},{p}) H {} vs {h}, K {} vs {k}", rc.h, rc.k);
            // outward normal ∥ ∇(x²/a²+…)
            let gr = [rc.point[0] / (a * a), rc.point[1] / (b * b), rc.point[2] / (c * c)];
            let gn = dot(gr, gr).sqrt();
            assert!((dot(gr, rc.normal) / gn - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn implicit_formulas_agree_with_radial_formulas_on_a_sphere_and_smooth_cube() {
        // q = 2: the unit sphere
        let (h, k) = power_surface_curvature(2.0, [0.6, 0.0, 0.8]);
        assert!((h - 1.0).abs() < 1e-14 && (k - 1.0).abs() < 1e-14);
        let (k1, k2) = power_surface_principal(2.0, [0.6, 0.0, 0.8]);
        assert!((k1 - 1.0).abs() < 1e-14 && (k2 - 1.0).abs() < 1e-14);
        // smooth cube eps = 0.5 (q = 4): radial formulas on a converged series vs implicit
        let co = Shape::SmoothCube { eps: 0.5 }.coefficients(60, 2.0).unwrap();
        let mut pe = PointEval::new(60);
        for (t, p) in [(0.4, 0.9), (2.2, 1.4)] {
            let rc = radial_curvature(&pe.eval_d2(&co.values, t, p), t, p);
            let (h, k) = power_surface_curvature(4.0, rc.point);
            assert!(
                (rc.h - h).abs() < 1e-3 * h.abs() && (rc.k - k).abs() < 1e-3 * k.abs().max(1.0),
                "H {} vs {h}, K {} vs {k}",
                rc.h,
                rc.k
            );
            let (k1, k2) = power_surface_principal(4.0, rc.point);
            assert!(((k1 + k2) / 2.0 - h).abs() < 1e-12 * h.abs() && (k1 * k2 - k).abs() < 1e-12 * k.abs().max(1.0));
        }
    }
}
