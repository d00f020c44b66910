//! Signed distance to a closed triangle mesh (positive inside), for the inscribed-sphere
//! search ([`super::inscribed`]).
//!
//! * **Distance**: exact point–triangle distance (closest-point regions of Ericson 2005,
//!   *Real-Time Collision Detection* §5.1.5) over a bounding-volume hierarchy of axis-aligned
//!   boxes (median split on the longest axis), pruned by box distance.
//! * **Sign**: the angle-weighted pseudonormal at the closest feature (Bærentzen & Aanæs
//!   2005, *Signed distance computation using the angle weighted pseudonormal*, IEEE TVCG
//!   11(3)): face normal, sum of the two face normals at an edge, angle-weighted vertex
//!   normal; exact for a closed, outward, manifold mesh.
//! * **Nearby queries** ([`NearDistance`]): a point deep inside a compact grain is at nearly the
//!   same distance from most triangles, so the box hierarchy prunes little there. The distance
//!   `d` is 1-Lipschitz, so for every `p` with `|p − c| ≤ δ` the closest triangle is among those
//!   within `|d(c)| + 2δ` of `c`; a simplex that has shrunk around an optimum only scans that
//!   short list. The answer is the same minimum as [`SignedDistance::query`] (exact pruning).

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use std::cell::RefCell;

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
    /// Per edge of [`EdgeTable`]: the sum of its faces' normals.
    edge_n: Vec<[f64; 3]>,
    /// Per face and side `k` (`v[k] → v[k+1]`): its edge's index in `edge_n`.
    face_edge: Vec<[u32; 3]>,
}

const LEAF: usize = 8;

