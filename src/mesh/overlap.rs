//! Overlap of placed grains: which pairs of closed triangle meshes share a point.
//!
//! Two closed, outward meshes *overlap* when the solids they bound intersect (touching counts):
//! either their surfaces cross (some pair of triangles intersects) or one solid lies inside the
//! other (a vertex of one has winding number ½ or more with respect to the other). This is the
//! check that a grain assembly is free of interpenetration; it is exact up to floating-point
//! rounding of the separating-axis projections.
//!
//! # Performance
//! Candidate pairs come from a sweep over the meshes' bounding boxes (sorted on x), so
//! well-separated grains cost O(n log n). For each candidate pair only the triangles inside
//! the intersection of the two boxes are tested against each other (O(Fa'·Fb')), then one
//! vertex per mesh is tested for containment (O(F)). Candidate pairs run in parallel (rayon);
//! the result is sorted, whatever the thread count.

use std::borrow::Borrow;

use rayon::prelude::*;

use super::mass::{cross, dot, norm, sub};
use super::Mesh;

type V = [f64; 3];

/// An axis-aligned box `[lo, hi]`.
#[derive(Debug, Clone, Copy)]
struct Aabb {
    lo: V,
    hi: V,
}

impl Aabb {
    fn of(points: impl IntoIterator<Item = V>) -> Aabb {
        let mut b = Aabb { lo: [f64::INFINITY; 3], hi: [f64::NEG_INFINITY; 3] };
        for p in points {
            for (k, &x) in p.iter().enumerate() {
                b.lo[k] = b.lo[k].min(x);
                b.hi[k] = b.hi[k].max(x);
            }
        }
        b
    }
    fn meets(&self, o: &Aabb) -> bool {
        (0..3).all(|k| self.lo[k] <= o.hi[k] && o.lo[k] <= self.hi[k])
    }
    fn intersection(&self, o: &Aabb) -> Aabb {
        let mut b = *self;
        for k in 0..3 {
            b.lo[k] = b.lo[k].max(o.lo[k]);
            b.hi[k] = b.hi[k].min(o.hi[k]);
        }
        b
    }
}

/// Whether two triangles (closed, as point sets) share a point, by the separating-axis test:
/// two convex sets are disjoint iff their projections onto some axis are; for two triangles the
/// axes to try are both normals, the nine edge–edge cross products and the six in-plane edge
/// normals (needed when the triangles are coplanar). Degenerate axes are skipped.
pub fn triangles_intersect(a: &[V; 3], b: &[V; 3]) -> bool {
    let ea = [sub(a[1], a[0]), sub(a[2], a[1]), sub(a[0], a[2])];
    let eb = [sub(b[1], b[0]), sub(b[2], b[1]), sub(b[0], b[2])];
    let na = cross(ea[0], ea[1]);
    let nb = cross(eb[0], eb[1]);
    let scale = ea.iter().chain(eb.iter()).map(|e| dot(*e, *e)).fold(0.0, f64::max);
    let tiny = 1e-24 * scale * scale;
    let separated = |axis: V| -> bool {
        if dot(axis, axis) <= tiny {
            return false;
        }
        let (mut alo, mut ahi, mut blo, mut bhi) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..3 {
            let pa = dot(axis, a[k]);
            let pb = dot(axis, b[k]);
            alo = alo.min(pa);
            ahi = ahi.max(pa);
            blo = blo.min(pb);
            bhi = bhi.max(pb);
        }
        ahi < blo || bhi < alo
    };
    if separated(na) || separated(nb) {
        return false;
    }
    for x in &ea {
        for y in &eb {
            if separated(cross(*x, *y)) {
                return false;
            }
        }
    }
    for e in &ea {
        if separated(cross(na, *e)) {
            return false;
        }
    }
    for e in &eb {
        if separated(cross(nb, *e)) {
            return false;
        }
    }
    true
}

