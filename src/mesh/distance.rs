//! Exact point–mesh distance: the one engine behind the descriptors' signed distance (the
//! inscribed sphere, [`crate::descriptors::inscribed`]) and the clumps' inscribed radii
//! ([`crate::clump`]).
//!
//! * **Distance**: exact point–triangle distance (closest-point regions of Ericson 2005,
//!   *Real-Time Collision Detection* §5.1.5, [`super::closest`]) over a bounding-volume
//!   hierarchy of axis-aligned boxes (median split on the longest axis), pruned by box
//!   distance ([`SignedDistance`], [`SurfaceDistance`]).
//! * **Sign** ([`SignedDistance`]): the angle-weighted pseudonormal at the closest feature
//!   (Bærentzen & Aanæs 2005, *Signed distance computation using the angle weighted
//!   pseudonormal*, IEEE TVCG 11(3)): face normal, sum of the two face normals at an edge,
//!   angle-weighted vertex normal; exact for a closed, outward, manifold mesh.
//! * **Nearby queries** ([`NearDistance`], [`LocalSurface`]): a point deep inside a compact
//!   grain is at nearly the same distance from most triangles, so the box hierarchy prunes
//!   little there. The distance `d` is 1-Lipschitz, so for every `p` with `|p − c| ≤ δ` the
//!   closest triangle is among those within `|d(c)| + 2δ` of `c`; a search that stays near `c`
//!   (a shrinking simplex, a compass search) only scans that short list. The answer is the
//!   same minimum as the full query (exact pruning).
//!
//! Every distance is the minimum over all triangles of the same per-triangle value
//! (`|p − closest point|`), so the two entry points give the same bits for the same point.
//!
//! No crate: parry3d-f64 would bring the same closest point and a BVH, but with a second
//! mesh type and a large dependency for a few hundred lines; the distances are tested
//! against brute force and analytic spheres instead.

use crate::error::{Error, Result};
use crate::mesh::closest::{closest_point_on_triangle, Feature};
use crate::mesh::mass::{cross, dist2, dot, norm, sub};
use crate::mesh::topology::EdgeTable;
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

/// The box hierarchy over a mesh's triangles, shared by the signed and unsigned queries.
#[derive(Debug, Clone)]
struct Tree {
    nodes: Vec<Node>,
    /// Triangle indices, leaf by leaf.
    order: Vec<u32>,
}

const LEAF: usize = 8;

impl Tree {
    /// O(#F log #F): median split on the longest axis of each box, by triangle centroid.
    fn new(mesh: &Mesh) -> Self {
        let nf = mesh.triangles.len();
        let cent: Vec<[f64; 3]> = (0..nf)
            .map(|f| {
                let p = mesh.corners(f);
                [(p[0][0] + p[1][0] + p[2][0]) / 3.0, (p[0][1] + p[1][1] + p[2][1]) / 3.0, (p[0][2] + p[1][2] + p[2][2]) / 3.0]
            })
            .collect();
        // per triangle, its box `[lo, hi]`: a node's box is the union of its triangles'
        let tbox: Vec<[[f64; 3]; 2]> = (0..nf)
            .map(|f| {
                let p = mesh.corners(f);
                let lo = [0, 1, 2].map(|a| p[0][a].min(p[1][a]).min(p[2][a]));
                let hi = [0, 1, 2].map(|a| p[0][a].max(p[1][a]).max(p[2][a]));
                [lo, hi]
            })
            .collect();
        let mut order: Vec<u32> = (0..nf as u32).collect();
        let mut nodes = Vec::with_capacity(2 * nf / LEAF + 1);
        if nf > 0 {
            build(&tbox, &cent, &mut order, 0, nf, &mut nodes);
        }
        Tree { nodes, order }
    }

