//! How faithful a clump is to its grain: one row of `quality.csv`.
//!
//! All lengths are made relative to the grain's equivalent-sphere radius
//! `R_eq = (3V/4π)^{1/3}`; volumes and inertias relative to the grain's own.

use super::union::UnionProperties;
use super::Sphere;
use crate::mesh::mass::{cross, dot, norm, sub};
use nalgebra::{Matrix3, SymmetricEigen};

/// Quality of one clump against its grain (the columns of `quality.csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Number of spheres.
    pub n_spheres: usize,
    /// Smallest radius.
    pub r_min: f64,
    /// Largest radius.
    pub r_max: f64,
    /// Volume of the union of the spheres (length³).
    pub volume: f64,
    /// `(V_clump − V_grain) / V_grain` (signed; negative when the clump is smaller).
    pub volume_error: f64,
    /// Distance between the clump's and the grain's centres of mass, `/ R_eq`.
    pub com_offset: f64,
    /// Largest relative error of the three principal inertias (sorted descending, each
    /// about its own centre of mass): `max_k |I_k,clump − I_k,grain| / I_k,grain`.
    pub inertia_error: f64,
    /// Area-weighted mean distance from the grain surface to the clump surface, `/ R_eq`.
    pub surface_mean: f64,
    /// Largest distance from the grain surface (face centroids and vertices) to the clump
    /// surface, `/ R_eq`.
    pub surface_max: f64,
    /// Relative error bound of `volume` (see [`super::union`]).
    pub volume_error_bound: f64,
}

/// Principal moments (descending) of a symmetric inertia tensor.
pub fn principal_moments(i: &[[f64; 3]; 3]) -> [f64; 3] {
    let m = Matrix3::from_fn(|a, b| i[a][b]);
    let e = SymmetricEigen::new(m);
    let mut v = [e.eigenvalues[0], e.eigenvalues[1], e.eigenvalues[2]];
    v.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
    v
}

/// Distance from `p` to the boundary of the union of `spheres`.
///
/// Outside the union it is `min_i (|p − c_i| − r_i)` (exact). Inside, the nearest boundary
/// point is an exposed radial projection `c_i + r_i (p − c_i)/|p − c_i|`, or the nearest
/// point of an exposed pairwise intersection circle, or an exposed triple point (a point on
/// three spheres, where an exposed arc ends); all three kinds are searched (exposed = not
/// strictly inside another sphere), so the distance is exact up to rounding.
pub fn distance_to_union(p: [f64; 3], spheres: &[Sphere]) -> f64 {
    distance_to_union_near(p, spheres, &mut 0, &mut Scratch::default())
}

/// Buffers of [`distance_to_union_near`], kept from one sample to the next.
#[derive(Default)]
struct Scratch {
    gap: Vec<f64>,
    tried: Vec<bool>,
    near: Vec<usize>,
}

/// `min_i (|p − c_i| − r_i)` and the `i` that attains it, starting from sphere `first`; a
/// sphere is skipped without its square root when `|p − c_i|² ≥ (best + r_i)²` (with a
/// margin against rounding), so the minimum is the same as over every sphere.
fn signed_gap(p: [f64; 3], spheres: &[Sphere], first: usize) -> (f64, usize) {
    let first = first.min(spheres.len().saturating_sub(1));
    let mut best = f64::INFINITY;
    let mut arg = first;
    for (i, s) in spheres[first..].iter().enumerate().map(|(k, s)| (k + first, s)).chain(spheres[..first].iter().enumerate()) {
        let g = sub(p, s.c);
        let d2 = dot(g, g);
        let reach = (best + s.r) * (1.0 + 1e-12);
        if reach <= 0.0 || d2 >= reach * reach {
            continue;
        }
        let v = d2.sqrt() - s.r;
        if v < best {
            best = v;
            arg = i;
        }
    }
    (best, arg)
}

