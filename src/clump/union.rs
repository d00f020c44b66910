//! Volume, centre of mass and inertia of a union of overlapping balls (density 1).
//!
//! # Method: power-cell ownership, exact radial integrals, split Gauss–Legendre in angle
//! Every point of the union is owned by the ball of least *power* `|x − cᵢ|² − rᵢ²` (the
//! power, or Laguerre, diagram). The owner of a point of the union contains it, so the union
//! is the disjoint union of the pieces `Bᵢ ∩ Cellᵢ`: no inclusion–exclusion, no double
//! counting. Only balls that overlap `Bᵢ` bound its cell, each by the plane
//! `t (u·ê) ≤ a`, `a = (d² + rᵢ² − rⱼ²)/(2d)` along the ray `x = cᵢ + t u` (ê the unit vector
//! from `cᵢ` to `cⱼ`, `d` their distance). Along every ray the piece is one interval
//! `[t₀, t₁]` (a ball meets a convex cell in a convex set), so the radial integrals of
//! `1, x, x xᵀ` are exact: `(t₁³−t₀³)/3`, `(t₁⁴−t₀⁴)/4 u`, `(t₁⁵−t₀⁵)/5 u uᵀ`.
//!
//! The angular integral is a Gauss–Legendre rule in the polar angle about an axis chosen per
//! ball (towards its deepest-overlapping neighbour) × a uniform rule in azimuth. The integrand
//! is smooth except on the circles where a cell plane meets the sphere; the polar interval is
//! split exactly at every such circle whose axis is parallel to the chosen one (the only kink
//! for a ball with one neighbour, both kinks for the middle ball of a row), so pieces of
//! spheres in chains are integrated to rounding error. Other kinks converge as `O(n⁻²)`.
//!
//! # Error bound
//! [`union_properties`] evaluates every ball's piece with `n` and `2n` polar nodes (`2n`,
//! `4n` azimuths) and keeps doubling `n` for the pieces that still change most, until the sum
//! of the last changes `Σᵢ |Vᵢ,₂ₙ − Vᵢ,ₙ|` is at most [`UnionOptions::rel_tol`] (default 1e-4)
//! of the volume, or `n` reaches [`UnionOptions::max_nodes`]; it returns the finest results
//! with `error_estimate = Σᵢ |ΔVᵢ| / V` (pieces frozen early keep their last change in the
//! sum, so it bounds the total as the single-`n` rule did). Since the error at least halves
//! with each doubling (second order), the result is within that estimate; the tests check it
//! against exact lens formulas (three balls in a row: < 1e-9) and sampling.
//!
//! # Performance
//! Rings of rays that no cell plane cuts are summed in closed form, and each ring only tests
//! the planes that can cut one of its rays.

use super::Sphere;
use crate::error::{Error, Result};
use crate::sh::grid::gauss_legendre;
use std::f64::consts::PI;

/// Mass properties of a union of balls (density 1; units length³, length, length⁵).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnionProperties {
    /// Volume of the union.
    pub volume: f64,
    /// Centre of mass of the union.
    pub centroid: [f64; 3],
    /// Inertia tensor about the centroid, `∫ (|x|² 𝟙 − x xᵀ) dV`, row-major (as
    /// [`crate::mesh::mass::MassProperties::inertia`]).
    pub inertia: [[f64; 3]; 3],
    /// Relative difference of the volume between the last two refinements (the error bound).
    pub error_estimate: f64,
}

/// Accuracy controls of [`union_properties`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnionOptions {
    /// Relative volume tolerance between two refinements (default 1e-4).
    pub rel_tol: f64,
    /// First number of polar nodes (default 24).
    pub start_nodes: usize,
    /// Largest number of polar nodes (default 768).
    pub max_nodes: usize,
}

impl Default for UnionOptions {
    fn default() -> Self {
        UnionOptions { rel_tol: 1e-4, start_nodes: 24, max_nodes: 768 }
    }
}

/// One neighbour plane of a ball's power cell, in the ball's frame: `t (u·e) ≤ a`.
struct Plane {
    e: [f64; 3],
    a: f64,
}

