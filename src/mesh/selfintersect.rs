//! Self-intersections of a triangle mesh: pairs of faces that cross or touch although the
//! surface does not join them there.
//!
//! Which pairs count, by the number of vertex indices the two faces share:
//! * **none**: the closed triangles share a point ([`super::overlap::triangles_intersect`],
//!   the separating-axis test; touching counts, since a closed surface never touches itself
//!   away from its edges);
//! * **one** (a common vertex `v`): the edge of either face opposite `v` crosses the other
//!   face. This is every transversal crossing beyond `v` (the crossing segment starts at `v`
//!   and ends on a boundary edge; an edge through `v` ending there would lie in the other
//!   face's plane). Coplanar vertex-sharing faces are not tested (a flat fan would need exact
//!   predicates to tell a fold from a neighbour);
//! * **two** (a common edge): not tested.
//!
//! # Performance
//! Candidate pairs come from a uniform grid of cubes of about twice the mean face size: each
//! face is listed in the cells its bounding box covers, and a pair is tested once, in the
//! first cell common to both boxes. O(#F) for a mesh of evenly sized faces.

use super::mass::{cross, dot, sub};
use super::overlap::triangles_intersect;
use super::Mesh;

type V = [f64; 3];

/// Up to `limit` self-intersecting face pairs `(f, g)`, `f < g`, ascending.
pub fn self_intersections(mesh: &Mesh, limit: usize) -> Vec<(u32, u32)> {
    let nf = mesh.triangles.len();
    if nf < 2 || limit == 0 {
        return Vec::new();
    }
    let boxes: Vec<(V, V)> = (0..nf).map(|f| bbox(&mesh.corners(f))).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut size = 0.0;
    for (a, b) in &boxes {
        for k in 0..3 {
            lo[k] = lo[k].min(a[k]);
            hi[k] = hi[k].max(b[k]);
        }
        size += (0..3).map(|k| b[k] - a[k]).fold(0.0, f64::max);
    }
    let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    // cells of twice the mean face size, at most 2^20 per axis
    let h = (2.0 * size / nf as f64).max(ext / (1 << 20) as f64);
    if !(h > 0.0) || !h.is_finite() {
        return Vec::new();
    }
    let cell = |x: V| -> [u64; 3] { [0, 1, 2].map(|k| ((x[k] - lo[k]) / h).floor().max(0.0) as u64) };
    let key = |c: [u64; 3]| (c[0] << 42) | (c[1] << 21) | c[2];
    let mut entries: Vec<(u64, u32)> = Vec::with_capacity(4 * nf);
    for (f, (a, b)) in boxes.iter().enumerate() {
        let (ca, cb) = (cell(*a), cell(*b));
        for i in ca[0]..=cb[0] {
            for j in ca[1]..=cb[1] {
                for k in ca[2]..=cb[2] {
                    entries.push((key([i, j, k]), f as u32));
                }
            }
        }
    }
    entries.sort_unstable();
    let mut found = Vec::new();
    let mut start = 0;
    while start < entries.len() {
        let mut end = start;
        while end < entries.len() && entries[end].0 == entries[start].0 {
            end += 1;
        }
        let here = entries[start].0;
        for x in start..end {
            for y in x + 1..end {
                let (f, g) = (entries[x].1 as usize, entries[y].1 as usize);
                let (bf, bg) = (boxes[f], boxes[g]);
                if !(0..3).all(|k| bf.0[k] <= bg.1[k] && bg.0[k] <= bf.1[k]) {
                    continue;
                }
                // test the pair only in the first cell common to both boxes
                let first = [0, 1, 2].map(|k| bf.0[k].max(bg.0[k]));
                if key(cell(first)) != here {
                    continue;
                }
                if faces_cross(mesh, f, g) {
                    found.push((f.min(g) as u32, f.max(g) as u32));
                }
            }
        }
        start = end;
    }
    found.sort_unstable();
    found.truncate(limit);
    found
}

/// Whether faces `f` and `g` intersect where the surface does not join them (module docs).
fn faces_cross(mesh: &Mesh, f: usize, g: usize) -> bool {
    let (tf, tg) = (mesh.triangles[f], mesh.triangles[g]);
    let (mut n, mut at) = (0, (0, 0));
    for i in 0..3 {
        for j in 0..3 {
            if tf[i] == tg[j] {
                n += 1;
                at = (i, j);
            }
        }
    }
    let (pf, pg) = (mesh.corners(f), mesh.corners(g));
    match n {
        0 => !one_side(&pf, &pg) && !one_side(&pg, &pf) && triangles_intersect(&pf, &pg),
        1 => {
            let (i, j) = at;
            edge_crosses(pf[(i + 1) % 3], pf[(i + 2) % 3], &pg) || edge_crosses(pg[(j + 1) % 3], pg[(j + 2) % 3], &pf)
        }
        _ => false,
    }
}

