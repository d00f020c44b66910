//! Volume, centre of mass and inertia of a union of overlapping balls (density 1).
//!
//! # Method: divergence theorem on the exposed spheres
//! The boundary of the union is the *exposed* part of every sphere: the points of sphere `i`
//! inside no other ball (a ball `j` that overlaps ball `i` covers the open cap
//! `u·ê > κ = (d² + rᵢ² − rⱼ²)/(2 d rᵢ)` of its directions `u`, `ê` the unit vector from `cᵢ`
//! to `cⱼ` and `d` their distance). With `x = cᵢ + rᵢ u`, `n = u`, `dA = rᵢ² dΩ` the
//! divergence theorem turns every mass integral into a surface integral of a cubic in `u`:
//! `V = ∮ x·n/3`, `∫x = ∮ x (x·n)/4`, `∫x xᵀ = ∮ x xᵀ (x·n)/5`, and those are the moments of
//! degree ≤ 3 of the exposed regions ([`super::exposed`]): Stokes' theorem along the exposed
//! arcs, which are found exactly. No inclusion–exclusion, never a sum of sphere volumes.
//!
//! # Error bound
//! The only approximation is the Gauss–Legendre rule along the arcs, whose integrands are
//! analytic: [`union_properties`] evaluates it with `n` and `2n` nodes per arc piece and keeps
//! doubling until `|V₂ₙ − Vₙ| ≤` [`UnionOptions::rel_tol`]` · V` (default 1e-9) or `2n` reaches
//! [`UnionOptions::max_nodes`]; it returns the `2n` result with `error_estimate = |V₂ₙ − Vₙ|/V`.
//! The `2n` rule's error is far below that difference (exponential convergence); the tests
//! check it against exact lens and solid-of-revolution formulas (< 1e-12) and an independent
//! line-by-line integration.
//!
//! # Performance
//! O(n² + Σᵢ kᵢ²) for n balls with kᵢ overlapping neighbours, plus a few hundred arc nodes per
//! ball: no angular grid.

use super::exposed::{ArcRule, Cap, Exposed};
use super::Sphere;
use crate::error::{Error, Result};
use crate::mesh::mass::{dot, norm, sub};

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
    /// Relative volume tolerance between two refinements of the arc rule (default 1e-9).
    pub rel_tol: f64,
    /// First number of Gauss–Legendre nodes per arc piece (default 8).
    pub start_nodes: usize,
    /// Largest number of nodes per arc piece (default 64).
    pub max_nodes: usize,
}

impl Default for UnionOptions {
    fn default() -> Self {
        UnionOptions { rel_tol: 1e-9, start_nodes: 8, max_nodes: 64 }
    }
}

/// Raw sums `∫1, ∫x, ∫x xᵀ` over the union (about a reference point).
#[derive(Default, Clone, Copy)]
struct Sums {
    v: f64,
    m1: [f64; 3],
    m2: [[f64; 3]; 3],
}

/// Volume, centre of mass and inertia of the union of `spheres` (see the module docs).
///
/// # Errors
/// [`Error::Empty`] for no spheres; [`Error::Param`] for a non-positive or non-finite
/// radius or centre.
pub fn union_properties(spheres: &[Sphere], opts: &UnionOptions) -> Result<UnionProperties> {
    if spheres.is_empty() {
        return Err(Error::Empty("a clump needs at least one sphere".into()));
    }
    for (i, s) in spheres.iter().enumerate() {
        if !(s.r.is_finite() && s.r > 0.0 && s.c.iter().all(|v| v.is_finite())) {
            return Err(Error::Param(format!("sphere {i}: centre {:?}, radius {} must be finite with r > 0", s.c, s.r)));
        }
    }
    // moments about the mean centre (well-conditioned sums)
    let nf = spheres.len() as f64;
    let o = [0, 1, 2].map(|a| spheres.iter().map(|s| s.c[a]).sum::<f64>() / nf);
    // each sphere's exposed arcs, found once for every refinement of the rule
    let caps: Vec<Option<Exposed>> = (0..spheres.len()).map(|i| caps_of(spheres, i).map(|c| Exposed::new(&c))).collect();
    let mut n = opts.start_nodes.max(2);
    let mut last = sums(spheres, &caps, o, &ArcRule::new(n));
    loop {
        let n2 = 2 * n;
        let cur = sums(spheres, &caps, o, &ArcRule::new(n2));
        let change = (cur.v - last.v).abs() / cur.v;
        if change <= opts.rel_tol || n2 >= opts.max_nodes {
            return Ok(finish(cur, o, change));
        }
        last = cur;
        n = n2;
    }
}

