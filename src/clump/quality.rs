//! How faithful a clump is to its grain: one row of `quality.csv`.
//!
//! All lengths are made relative to the grain's equivalent-sphere radius
//! `R_eq = (3V/4π)^{1/3}`; volumes and inertias relative to the grain's own.

use super::union::{norm, sub, UnionProperties};
use super::Sphere;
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
/// point of an exposed pairwise intersection circle, or a triple point; the first two kinds
/// are searched (exposed = not strictly inside another sphere), which is exact unless the
/// nearest point is a triple point (then it is an upper bound).
pub fn distance_to_union(p: [f64; 3], spheres: &[Sphere]) -> f64 {
    let out = spheres.iter().map(|s| norm(sub(p, s.c)) - s.r).fold(f64::INFINITY, f64::min);
    if out >= 0.0 {
        return out;
    }
    let tol = 1e-12 * spheres.iter().map(|s| s.r).fold(0.0, f64::max);
    let exposed = |q: [f64; 3], skip: (usize, usize)| {
        spheres.iter().enumerate().all(|(k, s)| k == skip.0 || k == skip.1 || norm(sub(q, s.c)) >= s.r - tol)
    };
    let mut best = f64::INFINITY;
    // gap[i] = distance from p to sphere i's surface: a lower bound of the distance to any
    // point of it, so pairs whose larger gap is not below the best are skipped
    let gap: Vec<f64> = spheres.iter().map(|s| (s.r - norm(sub(p, s.c))).abs()).collect();
    for (i, s) in spheres.iter().enumerate() {
        let d = sub(p, s.c);
        let l = norm(d);
        let u = if l > 0.0 { [d[0] / l, d[1] / l, d[2] / l] } else { [0.0, 0.0, 1.0] };
        let dist = gap[i];
        if dist < best {
            let q = [s.c[0] + s.r * u[0], s.c[1] + s.r * u[1], s.c[2] + s.r * u[2]];
            if exposed(q, (i, i)) {
                best = dist;
            }
        }
    }
    for i in 0..spheres.len() {
        if gap[i] >= best {
            continue;
        }
        for j in i + 1..spheres.len() {
            if gap[i].max(gap[j]) >= best {
                continue;
            }
            let (a, b) = (spheres[i], spheres[j]);
            let e = sub(b.c, a.c);
            let dd = norm(e);
            if dd >= a.r + b.r || dd <= (a.r - b.r).abs() || dd == 0.0 {
                continue;
            }
            let n = [e[0] / dd, e[1] / dd, e[2] / dd];
            let x = (dd * dd + a.r * a.r - b.r * b.r) / (2.0 * dd);
            let rho = (a.r * a.r - x * x).max(0.0).sqrt();
            let m = [a.c[0] + x * n[0], a.c[1] + x * n[1], a.c[2] + x * n[2]];
            let w = sub(p, m);
            let wn = super::union::dot(w, n);
            let wp = [w[0] - wn * n[0], w[1] - wn * n[1], w[2] - wn * n[2]];
            let lw = norm(wp);
            // on the axis every point of the circle is equally near: take any perpendicular
            let dir = if lw > 0.0 {
                [wp[0] / lw, wp[1] / lw, wp[2] / lw]
            } else {
                let t = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
                let c = [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]];
                let lc = norm(c);
                [c[0] / lc, c[1] / lc, c[2] / lc]
            };
            let q = [m[0] + rho * dir[0], m[1] + rho * dir[1], m[2] + rho * dir[2]];
            let dist = norm(sub(p, q));
            if dist < best && exposed(q, (i, j)) {
                best = dist;
            }
        }
    }
    if best.is_finite() {
        best
    } else {
        // nearest point is a triple point: fall back to the depth in the deepest sphere (a lower bound)
        spheres.iter().map(|s| s.r - norm(sub(p, s.c))).fold(0.0, f64::max)
    }
}

/// Surface deviations `(mean, max)` (absolute, length units) of sample points with weights
/// (weight 0 = counts for the maximum only).
pub fn surface_deviation(samples: &[[f64; 3]], weights: &[f64], spheres: &[Sphere]) -> (f64, f64) {
    let (mut sw, mut swd, mut mx) = (0.0, 0.0, 0.0f64);
    for (p, &w) in samples.iter().zip(weights) {
        let d = distance_to_union(*p, spheres);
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
    fn moments_sorted_descending() {
        let m = principal_moments(&[[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 2.0]]);
        assert_eq!(m, [3.0, 2.0, 1.0]);
    }
}