/// Whether the corners of `b` are all strictly on one side of the plane of `a` (then the
/// triangles are disjoint: the cheap rejection before the separating-axis test).
fn one_side(a: &[V; 3], b: &[V; 3]) -> bool {
    let n = cross(sub(a[1], a[0]), sub(a[2], a[0]));
    let s = b.map(|p| dot(n, sub(p, a[0])));
    s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0)
}

/// Whether segment `pq` crosses triangle `t` transversally (its endpoints strictly on
/// opposite sides of the plane, or one on it, and the crossing inside the closed triangle).
fn edge_crosses(p: V, q: V, t: &[V; 3]) -> bool {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let (sp, sq) = (dot(n, sub(p, t[0])), dot(n, sub(q, t[0])));
    if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) || (sp == 0.0 && sq == 0.0) {
        return false;
    }
    // the line pq passes through t iff it sees the three edges turning the same way
    let d = sub(q, p);
    let s = [0, 1, 2].map(|k| dot(d, cross(sub(t[k], p), sub(t[(k + 1) % 3], p))));
    (s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)) && s.iter().any(|&x| x != 0.0)
}

fn bbox(p: &[V; 3]) -> (V, V) {
    let lo = [0, 1, 2].map(|k| p[0][k].min(p[1][k]).min(p[2][k]));
    let hi = [0, 1, 2].map(|k| p[0][k].max(p[1][k]).max(p[2][k]));
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;

    #[test]
    fn icospheres_and_a_bumpy_sphere_are_clean() {
        for n in [1, 4, 20, 60] {
            assert!(self_intersections(&geodesic_sphere(n), 10).is_empty(), "icosphere {n}");
        }
        let mut m = geodesic_sphere(30);
        for p in m.positions.iter_mut() {
            let s = 1.0 + 0.2 * (5.0 * p[0]).sin() * (3.0 * p[1]).cos();
            *p = p.map(|x| x * s);
        }
        assert!(self_intersections(&m, 10).is_empty());
    }

    #[test]
    fn a_vertex_pushed_through_the_far_side_is_found() {
        // the vertex nearest the north pole goes to z = −1.5: its fan now pierces the south
        let mut m = geodesic_sphere(8);
        let v = (0..m.positions.len()).max_by(|&a, &b| m.positions[a][2].total_cmp(&m.positions[b][2])).unwrap();
        m.positions[v] = [0.01, 0.02, -1.5];
        let found = self_intersections(&m, 1000);
        assert!(!found.is_empty());
        // every reported pair really crosses, and a fan face of v is in one
        for &(f, g) in &found {
            assert!(f < g && faces_cross(&m, f as usize, g as usize));
        }
        assert!(found.iter().any(|&(f, g)| m.triangles[f as usize].contains(&(v as u32)) || m.triangles[g as usize].contains(&(v as u32))));
        assert_eq!(self_intersections(&m, 1).len(), 1);
    }

    #[test]
    fn two_overlapping_spheres_in_one_mesh_are_found_and_a_separate_pair_is_not() {
        let join = |shift: f64| {
            let a = geodesic_sphere(6);
            let mut m = a.clone();
            let n = a.positions.len() as u32;
            m.positions.extend(a.positions.iter().map(|p| [p[0] + shift, p[1], p[2]]));
            m.triangles.extend(a.triangles.iter().map(|t| t.map(|i| i + n)));
            m
        };
        assert!(!self_intersections(&join(1.0), 10).is_empty());
        assert!(self_intersections(&join(2.5), 10).is_empty());
    }

    #[test]
    fn a_grid_cell_never_hides_a_pair() {
        // brute force over all pairs agrees with the grid on a crumpled mesh
        // vertices moved sideways by up to about one edge length (a radial move keeps a
        // star-shaped mesh clean)
        let mut m = geodesic_sphere(5);
        for (i, p) in m.positions.iter_mut().enumerate() {
            let u = [0usize, 1, 2].map(|k| ((i * 7919 + k * 104729) % 13) as f64 / 13.0 - 0.5);
            *p = [0, 1, 2].map(|k| p[k] + 0.5 * u[k]);
        }
        let nf = m.triangles.len();
        let mut brute = Vec::new();
        for f in 0..nf {
            for g in f + 1..nf {
                if faces_cross(&m, f, g) {
                    brute.push((f as u32, g as u32));
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(self_intersections(&m, usize::MAX), brute);
    }
}
