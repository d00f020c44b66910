//! The radial function r(θ, φ) of a mesh: rays from the origin, outermost crossing.
//!
//! # Acceleration structure
//! Every ray starts at the same point (the grain's centroid, the origin of its principal
//! frame), so triangles are binned by the directions they subtend: a grid of equal-area bins,
//! uniform in `z = cos φ` and in a pseudo-angle of θ (monotone in θ, no trigonometry). A
//! triangle goes into every bin its spherical footprint overlaps: the θ-range is the circular
//! hull of its vertex angles (great-circle arcs are monotone in θ unless the triangle holds a
//! pole, tested exactly), the z-range includes the arcs' extrema. A ray tests only the
//! triangles of its own bin. Building costs O(#F); a query costs O(triangles per bin).
//!
//! # Results
//! For each direction: the largest distance at which the ray crosses the surface (the
//! outermost crossing), and the number of distinct crossings (1 for a star-shaped direction of
//! a closed surface around the origin; 3, 5, … where the grain is not star-shaped; 0 where the
//! ray escapes through a hole).

use crate::error::{Error, Result};
use crate::mesh::mass::{cross, dot, sub};
use crate::mesh::Mesh;
use crate::sh::grid::GaussLegendreGrid;

/// Pseudo-angle of (x, y) in [0, 4): monotone in atan2(y, x) mod 2π.
#[inline]
fn pseudo_angle(x: f64, y: f64) -> f64 {
    let s = x.abs() + y.abs();
    if s == 0.0 {
        return 0.0;
    }
    let p = y / s; // in [−1, 1]
    if x >= 0.0 {
        if y >= 0.0 {
            p
        } else {
            4.0 + p
        }
    } else {
        2.0 - p
    }
}

/// Triangles binned by direction as seen from the origin.
#[derive(Debug, Clone)]
pub struct DirectionBins {
    nz: usize,
    nt: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    tris: Vec<[[f64; 3]; 3]>,
}

impl DirectionBins {
    /// Bins the triangles of `mesh` (coordinates relative to the ray origin).
    ///
    /// # Errors
    /// [`Error::Mesh`] for an invalid mesh.
    pub fn new(mesh: &Mesh) -> Result<Self> {
        mesh.validate()?;
        let nf = mesh.triangles.len();
        // about two triangles per bin; nt = 2 nz keeps bins square near the equator
        let nz = (((nf as f64) / 4.0).sqrt().ceil() as usize).clamp(4, 2048);
        let nt = 2 * nz;
        // per-vertex direction data
        let dirs: Vec<[f64; 3]> = mesh.positions.iter().map(|p| unit_or_zero(*p)).collect();
        let pang: Vec<f64> = dirs.iter().map(|d| pseudo_angle(d[0], d[1])).collect();
        let foot: Vec<[u32; 4]> = mesh
            .triangles
            .iter()
            .map(|t| {
                let ids = [t[0] as usize, t[1] as usize, t[2] as usize];
                bin_footprint([dirs[ids[0]], dirs[ids[1]], dirs[ids[2]]], [pang[ids[0]], pang[ids[1]], pang[ids[2]]], nz, nt)
            })
            .collect();
        let (start, items) = bin_contents(&foot, nz, nt);
        let tris = (0..nf).map(|f| mesh.corners(f)).collect();
        Ok(DirectionBins { nz, nt, start, items, tris })
    }

    /// Distances of all crossings of the ray `t·d`, `t > 0` (unsorted, duplicates where the ray
    /// meets an edge shared by two triangles) appended to `out`.
    pub fn crossings(&self, d: [f64; 3], out: &mut Vec<f64>) {
        let n = dot(d, d).sqrt();
        let d = [d[0] / n, d[1] / n, d[2] / n];
        let zb = ((((d[2] + 1.0) * 0.5) * self.nz as f64).floor() as isize).clamp(0, self.nz as isize - 1) as usize;
        let tb = (((pseudo_angle(d[0], d[1]) * 0.25) * self.nt as f64).floor() as isize).rem_euclid(self.nt as isize) as usize;
        let b = zb * self.nt + tb;
        for &fi in &self.items[self.start[b] as usize..self.start[b + 1] as usize] {
            if let Some(t) = ray_triangle(d, &self.tris[fi as usize]) {
                out.push(t);
            }
        }
    }
}

