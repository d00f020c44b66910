//! A closed triangle mesh as a solid: closedness check, exact point–surface distance, and
//! voxelisation of the interior by exact ray parity.
//!
//! * Distance: the exact closest point on each triangle (Voronoi regions of the vertices,
//!   edges and face, as in Ericson, *Real-Time Collision Detection* §5.1.5), over a uniform
//!   grid of triangle buckets searched in growing shells, so a query touches only the
//!   triangles near the point. Exact up to rounding.
//! * Interior: for every voxel column (x, y) the crossings of the +z ray with the triangles
//!   are computed exactly (barycentric test in the xy-plane, with the column shifted off the
//!   lattice by an irrational fraction of a voxel so that no ray meets an edge or vertex), and
//!   voxel centres between the 1st–2nd, 3rd–4th, … crossings are inside.
//!
//! No crate: parry3d-f64 would bring the same closest-point and a BVH, but with a second
//! mesh type and a large dependency for two short routines; these are tested against
//! analytic spheres instead.

use super::union::{cross, dot, norm, sub};
use crate::error::{Error, Result};
use crate::Mesh;
use std::collections::HashMap;

/// Checks that every edge of `mesh` is shared by exactly two triangles with opposite
/// orientation (closed, oriented, edge-manifold).
///
/// # Errors
/// [`Error::Mesh`] saying how many edges are open or non-manifold, with one example edge.
pub fn check_closed(mesh: &Mesh) -> Result<()> {
    mesh.validate()?;
    if mesh.triangles.is_empty() {
        return Err(Error::Mesh("mesh has no triangles".into()));
    }
    let mut count: HashMap<(u32, u32), i32> = HashMap::with_capacity(mesh.triangles.len() * 3);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a, b)).or_insert(0) += 1;
        }
    }
    let mut bad = 0usize;
    let mut example = None;
    for (&(a, b), &n) in &count {
        let back = count.get(&(b, a)).copied().unwrap_or(0);
        if n != 1 || back != 1 {
            bad += 1;
            if example.is_none() || Some((a, b)) < example {
                example = Some((a, b));
            }
        }
    }
    if bad > 0 {
        let (a, b) = example.unwrap_or((0, 0));
        return Err(Error::Mesh(format!(
            "mesh is not closed: {bad} directed edges are open, non-manifold or inconsistently oriented (e.g. vertices {a}-{b}); give a closed outer shell"
        )));
    }
    Ok(())
}

/// Exact closest point to `p` on triangle `(a, b, c)`.
pub fn closest_point_on_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [a[0] + v * ab[0], a[1] + v * ab[1], a[2] + v * ab[2]];
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [a[0] + w * ac[0], a[1] + w * ac[1], a[2] + w * ac[2]];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        let bc = sub(c, b);
        return [b[0] + w * bc[0], b[1] + w * bc[1], b[2] + w * bc[2]];
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    [a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w, a[2] + ab[2] * v + ac[2] * w]
}