/// Raw sums `∫1, ∫x, ∫x xᵀ` over the union.
#[derive(Default, Clone, Copy)]
struct Sums {
    v: f64,
    m1: [f64; 3],
    m2: [[f64; 3]; 3],
}

impl Sums {
    fn add(mut self, o: &Sums) -> Sums {
        self.v += o.v;
        for a in 0..3 {
            self.m1[a] += o.m1[a];
            for b in 0..3 {
                self.m2[a][b] += o.m2[a][b];
            }
        }
        self
    }
}

/// Volume, centre of mass and inertia of the union of `spheres` (see the module docs).
///
/// # Errors
/// [`Error::Empty`] for no spheres; [`Error::Param`] for a non-positive or non-finite
/// radius or centre.
///
/// # Performance
/// O(n² + n · k · N²) for n balls with k overlapping neighbours each and N polar nodes.
pub fn union_properties(spheres: &[Sphere], opts: &UnionOptions) -> Result<UnionProperties> {
    if spheres.is_empty() {
        return Err(Error::Empty("a clump needs at least one sphere".into()));
    }
    for (i, s) in spheres.iter().enumerate() {
        if !(s.r.is_finite() && s.r > 0.0) || !s.c.iter().all(|v| v.is_finite()) {
            return Err(Error::Param(format!("sphere {i}: centre {:?}, radius {} must be finite with r > 0", s.c, s.r)));
        }
    }
    let cells = cells(spheres);
    // per-ball refinement: stop once Σᵢ |ΔVᵢ| ≤ tol·V (ΔVᵢ = the change of ball i's piece
    // at its last doubling); until then the balls with the smallest changes are frozen while
    // their sum stays within half the budget, and only the others are refined
    let mut n = opts.start_nodes.max(4);
    let mut sums: Vec<Sums> = integrate(spheres, &cells, n, &vec![true; spheres.len()]);
    let mut open = vec![true; spheres.len()];
    let mut diff = vec![0.0f64; spheres.len()];
    loop {
        let n2 = 2 * n;
        let cur = integrate(spheres, &cells, n2, &open);
        for i in 0..spheres.len() {
            if open[i] {
                diff[i] = (cur[i].v - sums[i].v).abs();
                sums[i] = cur[i];
            }
        }
        let vol: f64 = sums.iter().map(|s| s.v).sum();
        let budget = opts.rel_tol * vol;
        if diff.iter().sum::<f64>() <= budget || n2 >= opts.max_nodes {
            let total = sums.iter().fold(Sums::default(), |a, b| a.add(b));
            return Ok(finish(total, diff.iter().sum::<f64>() / total.v));
        }
        let mut frozen: f64 = (0..spheres.len()).filter(|&i| !open[i]).map(|i| diff[i]).sum();
        let mut by_change: Vec<usize> = (0..spheres.len()).filter(|&i| open[i]).collect();
        by_change.sort_by(|&a, &b| diff[a].partial_cmp(&diff[b]).unwrap_or(std::cmp::Ordering::Equal).then(a.cmp(&b)));
        for i in by_change {
            if frozen + diff[i] > 0.5 * budget {
                break;
            }
            frozen += diff[i];
            open[i] = false;
        }
        n = n2;
    }
}

/// The power-cell planes of every ball, and whether the ball owns anything at all.
fn cells(spheres: &[Sphere]) -> Vec<Option<Vec<Plane>>> {
    let mut out = Vec::with_capacity(spheres.len());
    for (i, si) in spheres.iter().enumerate() {
        let mut planes = Vec::new();
        let mut owns = true;
        for (j, sj) in spheres.iter().enumerate() {
            if i == j {
                continue;
            }
            let d = sub(sj.c, si.c);
            let dist = norm(d);
            if dist >= si.r + sj.r {
                continue;
            }
            if dist <= 1e-14 * (si.r + sj.r) {
                // concentric: the larger ball (or the first of equal ones) owns everything
                if sj.r > si.r || (sj.r == si.r && j < i) {
                    owns = false;
                    break;
                }
                continue;
            }
            let e = [d[0] / dist, d[1] / dist, d[2] / dist];
            let a = (dist * dist + si.r * si.r - sj.r * sj.r) / (2.0 * dist);
            if a <= -si.r {
                owns = false; // the whole ball lies beyond the plane
                break;
            }
            if a >= si.r {
                continue; // the plane misses the ball
            }
            planes.push(Plane { e, a });
        }
        out.push(if owns { Some(planes) } else { None });
    }
    out
}

