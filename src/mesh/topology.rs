//! Mesh topology: edges and their faces, boundary and non-manifold edges, degenerate faces,
//! connected components, orientation consistency, signed volume and containment.
//!
//! Definitions used throughout shgrain (thesis 2.1: a consistent triangulation has triangles
//! of three distinct segments, and every segment is shared by exactly two triangles):
//! * an **edge** is an unordered pair of distinct vertices used by at least one triangle
//!   side; a side whose two ends are the same vertex (a triangle with a repeated index) is
//!   not an edge;
//! * a **boundary edge** has one incident triangle side, a **manifold edge** two, a
//!   **non-manifold edge** more than two (counted with multiplicity: a triangle `[a, b, a]`
//!   uses the edge `{a, b}` twice);
//! * a **degenerate face** has a repeated index or zero area, where zero means
//!   `|(b−a)×(c−a)| ≤ rel·max(|b−a|², |c−a|², |c−b|²)` (`rel = 0` asks for exactly zero);
//! * two faces are **edge-connected** when they share an edge; **components** are the classes
//!   of that relation (two bodies touching at one vertex stay two components);
//!   **vertex components** also join faces that share only a vertex;
//! * a component is **consistently oriented** when every manifold edge is traversed in
//!   opposite directions by its two faces;
//! * a component is **closed** when it has neither boundary nor non-manifold edges, and then
//!   its signed volume (divergence theorem) is positive iff it is **outward** (triangles
//!   counter-clockwise seen from outside).
//!
//! Everything is in memory and O(#V + #F) (counting sort of the edges by their smaller
//! vertex; union–find for components), except [`winding_number`] which is O(#F) per point.

use super::Mesh;
use crate::error::{Error, Result};

/// One undirected edge `{v[0] < v[1]}` and its incident triangle sides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    /// The two vertices, smaller first.
    pub v: [u32; 2],
    /// Start of this edge's sides in [`EdgeTable::sides`].
    pub first: u32,
    /// Number of incident triangle sides (1 boundary, 2 manifold, > 2 non-manifold).
    pub count: u32,
}

/// A triangle side: the face it belongs to, and whether it runs from `v[0]` to `v[1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Side {
    /// Face index.
    pub face: u32,
    /// `true` when the face traverses the edge from its smaller to its larger vertex.
    pub forward: bool,
}

/// All edges of (a subset of the faces of) a mesh.
#[derive(Debug, Clone, Default)]
pub struct EdgeTable {
    /// Unique edges, sorted by `(v[0], v[1])`.
    pub edges: Vec<Edge>,
    /// Triangle sides grouped by edge (see [`Edge::first`]).
    pub sides: Vec<Side>,
}

impl EdgeTable {
    /// The edges of the faces `f` of `mesh` with `keep(f)` true.
    ///
    /// # Performance
    /// O(#V + #F): a counting sort by smaller vertex, then a small sort per vertex.
    pub fn new(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> EdgeTable {
        let nv = mesh.positions.len();
        let mut start = vec![0u32; nv + 1];
        let mut kept = Vec::with_capacity(mesh.triangles.len());
        for (f, t) in mesh.triangles.iter().enumerate() {
            if !keep(f) {
                continue;
            }
            kept.push(f as u32);
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a != b {
                    start[a.min(b) as usize + 1] += 1;
                }
            }
        }
        for i in 0..nv {
            start[i + 1] += start[i];
        }
        let total = start[nv] as usize;
        // (other vertex, face, forward) bucketed by the smaller vertex
        let mut fill = start.clone();
        let mut raw = vec![(0u32, Side { face: 0, forward: false }); total];
        for &f in &kept {
            let t = mesh.triangles[f as usize];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a == b {
                    continue;
                }
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                let slot = &mut fill[lo as usize];
                raw[*slot as usize] = (hi, Side { face: f, forward: a < b });
                *slot += 1;
            }
        }
        let mut edges = Vec::with_capacity(total / 2 + 1);
        let mut sides = Vec::with_capacity(total);
        for lo in 0..nv {
            let bucket = &mut raw[start[lo] as usize..start[lo + 1] as usize];
            bucket.sort_unstable_by_key(|&(hi, _)| hi);
            let mut i = 0;
            while i < bucket.len() {
                let hi = bucket[i].0;
                let first = sides.len() as u32;
                while i < bucket.len() && bucket[i].0 == hi {
                    sides.push(bucket[i].1);
                    i += 1;
                }
                edges.push(Edge { v: [lo as u32, hi], first, count: sides.len() as u32 - first });
            }
        }
        EdgeTable { edges, sides }
    }

    /// The sides of edge `e`.
    pub fn sides_of(&self, e: &Edge) -> &[Side] {
        &self.sides[e.first as usize..(e.first + e.count) as usize]
    }

    /// Number of boundary edges (one incident side).
    pub fn n_boundary(&self) -> usize {
        self.edges.iter().filter(|e| e.count == 1).count()
    }

    /// Number of non-manifold edges (more than two incident sides).
    pub fn n_non_manifold(&self) -> usize {
        self.edges.iter().filter(|e| e.count > 2).count()
    }

    /// Number of manifold edges whose two faces traverse them in the same direction
    /// (orientation flips).
    pub fn n_inconsistent(&self) -> usize {
        self.edges
            .iter()
            .filter(|e| {
                e.count == 2 && {
                    let s = self.sides_of(e);
                    s[0].forward == s[1].forward
                }
            })
            .count()
    }
}

