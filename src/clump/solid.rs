//! A closed triangle mesh as a solid: closedness check, exact point–surface distance, and
//! voxelisation of the interior by exact ray parity.
//!
//! * Distance: the exact closest point on each triangle ([`crate::mesh::closest`], the
//!   routine the descriptors' signed distance uses too), computed only for the triangles
//!   whose bounding ball is nearer than the best distance so far. Exact up to rounding.
//! * Interior: for every voxel column (x, y) the crossings of the +z ray with the triangles
//!   are computed exactly (barycentric test in the xy-plane, with the column shifted off the
//!   lattice by an irrational fraction of a voxel so that no ray meets an edge or vertex), and
//!   voxel centres between the 1st–2nd, 3rd–4th, … crossings are inside.
//!
//! No crate: parry3d-f64 would bring the same closest point and a BVH, but with a second
//! mesh type and a large dependency for a short scan; the distances are tested against
//! brute force and analytic spheres instead.

use crate::error::{Error, Result};
use crate::mesh::closest::closest_point_on_triangle;
use crate::mesh::mass::{cross, dot, norm, sub};
use crate::mesh::topology::{Edge, EdgeTable};
use crate::Mesh;

/// Checks that every edge of `mesh` is shared by exactly two triangles with opposite
/// orientation (closed, oriented, edge-manifold; the definitions of [`crate::mesh::topology`]).
///
/// # Errors
/// [`Error::Mesh`] saying how many edges are open or non-manifold or inconsistently
/// oriented, with one example edge.
pub fn check_closed(mesh: &Mesh) -> Result<()> {
    mesh.validate()?;
    if mesh.triangles.is_empty() {
        return Err(Error::Mesh("mesh has no triangles".into()));
    }
    let table = EdgeTable::new(mesh, |_| true);
    let bad = |e: &&Edge| {
        e.count != 2 || {
            let s = table.sides_of(e);
            s[0].forward == s[1].forward
        }
    };
    let n_bad = table.edges.iter().filter(bad).count();
    if let Some(e) = table.edges.iter().find(bad) {
        let [a, b] = e.v;
        return Err(Error::Mesh(format!(
            "mesh is not closed: {n_bad} edges are open, non-manifold or inconsistently oriented (e.g. vertices {a}-{b}); give a closed outer shell"
        )));
    }
    Ok(())
}

/// Exact unsigned distances from points to a mesh surface.
///
/// Every triangle carries a bounding ball (its centroid `m` and the largest corner distance
/// `s`, so `dist(p, T) ≥ |p − m| − s`); a query scans the balls and computes the exact
/// closest point only on triangles whose ball is nearer than the best distance so far. No
/// spatial index: the clump queries are few (tens per grain) and mostly deep inside, where a
/// grid or a box hierarchy prunes little (the ball around a deep point reaches most of a
/// compact grain's surface), and one scan of the balls is a few nanoseconds a triangle.
pub struct SurfaceDistance<'m> {
    mesh: &'m Mesh,
    /// Per triangle, its bounding ball `[m_x, m_y, m_z, s]`.
    balls: Vec<[f64; 4]>,
}

impl<'m> SurfaceDistance<'m> {
    /// The triangles of `mesh` with their bounding balls.
    pub fn new(mesh: &'m Mesh) -> Self {
        let balls = (0..mesh.triangles.len())
            .map(|f| {
                let t = mesh.corners(f);
                let m = [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
                [m[0], m[1], m[2], t.iter().map(|v| norm(sub(*v, m))).fold(0.0, f64::max)]
            })
            .collect();
        SurfaceDistance { mesh, balls }
    }

    /// Exact distance from `p` to the nearest point of the surface.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        self.distance_below(p, f64::INFINITY)
    }