    /// Depth-first traversal, nearer child first, of the boxes whose squared distance from `p`
    /// passes `keep(state, d²)`; `leaf` is called on each triangle of a kept leaf and may update
    /// `state` (a closest triangle so far tightens `keep`).
    fn visit<S>(&self, p: [f64; 3], state: &mut S, keep: impl Fn(&S, f64) -> bool, mut leaf: impl FnMut(&mut S, u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = vec![0u32];
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
            if !keep(state, box_dist2(n, p)) {
                continue;
            }
            if n.leaf {
                for &f in &self.order[n.a as usize..(n.a + n.b) as usize] {
                    leaf(state, f);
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
}

/// Signed distance to a closed, outward mesh (positive inside).
#[derive(Debug, Clone)]
pub struct SignedDistance<'m> {
    mesh: &'m Mesh,
    tree: Tree,
    face_n: Vec<[f64; 3]>,
    vert_n: Vec<[f64; 3]>,
    /// Per edge of [`EdgeTable`]: the sum of its faces' normals.
    edge_n: Vec<[f64; 3]>,
    /// Per face and side `k` (`v[k] → v[k+1]`): its edge's index in `edge_n`.
    face_edge: Vec<[u32; 3]>,
}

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
        Ok(SignedDistance { mesh, tree: Tree::new(mesh), face_n, vert_n, edge_n, face_edge })
    }

    /// The mesh.
    pub fn mesh(&self) -> &'m Mesh {
        self.mesh
    }

    /// Signed distance from `p` (positive inside) and the closest surface point.
    pub fn query(&self, p: [f64; 3]) -> (f64, [f64; 3]) {
        let mut best = Best { d2: f64::INFINITY, q: [0.0; 3], sign: 1.0 };
        self.tree.visit(p, &mut best, |b, d2| d2 < b.d2, |b, f| self.offer(p, f, b));
        (best.sign * best.d2.sqrt(), best.q)
    }

    /// [`Self::query`] when `|d(p)| ≥ t`, `None` when some triangle is nearer than `t` (the
    /// traversal stops there: cheap for points that cannot beat a distance `t` found already).
    pub fn query_if_farther(&self, p: [f64; 3], t: f64) -> Option<(f64, [f64; 3])> {
        let t2 = t * t;
        let mut best = Best { d2: f64::INFINITY, q: [0.0; 3], sign: 1.0 };
        self.tree.visit(p, &mut best, |b, d2| b.d2 >= t2 && d2 < b.d2, |b, f| self.offer(p, f, b));
        (best.d2 >= t2).then(|| (best.sign * best.d2.sqrt(), best.q))
    }

