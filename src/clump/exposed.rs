//! Integrals of the monomials of degree ≤ 3 over the *exposed* part of the unit sphere: the
//! sphere minus a set of open spherical caps (for one ball of a union, the caps are the parts
//! of its sphere inside the other balls).
//!
//! # Conventions
//! Directions `u` are unit vectors; cap `k` is `{u : u·e_k > κ_k}` (`e_k` unit, `κ_k` the
//! cosine of its angular radius); the exposed region is `E = S² \ ∪ₖ cap_k` and the measure is
//! the solid angle `dΩ` (steradians). Results are `∫_E 1`, `∫_E u_a`, `∫_E u_a u_b` and
//! `∫_E u_a u_b u_c` in the axes of the `e_k`.
//!
//! # Method: exposed arcs and Stokes
//! The boundary of `E` is made of the arcs of the cap circles that lie in no other cap: for
//! each circle the covered parameter intervals (one per crossing cap, in closed form) are
//! merged and their complement kept, so no arc is classified by a sample point. On `S²` minus
//! one point `−N`, `p dΩ = d(G_p dφ)` with `(θ, φ)` polar angles about `N` and
//! `G_p(θ, φ) = ∫₀^θ p sin θ' dθ'` (closed form for monomials). The pole is taken opposite the
//! centre of the largest cap, so `−N` lies in that cap at an angular distance at least its
//! radius from every exposed arc, and `∫_E p dΩ = ∮_{∂E} G_p dφ` exactly. Each arc is split
//! into pieces of at most π/4 and integrated by Gauss–Legendre: the integrands are analytic
//! along the arcs, so the rule converges exponentially (the only approximation).
//!
//! Ties: a circle lying exactly on another cap's circle (equal caps) is covered by the cap of
//! lower index, so coincident boundaries are counted once.

use crate::mesh::mass::{cross, dot, norm};
use std::f64::consts::PI;

/// An open spherical cap `{u : u·e > kappa}` (`e` a unit vector).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cap {
    /// Centre direction (unit).
    pub e: [f64; 3],
    /// Cosine of the angular radius (in (−1, 1) for a proper cap).
    pub kappa: f64,
}

/// `∫_E u^α dΩ` for every monomial of degree ≤ 3 (full symmetric tensors).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    /// `∫_E dΩ` (solid angle of `E`).
    pub m0: f64,
    /// `∫_E u_a dΩ`.
    pub m1: [f64; 3],
    /// `∫_E u_a u_b dΩ`.
    pub m2: [[f64; 3]; 3],
    /// `∫_E u_a u_b u_c dΩ`.
    pub m3: [[[f64; 3]; 3]; 3],
}

impl Moments {
    /// The whole sphere: `4π`, `0`, `(4π/3) 𝟙`, `0`.
    pub fn sphere() -> Self {
        let mut m = Moments { m0: 4.0 * PI, ..Default::default() };
        for a in 0..3 {
            m.m2[a][a] = 4.0 * PI / 3.0;
        }
        m
    }
}

/// The monomials `x^i y^j z^k`, `i + j + k ≤ 3`, as exponent triples.
const MONOMIALS: [[usize; 3]; 20] = [
    [0, 0, 0],
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [2, 0, 0],
    [1, 1, 0],
    [1, 0, 1],
    [0, 2, 0],
    [0, 1, 1],
    [0, 0, 2],
    [3, 0, 0],
    [2, 1, 0],
    [2, 0, 1],
    [1, 2, 0],
    [1, 1, 1],
    [1, 0, 2],
    [0, 3, 0],
    [0, 2, 1],
    [0, 1, 2],
    [0, 0, 3],
];

/// Gauss–Legendre nodes and weights on [−1, 1] for the arc rule.
pub struct ArcRule {
    x: Vec<f64>,
    w: Vec<f64>,
}

impl ArcRule {
    /// `n` nodes per arc piece.
    pub fn new(n: usize) -> Self {
        let (x, w) = crate::sh::grid::gauss_legendre(n.max(2));
        ArcRule { x, w }
    }
}

/// The moments of the part of the unit sphere outside `caps` (see the module docs); caps with
/// `kappa ≥ 1` are empty and ignored, a cap with `kappa ≤ −1` covers everything.
pub fn exposed_moments(caps: &[Cap], rule: &ArcRule) -> Moments {
    Exposed::new(caps).moments(rule)
}

