//! Convex hull and convexity `C = V_hull / V` (thesis eq. 3.21).
//!
//! Quickhull (Barber, Dobkin & Huhdanpaa 1996, *The Quickhull algorithm for convex hulls*, ACM
//! TOMS 22(4)) with **exact** orientation tests: every "is the point above this face" question
//! is Shewchuk's adaptive `orient3d` (the `robust` crate), whose sign is exact for any `f64`
//! input. So the combinatorial hull is exact — no tolerance, no facet merging — and rounding
//! enters only the volume and area sums. Points on a face's plane count as not above it, so a
//! flat facet stays triangulated (several triangles of one plane, possibly through points on
//! its boundary that were added before the facet was complete); the volume and area are those
//! of the exact polytope. Floating-point distances are
//! used only to choose which outside point to add next (Quickhull's "furthest point"), which
//! affects speed, never the result.
//!
//! Until 2026-12-17 this was Qhull itself (the `qhull` crate, option `Qt`); it needed bindgen
//! and so libclang at build time. The tests keep Qhull's numbers: fixed values recorded from it
//! (`tests` below, `tests/desc`), and scipy's `ConvexHull` (which wraps Qhull) at run time.

use crate::error::{Error, Result};
use crate::mesh::mass::{cross, dot, sub};
use robust::{orient2d, orient3d, Coord, Coord3D};

/// A convex hull: its triangles (indices into the input points) and volume.
#[derive(Debug, Clone)]
pub struct Hull {
    /// Triangles of the hull (indices into the input points), counter-clockwise seen from
    /// outside; a facet with more than three vertices is split into triangles of one plane.
    pub triangles: Vec<[u32; 3]>,
    /// Hull volume (length³).
    pub volume: f64,
    /// Hull surface area (length²).
    pub area: f64,
}

/// The convex hull of `points`.
///
/// # Errors
/// [`Error::Numeric`] for fewer than 4 points, non-finite coordinates, or points that span
/// no volume (all equal, collinear or coplanar).
///
/// # Performance
/// O(n log n) expected (Quickhull); about 1 µs per input point on a grain's grid.
pub fn convex_hull(points: &[[f64; 3]]) -> Result<Hull> {
    if points.len() < 4 {
        return Err(Error::Numeric(format!("convex hull of {} points: at least 4 are needed", points.len())));
    }
    if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(Error::Numeric(format!("convex hull: point {i} is not finite: {:?}", points[i])));
    }
    if points.len() > u32::MAX as usize {
        return Err(Error::Numeric(format!("convex hull of {} points: at most 2³² − 1 are supported", points.len())));
    }
    let triangles = Quickhull::new(points)?.run()?;
    let mut used = vec![false; points.len()];
    for &i in triangles.iter().flatten() {
        used[i as usize] = true;
    }
    // the mean of the hull's vertices, summed in index order
    let (mut o, mut n) = ([0.0; 3], 0usize);
    for (p, _) in points.iter().zip(&used).filter(|(_, &u)| u) {
        for a in 0..3 {
            o[a] += p[a];
        }
        n += 1;
    }
    let o = o.map(|x| x / n as f64);
    let (mut volume, mut area) = (0.0, 0.0);
    for t in &triangles {
        let [a, b, c] = t.map(|i| points[i as usize]);
        let (u, v, w) = (sub(a, o), sub(b, o), sub(c, o));
        volume += dot(u, cross(v, w)).abs() / 6.0;
        let n = cross(sub(b, a), sub(c, a));
        area += 0.5 * dot(n, n).sqrt();
    }
    Ok(Hull { triangles, volume, area })
}

fn c3(p: [f64; 3]) -> Coord3D<f64> {
    Coord3D { x: p[0], y: p[1], z: p[2] }
}