    /// Exact distance from `p` to the surface, given an upper bound `ub` of it (a point of
    /// the surface known to be that near, e.g. a boundary crossing): triangles whose ball is
    /// farther than `ub` are never looked at. A wrong `ub` (below the distance) only costs a
    /// second scan; the result is the same minimum over all triangles.
    pub fn distance_below(&self, p: [f64; 3], ub: f64) -> f64 {
        let mut best = ub;
        for (f, b) in self.balls.iter().enumerate() {
            if ball_misses([b[0], b[1], b[2]], b[3], p, best) {
                continue;
            }
            let t = self.mesh.corners(f);
            let d = norm(sub(p, closest_point_on_triangle(p, t).0));
            if d < best {
                best = d;
            }
        }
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
pub struct LocalSurface<'s> {
    sd: &'s SurfaceDistance<'s>,
    c: [f64; 3],
    rho: f64,
    /// Triangle indices, in bins of increasing ball lower bound `ℓ(T) = |c − m| − s`.
    ids: Vec<u32>,
    /// Per bin: the end of its indices in `ids` and the smallest `ℓ` of this and every later
    /// bin.
    bins: Vec<(u32, f64)>,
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
    fn within(sd: &'s SurfaceDistance<'s>, c: [f64; 3], rho: f64, reach: f64) -> Self {
        let mut near: Vec<(f64, u32)> = Vec::new();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (f, b) in sd.balls.iter().enumerate() {
            let g = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
            let g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
            let r = (reach + b[3]) * (1.0 + 1e-12);
            if g2 <= r * r {
                let l = g2.sqrt() - b[3];
                lo = lo.min(l);
                hi = hi.max(l);
                near.push((l, f as u32));
            }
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
        LocalSurface { sd, c, rho, ids, bins }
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
    pub fn distance_if_above(&self, q: [f64; 3], t: f64) -> Option<f64> {
        let off = norm(sub(q, self.c));
        debug_assert!(off <= self.rho * (1.0 + 1e-12), "{q:?} is outside the local region");
        let mut best = f64::INFINITY;
        let mut from = 0usize;
        for &(end, least) in &self.bins {
            if least - off >= best * (1.0 + 1e-12) {
                break;
            }
            for &f in &self.ids[from..end as usize] {
                let b = &self.sd.balls[f as usize];
                if ball_misses([b[0], b[1], b[2]], b[3], q, best) {
                    continue;
                }
                let tri = self.sd.mesh.corners(f as usize);
                best = best.min(norm(sub(q, closest_point_on_triangle(q, tri).0)));
                if best <= t {
                    return None;
                }
            }
            from = end as usize;
        }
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

/// Axis-aligned bounding box `(lo, hi)` of points.
pub fn bbox(p: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for q in p {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    (lo, hi)
}

/// A regular voxel grid over a solid: centre of voxel `(i, j, k)` is
/// `origin + (i, j, k)·h`, flat index `(i·ny + j)·nz + k`.
#[derive(Debug, Clone)]
pub struct VoxelGrid {
    /// Centre of voxel (0, 0, 0).
    pub origin: [f64; 3],
    /// Voxel edge length.
    pub h: f64,
    /// Voxels per axis.
    pub dims: [usize; 3],
    /// `true` where the voxel centre is inside the solid.
    pub inside: Vec<bool>,
}

impl VoxelGrid {
    /// Centre of voxel `idx` (flat index).
    pub fn center(&self, idx: usize) -> [f64; 3] {
        let [_, ny, nz] = self.dims;
        let k = idx % nz;
        let j = (idx / nz) % ny;
        self.center_ijk([idx / (ny * nz), j, k])
    }

    /// Centre of voxel `(i, j, k)`.
    pub fn center_ijk(&self, [i, j, k]: [usize; 3]) -> [f64; 3] {
        [self.origin[0] + i as f64 * self.h, self.origin[1] + j as f64 * self.h, self.origin[2] + k as f64 * self.h]
    }
}

/// Voxelises the interior of a closed mesh with `n` voxels along the longest bounding-box
/// side (at least one empty voxel layer of padding on every side, two on the low sides).
///
/// # Errors
/// [`Error::Param`] for `n < 4`; [`Error::Mesh`] for a degenerate (flat) bounding box.
pub fn voxelize(mesh: &Mesh, n: usize) -> Result<VoxelGrid> {
    if n < 4 {
        return Err(Error::Param(format!("voxel resolution {n} must be at least 4")));
    }
    let (lo, hi) = bbox(&mesh.positions);
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let maxe = ext[0].max(ext[1]).max(ext[2]);
    if !(maxe > 0.0) || !maxe.is_finite() {
        return Err(Error::Mesh("mesh has an empty or non-finite bounding box".into()));
    }
    let h = maxe / n as f64;
    // irrational shifts so that no column passes through a vertex or an edge
    let shift = [0.5 + 1e-4 * std::f64::consts::SQRT_2, 0.5 + 1e-4 * std::f64::consts::E / 3.0, 0.5];
    let dims = [0, 1, 2].map(|k| (ext[k] / h).ceil() as usize + 4);
    let origin = [0, 1, 2].map(|k| lo[k] - 2.0 * h + shift[k] * h);
    let [nx, ny, nz] = dims;
    let mut cross_z: Vec<Vec<f64>> = vec![Vec::new(); nx * ny];
    for f in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(f);
        let (tl, th) = bbox(&[a, b, c]);
        let i0 = ((tl[0] - origin[0]) / h).ceil().max(0.0) as usize;
        let i1 = ((th[0] - origin[0]) / h).floor();
        let j0 = ((tl[1] - origin[1]) / h).ceil().max(0.0) as usize;
        let j1 = ((th[1] - origin[1]) / h).floor();
        if i1 < 0.0 || j1 < 0.0 {
            continue;
        }
        let (i1, j1) = ((i1 as usize).min(nx - 1), (j1 as usize).min(ny - 1));
        let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area2 == 0.0 {
            continue;
        }
        for i in i0..=i1 {
            let x = origin[0] + i as f64 * h;
            for j in j0..=j1 {
                let y = origin[1] + j as f64 * h;
                let wa = (b[0] - x) * (c[1] - y) - (b[1] - y) * (c[0] - x);
                let wb = (c[0] - x) * (a[1] - y) - (c[1] - y) * (a[0] - x);
                let wc = (a[0] - x) * (b[1] - y) - (a[1] - y) * (b[0] - x);
                let (la, lb, lc) = (wa / area2, wb / area2, wc / area2);
                if la >= 0.0 && lb >= 0.0 && lc >= 0.0 {
                    cross_z[i * ny + j].push(la * a[2] + lb * b[2] + lc * c[2]);
                }
            }
        }
    }
    let mut inside = vec![false; nx * ny * nz];
    for (col, zs) in cross_z.iter_mut().enumerate() {
        if zs.len() < 2 {
            continue;
        }
        zs.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        for pair in zs.chunks_exact(2) {
            let k0 = ((pair[0] - origin[2]) / h).ceil().max(0.0) as usize;
            let k1 = ((pair[1] - origin[2]) / h).floor();
            if k1 < 0.0 {
                continue;
            }
            for k in k0..=(k1 as usize).min(nz - 1) {
                inside[col * nz + k] = true;
            }
        }
    }
    Ok(VoxelGrid { origin, h, dims, inside })
}

/// Area-weighted surface sample points of a mesh: every face centroid with its area, plus
/// every vertex (weight 0: they count for maxima only).
pub fn surface_samples(mesh: &Mesh) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut p = Vec::with_capacity(mesh.triangles.len() + mesh.positions.len());
    let mut w = Vec::with_capacity(p.capacity());
    for f in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(f);
        p.push([(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0, (a[2] + b[2] + c[2]) / 3.0]);
        w.push(0.5 * norm(cross(sub(b, a), sub(c, a))));
    }
    for &v in &mesh.positions {
        p.push(v);
        w.push(0.0);
    }
    (p, w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;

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

    #[test]
    fn voxel_volume_of_a_sphere() {
        let m = geodesic_sphere(24);
        let g = voxelize(&m, 64).unwrap();
        let n = g.inside.iter().filter(|&&b| b).count() as f64;
        let v = n * g.h.powi(3);
        let exact = crate::mesh::mass::mass_properties(&m).volume;
        assert!((v / exact - 1.0).abs() < 0.01, "{v} vs {exact}");
    }

    #[test]
    fn open_mesh_is_rejected() {
        let mut m = geodesic_sphere(2);
        m.triangles.pop();
        let e = check_closed(&m).unwrap_err();
        assert!(e.to_string().contains("not closed"), "{e}");
        assert!(e.to_string().contains(": 3 edges"), "{e}");
        // closed but one face turned over: its three edges are traversed twice the same way
        let mut m = geodesic_sphere(2);
        m.triangles[5].swap(0, 1);
        let e = check_closed(&m).unwrap_err();
        assert!(e.to_string().contains(": 3 edges") && e.to_string().contains("inconsistently"), "{e}");
        // a fin: a fourth face on an existing edge makes it non-manifold
        let mut m = geodesic_sphere(2);
        let [a, b, _] = m.triangles[0];
        m.positions.push([3.0, 3.0, 3.0]);
        m.triangles.push([b, a, (m.positions.len() - 1) as u32]);
        assert!(check_closed(&m).is_err());
        check_closed(&geodesic_sphere(3)).unwrap();
    }
}