    /// The triangles whose distance from `p` is at most `bound`.
    fn triangles_within(&self, p: [f64; 3], bound: f64) -> Vec<u32> {
        let b2 = bound * bound;
        let mut out = Vec::new();
        self.tree.visit(
            p,
            &mut out,
            |_, d2| d2 <= b2,
            |out, f| {
                if dist2(p, closest_point_on_triangle(p, self.mesh.corners(f as usize)).0) <= b2 {
                    out.push(f);
                }
            },
        );
        out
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

/// Exact unsigned distances from points to a mesh surface (the clumps' inscribed radii).
///
/// The same box hierarchy as [`SignedDistance`], without the pseudonormals; every triangle
/// also carries a bounding ball (its centroid `m` and the largest corner distance `s`, so
/// `dist(p, T) ≥ |p − m| − s`), which [`LocalSurface`] bins and prunes by.
#[derive(Debug, Clone)]
pub struct SurfaceDistance<'m> {
    mesh: &'m Mesh,
    tree: Tree,
    /// Per triangle, its bounding ball `[m_x, m_y, m_z, s]`.
    balls: Vec<[f64; 4]>,
    /// Per triangle, its plane `[n_x, n_y, n_z, n·a]` (unit normal `n`, corner `a`), so that
    /// `dist(p, T) ≥ |n·p − n·a|`; all zeros (no bound) for a triangle too thin for its normal
    /// to be accurate.
    planes: Vec<[f64; 4]>,
    /// What a plane bound must exceed a distance by to prove the triangle no nearer, against
    /// the rounding of the normal, the plane offset and the closest point (a billionth of
    /// the mesh's size: far beyond rounding, far below the gaps the bound is meant to show).
    plane_slack: f64,
    /// The largest bounding-ball radius.
    ball_max: f64,
}

impl<'m> SurfaceDistance<'m> {
    /// The hierarchy and the bounding balls of `mesh`'s triangles.
    pub fn new(mesh: &'m Mesh) -> Self {
        let balls: Vec<[f64; 4]> = (0..mesh.triangles.len())
            .map(|f| {
                let t = mesh.corners(f);
                let m = [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
                [m[0], m[1], m[2], t.iter().map(|v| norm(sub(*v, m))).fold(0.0, f64::max)]
            })
            .collect();
        let planes = (0..mesh.triangles.len())
            .map(|f| {
                let [a, b, c] = mesh.corners(f);
                let (u, v) = (sub(b, a), sub(c, a));
                let n = cross(u, v);
                let ln = norm(n);
                // the unit normal's direction is accurate to ~1e-16 / sin(angle at a), and the
                // closest point to ~1e-16 times the aspect ratio: keep the bound only where
                // twice the area is above 1e-3 of the longest edge squared (every angle above
                // ~0.06°)
                let w = sub(c, b);
                if !(ln > 1e-3 * dot(u, u).max(dot(v, v)).max(dot(w, w))) {
                    return [0.0; 4];
                }
                let n = [n[0] / ln, n[1] / ln, n[2] / ln];
                [n[0], n[1], n[2], dot(n, a)]
            })
            .collect();
        let size = mesh.positions.iter().flat_map(|p| p.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
        let ball_max = balls.iter().fold(0.0f64, |m, b| m.max(b[3]));
        SurfaceDistance { mesh, tree: Tree::new(mesh), balls, planes, plane_slack: 1e-9 * size, ball_max }
    }

    /// Exact distance from `p` to the nearest point of the surface.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        self.distance_below(p, f64::INFINITY)
    }

    /// Exact distance from `p` to the surface, given an upper bound `ub` of it (a point of
    /// the surface known to be that near, e.g. a boundary crossing): boxes farther than `ub`
    /// are never opened. A wrong `ub` (below the distance) only costs a second search; the
    /// result is the same minimum over all triangles.
    pub fn distance_below(&self, p: [f64; 3], ub: f64) -> f64 {
        let mut best = ub;
        // a box is opened unless it is farther than the best by a relative margin against
        // rounding (its squared distance and the triangles' are computed differently)
        self.tree.visit(
            p,
            &mut best,
            |b, d2| d2 < b * b * (1.0 + 1e-12),
            |b, f| {
                let d = norm(sub(p, closest_point_on_triangle(p, self.mesh.corners(f as usize)).0));
                if d < *b {
                    *b = d;
                }
            },
        );
        if best >= ub && ub < f64::INFINITY {
            return self.distance(p);
        }
        best
    }
}

/// The triangles of a mesh that can be nearest to any point of a small region: a local,
/// exact stand-in for [`SurfaceDistance::distance`] during a local search.
///
/// Built about a point `c` with radius `rho`: for every `q` with `|q − c| ≤ rho` the nearest
/// triangle `T` of `q` has `dist(c, T) ≤ dist(q, T) + rho ≤ dist(c) + 2 rho`, so the triangles
/// whose bounding ball reaches within `dist(c) + 2 rho` of `c` contain it and
/// [`LocalSurface::distance`] is exact there.
#[derive(Debug)]
pub struct LocalSurface<'s> {
    sd: &'s SurfaceDistance<'s>,
    c: [f64; 3],
    rho: f64,
    /// Triangle indices, in bins of increasing ball lower bound `ℓ(T) = |c − m| − s`.
    ids: Vec<u32>,
    /// The bounding balls and planes of the triangles of `ids`, in the same order (read in
    /// sequence by the queries).
    balls: Vec<[f64; 4]>,
    planes: Vec<[f64; 4]>,
    /// Per bin: the end of its indices in `ids` and the smallest `ℓ` of this and every later
    /// bin.
    bins: Vec<(u32, f64)>,
    /// The position in `ids` of the triangle nearest to the last point whose distance was
    /// found: tried first by the next query (a local search moves little, so it is usually
    /// within the bound that ends a rejected probe, and otherwise near the minimum).
    hint: std::cell::Cell<usize>,
}

/// Bins of a [`LocalSurface`] (the distance query stops at the first bin entirely beyond
/// the best distance).
const LOCAL_BINS: usize = 48;

impl<'s> LocalSurface<'s> {
    /// The triangles of `sd`'s mesh that can be nearest to a point within `rho` of `c`;
    /// also returns the exact distance from `c` to the surface. `guess`: an upper bound of
    /// that distance if one is known (it saves the search for it; a wrong guess only costs a
    /// second search, the result is the same).
    pub fn new(sd: &'s SurfaceDistance<'s>, c: [f64; 3], rho: f64, guess: Option<f64>) -> (Self, f64) {
        if let Some(g) = guess.filter(|g| *g >= 0.0 && g.is_finite()) {
            let local = Self::within(sd, c, rho, g + 2.0 * rho);
            let d0 = local.distance(c);
            // the nearest triangle is among them when the guess holds (then d0 ≤ guess and
            // every triangle within d0 + 2 rho is in)
            if d0 <= g {
                return (local, d0);
            }
        }
        let d0 = sd.distance(c);
        (Self::within(sd, c, rho, d0 + 2.0 * rho), d0)
    }