/// Whether each face is degenerate: a repeated index, or an area not above
/// `rel · (longest side)²` (see the module docs; `rel = 0` means exactly zero).
pub fn degenerate_faces(mesh: &Mesh, rel: f64) -> Vec<bool> {
    (0..mesh.triangles.len())
        .map(|f| {
            let t = mesh.triangles[f];
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return true;
            }
            let [a, b, c] = mesh.corners(f);
            let u = sub(b, a);
            let v = sub(c, a);
            let w = sub(c, b);
            let n = cross(u, v);
            let area2 = dot(n, n).sqrt();
            let l2 = dot(u, u).max(dot(v, v)).max(dot(w, w));
            area2 <= rel * l2
        })
        .collect()
}

/// Union–find with path halving and union by size.
#[derive(Debug, Clone)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind { parent: (0..n as u32).collect(), size: vec![1; n] }
    }
    /// The representative of `x`.
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = self.parent[x as usize];
        }
        x
    }
    /// Joins the classes of `a` and `b`.
    pub fn union(&mut self, a: u32, b: u32) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
    }
}

/// Edge-connected components of the faces with `keep(f)` (sides of other faces in `table`
/// are ignored): `labels[f]` is the component number (`u32::MAX` for faces not kept),
/// numbered in order of each component's first face; returns `(labels, number of components)`.
pub fn edge_components(mesh: &Mesh, table: &EdgeTable, keep: impl Fn(usize) -> bool) -> (Vec<u32>, usize) {
    let nf = mesh.triangles.len();
    let mut uf = UnionFind::new(nf);
    for e in &table.edges {
        let mut prev = u32::MAX;
        for s in table.sides_of(e) {
            if keep(s.face as usize) {
                if prev != u32::MAX {
                    uf.union(prev, s.face);
                }
                prev = s.face;
            }
        }
    }
    label(nf, |f| uf.find(f as u32), keep)
}

/// Vertex-connected components of the faces with `keep(f)` (faces sharing a vertex are
/// joined), labelled as in [`edge_components`].
pub fn vertex_components(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> (Vec<u32>, usize) {
    let mut uf = UnionFind::new(mesh.positions.len());
    for (f, t) in mesh.triangles.iter().enumerate() {
        if keep(f) {
            uf.union(t[0], t[1]);
            uf.union(t[1], t[2]);
        }
    }
    label(mesh.triangles.len(), |f| uf.find(mesh.triangles[f][0]), keep)
}

/// Dense labels, in order of first face, from a representative function.
pub(crate) fn label(nf: usize, mut root: impl FnMut(usize) -> u32, keep: impl Fn(usize) -> bool) -> (Vec<u32>, usize) {
    let mut map: Vec<u32> = Vec::new(); // root -> label, grown on demand
    let mut labels = vec![u32::MAX; nf];
    let mut n = 0u32;
    for (f, l) in labels.iter_mut().enumerate() {
        if keep(f) {
            let r = root(f) as usize;
            if r >= map.len() {
                map.resize(r + 1, u32::MAX);
            }
            if map[r] == u32::MAX {
                map[r] = n;
                n += 1;
            }
            *l = map[r];
        }
    }
    (labels, n as usize)
}

/// What one component is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentInfo {
    /// Its faces, ascending.
    pub faces: Vec<u32>,
    /// Boundary edges (one incident side).
    pub boundary_edges: usize,
    /// Non-manifold edges (more than two incident sides).
    pub non_manifold_edges: usize,
    /// Manifold edges traversed in the same direction by both faces.
    pub inconsistent_edges: usize,
    /// Signed volume (divergence theorem; meaningful when closed), length³.
    pub signed_volume: f64,
    /// Surface area, length².
    pub area: f64,
}