/// The caps of sphere `i` covered by the other balls; `None` when no point of its sphere is
/// exposed (inside another ball, or a duplicate of a ball of lower index).
fn caps_of(spheres: &[Sphere], i: usize) -> Option<Vec<Cap>> {
    let si = spheres[i];
    let mut caps = Vec::new();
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
            // concentric: the larger ball (or the first of equal ones) keeps the surface
            if sj.r > si.r || (sj.r == si.r && j < i) {
                return None;
            }
            continue;
        }
        let kappa = (dist * dist + si.r * si.r - sj.r * sj.r) / (2.0 * dist * si.r);
        if kappa <= -1.0 {
            return None; // sphere i lies inside ball j
        }
        if kappa < 1.0 {
            caps.push(Cap { e: [d[0] / dist, d[1] / dist, d[2] / dist], kappa });
        }
    }
    Some(caps)
}

/// `∫1, ∫x, ∫x xᵀ` over the union, `x` relative to `o`, with the arc rule `rule`.
fn sums(spheres: &[Sphere], exposed: &[Option<Exposed>], o: [f64; 3], rule: &ArcRule) -> Sums {
    let mut t = Sums::default();
    for (s, e) in spheres.iter().zip(exposed) {
        let Some(e) = e else { continue };
        let m = e.moments(rule);
        let (c, r) = (sub(s.c, o), s.r);
        let r2 = r * r;
        // ∫_E (c·u + r) dΩ and the first-moment contractions
        let cm1 = dot(c, m.m1);
        let m2c = [0, 1, 2].map(|a| dot(m.m2[a], c));
        let base = cm1 + r * m.m0; // ∫ (x·n) dΩ
        t.v += r2 / 3.0 * base;
        for a in 0..3 {
            // ∫ x_a (x·n) = c_a (c·M1 + r M0) + r ((M2 c)_a + r M1_a)
            let xa = c[a] * base + r * (m2c[a] + r * m.m1[a]);
            t.m1[a] += r2 / 4.0 * xa;
            for b in 0..3 {
                let m3c: f64 = (0..3).map(|k| m.m3[a][b][k] * c[k]).sum();
                let xab = c[a] * c[b] * base
                    + r * c[a] * (m2c[b] + r * m.m1[b])
                    + r * c[b] * (m2c[a] + r * m.m1[a])
                    + r2 * (m3c + r * m.m2[a][b]);
                t.m2[a][b] += r2 / 5.0 * xab;
            }
        }
    }
    t
}