/// The bins a triangle with vertex directions `u` (unit, or zero for a vertex at the origin)
/// and pseudo-angles `pang` overlaps, in a grid of `nz × nt` bins: `[z0, z1, t0, tcount]`, the
/// z-bins `z0..=z1` and the `tcount` θ-bins from `t0` on (cyclic).
fn bin_footprint(u: [[f64; 3]; 3], pang: [f64; 3], nz: usize, nt: usize) -> [u32; 4] {
    let zbin = |z: f64| ((((z + 1.0) * 0.5) * nz as f64).floor() as isize).clamp(0, nz as isize - 1) as usize;
    let eps = 1e-9;
    let degenerate = u.iter().any(|d| d == &[0.0; 3]);
    let mut zmin = u[0][2].min(u[1][2]).min(u[2][2]);
    let mut zmax = u[0][2].max(u[1][2]).max(u[2][2]);
    let mut wide = degenerate;
    for k in 0..3 {
        let (a, b) = (u[k], u[(k + 1) % 3]);
        if dot(a, b) < -0.5 {
            wide = true; // an edge over 120°: be conservative
        }
        let n = cross(a, b);
        let nn = dot(n, n);
        if nn < 1e-30 {
            continue;
        }
        // point of maximal z on the great circle: p* ∝ ẑ − (n_z/|n|²) n
        let pz = [-(n[2] / nn) * n[0], -(n[2] / nn) * n[1], 1.0 - (n[2] / nn) * n[2]];
        let on_arc = |p: [f64; 3]| dot(cross(a, p), n) >= 0.0 && dot(cross(p, b), n) >= 0.0;
        let zext = (1.0 - n[2] * n[2] / nn).max(0.0).sqrt();
        if on_arc(pz) {
            zmax = zmax.max(zext);
        }
        if on_arc(pz.map(|v| -v)) {
            zmin = zmin.min(-zext);
        }
    }
    // θ-range: circular hull of the three pseudo-angles
    let mut a = pang;
    a.sort_by(f64::total_cmp);
    let gaps = [a[1] - a[0], a[2] - a[1], a[0] + 4.0 - a[2]];
    let (gmax, gi) = gaps.iter().enumerate().map(|(i, g)| (*g, i)).fold((-1.0, 0), |m, x| if x.0 > m.0 { x } else { m });
    let (tlo, thi) = match gi {
        0 => (a[1], a[0] + 4.0),
        1 => (a[2], a[1] + 4.0),
        _ => (a[0], a[2]),
    };
    if gmax < 2.0 + eps {
        // the footprint may hold a pole: test ±ẑ inside the spherical triangle
        for (s, zp) in [(1.0, [0.0, 0.0, 1.0]), (-1.0, [0.0, 0.0, -1.0])] {
            if may_hold(&u, zp) {
                wide = true;
                if s > 0.0 {
                    zmax = 1.0;
                } else {
                    zmin = -1.0;
                }
            }
        }
    }
    let (z0, z1) = (zbin(zmin - eps), zbin(zmax + eps));
    let (t0, tcount) = if wide {
        (0, nt)
    } else {
        let b0 = (((tlo - eps) * 0.25) * nt as f64).floor() as isize;
        let b1 = (((thi + eps) * 0.25) * nt as f64).floor() as isize;
        (b0.rem_euclid(nt as isize) as usize, ((b1 - b0 + 1) as usize).min(nt))
    };
    [z0 as u32, z1 as u32, t0 as u32, tcount as u32]
}