/// Exact unsigned distances from points to a mesh surface, over a bucket grid.
pub struct SurfaceDistance<'a> {
    mesh: &'a Mesh,
    /// Per triangle, a bounding ball (centroid `m`, radius `s`): `dist(p, T) ≥ |p − m| − s`.
    balls: Vec<([f64; 3], f64)>,
    lo: [f64; 3],
    h: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl<'a> SurfaceDistance<'a> {
    /// Buckets the triangles of `mesh` (about 2 triangles per occupied bucket).
    pub fn new(mesh: &'a Mesh) -> Self {
        let (lo, hi) = bbox(&mesh.positions);
        let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let vol = (ext[0] * ext[1] * ext[2]).max(1e-300);
        let target = (mesh.triangles.len() as f64 / 2.0).max(1.0);
        // buckets on the surface scale like area: pick h so that the bbox holds ~target^(3/2) cells, capped
        let cells = target.powf(1.5).min(2.0e6).max(1.0);
        let mut h = (vol / cells).cbrt();
        let maxe = ext[0].max(ext[1]).max(ext[2]).max(1e-300);
        h = h.max(maxe / 200.0).min(maxe);
        let dims = [0, 1, 2].map(|k| ((ext[k] / h).floor() as usize + 1).max(1));
        let idx = |p: [f64; 3], k: usize| (((p[k] - lo[k]) / h).floor().max(0.0) as usize).min(dims[k] - 1);
        let ncell = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0u32; ncell + 1];
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for f in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.corners(f);
            let (tl, th) = bbox(&[a, b, c]);
            let (i0, i1) = (idx(tl, 0), idx(th, 0));
            let (j0, j1) = (idx(tl, 1), idx(th, 1));
            let (k0, k1) = (idx(tl, 2), idx(th, 2));
            for i in i0..=i1 {
                for j in j0..=j1 {
                    for k in k0..=k1 {
                        let cell = (i * dims[1] + j) * dims[2] + k;
                        pairs.push((cell as u32, f as u32));
                        counts[cell + 1] += 1;
                    }
                }
            }
        }
        for c in 1..=ncell {
            counts[c] += counts[c - 1];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; pairs.len()];
        for (cell, f) in pairs {
            let slot = &mut fill[cell as usize];
            items[*slot as usize] = f;
            *slot += 1;
        }
        let balls = (0..mesh.triangles.len())
            .map(|f| {
                let t = mesh.corners(f);
                let m = [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
                (m, t.iter().map(|v| norm(sub(*v, m))).fold(0.0, f64::max))
            })
            .collect();
        SurfaceDistance { mesh, balls, lo, h, dims, start: counts, items }
    }

    /// `true` when triangle `f` is certainly not nearer to `p` than `limit`.
    fn ball_misses(&self, f: usize, p: [f64; 3], limit: f64) -> bool {
        let (m, s) = self.balls[f];
        ball_misses(m, s, p, limit)
    }

    /// Calls `f(distance, triangle index)` for every triangle within `radius` of `p`, once
    /// each, in bucket order (deterministic).
    pub fn for_each_within(&self, p: [f64; 3], radius: f64, mut f: impl FnMut(f64, usize)) {
        let h = self.h;
        let cell_of = |x: f64, k: usize| (((x - self.lo[k]) / h).floor().max(0.0) as usize).min(self.dims[k] - 1);
        let lo = [0, 1, 2].map(|k| cell_of(p[k] - radius, k));
        let hi = [0, 1, 2].map(|k| cell_of(p[k] + radius, k));
        let gap2 = |k: usize, n: usize| {
            let a = self.lo[k] + n as f64 * h;
            let g = (a - p[k]).max(p[k] - a - h).max(0.0);
            g * g
        };
        let r2 = radius * radius;
        let mut seen = vec![false; self.mesh.triangles.len()];
        let mut ids = Vec::new();
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                let gij = gap2(0, i) + gap2(1, j);
                for k in lo[2]..=hi[2] {
                    if gij + gap2(2, k) > r2 {
                        continue;
                    }
                    let cell = (i * self.dims[1] + j) * self.dims[2] + k;
                    for &t in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize] {
                        if !std::mem::replace(&mut seen[t as usize], true) {
                            ids.push(t);
                        }
                    }
                }
            }
        }
        for t in ids {
            // strictly farther than radius when the ball misses a slightly larger radius
            if self.ball_misses(t as usize, p, radius * (1.0 + 1e-9)) {
                continue;
            }
            let c = self.mesh.corners(t as usize);
            let d = norm(sub(p, closest_point_on_triangle(p, c[0], c[1], c[2])));
            if d <= radius {
                f(d, t as usize);
            }
        }
    }

    /// Exact distance from `p` to the nearest point of the surface.
    ///
    /// # Performance
    /// Searches bucket shells outwards from `p`, skips every bucket whose box is farther
    /// than the best distance found (a valid lower bound, so the result is unchanged) and
    /// stops once a whole shell is: only the triangles in buckets that reach into the ball
    /// of the answer are tested, also for points deep inside the grain.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let h = self.h;
        let ci = [0, 1, 2].map(|k| ((p[k] - self.lo[k]) / h).floor() as i64);
        let maxr = (0..3).map(|k| ci[k].abs().max((ci[k] - self.dims[k] as i64).abs())).max().unwrap_or(0) + 1;
        // squared distance from p to the slab [lo + n h, lo + (n + 1) h] along axis k
        let gap2 = |k: usize, n: i64| {
            let a = self.lo[k] + n as f64 * h;
            let g = (a - p[k]).max(p[k] - a - h).max(0.0);
            g * g
        };
        let mut best = f64::INFINITY;
        let mut best2 = f64::INFINITY;
        for ring in 0..=maxr {
            // every point of a cell at Chebyshev ring `ring` is at least (ring − 1)·h from p
            if ((ring - 1).max(0) as f64) * h > best {
                break;
            }
            for di in -ring..=ring {
                let i = ci[0] + di;
                if i < 0 || i >= self.dims[0] as i64 {
                    continue;
                }
                let gi = gap2(0, i);
                if gi >= best2 {
                    continue;
                }
                for dj in -ring..=ring {
                    let j = ci[1] + dj;
                    if j < 0 || j >= self.dims[1] as i64 {
                        continue;
                    }
                    let gij = gi + gap2(1, j);
                    if gij >= best2 {
                        continue;
                    }
                    let edge = di.abs() == ring || dj.abs() == ring;
                    let step = if edge { 1 } else { (2 * ring).max(1) };
                    let mut dk = -ring;
                    while dk <= ring {
                        let k = ci[2] + dk;
                        if k >= 0 && k < self.dims[2] as i64 && gij + gap2(2, k) < best2 {
                            let cell = ((i as usize * self.dims[1] + j as usize) * self.dims[2]) + k as usize;
                            for &f in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize] {
                                if self.ball_misses(f as usize, p, best) {
                                    continue;
                                }
                                let [a, b, c] = self.mesh.corners(f as usize);
                                let d = norm(sub(p, closest_point_on_triangle(p, a, b, c)));
                                if d < best {
                                    best = d;
                                    best2 = d * d;
                                }
                            }
                        }
                        dk += step;
                    }
                }
            }
        }
        best
    }
}