/// [`distance_to_union`], trying sphere `*hint` first and leaving there the sphere nearest
/// to `p` (neighbouring samples of a surface share it, which makes the pruning tight).
fn distance_to_union_near(p: [f64; 3], spheres: &[Sphere], hint: &mut usize, scratch: &mut Scratch) -> f64 {
    let (out, arg) = signed_gap(p, spheres, *hint);
    *hint = arg;
    if out >= 0.0 {
        return out;
    }
    let tol = 1e-12 * spheres.iter().map(|s| s.r).fold(0.0, f64::max);
    let exposed =
        |q: [f64; 3], skip: [usize; 3]| spheres.iter().enumerate().all(|(k, s)| skip.contains(&k) || norm(sub(q, s.c)) >= s.r - tol);
    let mut best = f64::INFINITY;
    // gap[i] = distance from p to sphere i's surface: a lower bound of the distance to any
    // point of it. Radial projections are tried by increasing gap, so the first exposed one
    // is the nearest; then only spheres with a gap below the best can hold a nearer circle or
    // triple point (usually one to three of them).
    let n = spheres.len();
    let Scratch { gap, tried, near } = scratch;
    gap.clear();
    gap.extend(spheres.iter().map(|s| (s.r - norm(sub(p, s.c))).abs()));
    tried.clear();
    tried.resize(n, false);
    while let Some((i, g)) = gap.iter().copied().enumerate().filter(|&(i, g)| g < best && !tried[i]).min_by(|a, b| a.1.total_cmp(&b.1)) {
        let s = spheres[i];
        let d = sub(p, s.c);
        let l = norm(d);
        let u = if l > 0.0 { [d[0] / l, d[1] / l, d[2] / l] } else { [0.0, 0.0, 1.0] };
        let q = [s.c[0] + s.r * u[0], s.c[1] + s.r * u[1], s.c[2] + s.r * u[2]];
        if exposed(q, [i; 3]) {
            best = g;
            break;
        }
        tried[i] = true;
    }
    near.clear();
    near.extend((0..n).filter(|&i| gap[i] < best));
    for (k, &i) in near.iter().enumerate() {
        for &j in &near[k + 1..] {
            if gap[i].max(gap[j]) >= best {
                continue;
            }
            if let Some(q) = circle_point_nearest(p, spheres[i], spheres[j]) {
                let dist = norm(sub(p, q));
                if dist < best && exposed(q, [i, j, j]) {
                    best = dist;
                }
            }
        }
    }
    // where the circle's nearest point is covered, the nearest point of its exposed arcs is
    // an arc end: a point common to three spheres (a triple point)
    near.retain(|&i| gap[i] < best);
    for (a, &i) in near.iter().enumerate() {
        for (b, &j) in near.iter().enumerate().skip(a + 1) {
            for &k in &near[b + 1..] {
                if gap[i].max(gap[j]).max(gap[k]) >= best {
                    continue;
                }
                for q in triple_points(spheres[i], spheres[j], spheres[k]).into_iter().flatten() {
                    let dist = norm(sub(p, q));
                    if dist < best && exposed(q, [i, j, k]) {
                        best = dist;
                    }
                }
            }
        }
    }
    if best.is_finite() {
        best
    } else {
        // no exposed point found (a degenerate configuration): the depth in the deepest
        // sphere, a lower bound
        spheres.iter().map(|s| s.r - norm(sub(p, s.c))).fold(0.0, f64::max)
    }
}

/// The point of the intersection circle of two spheres nearest to `p` (`None` when the
/// spheres do not cross).
fn circle_point_nearest(p: [f64; 3], a: Sphere, b: Sphere) -> Option<[f64; 3]> {
    let e = sub(b.c, a.c);
    let dd = norm(e);
    if dd >= a.r + b.r || dd <= (a.r - b.r).abs() || dd == 0.0 {
        return None;
    }
    let n = [e[0] / dd, e[1] / dd, e[2] / dd];
    let x = (dd * dd + a.r * a.r - b.r * b.r) / (2.0 * dd);
    let rho = (a.r * a.r - x * x).max(0.0).sqrt();
    let m = [a.c[0] + x * n[0], a.c[1] + x * n[1], a.c[2] + x * n[2]];
    let w = sub(p, m);
    let wn = dot(w, n);
    let wp = [w[0] - wn * n[0], w[1] - wn * n[1], w[2] - wn * n[2]];
    let lw = norm(wp);
    // on the axis every point of the circle is equally near: take any perpendicular
    let dir = if lw > 0.0 { [wp[0] / lw, wp[1] / lw, wp[2] / lw] } else { super::exposed::perp_basis(n).0 };
    Some([m[0] + rho * dir[0], m[1] + rho * dir[1], m[2] + rho * dir[2]])
}