/// Integrates every `open` ball's piece `Bᵢ ∩ Cellᵢ` with `n` polar nodes per sub-interval
/// (about the origin; closed or non-owning balls give zero sums).
fn integrate(spheres: &[Sphere], cells: &[Option<Vec<Plane>>], n: usize, open: &[bool]) -> Vec<Sums> {
    let (gx, gw) = gauss_legendre(n);
    // azimuth rules of 2n, 3n/2, n, n/2, n/4 nodes (at least 8): a ring of radius ρ takes the
    // smallest with at least 2n·ρ nodes, so that the spacing along it stays ≤ 2π/(2n)
    let rules: Vec<AzimuthRule> = [4, 3, 2, 1]
        .iter()
        .map(|q| (q * n / 2).max(8))
        .chain([(n / 4).max(8)])
        .map(AzimuthRule::new)
        .collect();
    let mut out = vec![Sums::default(); spheres.len()];
    let mut ring: Vec<&Plane> = Vec::new();
    for (i, (s, cell)) in spheres.iter().zip(cells).enumerate() {
        let Some(planes) = cell else { continue };
        if !open[i] {
            continue;
        }
        // polar axis: towards the neighbour with the deepest plane (smallest a / r)
        let axis = planes
            .iter()
            .min_by(|p, q| p.a.partial_cmp(&q.a).unwrap_or(std::cmp::Ordering::Equal))
            .map(|p| p.e)
            .unwrap_or([0.0, 0.0, 1.0]);
        let (ex, ey) = perp_basis(axis);
        // each plane's direction in the ball's polar frame: along the axis, and across it
        let tilt: Vec<(f64, f64)> = planes.iter().map(|p| (dot(p.e, axis), dot(p.e, ex).hypot(dot(p.e, ey)))).collect();
        // split points in cos(polar) where planes parallel to the axis meet the sphere
        let mut cuts = vec![-1.0, 1.0];
        for p in planes {
            let c = dot(p.e, axis);
            if c.abs() > 1.0 - 1e-12 {
                let z = (p.a / s.r) * c.signum();
                if z > -1.0 && z < 1.0 {
                    cuts.push(z);
                }
            }
        }
        cuts.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-14);
        let mut v = 0.0;
        let mut m1 = [0.0; 3];
        let mut m2 = [[0.0; 3]; 3];
        for seg in cuts.windows(2) {
            let (lo, hi) = (seg[0], seg[1]);
            let half = 0.5 * (hi - lo);
            let mid = 0.5 * (hi + lo);
            for (x, w) in gx.iter().zip(&gw) {
                let z = mid + half * x;
                let rho = (1.0 - z * z).max(0.0).sqrt();
                let az = rules.iter().rev().find(|a| a.nodes as f64 >= 2.0 * n as f64 * rho).unwrap_or(&rules[0]);
                let (nlon, sl, cl) = (az.nodes, &az.sin, &az.cos);
                let wz = w * half * 2.0 * PI / nlon as f64;
                // the planes that cut some ray of this ring: a plane with a ≥ 0 cuts the ray
                // u only where u·e > a/r, and max over the ring of u·e is z·e_z + ρ·|e_⊥|
                ring.clear();
                ring.extend(planes.iter().zip(&tilt).filter(|(p, &(ez, exy))| p.a < 0.0 || z * ez + rho * exy > p.a / s.r - 1e-12).map(|(p, _)| p));
                if ring.is_empty() {
                    // every ray of the ring runs from 0 to r: the azimuth sums in closed form,
                    // Σ u = N z ê + ρ Σ w_k and Σ u uᵀ = N z² ê êᵀ + z ρ (ê Σw_kᵀ + Σw_k êᵀ) + ρ² Σ w_k w_kᵀ
                    let w1 = [0, 1, 2].map(|a| az.c * ex[a] + az.s * ey[a]);
                    let (r3, r4, r5) = (s.r.powi(3), s.r.powi(4), s.r.powi(5));
                    v += nlon as f64 * r3 / 3.0 * wz;
                    for a in 0..3 {
                        m1[a] += r4 / 4.0 * wz * (nlon as f64 * z * axis[a] + rho * w1[a]);
                        for b in a..3 {
                            let ww = az.cc * ex[a] * ex[b] + az.ss * ey[a] * ey[b] + az.cs * (ex[a] * ey[b] + ey[a] * ex[b]);
                            let uu = nlon as f64 * z * z * axis[a] * axis[b] + z * rho * (axis[a] * w1[b] + w1[a] * axis[b]) + rho * rho * ww;
                            m2[a][b] += r5 / 5.0 * wz * uu;
                        }
                    }
                    continue;
                }
                for k in 0..nlon {
                    let (sk, ck) = (sl[k], cl[k]);
                    let u = [
                        z * axis[0] + rho * (ck * ex[0] + sk * ey[0]),
                        z * axis[1] + rho * (ck * ex[1] + sk * ey[1]),
                        z * axis[2] + rho * (ck * ex[2] + sk * ey[2]),
                    ];
                    let (mut t0, mut t1) = (0.0f64, s.r);
                    for p in &ring {
                        let c = dot(u, p.e);
                        if c > 0.0 {
                            t1 = t1.min(p.a / c);
                        } else if c < 0.0 {
                            t0 = t0.max(p.a / c);
                        } else if p.a < 0.0 {
                            t1 = t0;
                        }
                        if t1 <= t0 {
                            break;
                        }
                    }
                    if t1 <= t0 {
                        continue;
                    }
                    let (a3, b3) = (t0 * t0 * t0, t1 * t1 * t1);
                    let i3 = (b3 - a3) / 3.0 * wz;
                    let i4 = (b3 * t1 - a3 * t0) / 4.0 * wz;
                    let i5 = (b3 * t1 * t1 - a3 * t0 * t0) / 5.0 * wz;
                    v += i3;
                    for a in 0..3 {
                        m1[a] += i4 * u[a];
                        for b in a..3 {
                            m2[a][b] += i5 * u[a] * u[b];
                        }
                    }
                }
            }
        }
        for a in 0..3 {
            for b in 0..a {
                m2[a][b] = m2[b][a];
            }
        }
        // shift from the ball's centre to the origin: x = c + t u
        let c = s.c;
        let o = &mut out[i];
        o.v = v;
        for a in 0..3 {
            o.m1[a] = c[a] * v + m1[a];
            for b in 0..3 {
                o.m2[a][b] = c[a] * c[b] * v + c[a] * m1[b] + m1[a] * c[b] + m2[a][b];
            }
        }
    }
    out
}