/// The triangles of a mesh that can be nearest to any point of a small region: a local,
/// exact stand-in for [`SurfaceDistance::distance`] during a local search.
///
/// Built about a point `c` with radius `rho`: for every `q` with `|q − c| ≤ rho` the nearest
/// triangle `T` of `q` has `dist(c, T) ≤ dist(q, T) + rho ≤ dist(c) + 2 rho`, so the triangles
/// within `dist(c) + 2 rho` of `c` contain it and [`LocalSurface::distance`] is exact there.
pub struct LocalSurface {
    c: [f64; 3],
    rho: f64,
    /// The triangles by increasing distance from `c`.
    tris: Vec<LocalTriangle>,
}

/// A triangle of a [`LocalSurface`] with its distance from the centre and a bounding ball.
struct LocalTriangle {
    /// `dist(c, T)`.
    dc: f64,
    /// Centre `m` of the bounding ball (the centroid) and its radius `s`: `dist(q, T) ≥ |q − m| − s`.
    m: [f64; 3],
    s: f64,
    corners: [[f64; 3]; 3],
}

impl LocalSurface {
    /// The triangles of `sd`'s mesh that can be nearest to a point within `rho` of `c`;
    /// also returns the exact distance from `c` to the surface. `guess`: an upper bound of
    /// that distance if one is known (it saves the search for it; a wrong guess only costs a
    /// second search, the result is the same).
    pub fn new(sd: &SurfaceDistance, c: [f64; 3], rho: f64, guess: Option<f64>) -> (Self, f64) {
        let collect = |reach: f64| {
            let mut tris = Vec::new();
            sd.for_each_within(c, reach, |dc, f| {
                let (m, s) = sd.balls[f];
                tris.push(LocalTriangle { dc, m, s, corners: sd.mesh.corners(f) })
            });
            tris
        };
        let mut tris = guess.map(|g| collect(g + 2.0 * rho)).unwrap_or_default();
        // the nearest triangle is among them when the guess holds (then d0 ≤ guess and every
        // triangle within d0 + 2 rho is in): otherwise search again about the exact distance
        let mut d0 = tris.iter().map(|t| t.dc).fold(f64::INFINITY, f64::min);
        if guess.is_none_or(|g| !(d0 <= g)) {
            d0 = sd.distance(c);
            tris = collect(d0 + 2.0 * rho);
        }
        tris.sort_by(|a, b| a.dc.partial_cmp(&b.dc).unwrap_or(std::cmp::Ordering::Equal));
        (LocalSurface { c, rho, tris }, d0)
    }