/// Whether `d` is strictly above the plane of the counter-clockwise triangle `(a, b, c)`
/// (exact: `orient3d` is negative for a point above).
fn above(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> bool {
    orient3d(c3(a), c3(b), c3(c), c3(d)) < 0.0
}

/// Whether three points are exactly collinear (all three coordinate projections are).
fn collinear(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
    (0..3).all(|k| {
        let (i, j) = (k, (k + 1) % 3);
        let q = |p: [f64; 3]| Coord { x: p[i], y: p[j] };
        orient2d(q(a), q(b), q(c)) == 0.0
    })
}

const NONE: u32 = u32::MAX;

/// A triangle of the current hull: vertices counter-clockwise from outside, `n[i]` the face
/// across the edge `v[i] → v[(i+1)%3]`, the outside points it owns and the furthest of them.
struct Face {
    v: [u32; 3],
    n: [u32; 3],
    /// The first vertex `a`, the floating-point normal `n̂ = fl((b − a) × (c − a))` and, per
    /// component, the sum of the absolute products in it (`|û_y v̂_z| + |û_z v̂_y|`, …): the
    /// filter of [`Quickhull::is_above`].
    a: [f64; 3],
    normal: [f64; 3],
    abs_normal: [f64; 3],
    /// The outside points it owns: a list threaded through `Quickhull::next`, in the order
    /// they were given (first and last; `NONE` when empty).
    head: u32,
    tail: u32,
    far: u32,
    far_d: f64,
    alive: bool,
}

struct Quickhull<'a> {
    p: &'a [[f64; 3]],
    faces: Vec<Face>,
    /// Per face: the pass that classified it, and whether it is visible in that pass.
    seen: Vec<(u32, bool)>,
    /// Per point: the new face whose first vertex it is, and the pass that set it.
    start_of: Vec<(u32, u32)>,
    /// Per point: the next point of the same face's outside list (`NONE` at the end).
    next: Vec<u32>,
}