    /// The triangles whose bounding ball comes within `reach` of `c`, binned by `ℓ`.
    ///
    /// # Performance
    /// Found through the box hierarchy: such a triangle's box lies within `reach + s` of `c`
    /// (its centroid is in it), so only the boxes within `reach` + the largest `s` are opened
    /// (with a margin against rounding); the set is the same as a scan of every triangle, in
    /// another order, which no query depends on (each takes a minimum).
    fn within(sd: &'s SurfaceDistance<'s>, c: [f64; 3], rho: f64, reach: f64) -> Self {
        let mut near: Vec<(f64, u32)> = Vec::new();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let open = (reach + sd.ball_max) * (1.0 + 1e-9);
        sd.tree.visit(
            c,
            &mut near,
            |_, d2| d2 <= open * open,
            |near, f| {
                let b = &sd.balls[f as usize];
                let g = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
                let g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
                let r = (reach + b[3]) * (1.0 + 1e-12);
                if g2 <= r * r {
                    near.push((g2.sqrt() - b[3], f));
                }
            },
        );
        for &(l, _) in &near {
            lo = lo.min(l);
            hi = hi.max(l);
        }
        let nb = if near.is_empty() { 0 } else { LOCAL_BINS };
        let w = (hi - lo) / nb as f64;
        let bin = |l: f64| if w > 0.0 { (((l - lo) / w) as usize).min(nb - 1) } else { 0 };
        let mut start = vec![0u32; nb + 1];
        let mut least = vec![f64::INFINITY; nb];
        for &(l, _) in &near {
            let b = bin(l);
            start[b + 1] += 1;
            least[b] = least[b].min(l);
        }
        for b in 0..nb {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut ids = vec![0u32; near.len()];
        for &(l, f) in &near {
            let slot = &mut fill[bin(l)];
            ids[*slot as usize] = f;
            *slot += 1;
        }
        for b in (0..nb.saturating_sub(1)).rev() {
            least[b] = least[b].min(least[b + 1]);
        }
        let bins = (0..nb).map(|b| (start[b + 1], least[b])).collect();
        let balls = ids.iter().map(|&f| sd.balls[f as usize]).collect();
        let planes = ids.iter().map(|&f| sd.planes[f as usize]).collect();
        LocalSurface { sd, c, rho, ids, balls, planes, bins, hint: std::cell::Cell::new(0) }
    }

    /// Number of triangles kept.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// `true` when no triangle is kept (never, for a region about a closed mesh).
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Exact distance from `q` (`|q − c| ≤ rho`) to the surface.
    ///
    /// # Performance
    /// Bins are visited by increasing `ℓ` and the visit stops once `ℓ − |q − c|` (a lower
    /// bound of `dist(q, T)`, by the triangle inequality) reaches the best distance for every
    /// later bin; a triangle whose bounding ball is farther than the best is skipped without
    /// its closest point. Both bounds are valid, so the result is the minimum over all
    /// triangles.
    ///
    /// # Panics
    /// In debug builds, when `q` is outside the region.
    pub fn distance(&self, q: [f64; 3]) -> f64 {
        self.distance_if_above(q, f64::NEG_INFINITY).unwrap_or(f64::INFINITY)
    }

    /// The exact distance from `q` (`|q − c| ≤ rho`) to the surface if it is above `t`,
    /// `None` otherwise: the search stops at the first triangle within `t` of `q` (a local
    /// search rejects most of its probes that way).
    ///
    /// # Panics
    /// In debug builds, when `q` is outside the region.
    ///
    /// # Performance
    /// The triangle nearest to the previous query's point is tried first; then, past the
    /// bounding-ball test, a triangle whose plane lies farther than the best distance (by
    /// `plane_slack`) is skipped without its closest point: on a smooth surface seen from
    /// inside, that is nearly every triangle but the nearest few. All bounds are valid, so the
    /// result is the minimum over all triangles, whatever the order.
    pub fn distance_if_above(&self, q: [f64; 3], t: f64) -> Option<f64> {
        let off = norm(sub(q, self.c));
        debug_assert!(off <= self.rho * (1.0 + 1e-12), "{q:?} is outside the local region");
        if self.ids.is_empty() {
            return Some(f64::INFINITY);
        }
        let tri_dist = |at: usize| norm(sub(q, closest_point_on_triangle(q, self.sd.mesh.corners(self.ids[at] as usize)).0));
        let mut arg = self.hint.get();
        let mut best = tri_dist(arg);
        if best <= t {
            return None;
        }
        let slack = self.sd.plane_slack;
        let mut from = 0usize;
        for &(end, least) in &self.bins {
            if least - off >= best * (1.0 + 1e-12) {
                break;
            }
            let end = end as usize;
            for (at, (b, pl)) in self.balls[from..end].iter().zip(&self.planes[from..end]).enumerate() {
                if ball_misses([b[0], b[1], b[2]], b[3], q, best) {
                    continue;
                }
                if (pl[0] * q[0] + pl[1] * q[1] + pl[2] * q[2] - pl[3]).abs() >= best + slack {
                    continue;
                }
                let d = tri_dist(from + at);
                if d < best {
                    best = d;
                    arg = from + at;
                    if best <= t {
                        return None;
                    }
                }
            }
            from = end;
        }
        self.hint.set(arg);
        Some(best)
    }
}

/// `true` when a triangle inside the ball (centre `m`, radius `s`) is certainly not nearer to
/// `p` than `limit`: `|p − m| − s ≥ limit`, with a relative margin against rounding.
fn ball_misses(m: [f64; 3], s: f64, p: [f64; 3], limit: f64) -> bool {
    let g = sub(p, m);
    let reach = (limit + s) * (1.0 + 1e-12);
    dot(g, g) >= reach * reach
}

fn build(tbox: &[[[f64; 3]; 2]], cent: &[[f64; 3]], order: &mut [u32], start: usize, end: usize, nodes: &mut Vec<Node>) -> u32 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &f in &order[start..end] {
        let [tl, th] = &tbox[f as usize];
        for a in 0..3 {
            lo[a] = lo[a].min(tl[a]);
            hi[a] = hi[a].max(th[a]);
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
        let l = build(tbox, cent, order, start, mid, nodes);
        let r = build(tbox, cent, order, mid, end, nodes);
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
    fn signed_and_unsigned_queries_give_the_same_bits() {
        let mut m = geodesic_sphere(10);
        for p in m.positions.iter_mut() {
            let s = 1.0 + 0.2 * (2.0 * p[0]).sin() * (3.0 * p[2]).cos();
            *p = p.map(|x| x * s);
        }
        let (sd, ud) = (SignedDistance::new(&m).unwrap(), SurfaceDistance::new(&m));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..500 {
            let p = [rng.gen_range(-1.4..1.4), rng.gen_range(-1.4..1.4), rng.gen_range(-1.4..1.4)];
            let d = ud.distance(p);
            assert_eq!(sd.query(p).0.abs(), d, "at {p:?}");
            assert_eq!(d, brute(&m, p), "at {p:?}");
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

    #[test]
    fn distance_to_a_sphere_mesh() {
        let m = geodesic_sphere(16);
        let sd = SurfaceDistance::new(&m);
        // inscribed polyhedron: distance from the centre is between cos(edge angle) and 1
        let d0 = sd.distance([0.0; 3]);
        assert!(d0 > 0.995 && d0 <= 1.0, "{d0}");
        for p in [[0.3, -0.2, 0.1], [2.0, 0.0, 0.0], [0.0, 0.0, -0.9]] {
            let d = sd.distance(p);
            let brute = (0..m.triangles.len())
                .map(|f| {
                    let [a, b, c] = m.corners(f);
                    norm(sub(p, closest_point_on_triangle(p, [a, b, c]).0))
                })
                .fold(f64::INFINITY, f64::min);
            assert!((d - brute).abs() < 1e-15, "{d} vs {brute}");
            // an upper bound, tight, loose or wrong (below the distance), changes nothing
            for ub in [brute, 1.5 * brute + 0.1, 0.5 * brute, 0.0] {
                assert_eq!(sd.distance_below(p, ub), d, "{p:?} ub {ub}");
            }
        }
    }

    #[test]
    fn local_surface_is_exact_in_its_region() {
        let mut m = geodesic_sphere(12);
        m.transform(&[[1.0, 0.0, 0.0], [0.0, 0.6, 0.0], [0.0, 0.0, 0.3]], [0.0; 3]);
        let sd = SurfaceDistance::new(&m);
        let c = [0.2, -0.1, 0.05];
        let (local, d0) = LocalSurface::new(&sd, c, 0.1, None);
        // a guess, too small or large, changes nothing
        for g in [0.01, 0.5, 3.0] {
            let (l, d) = LocalSurface::new(&sd, c, 0.1, Some(g));
            assert_eq!(d, d0);
            for k in 0..20 {
                let q = [c[0] + 0.05 * (1.1 * k as f64).sin(), c[1] - 0.04, c[2] + 0.03 * (0.7 * k as f64).cos()];
                assert_eq!(l.distance(q), sd.distance(q), "{q:?}");
            }
        }
        assert_eq!(d0, sd.distance(c));
        assert!(local.len() < m.triangles.len() / 2, "{} of {}", local.len(), m.triangles.len());
        for k in 0..50 {
            let t = k as f64;
            let q = [c[0] + 0.057 * (1.7 * t).sin(), c[1] + 0.057 * (2.3 * t).cos(), c[2] + 0.057 * (0.9 * t).sin()];
            let d = sd.distance(q);
            assert_eq!(local.distance(q), d, "{q:?}");
            // the thresholded query: the exact distance above the threshold, None at or below it
            assert_eq!(local.distance_if_above(q, d - 1e-9), Some(d), "{q:?}");
            assert_eq!(local.distance_if_above(q, d), None, "{q:?}");
            assert_eq!(local.distance_if_above(q, d + 1e-3), None, "{q:?}");
        }
    }
}