/// The exposed part of the unit sphere outside a set of caps, as its boundary arcs: found
/// once, then integrated with any [`ArcRule`] ([`Exposed::moments`]; the union refines its
/// rule on the same arcs).
pub enum Exposed {
    /// A cap with `kappa ≤ −1` covers everything.
    Covered,
    /// No proper cap: the whole sphere.
    Sphere,
    /// Bounded by arcs of the cap circles.
    Arcs {
        /// The local frame `(f0, f1, N)`, `N` opposite the largest cap's centre.
        frame: [[f64; 3]; 3],
        /// Per cap, its circle and exposed arcs.
        circles: Vec<Circle>,
    },
}

/// One cap circle of an [`Exposed`] region (`u(t) = κ e + σ (cos t p + sin t q)`, `σ` the
/// sine of its angular radius) with the parameter intervals that are exposed.
pub struct Circle {
    cap: Cap,
    p: [f64; 3],
    q: [f64; 3],
    s: f64,
    arcs: Vec<(f64, f64)>,
}

impl Exposed {
    /// The exposed arcs of the sphere outside `caps` (as [`exposed_moments`]).
    pub fn new(caps: &[Cap]) -> Self {
        if caps.iter().any(|c| c.kappa <= -1.0) {
            return Exposed::Covered;
        }
        let caps: Vec<Cap> = caps.iter().copied().filter(|c| c.kappa < 1.0).collect();
        let Some(big) = caps.iter().min_by(|a, b| a.kappa.partial_cmp(&b.kappa).unwrap_or(std::cmp::Ordering::Equal)) else {
            return Exposed::Sphere;
        };
        // local frame (f0, f1, N) with N opposite the largest cap's centre
        let n = [-big.e[0], -big.e[1], -big.e[2]];
        let (f0, f1) = perp_basis(n);
        let circles = caps
            .iter()
            .enumerate()
            .map(|(j, cj)| {
                let (p, q) = perp_basis(cj.e);
                let s = (1.0 - cj.kappa * cj.kappa).max(0.0).sqrt();
                Circle { cap: *cj, p, q, s, arcs: exposed_arcs(&caps, j, p, q, s) }
            })
            .collect();
        Exposed::Arcs { frame: [f0, f1, n], circles }
    }

    /// The moments of the exposed region with the arc rule `rule`.
    pub fn moments(&self, rule: &ArcRule) -> Moments {
        match self {
            Exposed::Covered => Moments::default(),
            Exposed::Sphere => Moments::sphere(),
            Exposed::Arcs { frame, circles } => {
                let mut local = [0.0f64; 20];
                for c in circles {
                    for &(t0, t1) in &c.arcs {
                        integrate_arc(&c.cap, c.p, c.q, c.s, t0, t1, frame, rule, &mut local);
                    }
                }
                to_global(&local, frame)
            }
        }
    }
}

/// The parameter intervals `[t0, t1] ⊂ [0, 2π]` of circle `j` (`u(t) = κ e + σ (cos t p +
/// sin t q)`) that lie in no other cap.
fn exposed_arcs(caps: &[Cap], j: usize, p: [f64; 3], q: [f64; 3], sj: f64) -> Vec<(f64, f64)> {
    let cj = caps[j];
    let mut covered: Vec<(f64, f64)> = Vec::new();
    for (k, ck) in caps.iter().enumerate() {
        if k == j {
            continue;
        }
        // u(t)·e_k > κ_k  ⇔  A cos t + B sin t > C
        let (a, b) = (sj * dot(p, ck.e), sj * dot(q, ck.e));
        let c = ck.kappa - cj.kappa * dot(cj.e, ck.e);
        let r = a.hypot(b);
        if r == 0.0 && c == 0.0 {
            if k < j {
                return Vec::new(); // the same circle: the lower index keeps it
            }
            continue;
        }
        if c <= -r {
            return Vec::new(); // the whole circle is inside cap k
        }
        if c >= r {
            continue; // the circle misses cap k
        }
        let (alpha, beta) = (b.atan2(a), (c / r).acos());
        let lo = (alpha - beta).rem_euclid(2.0 * PI);
        let hi = lo + 2.0 * beta;
        if hi > 2.0 * PI {
            covered.push((lo, 2.0 * PI));
            covered.push((0.0, hi - 2.0 * PI));
        } else {
            covered.push((lo, hi));
        }
    }
    covered.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap_or(std::cmp::Ordering::Equal));
    let mut arcs = Vec::new();
    let mut t = 0.0;
    for (lo, hi) in covered {
        if lo > t {
            arcs.push((t, lo));
        }
        t = t.max(hi);
    }
    if t < 2.0 * PI {
        arcs.push((t, 2.0 * PI));
    }
    arcs
}

