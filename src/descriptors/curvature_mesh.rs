//! Discrete curvature of a closed triangle mesh: Meyer, Desbrun, Schröder & Barr (2003),
//! *Discrete differential-geometry operators for triangulated 2-manifolds* (VisMath 2002).
//!
//! At each vertex `i` with mixed Voronoi area `A_i` (their Fig. 4: the Voronoi area for
//! non-obtuse triangles, half or a quarter of the triangle area for obtuse ones; the areas
//! tile the surface, `Σ A_i = S`):
//! * mean-curvature normal `𝐊(x_i) = (1/2A_i) Σ_j (cot α_ij + cot β_ij)(x_i − x_j)` (eq. 8),
//!   `H_i = ½ 𝐊·n_i` with `n_i` the area-weighted vertex normal (positive on convex parts);
//! * Gaussian curvature `K_i = (2π − Σ_f θ_f) / A_i` (eq. 9, the angle deficit), so that
//!   `Σ K_i A_i = 2πχ` holds **exactly** (discrete Gauss–Bonnet: 4π for a closed genus-0 mesh);
//! * `κ1,2 = H ∓ √max(H² − K, 0)` (eq. 10).

use crate::mesh::Mesh;
use std::f64::consts::PI;

/// Per-vertex curvatures of a mesh.
#[derive(Debug, Clone, Default)]
pub struct VertexCurvature {
    /// Mean curvature `H_i` (1/length, positive on convex parts).
    pub h: Vec<f64>,
    /// Gaussian curvature `K_i` (1/length²).
    pub k: Vec<f64>,
    /// Smaller principal curvature.
    pub k1: Vec<f64>,
    /// Larger principal curvature.
    pub k2: Vec<f64>,
    /// Mixed Voronoi area `A_i` (length²).
    pub area: Vec<f64>,
}

/// Meyer et al. curvatures at every vertex of a closed, outward-oriented mesh.
///
/// Vertices used by no triangle get zero area and zero curvature. On an open mesh the
/// boundary values are meaningless (the caller refuses open meshes first).
///
/// # Performance
/// O(#F).
pub fn vertex_curvature(mesh: &Mesh) -> VertexCurvature {
    let nv = mesh.positions.len();
    let mut area = vec![0.0; nv];
    let mut kvec = vec![[0.0; 3]; nv];
    let mut angle = vec![0.0; nv];
    let mut normal = vec![[0.0; 3]; nv];
    for (f, t) in mesh.triangles.iter().enumerate() {
        let p = mesh.corners(f);
        let e = |i: usize, j: usize| sub(p[j], p[i]);
        let n = cross(e(0, 1), e(0, 2));
        let af = 0.5 * dot(n, n).sqrt();
        if af == 0.0 {
            continue;
        }
        // angle and cotangent at each corner
        let mut cot = [0.0; 3];
        let mut ang = [0.0; 3];
        for c in 0..3 {
            let (a, b) = (e(c, (c + 1) % 3), e(c, (c + 2) % 3));
            let cr = cross(a, b);
            let s = dot(cr, cr).sqrt();
            let d = dot(a, b);
            cot[c] = d / s;
            ang[c] = s.atan2(d);
        }
        let obtuse = ang.iter().position(|&a| a > PI / 2.0);
        for c in 0..3 {
            let vi = t[c] as usize;
            let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
            // edges c–c1 (opposite angle at c2) and c–c2 (opposite angle at c1)
            let l1 = dot(e(c, c1), e(c, c1));
            let l2 = dot(e(c, c2), e(c, c2));
            area[vi] += match obtuse {
                None => (l1 * cot[c2] + l2 * cot[c1]) / 8.0,
                Some(o) if o == c => af / 2.0,
                Some(_) => af / 4.0,
            };
            for a in 0..3 {
                kvec[vi][a] += 0.5 * (cot[c2] * (p[c][a] - p[c1][a]) + cot[c1] * (p[c][a] - p[c2][a]));
                normal[vi][a] += n[a];
            }
            angle[vi] += ang[c];
        }
    }
    let mut out = VertexCurvature { h: vec![0.0; nv], k: vec![0.0; nv], k1: vec![0.0; nv], k2: vec![0.0; nv], area };
    for i in 0..nv {
        let a = out.area[i];
        if a <= 0.0 {
            continue;
        }
        let nn = dot(normal[i], normal[i]).sqrt();
        let n = normal[i].map(|x| x / nn);
        // 𝐊 = (1/2A) Σ (cot α + cot β)(x_i − x_j) = 2H n; kvec holds ½Σ(...), so 𝐊 = kvec/A
        let h = 0.5 * dot(kvec[i], n) / a;
        let k = (2.0 * PI - angle[i]) / a;
        let d = (h * h - k).max(0.0).sqrt();
        out.h[i] = h;
        out.k[i] = k;
        out.k1[i] = h - d;
        out.k2[i] = h + d;
    }
    out
}

use crate::mesh::mass::{cross, dot, sub};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::surface_area;
    use crate::mesh::sphere::geodesic_sphere;

    #[test]
    fn icosphere_curvature_tends_to_one_over_r() {
        let mut last = f64::INFINITY;
        for n in [4, 8, 16, 32] {
            let mut m = geodesic_sphere(n);
            m.transform(&[[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]], [1.0, -3.0, 0.5]);
            let c = vertex_curvature(&m);
            let s: f64 = c.area.iter().sum();
            assert!((s / surface_area(&m) - 1.0).abs() < 1e-12, "mixed areas tile the surface");
            let gb: f64 = c.k.iter().zip(&c.area).map(|(k, a)| k * a).sum();
            assert!((gb / (4.0 * PI) - 1.0).abs() < 1e-12, "discrete Gauss-Bonnet {gb}");
            let err = c.h.iter().map(|h| (h - 0.5).abs()).fold(0.0, f64::max);
            assert!(err < last, "max |H − 1/R| must fall with refinement");
            last = err;
        }
        assert!(last < 2e-3, "{last}");
    }
}
