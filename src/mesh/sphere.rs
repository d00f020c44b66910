//! Geodesic unit spheres: the icosahedron with every edge cut into `n` parts.
//!
//! `n` is any positive integer (not only powers of two): the sphere has `20 n²` triangles and
//! `10 n² + 2` vertices, all on the unit sphere, outward oriented. Used for reconstruction
//! (directions at which r(θ, φ) is evaluated) and for test meshes.

use super::Mesh;
use std::collections::HashMap;

/// The 12 vertices of the icosahedron (unit length) and its 20 outward faces.
fn icosahedron() -> ([[f64; 3]; 12], [[usize; 3]; 20]) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut v = [[0.0; 3]; 12];
    for (o, r) in v.iter_mut().zip(raw) {
        let n = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        *o = [r[0] / n, r[1] / n, r[2] / n];
    }
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (v, f)
}

/// A geodesic unit sphere with `20 n²` triangles (`n ≥ 1`; `n = 0` is taken as 1).
///
/// Vertices shared by neighbouring icosahedron faces are computed once from a canonical
/// (sorted) barycentric key, so the mesh is exactly closed and manifold.
pub fn geodesic_sphere(n: usize) -> Mesh {
    let n = n.max(1);
    let (iv, faces) = icosahedron();
    let mut index: HashMap<[(usize, usize); 3], u32> = HashMap::new();
    let mut positions: Vec<[f64; 3]> = Vec::with_capacity(10 * n * n + 2);
    let mut vertex = |w: [(usize, usize); 3]| -> u32 {
        // canonical key: (icosahedron vertex, weight) pairs with weight > 0, sorted by vertex
        let mut key = w.map(|(v, k)| if k == 0 { (usize::MAX, 0) } else { (v, k) });
        key.sort_unstable();
        *index.entry(key).or_insert_with(|| {
            let mut p = [0.0; 3];
            for &(v, k) in key.iter().filter(|(v, _)| *v != usize::MAX) {
                for d in 0..3 {
                    p[d] += k as f64 * iv[v][d];
                }
            }
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            positions.push([p[0] / r, p[1] / r, p[2] / r]);
            (positions.len() - 1) as u32
        })
    };
    let mut triangles = Vec::with_capacity(20 * n * n);
    for [a, b, c] in faces {
        // point (i, j): weights a: n-i-j, b: i, c: j
        let id = |i: usize, j: usize, vx: &mut dyn FnMut([(usize, usize); 3]) -> u32| vx([(a, n - i - j), (b, i), (c, j)]);
        for j in 0..n {
            for i in 0..(n - j) {
                let p0 = id(i, j, &mut vertex);
                let p1 = id(i + 1, j, &mut vertex);
                let p2 = id(i, j + 1, &mut vertex);
                triangles.push([p0, p1, p2]);
                if i + j + 1 < n {
                    let p3 = id(i + 1, j + 1, &mut vertex);
                    triangles.push([p1, p3, p2]);
                }
            }
        }
    }
    Mesh { positions, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::mass_properties;

    #[test]
    fn counts_and_closure() {
        for n in [1, 2, 3, 7] {
            let m = geodesic_sphere(n);
            assert_eq!(m.n_triangles(), 20 * n * n);
            assert_eq!(m.n_vertices(), 10 * n * n + 2);
            // closed 2-manifold: every directed edge appears once and its reverse once
            let mut e = std::collections::HashMap::new();
            for t in &m.triangles {
                for k in 0..3 {
                    *e.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
                }
            }
            for (&(a, b), &c) in &e {
                assert_eq!(c, 1);
                assert_eq!(e.get(&(b, a)), Some(&1), "edge {a}-{b} has no twin");
            }
            let mp = mass_properties(&m);
            assert!(mp.volume > 0.0 && mp.volume < 4.0 / 3.0 * std::f64::consts::PI);
        }
    }

    #[test]
    fn volume_converges_to_the_ball() {
        let v = 4.0 / 3.0 * std::f64::consts::PI;
        let e1 = (mass_properties(&geodesic_sphere(8)).volume - v).abs();
        let e2 = (mass_properties(&geodesic_sphere(16)).volume - v).abs();
        // inscribed polyhedron: error O(h²), so halving h divides it by about 4
        assert!(e2 < e1 / 3.5 && e2 / v < 3e-3, "{e1} {e2}");
    }
}
