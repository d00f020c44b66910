//! The largest inscribed sphere of a closed mesh: the interior point farthest from the
//! surface, `max_p d(p)` with `d` the signed distance (positive inside, [`crate::mesh::distance`]).
//!
//! * **Maximisation**: `d` is continuous but not smooth nor concave in general, so a
//!   derivative-free Nelder–Mead simplex (Nelder & Mead 1965) is run from the best few nodes
//!   of a 5×5×5 lattice over the bounding box and from the centroid, restarted at its optimum
//!   until it gains less than `1e-12·diameter`. A global optimum is not guaranteed for very
//!   irregular grains (several local maxima), the lattice makes missing a much larger one
//!   unlikely; the result is always a sphere that fits inside (its radius is the distance from
//!   its centre to the surface).
//! * **Speed**: the simplex's queries go through [`NearDistance`], which answers from the few
//!   triangles that can be closest once the simplex is small (exact pruning by the Lipschitz
//!   bound of `d`).

use crate::error::{Error, Result};
pub use crate::mesh::distance::{NearDistance, SignedDistance};
use crate::mesh::mass::{norm, sub};
use crate::mesh::Mesh;

/// The largest inscribed sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InscribedSphere {
    /// Centre (same coordinates as the mesh).
    pub center: [f64; 3],
    /// Radius (length).
    pub radius: f64,
    /// The closest surface point to the centre (where the sphere touches the surface).
    pub touch: [f64; 3],
}

/// Largest inscribed sphere of a closed, outward mesh; `hint` is a point believed to be inside
/// (the centroid), used as one of the starts.
///
/// # Errors
/// [`Error::Mesh`] when no start point lies inside the mesh (an open or inside-out mesh).
pub fn inscribed_sphere(mesh: &Mesh, hint: [f64; 3]) -> Result<InscribedSphere> {
    inscribed_sphere_tol(mesh, hint, 1e-12)
}

/// [`inscribed_sphere`] with the simplex stopping when it gains less than `rel_tol·diameter`.
///
/// # Errors
/// As [`inscribed_sphere`].
pub fn inscribed_sphere_tol(mesh: &Mesh, hint: [f64; 3], rel_tol: f64) -> Result<InscribedSphere> {
    inscribed_sphere_in(&SignedDistance::new(mesh)?, hint, rel_tol)
}

/// [`inscribed_sphere_tol`] with the distance structure of the mesh already built.
///
/// # Errors
/// As [`inscribed_sphere`].
pub fn inscribed_sphere_in(sd: &SignedDistance, hint: [f64; 3], rel_tol: f64) -> Result<InscribedSphere> {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &sd.mesh().positions {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let diam = norm(sub(hi, lo));
    // the lattice nodes, nearest to the hint first; a node that cannot beat the second best
    // start so far is dropped as soon as the distance query sees a nearer triangle
    let n = 5;
    let mut nodes = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let t = [(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64, (k as f64 + 0.5) / n as f64];
                nodes.push([lo[0] + t[0] * (hi[0] - lo[0]), lo[1] + t[1] * (hi[1] - lo[1]), lo[2] + t[2] * (hi[2] - lo[2])]);
            }
        }
    }
    nodes.sort_by(|a, b| norm(sub(*a, hint)).total_cmp(&norm(sub(*b, hint))));
    let hint_start = (-sd.query(hint).0, hint);
    // `starts`: the two best (most negative −d) so far, ascending
    let mut starts: Vec<(f64, [f64; 3])> = vec![hint_start];
    for p in nodes {
        let bar = if starts.len() < 2 { 0.0 } else { (-starts[1].0).max(0.0) };
        if let Some((d, _)) = sd.query_if_farther(p, bar) {
            starts.push((-d, p));
            starts.sort_by(|a, b| a.0.total_cmp(&b.0));
            starts.truncate(2);
        }
    }
    if !(starts[0].0 < 0.0) {
        return Err(Error::Mesh("no interior point found for the inscribed sphere: is the mesh closed and outward?".into()));
    }
    let mut best = (f64::INFINITY, hint);
    let mut cands = starts.clone();
    if hint_start.0 < 0.0 && !cands.contains(&hint_start) {
        cands.push(hint_start);
    }
    for (v0, p0) in cands {
        let near = NearDistance::new(sd);
        let step = 0.25 * (-v0).max(1e-3 * diam);
        let (v, p) = nelder_mead(&|p| -near.query(p).0, p0, step, rel_tol * diam);
        if v < best.0 {
            best = (v, p);
        }
    }
    let (d, touch) = sd.query(best.1);
    Ok(InscribedSphere { center: best.1, radius: d, touch })
}