/// The (up to two) points common to the surfaces of three spheres; `None` where there are
/// none or the centres are (nearly) collinear.
fn triple_points(a: Sphere, b: Sphere, c: Sphere) -> [Option<[f64; 3]>; 2] {
    let (ab, ac) = (sub(b.c, a.c), sub(c.c, a.c));
    let d = norm(ab);
    if d == 0.0 {
        return [None, None];
    }
    let ex = ab.map(|v| v / d);
    let i = dot(ex, ac);
    let ey = [ac[0] - i * ex[0], ac[1] - i * ex[1], ac[2] - i * ex[2]];
    let j = norm(ey);
    if j <= 1e-12 * (d + norm(ac)) {
        return [None, None];
    }
    let ey = ey.map(|v| v / j);
    let ez = cross(ex, ey);
    let x = (a.r * a.r - b.r * b.r + d * d) / (2.0 * d);
    let y = (a.r * a.r - c.r * c.r + i * i + j * j) / (2.0 * j) - i / j * x;
    let z2 = a.r * a.r - x * x - y * y;
    if z2 < 0.0 {
        return [None, None];
    }
    let z = z2.sqrt();
    let at = |z: f64| [0, 1, 2].map(|m| a.c[m] + x * ex[m] + y * ey[m] + z * ez[m]);
    [Some(at(z)), Some(at(-z))]
}

/// Surface deviations `(mean, max)` (absolute, length units) of sample points with weights
/// (weight 0 = counts for the maximum only).
pub fn surface_deviation(samples: &[[f64; 3]], weights: &[f64], spheres: &[Sphere]) -> (f64, f64) {
    surface_deviation_given(samples, weights, spheres, None)
}

/// [`surface_deviation`] with `gaps[k] = min_i max(0, |p_k − c_i| − r_i)` over `spheres`
/// already known (a greedy pass keeps it up to date sphere by sphere): that is the exact
/// distance wherever it is positive (the sample is outside the union), so only the samples
/// inside the union are searched. The same numbers as without `gaps`.
pub fn surface_deviation_given(samples: &[[f64; 3]], weights: &[f64], spheres: &[Sphere], gaps: Option<&[f64]>) -> (f64, f64) {
    let (mut sw, mut swd, mut mx) = (0.0, 0.0, 0.0f64);
    let (mut hint, mut scratch) = (0, Scratch::default());
    for (k, (p, &w)) in samples.iter().zip(weights).enumerate() {
        let d = match gaps {
            Some(g) if g[k] > 0.0 => g[k],
            _ => distance_to_union_near(*p, spheres, &mut hint, &mut scratch),
        };
        sw += w;
        swd += w * d;
        mx = mx.max(d);
    }
    (if sw > 0.0 { swd / sw } else { 0.0 }, mx)
}