impl ComponentInfo {
    /// No boundary and no non-manifold edge.
    pub fn closed(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0
    }
    /// Every manifold edge traversed in opposite directions.
    pub fn consistent(&self) -> bool {
        self.inconsistent_edges == 0
    }
    /// Closed, consistently oriented and of positive signed volume: the triangles are
    /// counter-clockwise seen from outside.
    pub fn outward(&self) -> bool {
        self.closed() && self.consistent() && self.signed_volume > 0.0
    }
}

/// Per-component facts for the labelling of [`edge_components`]; `table` may hold sides of
/// unlabelled faces too (they are not counted: an edge's kind is decided by its sides on
/// labelled faces).
pub fn component_info(mesh: &Mesh, table: &EdgeTable, labels: &[u32], n: usize) -> Vec<ComponentInfo> {
    let mut out: Vec<ComponentInfo> = (0..n)
        .map(|_| ComponentInfo {
            faces: Vec::new(),
            boundary_edges: 0,
            non_manifold_edges: 0,
            inconsistent_edges: 0,
            signed_volume: 0.0,
            area: 0.0,
        })
        .collect();
    let o = reference_point(mesh);
    for (f, &l) in labels.iter().enumerate() {
        if l == u32::MAX {
            continue;
        }
        let c = &mut out[l as usize];
        c.faces.push(f as u32);
        let [a, b, d] = mesh.corners(f);
        let (a, b, d) = (sub(a, o), sub(b, o), sub(d, o));
        let n = cross(sub(b, a), sub(d, a));
        c.signed_volume += dot(a, cross(b, d)) / 6.0;
        c.area += 0.5 * dot(n, n).sqrt();
    }
    for e in &table.edges {
        let mut kept = [Side { face: 0, forward: false }; 2];
        let mut count = 0usize;
        let mut l = u32::MAX;
        for s in table.sides_of(e) {
            let ls = labels[s.face as usize];
            if ls != u32::MAX {
                if count < 2 {
                    kept[count] = *s;
                }
                count += 1;
                l = ls;
            }
        }
        if count == 0 {
            continue;
        }
        let c = &mut out[l as usize];
        match count {
            1 => c.boundary_edges += 1,
            2 => {
                if kept[0].forward == kept[1].forward {
                    c.inconsistent_edges += 1
                }
            }
            _ => c.non_manifold_edges += 1,
        }
    }
    out
}

/// The centre of the bounding box, used as the origin of the signed-volume sums (keeps the
/// numbers small so that rounding does not swamp small bodies far from the origin).
pub fn reference_point(mesh: &Mesh) -> [f64; 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &mesh.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if mesh.positions.is_empty() {
        return [0.0; 3];
    }
    [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])]
}

/// The generalised winding number of the surface made of `faces` of `mesh` about `p`: the
/// sum of the signed solid angles of the triangles (Van Oosterom–Strackee formula) over 4π.
/// For a closed outward surface it is 1 inside, 0 outside (−1 inside an inside-out one),
/// and it degrades gracefully for open surfaces.
///
/// # Performance
/// O(#faces) per point.
pub fn winding_number(mesh: &Mesh, faces: &[u32], p: [f64; 3]) -> f64 {
    let mut sum = 0.0;
    for &f in faces {
        let [a, b, c] = mesh.corners(f as usize);
        let (a, b, c) = (sub(a, p), sub(b, p), sub(c, p));
        let (la, lb, lc) = (dot(a, a).sqrt(), dot(b, b).sqrt(), dot(c, c).sqrt());
        let num = dot(a, cross(b, c));
        let den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
        sum += 2.0 * num.atan2(den);
    }
    sum / (4.0 * std::f64::consts::PI)
}