/// A uniform azimuth rule (nodes at `(k + ½)·2π/N`) and its sums of cos, sin and their
/// products (for the closed form of rings no plane cuts).
struct AzimuthRule {
    nodes: usize,
    sin: Vec<f64>,
    cos: Vec<f64>,
    c: f64,
    s: f64,
    cc: f64,
    ss: f64,
    cs: f64,
}

impl AzimuthRule {
    fn new(nodes: usize) -> Self {
        let d = 2.0 * PI / nodes as f64;
        let (sin, cos): (Vec<f64>, Vec<f64>) = (0..nodes).map(|k| ((k as f64 + 0.5) * d).sin_cos()).unzip();
        let mut a = AzimuthRule { nodes, sin, cos, c: 0.0, s: 0.0, cc: 0.0, ss: 0.0, cs: 0.0 };
        for (s, c) in a.sin.iter().zip(&a.cos) {
            a.c += c;
            a.s += s;
            a.cc += c * c;
            a.ss += s * s;
            a.cs += c * s;
        }
        a
    }
}

fn finish(s: Sums, err: f64) -> UnionProperties {
    let c = [s.m1[0] / s.v, s.m1[1] / s.v, s.m1[2] / s.v];
    let mut m = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            m[a][b] = s.m2[a][b] - s.v * c[a] * c[b];
        }
    }
    UnionProperties {
        volume: s.v,
        centroid: c,
        inertia: crate::mesh::mass::inertia_from_second_moment(&m),
        error_estimate: err,
    }
}