impl<'a> Quickhull<'a> {
    fn new(p: &'a [[f64; 3]]) -> Result<Self> {
        let mut q = Quickhull { p, faces: Vec::new(), seen: Vec::new(), start_of: vec![(NONE, NONE); p.len()], next: vec![NONE; p.len()] };
        let [a, b, c, d] = q.initial_simplex()?;
        // four faces, each oriented so that the opposite vertex is below it
        let mut tris = [[a, b, c, d], [a, b, d, c], [a, c, d, b], [b, c, d, a]];
        for t in &mut tris {
            if above(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize], p[t[3] as usize]) {
                t.swap(1, 2); // the opposite vertex must be below
            }
        }
        for t in &tris {
            q.push_face([t[0], t[1], t[2]]);
        }
        for f in 0..4 {
            for i in 0..3 {
                let (x, y) = (q.faces[f].v[i], q.faces[f].v[(i + 1) % 3]);
                let g = (0..4).find(|&g| g != f && (0..3).any(|j| q.faces[g].v[j] == y && q.faces[g].v[(j + 1) % 3] == x));
                q.faces[f].n[i] = g.ok_or_else(|| Error::Numeric("convex hull: inconsistent initial simplex".into()))? as u32;
            }
        }
        let corners = [a, b, c, d];
        for i in 0..p.len() as u32 {
            if !corners.contains(&i) {
                q.assign(i, 0..4);
            }
        }
        Ok(q)
    }

    /// Four points spanning a tetrahedron: the extremes of the widest axis, the point furthest
    /// from their line, the point furthest from that plane (chosen in floating point, checked
    /// exactly, with an exact scan of all points when the choice is degenerate).
    fn initial_simplex(&self) -> Result<[u32; 4]> {
        let p = self.p;
        let n = p.len();
        let mut best = (0usize, 0usize, -1.0f64);
        for k in 0..3 {
            let lo = (0..n).min_by(|&i, &j| p[i][k].total_cmp(&p[j][k])).unwrap_or(0);
            let hi = (0..n).max_by(|&i, &j| p[i][k].total_cmp(&p[j][k])).unwrap_or(0);
            if p[hi][k] - p[lo][k] > best.2 {
                best = (lo, hi, p[hi][k] - p[lo][k]);
            }
        }
        let (a, b) = (best.0, best.1);
        if !(best.2 > 0.0) {
            return Err(Error::Numeric(format!("convex hull: all {n} points are equal: they span no volume")));
        }
        let ab = sub(p[b], p[a]);
        let line_d = |i: usize| {
            let x = cross(ab, sub(p[i], p[a]));
            dot(x, x)
        };
        let mut c = (0..n).max_by(|&i, &j| line_d(i).total_cmp(&line_d(j))).unwrap_or(0);
        if collinear(p[a], p[b], p[c]) {
            c = (0..n)
                .find(|&i| !collinear(p[a], p[b], p[i]))
                .ok_or_else(|| Error::Numeric(format!("convex hull: all {n} points are collinear: they span no volume")))?;
        }
        let plane_d = |i: usize| orient3d(c3(p[a]), c3(p[b]), c3(p[c]), c3(p[i])).abs();
        let mut d = (0..n).max_by(|&i, &j| plane_d(i).total_cmp(&plane_d(j))).unwrap_or(0);
        if plane_d(d) == 0.0 {
            d = (0..n)
                .find(|&i| plane_d(i) != 0.0)
                .ok_or_else(|| Error::Numeric(format!("convex hull: all {n} points are coplanar: they span no volume")))?;
        }
        Ok([a as u32, b as u32, c as u32, d as u32])
    }

    fn push_face(&mut self, v: [u32; 3]) -> u32 {
        let [a, b, c] = v.map(|i| self.p[i as usize]);
        let (u, w) = (sub(b, a), sub(c, a));
        let normal = cross(u, w);
        let abs_normal = [
            (u[1] * w[2]).abs() + (u[2] * w[1]).abs(),
            (u[2] * w[0]).abs() + (u[0] * w[2]).abs(),
            (u[0] * w[1]).abs() + (u[1] * w[0]).abs(),
        ];
        self.faces.push(Face { v, n: [NONE; 3], a, normal, abs_normal, head: NONE, tail: NONE, far: NONE, far_d: 0.0, alive: true });
        self.seen.push((NONE, false));
        (self.faces.len() - 1) as u32
    }

    /// Whether point `i` is strictly above face `f` (exactly [`above`]), and the floating-point
    /// `d = n̂·fl(x − a)` (|n| times the distance above the plane, used to pick the furthest point).
    ///
    /// A static filter decides first: `d` is a sum of the six permanent terms `±û_i v̂_j ŵ_k`
    /// of `det(b − a, c − a, x − a)` (which has the sign of `−orient3d(a, b, c, x)`), each
    /// carrying at most 8 roundings (the three differences, the cross product's product and
    /// difference, the product with `ŵ` and the two additions), so `|d − det| ≤ γ₈·P ≈ 8.9e-16·P`
    /// with `P = Σ|û_i v̂_j ŵ_k|`. When `|d| > 1e-14·P + 1e-290` (a wide margin, also over
    /// gradual underflow) the sign of `d` is the exact sign; otherwise, and for non-finite
    /// values, Shewchuk's adaptive `orient3d` decides. Same answers as `orient3d` alone, about
    /// a third of the memory traffic (no gather of the three vertices).
    fn is_above(&self, f: u32, i: u32) -> (bool, f64) {
        let face = &self.faces[f as usize];
        let x = self.p[i as usize];
        let w = sub(x, face.a);
        let d = dot(face.normal, w);
        let perm = face.abs_normal[0] * w[0].abs() + face.abs_normal[1] * w[1].abs() + face.abs_normal[2] * w[2].abs();
        if d.abs() > 1e-14 * perm + 1e-290 {
            return (d > 0.0, d);
        }
        let v = face.v;
        (above(self.p[v[0] as usize], self.p[v[1] as usize], self.p[v[2] as usize], x), d)
    }

    /// Gives point `i` to the first face of `faces` it is strictly above (none: it is inside
    /// or on the hull and never a vertex of it).
    fn assign(&mut self, i: u32, faces: impl IntoIterator<Item = usize>) {
        for f in faces {
            if let (true, d) = self.is_above(f as u32, i) {
                let face = &mut self.faces[f];
                if face.far == NONE || d > face.far_d {
                    (face.far, face.far_d) = (i, d);
                }
                if face.tail == NONE {
                    face.head = i;
                } else {
                    self.next[face.tail as usize] = i;
                }
                face.tail = i;
                self.next[i as usize] = NONE;
                return;
            }
        }
    }

    fn run(mut self) -> Result<Vec<[u32; 3]>> {
        let mut todo: Vec<u32> = (0..4).collect();
        let mut pass = 0u32;
        let mut visible = Vec::new();
        let mut horizon: Vec<(u32, u32, u32)> = Vec::new();
        let mut stack = Vec::new();
        while let Some(f0) = todo.pop() {
            let face = &self.faces[f0 as usize];
            if !face.alive || face.head == NONE {
                continue;
            }
            let apex = face.far;
            pass += 1;
            // faces visible from the apex (a connected disk: exact predicates), and the horizon
            visible.clear();
            horizon.clear();
            stack.clear();
            stack.push(f0);
            self.seen[f0 as usize] = (pass, true);
            while let Some(g) = stack.pop() {
                visible.push(g);
                for e in 0..3 {
                    let h = self.faces[g as usize].n[e];
                    let vis = match self.seen[h as usize] {
                        (s, v) if s == pass => v,
                        _ => {
                            let v = self.is_above(h, apex).0;
                            self.seen[h as usize] = (pass, v);
                            if v {
                                stack.push(h);
                            }
                            v
                        }
                    };
                    if !vis {
                        let gv = self.faces[g as usize].v;
                        horizon.push((gv[e], gv[(e + 1) % 3], h));
                    }
                }
            }
            // a cone of new faces from the horizon to the apex
            let first_new = self.faces.len();
            for &(a, b, h) in &horizon {
                let f = self.push_face([a, b, apex]);
                self.faces[f as usize].n[0] = h;
                let hf = &mut self.faces[h as usize];
                let j = (0..3).find(|&j| hf.v[j] == b && hf.v[(j + 1) % 3] == a);
                let j = j.ok_or_else(|| Error::Numeric("convex hull: horizon edge without its twin (internal error)".into()))?;
                hf.n[j] = f;
                if self.start_of[a as usize].1 == pass {
                    return Err(Error::Numeric("convex hull: horizon is not a simple loop (internal error)".into()));
                }
                self.start_of[a as usize] = (f, pass);
            }
            for f in first_new..self.faces.len() {
                let b = self.faces[f].v[1];
                let next = self.start_of[b as usize];
                if next.1 != pass {
                    return Err(Error::Numeric("convex hull: horizon is not a closed loop (internal error)".into()));
                }
                self.faces[f].n[1] = next.0;
            }
            for f in first_new..self.faces.len() {
                let next = self.faces[f].n[1];
                self.faces[next as usize].n[2] = f as u32;
            }
            // the points of the removed faces go to the new faces they are above, or are inside
            for &g in &visible {
                self.faces[g as usize].alive = false;
                let mut i = std::mem::replace(&mut self.faces[g as usize].head, NONE);
                self.faces[g as usize].tail = NONE;
                while i != NONE {
                    let after = self.next[i as usize];
                    if i != apex {
                        self.assign(i, first_new..self.faces.len());
                    }
                    i = after;
                }
            }
            todo.extend((first_new as u32..self.faces.len() as u32).filter(|&f| self.faces[f as usize].head != NONE));
        }
        Ok(self.faces.iter().filter(|f| f.alive).map(|f| f.v).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{seq::SliceRandom, Rng, SeedableRng};

    /// Checks, exactly, that `h` is the convex hull of `p`: a closed, consistently oriented
    /// triangle surface on input points with no input point above any of its planes (such a
    /// surface bounds the intersection of those half-spaces, which contains every point and has
    /// its vertices among them: the hull).
    fn assert_is_hull(p: &[[f64; 3]], h: &Hull) {
        let mut edges = std::collections::HashMap::new();
        for t in &h.triangles {
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "{t:?}");
            for i in 0..3 {
                *edges.entry((t[i], t[(i + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!((n, edges.get(&(b, a)).copied()), (1, Some(1)), "edge {a}-{b}");
        }
        let nv = h.triangles.iter().flatten().collect::<std::collections::HashSet<_>>().len();
        assert_eq!(nv + h.triangles.len() - edges.len() / 2, 2, "Euler characteristic");
        for t in &h.triangles {
            let [a, b, c] = t.map(|i| p[i as usize]);
            for (i, &x) in p.iter().enumerate() {
                assert!(!above(a, b, c, x), "point {i} above face {t:?}");
            }
        }
    }

    #[test]
    fn filtered_orientation_equals_orient3d() {
        // faces and points on and within a few ulps of common planes, and far from them: the
        // filter must give orient3d's answer every time (both branches are taken)
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut p: Vec<[f64; 3]> = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for _ in 0..400 {
            let (x, y) = (rng.gen_range(-3i32..4) as f64 * 0.1, rng.gen_range(-3i32..4) as f64 * 0.1);
            let z = [0.0, 1e-17, -1e-17, f64::EPSILON, 1e-3, rng.gen_range(-1.0..1.0)][rng.gen_range(0..6)];
            // the plane x + y + z = 1 (rounded) and the plane z = 0, nudged by ulps or not
            p.push([x, y, z]);
            let w = 1.0 - x - y;
            p.push([x, y, if rng.gen_bool(0.5) { w } else { w + rng.gen_range(-2i32..3) as f64 * f64::EPSILON }]);
        }
        let mut q = Quickhull::new(&p).unwrap();
        let (mut exact, mut filtered) = (0, 0);
        for _ in 0..300 {
            let t = [0, 1, 2].map(|_| rng.gen_range(0..p.len() as u32));
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                continue;
            }
            let f = q.push_face(t);
            for i in 0..p.len() as u32 {
                let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
                let want = above(a, b, c, p[i as usize]);
                assert_eq!(q.is_above(f, i).0, want, "face {t:?}, point {i}");
                let x = sub(p[i as usize], a);
                let face = &q.faces[f as usize];
                let perm: f64 = (0..3).map(|k| face.abs_normal[k] * x[k].abs()).sum();
                if dot(face.normal, x).abs() > 1e-14 * perm + 1e-290 {
                    filtered += 1;
                } else {
                    exact += 1;
                }
            }
        }
        assert!(exact > 1000 && filtered > 1000, "exact {exact}, filtered {filtered}");
    }

    #[test]
    fn cube_with_interior_and_coplanar_points() {
        let mut p: Vec<[f64; 3]> =
            (0..8).map(|i| [(i & 1) as f64 * 2.0, ((i >> 1) & 1) as f64 * 3.0, ((i >> 2) & 1) as f64 * 5.0]).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..500 {
            p.push([rng.gen_range(0.0..2.0), rng.gen_range(0.0..3.0), rng.gen_range(0.0..5.0)]);
        }
        // points exactly on faces and edges
        for _ in 0..100 {
            p.push([0.0, rng.gen_range(0.0..3.0), rng.gen_range(0.0..5.0)]);
            p.push([rng.gen_range(0.0..2.0), 3.0, 5.0]);
        }
        let h = convex_hull(&p).unwrap();
        assert!((h.volume - 30.0).abs() < 1e-12, "{}", h.volume);
        assert!((h.area - 62.0).abs() < 1e-12, "{}", h.area);
        assert_is_hull(&p, &h);
    }

    #[test]
    fn integer_lattice_is_exact_despite_every_degeneracy() {
        // 6×6×6 lattice, shuffled: every face holds 36 coplanar points, many collinear
        let mut p: Vec<[f64; 3]> = (0..216).map(|i| [(i % 6) as f64, ((i / 6) % 6) as f64, (i / 36) as f64]).collect();
        p.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(2));
        let h = convex_hull(&p).unwrap();
        assert!((h.volume - 125.0).abs() < 1e-12 && (h.area - 150.0).abs() < 1e-12, "{} {}", h.volume, h.area);
        assert_is_hull(&p, &h);
    }

    #[test]
    fn random_clouds_give_exact_hulls() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        // in a ball, on a sphere (nearly cospherical: many nearly coplanar quadruples), and on
        // a sphere scaled far from the origin (large coordinates, small differences)
        for case in 0..3 {
            let p: Vec<[f64; 3]> = (0..2000)
                .map(|_| {
                    let mut x = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0f64..1.0)];
                    if case > 0 {
                        let n = dot(x, x).sqrt();
                        x = x.map(|v| v / n);
                    }
                    if case == 2 {
                        x = [x[0] * 1e-3 + 4.0e3, x[1] * 1e-3 - 2.0e3, x[2] * 1e-3 + 1.0e3];
                    }
                    x
                })
                .collect();
            let h = convex_hull(&p).unwrap();
            assert_is_hull(&p, &h);
        }
    }

    /// A seeded random SH series of degree 20: "sand" (c_lm ~ N(0, (0.08·c0/(l+1)²)²), nearly
    /// convex) or "rough" (N(0, (0.06/l)²), bench/make_grains.py's spectrum).
    fn grain(seed: u64, rough: bool) -> crate::sh::Coeffs {
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut c = crate::sh::Coeffs::zeros(20, crate::sh::FrameKind::Input);
        let c0 = (4.0 * std::f64::consts::PI).sqrt();
        c.values[0] = c0;
        for i in 1..c.values.len() {
            let l = (i as f64).sqrt().floor();
            let s = if rough { 0.06 / l } else { 0.08 * c0 / (l + 1.0).powi(2) };
            c.values[i] = Normal::new(0.0, s).unwrap().sample(&mut rng);
        }
        c
    }

    #[test]
    #[allow(clippy::excessive_precision)] // reference values as recorded (17 significant digits + 1)
    fn volumes_and_areas_are_qhulls() {
        // Qhull 2020.2 (the qhull crate 0.4.1, option Qt, this module until 2026-12-17) on the
        // same points, printed with 17 digits: volume, area, triangles. Ours agreed to < 1e-14
        // with the same triangle counts (stones: tests/desc).
        use crate::descriptors::sh_integrals::{ShSurface, SurfaceGrid};
        let grid =
            |c: &crate::sh::Coeffs, os: f64| ShSurface::new(c, SurfaceGrid::for_lmax(c.lmax(), os).unwrap()).unwrap().grid_mesh().positions;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut ball = Vec::new();
        while ball.len() < 3000 {
            let p = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0f64..1.0)];
            if dot(p, p) < 1.0 {
                ball.push(p);
            }
        }
        let cases = [
            (
                "bumpy degree-12 grain, os 4 grid",
                grid(&crate::descriptors::sh_integrals::tests::bumpy_grain(), 4.0),
                4.29187859069176447e0,
                1.29022908972710173e1,
                5442,
            ),
            ("3000 points in a ball", ball, 3.83005496718419547e0, 1.19453601932994165e1, 430),
            ("sand grain 0, os 3 grid", grid(&grain(0, false), 3.0), 4.21680993856622788e0, 1.27223415333701464e1, 9062),
            ("sand grain 2, os 3 grid", grid(&grain(2, false), 3.0), 4.23003637284439193e0, 1.27600094036807388e1, 9656),
            ("rough grain 0, os 3 grid", grid(&grain(0, true), 3.0), 4.47610642943667347e0, 1.33312274973730940e1, 1792),
        ];
        for (name, p, v, s, nt) in cases {
            let h = convex_hull(&p).unwrap();
            assert!((h.volume / v - 1.0).abs() < 1e-13, "{name}: volume {} vs Qhull {v}", h.volume);
            assert!((h.area / s - 1.0).abs() < 1e-13, "{name}: area {} vs Qhull {s}", h.area);
            assert_eq!(h.triangles.len(), nt, "{name}");
            assert_is_hull(&p, &h);
        }
    }

    #[test]
    fn degenerate_input_is_an_error() {
        let flat: Vec<[f64; 3]> = (0..20).map(|i| [i as f64, (i * i) as f64, 0.0]).collect();
        assert!(convex_hull(&flat).unwrap_err().to_string().contains("coplanar"));
        assert!(convex_hull(&flat[..3]).is_err());
        let line: Vec<[f64; 3]> = (0..20).map(|i| [i as f64, 2.0 * i as f64, -(i as f64)]).collect();
        assert!(convex_hull(&line).unwrap_err().to_string().contains("collinear"));
        assert!(convex_hull(&[[1.0, 2.0, 3.0]; 9]).unwrap_err().to_string().contains("equal"));
        let mut nan = flat.clone();
        nan[3][1] = f64::NAN;
        assert!(convex_hull(&nan).unwrap_err().to_string().contains("point 3"));
    }
}