/// Minimises `f` (a function of a point) by Nelder–Mead from `p0` with an initial simplex of size `step`, restarting at the optimum
/// with a fresh simplex until a restart gains less than `tol`.
pub fn nelder_mead(f: &dyn Fn([f64; 3]) -> f64, p0: [f64; 3], step: f64, tol: f64) -> (f64, [f64; 3]) {
    let mut x = p0;
    let mut fx = f(x);
    let mut step = step;
    for _restart in 0..5 {
        let mut s: Vec<([f64; 3], f64)> = vec![(x, fx)];
        for a in 0..3 {
            let mut q = x;
            q[a] += step;
            s.push((q, f(q)));
        }
        for _ in 0..300 {
            s.sort_by(|a, b| a.1.total_cmp(&b.1));
            let size = (1..4).map(|i| norm(sub(s[i].0, s[0].0))).fold(0.0, f64::max);
            if size < tol {
                break;
            }
            let c = [0, 1, 2].map(|a| (s[0].0[a] + s[1].0[a] + s[2].0[a]) / 3.0);
            let w = s[3];
            let pt = |t: f64| [0, 1, 2].map(|a| c[a] + t * (w.0[a] - c[a]));
            let xr = pt(-1.0);
            let fr = f(xr);
            if fr < s[0].1 {
                let xe = pt(-2.0);
                let fe = f(xe);
                s[3] = if fe < fr { (xe, fe) } else { (xr, fr) };
            } else if fr < s[2].1 {
                s[3] = (xr, fr);
            } else {
                let xc = if fr < w.1 { pt(-0.5) } else { pt(0.5) };
                let fc = f(xc);
                if fc < w.1.min(fr) {
                    s[3] = (xc, fc);
                } else {
                    let b = s[0].0;
                    for v in s.iter_mut().skip(1) {
                        v.0 = [0, 1, 2].map(|a| b[a] + 0.5 * (v.0[a] - b[a]));
                        v.1 = f(v.0);
                    }
                }
            }
        }
        s.sort_by(|a, b| a.1.total_cmp(&b.1));
        let gain = fx - s[0].1;
        x = s[0].0;
        fx = s[0].1;
        step = (1..4).map(|i| norm(sub(s[i].0, s[0].0))).fold(0.0, f64::max).max(tol) * 10.0;
        if gain < tol {
            break;
        }
    }
    (fx, x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::{cross, dot};
    use crate::mesh::sphere::geodesic_sphere;

    #[test]
    fn icosphere_inscribed_sphere_is_the_face_inradius() {
        let mut m = geodesic_sphere(5);
        m.transform(&[[3.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 3.0]], [0.2, 0.1, -0.4]);
        // the inscribed sphere of a convex polyhedron centred at the origin touches the nearest face plane
        let inr = (0..m.triangles.len())
            .map(|f| {
                let [a, b, c] = m.corners(f);
                let n = cross(sub(b, a), sub(c, a));
                dot(n, sub(a, [0.2, 0.1, -0.4])) / norm(n)
            })
            .fold(f64::INFINITY, f64::min);
        let s = inscribed_sphere(&m, [0.2, 0.1, -0.4]).unwrap();
        assert!(s.radius >= inr - 1e-9 && s.radius < 3.0, "{} vs {inr}", s.radius);
        assert!((s.radius - inr).abs() < 1e-3 * inr, "{} vs {inr}", s.radius);
    }
}