pub(crate) use super::mass::{cross, dot, sub};

/// Checks that every edge of `mesh` is shared by exactly two triangles with opposite
/// orientation (closed, oriented, edge-manifold; the definitions of this module): the one definition of
/// a closed mesh that clumps and descriptors share.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;
    use crate::testing::tetrahedron as tetra;

    #[test]
    fn closed_tetrahedron() {
        let m = tetra();
        let t = EdgeTable::new(&m, |_| true);
        assert_eq!(t.edges.len(), 6);
        assert_eq!((t.n_boundary(), t.n_non_manifold(), t.n_inconsistent()), (0, 0, 0));
        let (l, n) = edge_components(&m, &t, |_| true);
        assert_eq!(n, 1);
        let info = component_info(&m, &t, &l, n);
        assert!(info[0].closed() && info[0].consistent() && info[0].outward());
        assert!((info[0].signed_volume - 1.0 / 6.0).abs() < 1e-15);
        assert!((winding_number(&m, &info[0].faces, [0.1, 0.1, 0.1]) - 1.0).abs() < 1e-12);
        assert!(winding_number(&m, &info[0].faces, [2.0, 0.1, 0.1]).abs() < 1e-12);
    }

    #[test]
    fn open_flipped_nonmanifold_and_degenerate() {
        let mut m = tetra();
        m.triangles.pop(); // a hole: 3 boundary edges
        let t = EdgeTable::new(&m, |_| true);
        assert_eq!(t.n_boundary(), 3);
        m.triangles.push([1, 3, 2]); // closed again but this face flipped: its 3 edges inconsistent
        let t = EdgeTable::new(&m, |_| true);
        assert_eq!((t.n_boundary(), t.n_inconsistent()), (0, 3));
        m.triangles.push([0, 1, 0]); // repeated index: uses {0,1} twice, (0,0) is no edge
        m.positions.push([0.5, 0.5, 0.5]);
        m.positions.push([1.0, 1.0, 1.0]);
        m.triangles.push([4, 4, 5]); // another degenerate one, separate
        let t = EdgeTable::new(&m, |_| true);
        assert_eq!(t.n_non_manifold(), 1);
        assert_eq!(t.edges.len(), 7);
        assert_eq!(degenerate_faces(&m, 0.0), vec![false, false, false, false, true, true]);
        let (_, n) = vertex_components(&m, |_| true);
        assert_eq!(n, 2);
    }

    #[test]
    fn zero_area_without_repeated_index() {
        let m =
            Mesh { positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]], triangles: vec![[0, 1, 2], [0, 1, 3]] };
        assert_eq!(degenerate_faces(&m, 0.0), vec![true, false]);
    }

    #[test]
    fn two_spheres_are_two_components_with_their_volumes() {
        let mut a = geodesic_sphere(6);
        let b0 = geodesic_sphere(4);
        let off = a.positions.len() as u32;
        a.positions.extend(b0.positions.iter().map(|p| [0.5 * p[0] + 5.0, 0.5 * p[1], 0.5 * p[2]]));
        a.triangles.extend(b0.triangles.iter().map(|t| [t[0] + off, t[2] + off, t[1] + off])); // inside-out
        let t = EdgeTable::new(&a, |_| true);
        let (l, n) = edge_components(&a, &t, |_| true);
        assert_eq!(n, 2);
        let info = component_info(&a, &t, &l, n);
        let vol_a: f64 = crate::mesh::mass::mass_properties(&geodesic_sphere(6)).volume;
        assert!((info[0].signed_volume - vol_a).abs() < 1e-12 * vol_a);
        assert!(info[0].outward() && !info[1].outward(), "the second sphere is inside-out");
        let vol_b = crate::mesh::mass::mass_properties(&b0).volume * 0.125;
        assert!((info[1].signed_volume + vol_b).abs() < 1e-12 * vol_b);
        assert_eq!(info[0].faces.len(), 20 * 36);
    }
}