/// The closest triangle found so far: squared distance, closest point, sign.
struct Best {
    d2: f64,
    q: [f64; 3],
    sign: f64,
}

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
            }
        }
        // edges by a counting sort (EdgeTable), not a hash map: linear and cache-friendly
        let table = EdgeTable::new(mesh, |_| true);
        let mut edge_n = vec![[0.0; 3]; table.edges.len()];
        let mut face_edge = vec![[u32::MAX; 3]; nf];
        for (e, edge) in table.edges.iter().enumerate() {
            for side in table.sides_of(edge) {
                let f = side.face as usize;
                add(&mut edge_n[e], face_n[f], 1.0);
                let t = mesh.triangles[f];
                if let Some(k) = (0..3).find(|&k| t[k].min(t[(k + 1) % 3]) == edge.v[0] && t[k].max(t[(k + 1) % 3]) == edge.v[1]) {
                    face_edge[f][k] = e as u32;
                }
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
        Ok(SignedDistance { mesh, nodes, order, face_n, vert_n, edge_n, face_edge })
    }

    /// The mesh.
    pub fn mesh(&self) -> &'m Mesh {
        self.mesh
    }

    /// Signed distance from `p` (positive inside) and the closest surface point.
    pub fn query(&self, p: [f64; 3]) -> (f64, [f64; 3]) {
        let mut best = Best { d2: f64::INFINITY, q: [0.0; 3], sign: 1.0 };
        self.visit(p, &mut best, |b, d2| d2 < b.d2, |sd, b, f| sd.offer(p, f, b));
        (best.sign * best.d2.sqrt(), best.q)
    }

    /// [`Self::query`] when `|d(p)| ≥ t`, `None` when some triangle is nearer than `t` (the
    /// traversal stops there: cheap for points that cannot beat a distance `t` found already).
    pub fn query_if_farther(&self, p: [f64; 3], t: f64) -> Option<(f64, [f64; 3])> {
        let t2 = t * t;
        let mut best = Best { d2: f64::INFINITY, q: [0.0; 3], sign: 1.0 };
        self.visit(p, &mut best, |b, d2| b.d2 >= t2 && d2 < b.d2, |sd, b, f| sd.offer(p, f, b));
        (best.d2 >= t2).then(|| (best.sign * best.d2.sqrt(), best.q))
    }

    /// The triangles whose distance from `p` is at most `bound`.
    fn triangles_within(&self, p: [f64; 3], bound: f64) -> Vec<u32> {
        let b2 = bound * bound;
        let mut out = Vec::new();
        self.visit(
            p,
            &mut out,
            |_, d2| d2 <= b2,
            |sd, out, f| {
                if dist2(p, closest_point_on_triangle(p, sd.mesh.corners(f as usize)).0) <= b2 {
                    out.push(f);
                }
            },
        );
        out
    }

    /// Depth-first traversal, nearer child first, of the boxes whose squared distance from `p`
    /// passes `keep(state, d²)`; `leaf` is called on each triangle of a kept leaf and may update
    /// `state` (a closest triangle so far tightens `keep`).
    fn visit<S>(&self, p: [f64; 3], state: &mut S, keep: impl Fn(&S, f64) -> bool, mut leaf: impl FnMut(&Self, &mut S, u32)) {
        let mut stack = vec![0u32];
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
            if !keep(state, box_dist2(n, p)) {
                continue;
            }
            if n.leaf {
                for &f in &self.order[n.a as usize..(n.a + n.b) as usize] {
                    leaf(self, state, f);
                }
            } else {
                let (l, r) = (n.a, n.b);
                let (dl, dr) = (box_dist2(&self.nodes[l as usize], p), box_dist2(&self.nodes[r as usize], p));
                if dl < dr {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
    }

    /// Updates `best` with triangle `f` if it is closer to `p`.
    fn offer(&self, p: [f64; 3], f: u32, best: &mut Best) {
        let t = self.mesh.triangles[f as usize];
        let (q, feat) = closest_point_on_triangle(p, self.mesh.corners(f as usize));
        let d2 = dist2(p, q);
        if d2 < best.d2 {
            let pn = match feat {
                Feature::Face => self.face_n[f as usize],
                Feature::Vertex(v) => self.vert_n[t[v] as usize],
                Feature::Edge(u, v) => {
                    let k = match (u.min(v), u.max(v)) {
                        (0, 1) => 0,
                        (1, 2) => 1,
                        _ => 2,
                    };
                    self.edge_n.get(self.face_edge[f as usize][k] as usize).copied().unwrap_or(self.face_n[f as usize])
                }
            };
            *best = Best { d2, q, sign: if dot(sub(p, q), pn) > 0.0 { -1.0 } else { 1.0 } };
        }
    }
}

/// [`SignedDistance::query`] for a sequence of nearby points (a shrinking simplex): it keeps a
/// centre `c`, a radius `δ` and the triangles within `|d(c)| + 2δ` of `c`, and answers a query
/// within `δ` of `c` from that list alone (the same value as the full query). A query outside
/// the ball re-centres it there with `δ` = twice the distance moved, capped at `|d|/100` (the
/// list stays short on compact grains, where most triangles are within `1.1·d`); after a move
/// longer than `|d|/100` it answers by the full query and lists nothing.
#[derive(Debug)]
pub struct NearDistance<'s, 'm> {
    sd: &'s SignedDistance<'m>,
    ball: RefCell<Option<Ball>>,
}

#[derive(Debug)]
struct Ball {
    center: [f64; 3],
    delta: f64,
    faces: Vec<u32>,
}

impl<'s, 'm> NearDistance<'s, 'm> {
    /// A cache over `sd`, empty until the first query.
    pub fn new(sd: &'s SignedDistance<'m>) -> Self {
        NearDistance { sd, ball: RefCell::new(None) }
    }

    /// Signed distance from `p` and the closest surface point, as [`SignedDistance::query`].
    pub fn query(&self, p: [f64; 3]) -> (f64, [f64; 3]) {
        let mut ball = self.ball.borrow_mut();
        let moved = ball.as_ref().map_or(f64::INFINITY, |b| norm(sub(p, b.center)));
        if let Some(b) = ball.as_ref().filter(|b| moved <= b.delta) {
            let mut best = Best { d2: f64::INFINITY, q: [0.0; 3], sign: 1.0 };
            for &f in &b.faces {
                self.sd.offer(p, f, &mut best);
            }
            return (best.sign * best.d2.sqrt(), best.q);
        }
        let (d, q) = self.sd.query(p);
        let delta = (2.0 * moved).min(0.01 * d.abs());
        let faces = if moved <= 0.01 * d.abs() { self.sd.triangles_within(p, d.abs() + 2.0 * delta) } else { Vec::new() };
        *ball = Some(Ball { center: p, delta: if faces.is_empty() { -1.0 } else { delta }, faces });
        (d, q)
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
        let ax = if ext[0] >= ext[1] && ext[0] >= ext[2] {
            0
        } else if ext[1] >= ext[2] {
            1
        } else {
            2
        };
        let mid = (start + end) / 2;
        order[start..end].select_nth_unstable_by(mid - start, |&x, &y| cent[x as usize][ax].total_cmp(&cent[y as usize][ax]));
        let l = build(mesh, cent, order, start, mid, nodes);
        let r = build(mesh, cent, order, mid, end, nodes);
        nodes[id as usize] = Node { lo, hi, a: l, b: r, leaf: false };
    }
    id
}

fn box_dist2(n: &Node, p: [f64; 3]) -> f64 {
    let mut d = 0.0;
    for a in 0..3 {
        let v = if p[a] < n.lo[a] {
            n.lo[a] - p[a]
        } else if p[a] > n.hi[a] {
            p[a] - n.hi[a]
        } else {
            0.0
        };
        d += v * v;
    }
    d
}
fn add(a: &mut [f64; 3], b: [f64; 3], s: f64) {
    for i in 0..3 {
        a[i] += s * b[i];
    }
}
use crate::mesh::closest::{closest_point_on_triangle, Feature};
use crate::mesh::mass::{cross, dist2, dot, norm, sub};
use crate::mesh::topology::EdgeTable;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;
    use rand::{Rng, SeedableRng};

    fn brute(m: &Mesh, p: [f64; 3]) -> f64 {
        (0..m.triangles.len()).map(|f| dist2(p, closest_point_on_triangle(p, m.corners(f)).0)).fold(f64::INFINITY, f64::min).sqrt()
    }

    #[test]
    fn distance_matches_brute_force_and_sign_is_right() {
        let m = geodesic_sphere(6);
        let sd = SignedDistance::new(&m).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..300 {
            let p = [rng.gen_range(-1.5..1.5), rng.gen_range(-1.5..1.5), rng.gen_range(-1.5..1.5)];
            let (d, _) = sd.query(p);
            let bf = brute(&m, p);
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
    fn near_queries_equal_full_queries_on_a_shrinking_walk() {
        // a random walk whose steps shrink from 0.3 to 1e-9 (a simplex converging), on a bumpy
        // closed mesh: the cached answers must be the full query's, value and point
        let mut m = geodesic_sphere(12);
        for p in m.positions.iter_mut() {
            let s = 1.0 + 0.15 * (3.0 * p[0]).sin() * (2.0 * p[1]).cos() + 0.1 * (4.0 * p[2]).sin();
            *p = p.map(|x| x * s);
        }
        let sd = SignedDistance::new(&m).unwrap();
        let near = NearDistance::new(&sd);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut p, mut step, mut cached) = ([0.05, -0.02, 0.1], 0.3, 0);
        for _ in 0..400 {
            if near.ball.borrow().as_ref().is_some_and(|b| norm(sub(p, b.center)) <= b.delta && b.faces.len() < m.triangles.len() / 4) {
                cached += 1;
            }
            let full = sd.query(p);
            let fast = near.query(p);
            assert_eq!(full, fast, "at {p:?}");
            assert!((full.0.abs() - brute(&m, p)).abs() < 1e-14);
            p = [0, 1, 2].map(|a| p[a] + step * rng.gen_range(-1.0..1.0));
            step *= 0.95;
        }
        assert!(cached > 300, "the short list was used for {cached} of 400 queries");
    }
}