    /// Exact distance from `q` (`|q − c| ≤ rho`) to the surface.
    ///
    /// # Performance
    /// Triangles are visited by increasing `dist(c, T)` and the visit stops once
    /// `dist(c, T) − |q − c|` (a lower bound of `dist(q, T)`) reaches the best distance; a
    /// triangle whose bounding ball is farther than the best is skipped without its closest
    /// point. Both bounds are valid, so the result is the minimum over all triangles.
    ///
    /// # Panics
    /// In debug builds, when `q` is outside the region.
    pub fn distance(&self, q: [f64; 3]) -> f64 {
        let off = norm(sub(q, self.c));
        debug_assert!(off <= self.rho * (1.0 + 1e-12), "{q:?} is outside the local region");
        let mut best = f64::INFINITY;
        for t in &self.tris {
            // triangle inequality: dist(q, T) ≥ dist(c, T) − |q − c|
            if t.dc - off >= best {
                break;
            }
            if ball_misses(t.m, t.s, q, best) {
                continue;
            }
            let [a, b, c] = t.corners;
            best = best.min(norm(sub(q, closest_point_on_triangle(q, a, b, c))));
        }
        best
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
    fn closest_point_regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let q = closest_point_on_triangle([0.2, 0.2, 3.0], a, b, c);
        assert!((q[0] - 0.2).abs() < 1e-15 && (q[1] - 0.2).abs() < 1e-15 && q[2] == 0.0, "{q:?}");
        assert_eq!(closest_point_on_triangle([-1.0, -1.0, 0.0], a, b, c), a);
        assert_eq!(closest_point_on_triangle([0.5, -2.0, 1.0], a, b, c), [0.5, 0.0, 0.0]);
        let q = closest_point_on_triangle([1.0, 1.0, 0.0], a, b, c);
        assert!((q[0] - 0.5).abs() < 1e-15 && (q[1] - 0.5).abs() < 1e-15);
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
                    norm(sub(p, closest_point_on_triangle(p, a, b, c)))
                })
                .fold(f64::INFINITY, f64::min);
            assert!((d - brute).abs() < 1e-15, "{d} vs {brute}");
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
        assert!(local.tris.len() < m.triangles.len() / 2, "{} of {}", local.tris.len(), m.triangles.len());
        for k in 0..50 {
            let t = k as f64;
            let q = [c[0] + 0.057 * (1.7 * t).sin(), c[1] + 0.057 * (2.3 * t).cos(), c[2] + 0.057 * (0.9 * t).sin()];
            assert_eq!(local.distance(q), sd.distance(q), "{q:?}");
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
        check_closed(&geodesic_sphere(3)).unwrap();
    }
}