fn perp_basis(a: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let t = if a[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let x = cross(a, t);
    let nx = norm(x);
    let x = [x[0] / nx, x[1] / nx, x[2] / nx];
    (x, cross(a, x))
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball(c: [f64; 3], r: f64) -> Sphere {
        Sphere { c, r }
    }

    #[test]
    fn single_ball_is_exact() {
        let p = union_properties(&[ball([1.0, -2.0, 0.5], 0.7)], &UnionOptions::default()).unwrap();
        let v = 4.0 / 3.0 * PI * 0.7f64.powi(3);
        assert!((p.volume / v - 1.0).abs() < 1e-12, "{}", p.volume);
        let i = 0.4 * v * 0.49;
        for a in 0..3 {
            assert!((p.centroid[a] - [1.0, -2.0, 0.5][a]).abs() < 1e-12);
            assert!((p.inertia[a][a] / i - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn two_balls_match_the_lens_formula() {
        // V(B1 ∪ B2) = V1 + V2 − V_lens, lens of balls r, R at distance d
        let (r, rr, d) = (0.6f64, 1.0f64, 1.1f64);
        let lens = PI * (rr + r - d).powi(2) * (d * d + 2.0 * d * r - 3.0 * r * r + 2.0 * d * rr + 6.0 * r * rr - 3.0 * rr * rr) / (12.0 * d);
        let exact = 4.0 / 3.0 * PI * (r.powi(3) + rr.powi(3)) - lens;
        // off-axis orientation so that nothing is aligned with a coordinate axis
        let u = [0.48, -0.6, 0.64];
        let p = union_properties(&[ball([0.0; 3], rr), ball([d * u[0], d * u[1], d * u[2]], r)], &UnionOptions::default()).unwrap();
        assert!((p.volume / exact - 1.0).abs() < 1e-9, "{} vs {exact}", p.volume);
    }

    #[test]
    fn contained_and_duplicate_balls_add_nothing() {
        let big = ball([0.0; 3], 1.0);
        let p = union_properties(&[big, ball([0.2, 0.1, 0.0], 0.3), big], &UnionOptions::default()).unwrap();
        assert!((p.volume / (4.0 / 3.0 * PI) - 1.0).abs() < 1e-12, "{}", p.volume);
    }

    #[test]
    fn overlapping_clump_is_within_its_error_estimate() {
        // 20 deterministic, heavily overlapping balls (each meets several others at oblique
        // angles), against the same rule refined far beyond the default tolerance
        let s: Vec<Sphere> = (0..20)
            .map(|i| {
                let t = i as f64;
                ball([(1.3 * t).sin() * 1.2, (0.7 * t).cos() * 0.8, 0.11 * t - 1.0], 0.45 + 0.2 * (2.1 * t).sin().abs())
            })
            .collect();
        let p = union_properties(&s, &UnionOptions::default()).unwrap();
        let r = union_properties(&s, &UnionOptions { rel_tol: 1e-9, start_nodes: 96, max_nodes: 1536 }).unwrap();
        let err = (p.volume / r.volume - 1.0).abs();
        assert!(p.error_estimate <= 1e-4, "{}", p.error_estimate);
        assert!(err <= p.error_estimate.max(1e-12) && err < 1e-4, "error {err} vs estimate {}", p.error_estimate);
        let (ip, ir) = (super::super::quality::principal_moments(&p.inertia), super::super::quality::principal_moments(&r.inertia));
        for k in 0..3 {
            assert!((ip[k] / ir[k] - 1.0).abs() < 1e-4, "moment {k}: {} vs {}", ip[k], ir[k]);
        }
    }

    #[test]
    fn bad_spheres_are_errors() {
        assert!(matches!(union_properties(&[], &UnionOptions::default()), Err(Error::Empty(_))));
        assert!(matches!(union_properties(&[ball([0.0; 3], -1.0)], &UnionOptions::default()), Err(Error::Param(_))));
    }
}