/// The generalised winding number of `mesh` about point `p`: 1 inside a closed outward
/// surface, 0 outside (the sum of the triangles' signed solid angles over 4π, by the
/// Van Oosterom–Strackee formula).
pub fn winding_number(mesh: &Mesh, p: V) -> f64 {
    let mut total = 0.0;
    for f in 0..mesh.n_triangles() {
        let [a, b, c] = mesh.corners(f);
        let (a, b, c) = (sub(a, p), sub(b, p), sub(c, p));
        let (la, lb, lc) = (norm(a), norm(b), norm(c));
        let num = dot(a, cross(b, c));
        let den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
        total += 2.0 * num.atan2(den);
    }
    total / (4.0 * std::f64::consts::PI)
}

/// Whether the solids bounded by the closed outward meshes `a` and `b` share a point.
pub fn meshes_overlap(a: &Mesh, b: &Mesh) -> bool {
    let ba = Aabb::of(a.positions.iter().copied());
    let bb = Aabb::of(b.positions.iter().copied());
    if !ba.meets(&bb) {
        return false;
    }
    pair_overlaps(a, &ba, b, &bb)
}

fn pair_overlaps(a: &Mesh, ba: &Aabb, b: &Mesh, bb: &Aabb) -> bool {
    let region = ba.intersection(bb);
    let near = |m: &Mesh| -> Vec<([V; 3], Aabb)> {
        (0..m.n_triangles())
            .filter_map(|f| {
                let t = m.corners(f);
                let bt = Aabb::of(t);
                bt.meets(&region).then_some((t, bt))
            })
            .collect()
    };
    let ta = near(a);
    let tb = near(b);
    for (x, bx) in &ta {
        for (y, by) in &tb {
            if bx.meets(by) && triangles_intersect(x, y) {
                return true;
            }
        }
    }
    // No crossing surfaces: overlap only if one solid holds the other.
    (!a.positions.is_empty() && winding_number(b, a.positions[0]) >= 0.5)
        || (!b.positions.is_empty() && winding_number(a, b.positions[0]) >= 0.5)
}