/// Centroid (`o` + the mean of `x`) and inertia about it from sums relative to `o`.
fn finish(s: Sums, o: [f64; 3], err: f64) -> UnionProperties {
    let c = [s.m1[0] / s.v, s.m1[1] / s.v, s.m1[2] / s.v];
    let mut m = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            m[a][b] = s.m2[a][b] - s.v * c[a] * c[b];
        }
    }
    UnionProperties {
        volume: s.v,
        centroid: [o[0] + c[0], o[1] + c[1], o[2] + c[2]],
        inertia: crate::mesh::mass::inertia_from_second_moment(&m),
        error_estimate: err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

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
        let lens =
            PI * (rr + r - d).powi(2) * (d * d + 2.0 * d * r - 3.0 * r * r + 2.0 * d * rr + 6.0 * r * rr - 3.0 * rr * rr) / (12.0 * d);
        let exact = 4.0 / 3.0 * PI * (r.powi(3) + rr.powi(3)) - lens;
        // off-axis orientation so that nothing is aligned with a coordinate axis
        let u = [0.48, -0.6, 0.64];
        let p = union_properties(&[ball([0.0; 3], rr), ball([d * u[0], d * u[1], d * u[2]], r)], &UnionOptions::default()).unwrap();
        assert!((p.volume / exact - 1.0).abs() < 1e-12, "{} vs {exact}", p.volume);
    }

    #[test]
    fn contained_and_duplicate_balls_add_nothing() {
        let big = ball([0.0; 3], 1.0);
        let p = union_properties(&[big, ball([0.2, 0.1, 0.0], 0.3), big], &UnionOptions::default()).unwrap();
        assert!((p.volume / (4.0 / 3.0 * PI) - 1.0).abs() < 1e-12, "{}", p.volume);
    }

    /// 20 deterministic, heavily overlapping balls (each meets several others at oblique angles).
    fn clump20() -> Vec<Sphere> {
        (0..20)
            .map(|i| {
                let t = i as f64;
                ball([(1.3 * t).sin() * 1.2, (0.7 * t).cos() * 0.8, 0.11 * t - 1.0], 0.45 + 0.2 * (2.1 * t).sin().abs())
            })
            .collect()
    }

    /// Independent reference: exact unions of the balls' chords along z, midpoint rule on an
    /// `n × n` grid in (x, y); returns (V, centroid, second moment about the centroid).
    fn by_chords(s: &[Sphere], n: usize) -> (f64, [f64; 3], [[f64; 3]; 3]) {
        let lo = [0, 1].map(|a| s.iter().map(|b| b.c[a] - b.r).fold(f64::INFINITY, f64::min));
        let hi = [0, 1].map(|a| s.iter().map(|b| b.c[a] + b.r).fold(f64::NEG_INFINITY, f64::max));
        let h = [(hi[0] - lo[0]) / n as f64, (hi[1] - lo[1]) / n as f64];
        let (mut v, mut m1, mut m2) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
        let mut iv: Vec<(f64, f64)> = Vec::new();
        for i in 0..n {
            let x = lo[0] + (i as f64 + 0.5) * h[0];
            for j in 0..n {
                let y = lo[1] + (j as f64 + 0.5) * h[1];
                iv.clear();
                for b in s {
                    let q = b.r * b.r - (x - b.c[0]).powi(2) - (y - b.c[1]).powi(2);
                    if q > 0.0 {
                        iv.push((b.c[2] - q.sqrt(), b.c[2] + q.sqrt()));
                    }
                }
                iv.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                let mut k = 0;
                while k < iv.len() {
                    let (z0, mut z1) = iv[k];
                    while k + 1 < iv.len() && iv[k + 1].0 <= z1 {
                        k += 1;
                        z1 = z1.max(iv[k].1);
                    }
                    k += 1;
                    let w = h[0] * h[1];
                    let (l, zm, zz) = (z1 - z0, (z1 * z1 - z0 * z0) / 2.0, (z1.powi(3) - z0.powi(3)) / 3.0);
                    v += w * l;
                    let p = [x * l, y * l, zm];
                    for a in 0..3 {
                        m1[a] += w * p[a];
                    }
                    let q = [[x * x * l, x * y * l, x * zm], [x * y * l, y * y * l, y * zm], [x * zm, y * zm, zz]];
                    for a in 0..3 {
                        for b in 0..3 {
                            m2[a][b] += w * q[a][b];
                        }
                    }
                }
            }
        }
        let c = m1.map(|m| m / v);
        for a in 0..3 {
            for b in 0..3 {
                m2[a][b] -= v * c[a] * c[b];
            }
        }
        (v, c, m2)
    }

    #[test]
    fn overlapping_clump_matches_an_independent_integration() {
        let s = clump20();
        let p = union_properties(&s, &UnionOptions::default()).unwrap();
        assert!(p.error_estimate <= 1e-9, "{}", p.error_estimate);
        let (v, c, m2) = by_chords(&s, 1500);
        assert!((p.volume / v - 1.0).abs() < 1e-5, "{} vs {v}", p.volume);
        let ir = crate::mesh::mass::inertia_from_second_moment(&m2);
        let (ip, ir) = (super::super::quality::principal_moments(&p.inertia), super::super::quality::principal_moments(&ir));
        for k in 0..3 {
            assert!((p.centroid[k] - c[k]).abs() < 1e-5, "centroid {:?} vs {c:?}", p.centroid);
            assert!((ip[k] / ir[k] - 1.0).abs() < 1e-5, "moment {k}: {} vs {}", ip[k], ir[k]);
        }
        // the same clump rotated and moved: other caps, poles and arcs, the same union
        let (ca, sa) = (0.6f64, 0.8f64);
        let moved: Vec<Sphere> =
            s.iter().map(|b| ball([ca * b.c[0] - sa * b.c[2] + 3.0, b.c[1] - 2.0, sa * b.c[0] + ca * b.c[2] + 0.5], b.r)).collect();
        let q = union_properties(&moved, &UnionOptions::default()).unwrap();
        assert!((q.volume / p.volume - 1.0).abs() < 1e-12, "{} vs {}", q.volume, p.volume);
        let iq = super::super::quality::principal_moments(&q.inertia);
        for k in 0..3 {
            assert!((iq[k] / ip[k] - 1.0).abs() < 1e-11, "moment {k}: {} vs {}", iq[k], ip[k]);
        }
    }

    #[test]
    fn bad_spheres_are_errors() {
        assert!(matches!(union_properties(&[], &UnionOptions::default()), Err(Error::Empty(_))));
        assert!(matches!(union_properties(&[ball([0.0; 3], -1.0)], &UnionOptions::default()), Err(Error::Param(_))));
    }
}