/// The triangles of each of the `nz × nt` bins from the triangles' footprints
/// ([`bin_footprint`]), by a counting sort: `(start, items)`, bin `b` holding
/// `items[start[b]..start[b + 1]]` in triangle order.
fn bin_contents(foot: &[[u32; 4]], nz: usize, nt: usize) -> (Vec<u32>, Vec<u32>) {
    let nb = nz * nt;
    let mut count = vec![0u32; nb + 1];
    for f in foot {
        for z in f[0]..=f[1] {
            for k in 0..f[3] {
                count[z as usize * nt + ((f[2] + k) as usize % nt) + 1] += 1;
            }
        }
    }
    for i in 0..nb {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut items = vec![0u32; count[nb] as usize];
    for (fi, f) in foot.iter().enumerate() {
        for z in f[0]..=f[1] {
            for k in 0..f[3] {
                let b = z as usize * nt + ((f[2] + k) as usize % nt);
                items[fill[b] as usize] = fi as u32;
                fill[b] += 1;
            }
        }
    }
    (count, items)
}

/// Möller–Trumbore intersection of the ray `t·d` (origin 0) with a triangle; edges and
/// vertices count as inside (relative tolerance 1e-12) so that no ray slips between two
/// triangles. Returns `t > 0`.
#[inline]
fn ray_triangle(d: [f64; 3], [a, b, c]: &[[f64; 3]; 3]) -> Option<f64> {
    let e1 = sub(*b, *a);
    let e2 = sub(*c, *a);
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = [-a[0], -a[1], -a[2]];
    let u = dot(s, p) * inv;
    let tol = 1e-12;
    if u < -tol || u > 1.0 + tol {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(d, q) * inv;
    if v < -tol || u + v > 1.0 + tol {
        return None;
    }
    let t = dot(e2, q) * inv;
    (t > 0.0).then_some(t)
}

/// Radial samples of a mesh along a set of directions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RadialSamples {
    /// Outermost crossing distance per direction (`NaN` where the ray escapes).
    pub r: Vec<f64>,
    /// Number of distinct crossings per direction.
    pub crossings: Vec<u32>,
}

impl RadialSamples {
    /// Fraction of directions with more than one crossing (not star-shaped there).
    pub fn multi_fraction(&self) -> f64 {
        self.crossings.iter().filter(|&&c| c > 1).count() as f64 / self.crossings.len().max(1) as f64
    }

    /// Fraction of directions with no crossing (the ray escapes: an open mesh).
    pub fn miss_fraction(&self) -> f64 {
        self.crossings.iter().filter(|&&c| c == 0).count() as f64 / self.crossings.len().max(1) as f64
    }
}

/// Casts a ray from the origin of `mesh`'s coordinates along every direction.
///
/// Crossings closer than 1e-9 relative to each other are counted once (a ray through an edge
/// meets both triangles at the same distance).
///
/// # Errors
/// [`Error::Mesh`] for an invalid mesh; [`Error::Param`] for a zero or non-finite direction.
pub fn cast(mesh: &Mesh, dirs: &[[f64; 3]]) -> Result<RadialSamples> {
    let bins = DirectionBins::new(mesh)?;
    let mut out = RadialSamples { r: Vec::with_capacity(dirs.len()), crossings: Vec::with_capacity(dirs.len()) };
    let mut ts = Vec::new();
    for (i, d) in dirs.iter().enumerate() {
        if !(d.iter().all(|v| v.is_finite()) && dot(*d, *d) > 0.0) {
            return Err(Error::Param(format!("direction {i} {d:?} is zero or not finite")));
        }
        ts.clear();
        bins.crossings(*d, &mut ts);
        let (r, n) = outermost_and_distinct(&mut ts);
        out.r.push(r);
        out.crossings.push(n);
    }
    Ok(out)
}

/// Casts rays from the origin along every node of a Gauss–Legendre grid (row-major, as
/// [`GaussLegendreGrid::directions`]) by rasterising each triangle's angular footprint onto the grid: a
/// triangle is tested only against the grid directions inside its footprint, so no
/// per-direction structure is built. Same results as [`cast`] on `grid.directions()`.
///
/// Footprint: the z-range of each edge's great-circle arc is bounded by its endpoints'
/// z divided by `cos(α/2)` (α the arc's angle: a point of the arc is a point of the chord
/// over its length, which is at least `cos(α/2)`); the θ-range is the circular hull of the
/// vertices' azimuths; a triangle holding a pole gets every azimuth.
///
/// # Errors
/// [`Error::Mesh`] for an invalid mesh.
///
/// # Performance
/// O(#V + #F) with a small constant, plus one ray–triangle test per (triangle, direction)
/// pair whose footprints meet.
pub fn cast_grid(mesh: &Mesh, grid: &GaussLegendreGrid) -> Result<RadialSamples> {
    mesh.validate()?;
    let (nlat, nlon) = (grid.nlat, grid.nlon);
    // normalised exactly as `cast` does, so that both give bit-identical distances
    let dirs: Vec<[f64; 3]> = grid
        .directions()
        .iter()
        .map(|d| {
            let n = dot(*d, *d).sqrt();
            [d[0] / n, d[1] / n, d[2] / n]
        })
        .collect();
    let unit: Vec<[f64; 3]> = mesh.positions.iter().map(|p| unit_or_zero(*p)).collect();
    // rows ascending in z for binary search (grid rows descend in cos φ)
    let zrow: Vec<f64> = grid.cos_phi.iter().rev().copied().collect();
    let mut hits: Vec<(u32, f64)> = Vec::new();
    for t in &mesh.triangles {
        let u = [unit[t[0] as usize], unit[t[1] as usize], unit[t[2] as usize]];
        if u.iter().any(|d| d == &[0.0; 3]) {
            // a vertex at the origin: test this triangle against every direction
            let tri = mesh_tri(mesh, t);
            for (i, d) in dirs.iter().enumerate() {
                if let Some(tt) = ray_triangle(*d, &tri) {
                    hits.push((i as u32, tt));
                }
            }
            continue;
        }
        let Some((rows, k0, k1)) = grid_footprint(&u, &zrow, nlon) else { continue };
        let tri = mesh_tri(mesh, t);
        for r in rows {
            let j = nlat - 1 - r;
            for kk in k0..=k1 {
                let k = kk.rem_euclid(nlon as isize) as usize;
                let i = j * nlon + k;
                if let Some(tt) = ray_triangle(dirs[i], &tri) {
                    hits.push((i as u32, tt));
                }
            }
        }
    }
    Ok(outermost_per_direction(hits, dirs.len()))
}

/// The grid nodes a triangle with unit vertex directions `u` may hit ([`cast_grid`]'s
/// footprint): the rows (indices into `zrow`, the grid's `cos φ` ascending) and the azimuth
/// columns `k0..=k1` (of `nlon`, to be taken modulo `nlon`); `None` when it covers no node.
fn grid_footprint(u: &[[f64; 3]; 3], zrow: &[f64], nlon: usize) -> Option<(std::ops::Range<usize>, isize, isize)> {
    let dth = 2.0 * std::f64::consts::PI / nlon as f64;
    let eps = 1e-9;
    let (mut zlo, mut zhi) = (f64::MAX, f64::MIN);
    let mut wide = false;
    for k in 0..3 {
        let (a, b) = (u[k], u[(k + 1) % 3]);
        let c2 = 0.5 * (1.0 + dot(a, b));
        if c2 < 0.25 {
            wide = true; // an edge over 120 degrees: be conservative
            zlo = -1.0;
            zhi = 1.0;
            break;
        }
        let ch = c2.sqrt();
        let (lo, hi) = (a[2].min(b[2]), a[2].max(b[2]));
        zhi = zhi.max(if hi > 0.0 { hi / ch } else { hi });
        zlo = zlo.min(if lo < 0.0 { lo / ch } else { lo });
    }
    // rows inside [zlo, zhi]
    let r0 = zrow.partition_point(|&z| z < zlo - eps);
    let r1 = zrow.partition_point(|&z| z <= zhi + eps);
    if r0 >= r1 {
        return None;
    }
    // azimuth range: circular hull of the vertices' azimuths in [0, 2π)
    let tau = 2.0 * std::f64::consts::PI;
    let mut th = u.map(|v| v[1].atan2(v[0]).rem_euclid(tau));
    th.sort_by(f64::total_cmp);
    let gaps = [th[1] - th[0], th[2] - th[1], th[0] + tau - th[2]];
    let gi = if gaps[0] >= gaps[1] && gaps[0] >= gaps[2] {
        0
    } else if gaps[1] >= gaps[2] {
        1
    } else {
        2
    };
    let (tlo, thi) = match gi {
        0 => (th[1], th[0] + tau),
        1 => (th[2], th[1] + tau),
        _ => (th[0], th[2]),
    };
    if !wide && gaps[gi] < std::f64::consts::PI + 1e-6 {
        // the vertices surround the z axis: the triangle may hold a pole
        if may_hold(u, [0.0, 0.0, 1.0]) || may_hold(u, [0.0, 0.0, -1.0]) {
            wide = true;
        }
    }
    let (r0, r1) = if wide {
        // with a pole inside, z reaches ±1 on that side
        (
            zrow.partition_point(|&z| z < zlo.min(if u.iter().any(|d| d[2] < 0.0) { -1.0 } else { zlo }) - eps),
            zrow.partition_point(|&z| z <= zhi.max(if u.iter().any(|d| d[2] > 0.0) { 1.0 } else { zhi }) + eps),
        )
    } else {
        (r0, r1)
    };
    let (k0, k1) =
        if wide { (0isize, nlon as isize - 1) } else { (((tlo - eps) / dth).ceil() as isize, ((thi + eps) / dth).floor() as isize) };
    (k0 <= k1).then_some((r0..r1, k0, k1))
}

/// The outermost crossing and the number of distinct crossings of each of `n` directions
/// from the hits `(direction, distance)` (crossings closer than 1e-9 relative count once).
fn outermost_per_direction(mut hits: Vec<(u32, f64)>, n: usize) -> RadialSamples {
    hits.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut out = RadialSamples { r: vec![f64::NAN; n], crossings: vec![0; n] };
    let mut last = (u32::MAX, f64::NEG_INFINITY);
    for &(i, t) in &hits {
        let iu = i as usize;
        if i != last.0 || t - last.1 > 1e-9 * t.abs().max(1e-300) {
            out.crossings[iu] += 1;
        }
        out.r[iu] = t;
        last = (i, t);
    }
    out
}

#[inline]
fn mesh_tri(mesh: &Mesh, t: &[u32; 3]) -> [[f64; 3]; 3] {
    [mesh.positions[t[0] as usize], mesh.positions[t[1] as usize], mesh.positions[t[2] as usize]]
}

/// Whether the spherical triangle of unit vectors `u` holds the direction `p` (edges count
/// as inside, relative tolerance 1e-12), or is too flat to tell (then `true`, conservatively).
fn may_hold(u: &[[f64; 3]; 3], p: [f64; 3]) -> bool {
    let det = dot(u[0], cross(u[1], u[2]));
    let d0 = dot(p, cross(u[1], u[2]));
    let d1 = dot(u[0], cross(p, u[2]));
    let d2 = dot(u[0], cross(u[1], p));
    let tol = 1e-12;
    let inside = if det >= 0.0 { d0 >= -tol && d1 >= -tol && d2 >= -tol } else { d0 <= tol && d1 <= tol && d2 <= tol };
    inside || det.abs() < 1e-12
}

/// The largest crossing distance (`NaN` when there is none) and the number of distinct
/// crossings: distances within 1e-9 relative of the previous one are the same crossing (a ray
/// through an edge meets both triangles). Sorts `ts`.
fn outermost_and_distinct(ts: &mut [f64]) -> (f64, u32) {
    ts.sort_by(f64::total_cmp);
    let mut distinct = 0u32;
    let mut last = f64::NEG_INFINITY;
    for &t in ts.iter() {
        if t - last > 1e-9 * t.abs().max(1e-300) {
            distinct += 1;
            last = t;
        }
    }
    (ts.last().copied().unwrap_or(f64::NAN), distinct)
}

/// Unit vector of `p` (zero for the zero vector).
#[inline]
fn unit_or_zero(p: [f64; 3]) -> [f64; 3] {
    let n = dot(p, p).sqrt();
    if n > 0.0 {
        [p[0] / n, p[1] / n, p[2] / n]
    } else {
        [0.0; 3]
    }
}

/// Reference implementation for tests: every triangle for every direction (the thesis's
/// method), O(#F × #directions).
pub fn cast_brute_force(mesh: &Mesh, dirs: &[[f64; 3]]) -> RadialSamples {
    let tris: Vec<_> = (0..mesh.triangles.len()).map(|f| mesh.corners(f)).collect();
    let mut out = RadialSamples::default();
    for d in dirs {
        let n = dot(*d, *d).sqrt();
        let d = [d[0] / n, d[1] / n, d[2] / n];
        let mut ts: Vec<f64> = tris.iter().filter_map(|t| ray_triangle(d, t)).collect();
        let (r, n) = outermost_and_distinct(&mut ts);
        out.r.push(r);
        out.crossings.push(n);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;
    use crate::sh::grid::GaussLegendreGrid;

    #[test]
    fn sphere_radius_everywhere_and_matches_brute_force() {
        let m = geodesic_sphere(20);
        let g = GaussLegendreGrid::for_lmax(20, 2.0).unwrap();
        let dirs = g.directions();
        let s = cast(&m, &dirs).unwrap();
        let b = cast_brute_force(&m, &dirs);
        assert_eq!(s.crossings, b.crossings);
        for (x, y) in s.r.iter().zip(&b.r) {
            assert_eq!(x, y);
        }
        assert!(s.r.iter().all(|&r| r <= 1.0 + 1e-12 && r > 0.99), "inscribed polyhedron radii");
        assert_eq!(s.multi_fraction(), 0.0);
        assert_eq!(s.miss_fraction(), 0.0);
    }

    #[test]
    fn grid_rasteriser_matches_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for (n, lmax, os, shift) in [(20usize, 20usize, 2.0, [0.0; 3]), (9, 30, 1.0, [0.1, -0.2, 0.05]), (3, 20, 2.0, [0.0, 0.0, 0.3])] {
            let mut m = geodesic_sphere(n);
            for p in &mut m.positions {
                let s = 1.0 + 0.3 * rng.gen_range(-1.0..1.0);
                *p = [p[0] * s + shift[0], p[1] * s + shift[1], p[2] * s + shift[2]];
            }
            let g = GaussLegendreGrid::for_lmax(lmax, os).unwrap();
            let a = cast_grid(&m, &g).unwrap();
            let b = cast_brute_force(&m, &g.directions());
            assert_eq!(a.crossings, b.crossings, "n={n}");
            for (x, y) in a.r.iter().zip(&b.r) {
                assert!(x == y || (x.is_nan() && y.is_nan()), "{x} vs {y}");
            }
        }
        // nested spheres (two crossings everywhere) and an open mesh
        let mut a = geodesic_sphere(5);
        let b = geodesic_sphere(5);
        let off = a.positions.len() as u32;
        a.positions.extend(b.positions.iter().map(|p| p.map(|v| 0.5 * v)));
        a.triangles.extend(b.triangles.iter().map(|t| [t[0] + off, t[2] + off, t[1] + off]));
        let g = GaussLegendreGrid::for_lmax(10, 2.0).unwrap();
        assert_eq!(cast_grid(&a, &g).unwrap().crossings, cast_brute_force(&a, &g.directions()).crossings);
    }

    #[test]
    fn poles_and_seams_are_covered() {
        // rays exactly through the poles, the θ = 0 seam and vertices of the mesh
        let m = geodesic_sphere(7);
        let mut dirs = vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [1.0, -1e-17, 0.3], [-1.0, 0.0, 0.0]];
        dirs.extend(m.positions.iter().step_by(5).copied());
        let s = cast(&m, &dirs).unwrap();
        assert_eq!(s.miss_fraction(), 0.0, "{:?}", s.crossings);
        assert!(s.crossings.iter().all(|&c| c == 1), "{:?}", s.crossings);
    }

    #[test]
    fn non_star_shaped_and_open_meshes_are_reported() {
        // two nested spheres (a hollow grain): every ray crosses twice
        let mut a = geodesic_sphere(6);
        let b = geodesic_sphere(6);
        let off = a.positions.len() as u32;
        a.positions.extend(b.positions.iter().map(|p| p.map(|v| 0.5 * v)));
        a.triangles.extend(b.triangles.iter().map(|t| [t[0] + off, t[2] + off, t[1] + off]));
        let dirs = GaussLegendreGrid::for_lmax(8, 1.0).unwrap().directions();
        let s = cast(&a, &dirs).unwrap();
        assert!(s.crossings.iter().all(|&c| c == 2));
        assert_eq!(s.multi_fraction(), 1.0);
        assert!(s.r.iter().all(|&r| r > 0.9));
        // a hole: drop the faces around the north pole
        let mut open = geodesic_sphere(6);
        open.triangles.retain(|t| t.iter().all(|&v| open.positions[v as usize][2] < 0.9));
        let s = cast(&open, &[[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]).unwrap();
        assert_eq!(s.crossings, vec![0, 1]);
        assert!(s.r[0].is_nan());
        assert!((s.miss_fraction() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn random_bumpy_mesh_matches_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut m = geodesic_sphere(9);
        for p in &mut m.positions {
            let s = 1.0 + 0.3 * rng.gen_range(-1.0..1.0) + 0.4 * p[0] * p[1];
            *p = p.map(|v| v * s);
        }
        let dirs: Vec<[f64; 3]> =
            (0..2000).map(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)]).collect();
        let s = cast(&m, &dirs).unwrap();
        let b = cast_brute_force(&m, &dirs);
        assert_eq!(s.crossings, b.crossings);
        assert_eq!(s.r.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.r.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    }
}