/// Every pair `(i, j)`, `i < j`, of `meshes` whose solids overlap, in increasing order.
///
/// The meshes must be closed and outward (as [`crate::mesh::sphere::geodesic_sphere`] and SH
/// reconstructions are); for an open mesh the containment half of the test is meaningless.
pub fn overlapping_pairs<M: Borrow<Mesh> + Sync>(meshes: &[M]) -> Vec<(usize, usize)> {
    let meshes: Vec<&Mesh> = meshes.iter().map(|m| m.borrow()).collect();
    let boxes: Vec<Aabb> = meshes.iter().map(|m| Aabb::of(m.positions.iter().copied())).collect();
    let mut order: Vec<usize> = (0..meshes.len()).filter(|&i| !meshes[i].positions.is_empty()).collect();
    order.sort_by(|&i, &j| boxes[i].lo[0].total_cmp(&boxes[j].lo[0]).then(i.cmp(&j)));
    let mut candidates = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if boxes[j].lo[0] > boxes[i].hi[0] {
                break;
            }
            if boxes[i].meets(&boxes[j]) {
                candidates.push((i.min(j), i.max(j)));
            }
        }
    }
    // a handful of candidates is tested on the calling thread (no thread pool is started for
    // them: hosts that check two grains do not get rayon's global pool as a side effect)
    let test = |&(i, j): &(usize, usize)| pair_overlaps(meshes[i], &boxes[i], meshes[j], &boxes[j]);
    let mut pairs: Vec<(usize, usize)> = if candidates.len() < 8 {
        candidates.into_iter().filter(test).collect()
    } else {
        candidates.into_par_iter().filter(test).collect()
    };
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;

    fn moved(m: &Mesh, scale: f64, t: V) -> Mesh {
        let mut m = m.clone();
        for p in &mut m.positions {
            for k in 0..3 {
                p[k] = p[k] * scale + t[k];
            }
        }
        m
    }

    fn cube() -> Mesh {
        crate::testing::cuboid(1.0, 1.0, 1.0)
    }

    #[test]
    fn triangle_pairs_table() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        // (other triangle, intersects?)
        let cases: [([V; 3], bool); 7] = [
            // crossing the plane through the interior
            ([[0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.3, 0.25, 1.0]], true),
            // above the plane
            ([[0.2, 0.2, 0.1], [0.8, 0.1, 0.1], [0.1, 0.8, 0.1]], false),
            // coplanar, overlapping
            ([[0.1, 0.1, 0.0], [2.0, 0.1, 0.0], [0.1, 2.0, 0.0]], true),
            // coplanar, disjoint across the hypotenuse
            ([[1.0, 1.0, 0.0], [2.0, 1.0, 0.0], [1.0, 2.0, 0.0]], false),
            // piercing beyond the hypotenuse (segment crossing the plane outside the triangle)
            ([[0.6, 0.6, -1.0], [0.6, 0.6, 1.0], [0.7, 0.7, 0.0]], false),
            // sharing a vertex only: touching counts
            ([[1.0, 0.0, 0.0], [2.0, 0.0, 1.0], [2.0, 1.0, 0.0]], true),
            // edge–edge skew, separated by 1e-9
            ([[0.5, -1.0, 1e-9], [0.5, 1.0, 1e-9], [0.5, 0.0, 1.0]], false),
        ];
        for (k, (o, want)) in cases.iter().enumerate() {
            assert_eq!(triangles_intersect(&t, o), *want, "case {k}");
            assert_eq!(triangles_intersect(o, &t), *want, "case {k} swapped");
        }
    }

    #[test]
    fn winding_number_of_a_sphere_is_one_inside_and_zero_outside() {
        let s = geodesic_sphere(8);
        for (p, want) in [([0.0, 0.0, 0.0], 1.0), ([0.3, -0.2, 0.5], 1.0), ([1.5, 0.0, 0.0], 0.0), ([0.0, 3.0, -2.0], 0.0)] {
            let w = winding_number(&s, p);
            assert!((w - want).abs() < 1e-12, "{p:?}: {w}");
        }
    }

    #[test]
    fn spheres_overlap_exactly_when_their_distance_says_so() {
        // Inscribed polyhedra of the unit ball: apart beyond 2 they cannot meet; below twice
        // the inradius (> 0.99 at n = 8) they must.
        let s = geodesic_sphere(8);
        for (d, want) in [(2.0 + 1e-9, false), (2.5, false), (1.97, true), (1.0, true), (0.0, true)] {
            let b = moved(&s, 1.0, [d, 0.0, 0.0]);
            assert_eq!(meshes_overlap(&s, &b), want, "d = {d}");
        }
        // A small sphere inside a big one: no crossing surfaces, still an overlap.
        let inner = moved(&s, 0.2, [0.1, 0.1, 0.1]);
        assert!(meshes_overlap(&s, &inner) && meshes_overlap(&inner, &s));
    }

    #[test]
    fn cubes_table() {
        let c = cube();
        for (t, want) in [
            ([1.0 + 1e-9, 0.0, 0.0], false),
            ([0.999, 0.3, 0.2], true),
            ([1.0, 1.0, 1.0], true), // corner contact
            ([0.5, 0.5, 1.0 + 1e-12], false),
        ] {
            assert_eq!(meshes_overlap(&c, &moved(&c, 1.0, t)), want, "{t:?}");
        }
    }

    #[test]
    fn pairs_of_a_row_of_spheres() {
        // Spheres of radius 1 at x = 0, 1.9, 4.5, 6.0, 20: (0,1) and (2,3) overlap.
        let s = geodesic_sphere(6);
        let xs = [0.0, 1.9, 4.5, 6.0, 20.0];
        let meshes: Vec<Mesh> = xs.iter().map(|&x| moved(&s, 1.0, [x, 0.0, 0.0])).collect();
        assert_eq!(overlapping_pairs(&meshes), vec![(0, 1), (2, 3)]);
        let rev: Vec<Mesh> = meshes.iter().rev().cloned().collect();
        assert_eq!(overlapping_pairs(&rev), vec![(1, 2), (3, 4)]);
    }
}
