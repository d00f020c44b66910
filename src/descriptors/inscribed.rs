//! The largest inscribed sphere of a closed mesh: the interior point farthest from the
//! surface, `max_p d(p)` with `d` the signed distance (positive inside).
//!
//! * **Distance**: exact point–triangle distance (closest-point regions of Ericson 2005,
//!   *Real-Time Collision Detection* §5.1.5) over a bounding-volume hierarchy of axis-aligned
//!   boxes (median split on the longest axis), pruned by box distance.
//! * **Sign**: the angle-weighted pseudonormal at the closest feature (Bærentzen & Aanæs
//!   2005, *Signed distance computation using the angle weighted pseudonormal*, IEEE TVCG
//!   11(3)): face normal, sum of the two face normals at an edge, angle-weighted vertex
//!   normal; exact for a closed, outward, manifold mesh.
//! * **Maximisation**: `d` is continuous but not smooth nor concave in general, so a
//!   derivative-free Nelder–Mead simplex (Nelder & Mead 1965) is run from the best few nodes
//!   of a 5×5×5 lattice over the bounding box and from the centroid, restarted at its optimum
//!   until it gains less than `1e-12·diameter`. A global optimum is not guaranteed for very
//!   irregular grains (several local maxima), the lattice makes missing a much larger one
//!   unlikely; the result is always a sphere that fits inside (its radius is the distance from
//!   its centre to the surface).

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use std::collections::HashMap;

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

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    /// leaf: first triangle index in `order`, count; inner: children `left`, `right`
    a: u32,
    b: u32,
    leaf: bool,
}

/// Signed distance to a closed, outward mesh (positive inside).
#[derive(Debug, Clone)]
pub struct SignedDistance<'m> {
    mesh: &'m Mesh,
    nodes: Vec<Node>,
    order: Vec<u32>,
    face_n: Vec<[f64; 3]>,
    vert_n: Vec<[f64; 3]>,
    edge_n: HashMap<(u32, u32), [f64; 3]>,
}

const LEAF: usize = 8;

impl<'m> SignedDistance<'m> {
    /// Builds the hierarchy and pseudonormals.
    ///
    /// # Errors
    /// [`Error::Mesh`] for a mesh without triangles.
    ///
    /// # Performance
    /// O(#F log #F) to build; a query is about O(log #F) for points near the surface and
    /// visits more boxes for points deep inside.
    pub fn new(mesh: &'m Mesh) -> Result<Self> {
        let nf = mesh.triangles.len();
        if nf == 0 {
            return Err(Error::Mesh("inscribed sphere of a mesh without triangles".into()));
        }
        let mut face_n = Vec::with_capacity(nf);
        let mut vert_n = vec![[0.0; 3]; mesh.positions.len()];
        let mut edge_n: HashMap<(u32, u32), [f64; 3]> = HashMap::with_capacity(3 * nf / 2);
        for (f, t) in mesh.triangles.iter().enumerate() {
            let p = mesh.corners(f);
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let l = norm(n);
            let n = if l > 0.0 { n.map(|x| x / l) } else { [0.0; 3] };
            face_n.push(n);
            for c in 0..3 {
                let (a, b) = (sub(p[(c + 1) % 3], p[c]), sub(p[(c + 2) % 3], p[c]));
                let ang = norm(cross(a, b)).atan2(dot(a, b));
                add(&mut vert_n[t[c] as usize], n, ang);
                let (i, j) = (t[c].min(t[(c + 1) % 3]), t[c].max(t[(c + 1) % 3]));
                add(edge_n.entry((i, j)).or_insert([0.0; 3]), n, 1.0);
            }
        }
        let cent: Vec<[f64; 3]> = (0..nf)
            .map(|f| {
                let p = mesh.corners(f);
                [(p[0][0] + p[1][0] + p[2][0]) / 3.0, (p[0][1] + p[1][1] + p[2][1]) / 3.0, (p[0][2] + p[1][2] + p[2][2]) / 3.0]
            })
            .collect();
        let mut order: Vec<u32> = (0..nf as u32).collect();
        let mut nodes = Vec::with_capacity(2 * nf / LEAF + 1);
        build(mesh, &cent, &mut order, 0, nf, &mut nodes);
        Ok(SignedDistance { mesh, nodes, order, face_n, vert_n, edge_n })
    }

