//! A closed triangle mesh as a solid: closedness check and voxelisation of the interior by
//! exact ray parity (the exact point–surface distance is [`crate::mesh::distance`]).
//!
//! * Interior: for every voxel column (x, y) the crossings of the +z ray with the triangles
//!   are computed exactly (barycentric test in the xy-plane, with the column shifted off the
//!   lattice by an irrational fraction of a voxel so that no ray meets an edge or vertex), and
//!   voxel centres between the 1st–2nd, 3rd–4th, … crossings are inside.

use crate::error::{Error, Result};
use crate::mesh::mass::{cross, norm, sub};
use crate::Mesh;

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
        use crate::mesh::topology::check_closed;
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