/// Adds `∫ G_p dφ` along the arc `t ∈ [t0, t1]` of cap `cj`'s circle, traversed with the
/// exposed region on its left (decreasing `t`), for every monomial `p` of the local frame.
#[allow(clippy::too_many_arguments)]
fn integrate_arc(
    cj: &Cap,
    p: [f64; 3],
    q: [f64; 3],
    sj: f64,
    t0: f64,
    t1: f64,
    frame: &[[f64; 3]; 3],
    rule: &ArcRule,
    out: &mut [f64; 20],
) {
    let pieces = ((t1 - t0) / (PI / 4.0)).ceil().max(1.0) as usize;
    let len = (t1 - t0) / pieces as f64;
    // the circle's centre and axes in the local frame
    let lc = frame.map(|f| cj.kappa * dot(cj.e, f));
    let lp = frame.map(|f| sj * dot(p, f));
    let lq = frame.map(|f| sj * dot(q, f));
    for piece in 0..pieces {
        let a = t0 + piece as f64 * len;
        for (x, w) in rule.x.iter().zip(&rule.w) {
            let t = a + 0.5 * len * (x + 1.0);
            let (st, ct) = t.sin_cos();
            let u = [0, 1, 2].map(|k| lc[k] + ct * lp[k] + st * lq[k]);
            let du = [0, 1, 2].map(|k| -st * lp[k] + ct * lq[k]);
            let rho2 = u[0] * u[0] + u[1] * u[1];
            if rho2 == 0.0 {
                continue; // on the pole N every G_p vanishes
            }
            let rho = rho2.sqrt();
            // dφ/dt, and minus for the traversal towards decreasing t
            let wt = -0.5 * len * w * (u[0] * du[1] - u[1] * du[0]) / rho2;
            let (cphi, sphi, z) = (u[0] / rho, u[1] / rho, u[2]);
            let ii = polar_integrals(rho, z);
            // x.powi(n) for n ≤ 3, as its repeated squaring rounds: 1, x, x·x, x·(x·x)
            let pw = |x: f64| [1.0, x, x * x, x * (x * x)];
            let (cp, sp) = (pw(cphi), pw(sphi));
            for (m, [i, j, k]) in MONOMIALS.iter().enumerate() {
                out[m] += wt * cp[*i] * sp[*j] * ii[i + j + 1][*k];
            }
        }
    }
}

/// `I[n][k] = ∫₀^θ sinⁿθ' cosᵏθ' dθ'` for `n + k ≤ 4`, `n ≥ 1`, at `sin θ = s`, `cos θ = c`.
fn polar_integrals(s: f64, c: f64) -> [[f64; 4]; 5] {
    let theta = s.atan2(c);
    // 1 − c without cancellation near the pole
    let omc = if c > 0.0 { s * s / (1.0 + c) } else { 1.0 - c };
    let one_minus_pow = |m: i32| omc * (0..m).map(|e| c.powi(e)).sum::<f64>(); // 1 − c^m
    let mut i = [[0.0; 4]; 5];
    for k in 0..4 {
        i[1][k] = one_minus_pow(k as i32 + 1) / (k as f64 + 1.0);
    }
    let (s2, c2) = (2.0 * s * c, c * c - s * s); // sin 2θ, cos 2θ
    let s4 = 2.0 * s2 * c2; // sin 4θ
    i[2][0] = (theta - s * c) / 2.0;
    i[2][1] = s * s * s / 3.0;
    i[2][2] = theta / 8.0 - s4 / 32.0;
    i[3][0] = omc * omc * (2.0 + c) / 3.0;
    i[3][1] = s.powi(4) / 4.0;
    i[4][0] = 3.0 * theta / 8.0 - s2 / 4.0 + s4 / 32.0;
    i
}