    /// Signed distance from `p` (positive inside) and the closest surface point.
    pub fn query(&self, p: [f64; 3]) -> (f64, [f64; 3]) {
        let mut best = f64::INFINITY;
        let mut best_q = [0.0; 3];
        let mut best_sign = 1.0;
        let mut stack = vec![0u32];
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
            if box_dist2(n, p) >= best {
                continue;
            }
            if n.leaf {
                for &f in &self.order[n.a as usize..(n.a + n.b) as usize] {
                    let t = self.mesh.triangles[f as usize];
                    let c = self.mesh.corners(f as usize);
                    let (q, feat) = closest_on_triangle(p, c);
                    let d2 = dist2(p, q);
                    if d2 < best {
                        best = d2;
                        best_q = q;
                        let pn = match feat {
                            Feature::Face => self.face_n[f as usize],
                            Feature::Vertex(v) => self.vert_n[t[v] as usize],
                            Feature::Edge(u, v) => {
                                let (i, j) = (t[u].min(t[v]), t[u].max(t[v]));
                                self.edge_n.get(&(i, j)).copied().unwrap_or(self.face_n[f as usize])
                            }
                        };
                        best_sign = if dot(sub(p, q), pn) > 0.0 { -1.0 } else { 1.0 };
                    }
                }
            } else {
                let (l, r) = (n.a, n.b);
                let (dl, dr) = (box_dist2(&self.nodes[l as usize], p), box_dist2(&self.nodes[r as usize], p));
                // visit the nearer child first
                if dl < dr {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
        (best_sign * best.sqrt(), best_q)
    }
}

fn build(mesh: &Mesh, cent: &[[f64; 3]], order: &mut [u32], start: usize, end: usize, nodes: &mut Vec<Node>) -> u32 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &f in &order[start..end] {
        for p in mesh.corners(f as usize) {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    }
    let id = nodes.len() as u32;
    nodes.push(Node { lo, hi, a: start as u32, b: (end - start) as u32, leaf: true });
    if end - start > LEAF {
        let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let ax = if ext[0] >= ext[1] && ext[0] >= ext[2] { 0 } else if ext[1] >= ext[2] { 1 } else { 2 };
        let mid = (start + end) / 2;
        order[start..end].select_nth_unstable_by(mid - start, |&x, &y| cent[x as usize][ax].total_cmp(&cent[y as usize][ax]));
        let l = build(mesh, cent, order, start, mid, nodes);
        let r = build(mesh, cent, order, mid, end, nodes);
        nodes[id as usize] = Node { lo, hi, a: l, b: r, leaf: false };
    }
    id
}

#[derive(Debug, Clone, Copy)]
enum Feature {
    Face,
    Vertex(usize),
    Edge(usize, usize),
}

/// Closest point on triangle `abc` to `p` (Ericson 2005, §5.1.5) and its feature.
fn closest_on_triangle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> ([f64; 3], Feature) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (axpy(a, ab, v), Feature::Edge(0, 1));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (axpy(a, ac, w), Feature::Edge(0, 2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (axpy(b, sub(c, b), w), Feature::Edge(1, 2));
    }
    let den = 1.0 / (va + vb + vc);
    let (v, w) = (vb * den, vc * den);
    ([a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w, a[2] + ab[2] * v + ac[2] * w], Feature::Face)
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
    let sd = SignedDistance::new(mesh)?;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &mesh.positions {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let diam = norm(sub(hi, lo));
    let f = |p: [f64; 3]| -sd.query(p).0;
    let n = 5;
    let mut starts: Vec<(f64, [f64; 3])> = vec![(f(hint), hint)];
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let t = [(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64, (k as f64 + 0.5) / n as f64];
                let p = [lo[0] + t[0] * (hi[0] - lo[0]), lo[1] + t[1] * (hi[1] - lo[1]), lo[2] + t[2] * (hi[2] - lo[2])];
                starts.push((f(p), p));
            }
        }
    }
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if !(starts[0].0 < 0.0) {
        return Err(Error::Mesh("no interior point found for the inscribed sphere: is the mesh closed and outward?".into()));
    }
    let mut best = (f64::INFINITY, hint);
    let hint_start = (f(hint), hint);
    let mut cands: Vec<(f64, [f64; 3])> = starts.iter().take(2).copied().collect();
    if hint_start.0 < 0.0 {
        cands.push(hint_start);
    }
    for (v0, p0) in cands {
        let step = 0.25 * (-v0).max(1e-3 * diam);
        let (v, p) = nelder_mead(&f, p0, step, rel_tol * diam);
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

fn box_dist2(n: &Node, p: [f64; 3]) -> f64 {
    let mut d = 0.0;
    for a in 0..3 {
        let v = if p[a] < n.lo[a] { n.lo[a] - p[a] } else if p[a] > n.hi[a] { p[a] - n.hi[a] } else { 0.0 };
        d += v * v;
    }
    d
}
fn add(a: &mut [f64; 3], b: [f64; 3], s: f64) {
    for i in 0..3 {
        a[i] += s * b[i];
    }
}
fn axpy(a: [f64; 3], d: [f64; 3], t: f64) -> [f64; 3] {
    [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;
    use rand::{Rng, SeedableRng};

    #[test]
    fn distance_matches_brute_force_and_sign_is_right() {
        let m = geodesic_sphere(6);
        let sd = SignedDistance::new(&m).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..300 {
            let p = [rng.gen_range(-1.5..1.5), rng.gen_range(-1.5..1.5), rng.gen_range(-1.5..1.5)];
            let (d, _) = sd.query(p);
            let bf = (0..m.triangles.len()).map(|f| dist2(p, closest_on_triangle(p, m.corners(f)).0)).fold(f64::INFINITY, f64::min).sqrt();
            assert!((d.abs() - bf).abs() < 1e-14, "{d} vs {bf}");
            // inside the polyhedron iff inside the sphere, except in the thin sliver between
            let r = norm(p);
            if r < 0.98 {
                assert!(d > 0.0);
            } else if r > 1.0 {
                assert!(d < 0.0);
            }
        }
    }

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