/// The quality row of a clump (`spheres` in the grain's frame, before re-centring) given the
/// grain's volume, centroid and inertia (density 1) and its surface samples.
pub fn assess(
    spheres: &[Sphere],
    union: &UnionProperties,
    grain_volume: f64,
    grain_centroid: [f64; 3],
    grain_inertia: &[[f64; 3]; 3],
    samples: &[[f64; 3]],
    weights: &[f64],
) -> Quality {
    let req = (3.0 * grain_volume / (4.0 * std::f64::consts::PI)).cbrt();
    let ig = principal_moments(grain_inertia);
    let iu = principal_moments(&union.inertia);
    let inertia_error = (0..3).map(|k| ((iu[k] - ig[k]) / ig[k]).abs()).fold(0.0, f64::max);
    let (smean, smax) = surface_deviation(samples, weights, spheres);
    Quality {
        n_spheres: spheres.len(),
        r_min: spheres.iter().map(|s| s.r).fold(f64::INFINITY, f64::min),
        r_max: spheres.iter().map(|s| s.r).fold(0.0, f64::max),
        volume: union.volume,
        volume_error: (union.volume - grain_volume) / grain_volume,
        com_offset: norm(sub(union.centroid, grain_centroid)) / req,
        inertia_error,
        surface_mean: smean / req,
        surface_max: smax / req,
        volume_error_bound: union.error_estimate,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_outside_two_spheres() {
        let s = [Sphere { c: [0.0; 3], r: 1.0 }, Sphere { c: [3.0, 0.0, 0.0], r: 0.5 }];
        assert!((distance_to_union([1.5, 0.0, 0.0], &s) - 0.5).abs() < 1e-15);
        assert!((distance_to_union([3.0, 2.0, 0.0], &s) - 1.5).abs() < 1e-15);
        // inside the big sphere: radial projection
        assert!((distance_to_union([0.1, 0.0, 0.0], &s) - 0.9).abs() < 1e-15);
        // inside two overlapping spheres, on the axis: nearest is the intersection circle
        let t = [Sphere { c: [0.0; 3], r: 1.0 }, Sphere { c: [1.0, 0.0, 0.0], r: 1.0 }];
        let d = distance_to_union([0.5, 0.0, 0.0], &t);
        assert!((d - (1.0f64 - 0.25).sqrt()).abs() < 1e-15, "{d}");
    }

    #[test]
    fn distance_matches_a_dense_sampling_of_the_union_boundary() {
        // 12 overlapping spheres (a deterministic scatter) and points inside and outside
        let h = |k: usize, a: f64| ((k as f64 + 1.0) * a).sin();
        let spheres: Vec<Sphere> =
            (0..12).map(|k| Sphere { c: [0.8 * h(k, 1.3), 0.6 * h(k, 2.1), 0.5 * h(k, 0.7)], r: 0.45 + 0.25 * h(k, 3.7).abs() }).collect();
        // the boundary: Fibonacci points of every sphere that lie in no other ball
        let n = 40_000;
        let mut boundary = Vec::new();
        for (i, s) in spheres.iter().enumerate() {
            for k in 0..n {
                let z = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
                let t = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                let w = (1.0 - z * z).sqrt();
                let q = [s.c[0] + s.r * w * t.cos(), s.c[1] + s.r * w * t.sin(), s.c[2] + s.r * z];
                if spheres.iter().enumerate().all(|(j, o)| j == i || norm(sub(q, o.c)) >= o.r) {
                    boundary.push(q);
                }
            }
        }
        // spacing of the sample on the largest sphere (r < 0.7): a nearest sampled point is
        // within it of the nearest boundary point
        let spacing = 0.7 * (4.0 * std::f64::consts::PI / n as f64).sqrt();
        let (mut inside, mut hint) = (0, 0);
        for k in 0..300 {
            let p = [1.3 * h(k, 0.37), 1.0 * h(k, 0.53), 0.8 * h(k, 0.91)];
            let d = distance_to_union(p, &spheres);
            // the running hint changes nothing
            assert_eq!(distance_to_union_near(p, &spheres, &mut hint, &mut Scratch::default()), d);
            let sampled = boundary.iter().map(|q| norm(sub(p, *q))).fold(f64::INFINITY, f64::min);
            let out = spheres.iter().map(|s| norm(sub(p, s.c)) - s.r).fold(f64::INFINITY, f64::min);
            if out >= 0.0 {
                assert_eq!(d, out);
            } else {
                inside += 1;
            }
            // exact: never above a boundary point's distance, and within the sample spacing
            assert!(d <= sampled + 1e-12 && d >= sampled - spacing, "{p:?}: {d} vs sampled {sampled}");
        }
        assert!(inside > 50 && inside < 250, "{inside} of 300 points inside");
    }

    #[test]
    fn known_outside_gaps_give_the_same_deviation() {
        let h = |k: usize, a: f64| ((k as f64 + 1.0) * a).sin();
        let spheres: Vec<Sphere> =
            (0..9).map(|k| Sphere { c: [0.7 * h(k, 1.9), 0.5 * h(k, 2.3), 0.4 * h(k, 0.8)], r: 0.3 + 0.2 * h(k, 2.9).abs() }).collect();
        let samples: Vec<[f64; 3]> = (0..500).map(|k| [1.2 * h(k, 0.41), 0.9 * h(k, 0.67), 0.7 * h(k, 1.13)]).collect();
        let weights: Vec<f64> = (0..500).map(|k| if k % 7 == 0 { 0.0 } else { 1.0 + h(k, 0.3).abs() }).collect();
        // the running clamped gaps of a greedy pass, sphere by sphere
        let mut gaps = vec![f64::INFINITY; samples.len()];
        for s in &spheres {
            for (g, p) in gaps.iter_mut().zip(&samples) {
                *g = g.min((norm(sub(*p, s.c)) - s.r).max(0.0));
            }
        }
        assert!(gaps.iter().filter(|&&g| g == 0.0).count() > 50, "too few samples inside");
        assert_eq!(surface_deviation_given(&samples, &weights, &spheres, Some(&gaps)), surface_deviation(&samples, &weights, &spheres));
    }

    #[test]
    fn moments_sorted_descending() {
        let m = principal_moments(&[[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 2.0]]);
        assert_eq!(m, [3.0, 2.0, 1.0]);
    }
}