/// Rotates the local monomial integrals (frame rows `f_p`) to full tensors in global axes:
/// `u_a = Σ_p f_p[a] v_p` with `v` the local coordinates.
fn to_global(local: &[f64; 20], frame: &[[f64; 3]; 3]) -> Moments {
    // symmetric local tensors from the monomial list
    let mut l1 = [0.0; 3];
    let mut l2 = [[0.0; 3]; 3];
    let mut l3 = [[[0.0; 3]; 3]; 3];
    for p in 0..3 {
        for q in 0..3 {
            for r in 0..3 {
                let mut e = [0usize; 3];
                e[p] += 1;
                e[q] += 1;
                e[r] += 1;
                l3[p][q][r] = local[index(e)];
            }
            let mut e = [0usize; 3];
            e[p] += 1;
            e[q] += 1;
            l2[p][q] = local[index(e)];
        }
        let mut e = [0usize; 3];
        e[p] += 1;
        l1[p] = local[index(e)];
    }
    let f = frame;
    let mut m = Moments { m0: local[0], ..Default::default() };
    for a in 0..3 {
        m.m1[a] = (0..3).map(|p| f[p][a] * l1[p]).sum();
        for b in 0..3 {
            m.m2[a][b] = (0..3).flat_map(|p| (0..3).map(move |q| (p, q))).map(|(p, q)| f[p][a] * f[q][b] * l2[p][q]).sum();
        }
    }
    // m3 in three one-index contractions
    let mut t1 = [[[0.0; 3]; 3]; 3];
    let mut t2 = [[[0.0; 3]; 3]; 3];
    for a in 0..3 {
        for q in 0..3 {
            for r in 0..3 {
                t1[a][q][r] = (0..3).map(|p| f[p][a] * l3[p][q][r]).sum();
            }
        }
    }
    for a in 0..3 {
        for b in 0..3 {
            for r in 0..3 {
                t2[a][b][r] = (0..3).map(|q| f[q][b] * t1[a][q][r]).sum();
            }
        }
    }
    for a in 0..3 {
        for b in 0..3 {
            for c in 0..3 {
                m.m3[a][b][c] = (0..3).map(|r| f[r][c] * t2[a][b][r]).sum();
            }
        }
    }
    m
}

/// Position of the exponent triple `e` in [`MONOMIALS`].
fn index(e: [usize; 3]) -> usize {
    MONOMIALS.iter().position(|m| *m == e).unwrap_or(0)
}

/// A right-handed orthonormal pair `(x, y)` with `x × y = a` (`a` unit).
pub(crate) fn perp_basis(a: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let t = if a[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let x = cross(t, a);
    let nx = norm(x);
    let x = [x[0] / nx, x[1] / nx, x[2] / nx];
    (x, cross(a, x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cap_area(kappa: f64) -> f64 {
        2.0 * PI * (1.0 - kappa)
    }

    #[test]
    fn one_cap_leaves_the_rest_of_the_sphere() {
        let e = [0.48, -0.6, 0.64];
        for kappa in [0.9, 0.2, -0.7] {
            let m = exposed_moments(&[Cap { e, kappa }], &ArcRule::new(8));
            assert!((m.m0 - (4.0 * PI - cap_area(kappa))).abs() < 1e-12, "{kappa}: {}", m.m0);
            // ∫_cap u = π (1 − κ²) e, so ∫_E u = −π (1 − κ²) e
            for a in 0..3 {
                assert!((m.m1[a] + PI * (1.0 - kappa * kappa) * e[a]).abs() < 1e-12, "{:?}", m.m1);
            }
            // ∫_cap (u·e)² = 2π (1 − κ³)/3
            let uee: f64 = (0..3).map(|a| (0..3).map(|b| e[a] * m.m2[a][b] * e[b]).sum::<f64>()).sum();
            assert!((uee - (4.0 * PI / 3.0 - 2.0 * PI * (1.0 - kappa.powi(3)) / 3.0)).abs() < 1e-12, "{uee}");
            // ∫_cap (u·e)³ = 2π (1 − κ⁴)/4
            let mut ueee = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    for c in 0..3 {
                        ueee += e[a] * e[b] * e[c] * m.m3[a][b][c];
                    }
                }
            }
            assert!((ueee + 2.0 * PI * (1.0 - kappa.powi(4)) / 4.0).abs() < 1e-12, "{ueee}");
        }
    }

    #[test]
    fn disjoint_caps_add_and_equal_caps_count_once() {
        let (a, b) = (Cap { e: [0.0, 0.0, 1.0], kappa: 0.8 }, Cap { e: [0.0, 0.6, -0.8], kappa: 0.7 });
        let m = exposed_moments(&[a, b], &ArcRule::new(8));
        assert!((m.m0 - (4.0 * PI - cap_area(0.8) - cap_area(0.7))).abs() < 1e-12, "{}", m.m0);
        let m = exposed_moments(&[a, a, b], &ArcRule::new(8));
        assert!((m.m0 - (4.0 * PI - cap_area(0.8) - cap_area(0.7))).abs() < 1e-12, "{}", m.m0);
        // a cap inside another adds nothing
        let m = exposed_moments(&[a, Cap { e: [0.0, 0.1, 0.99f64.sqrt()], kappa: 0.99 }], &ArcRule::new(8));
        assert!((m.m0 - (4.0 * PI - cap_area(0.8))).abs() < 1e-12, "{}", m.m0);
        assert_eq!(exposed_moments(&[a, Cap { e: a.e, kappa: -1.0 }], &ArcRule::new(8)), Moments::default());
    }
}
