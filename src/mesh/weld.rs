//! Exact welding: vertices whose coordinates are bit-identical become one vertex.
//!
//! Formats such as STL store every triangle with its own three corners ("triangle soup"), so
//! the same point appears once per incident triangle. Welding merges corners whose three
//! coordinates are *exactly* equal (no tolerance: two points a rounding error apart stay
//! two vertices, so welding never changes the geometry). `-0.0` and `+0.0` compare equal and
//! are welded (stored as `+0.0`); NaN coordinates are never welded (the readers reject them
//! first). New vertices are numbered in order of first appearance, so welding is
//! deterministic and an already-welded mesh in first-appearance order comes back unchanged.
//!
//! # Performance
//! One pass with an open-addressing hash table keyed on the coordinates' bit patterns (a
//! multiply–xor hash, no SipHash), O(#corners) expected time; about 1–2 ms for 80k triangles
//! (see `docs/io.md` and `benches/mesh_io.rs`).

use super::Mesh;

/// A fast, non-cryptographic hash of a 96- or 192-bit key (multiply–xor–rotate, in the style
/// of FxHash/wyhash mixing). Only used for in-memory tables; never exposed.
#[inline(always)]
fn mix(words: &[u64]) -> u64 {
    const K: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut h: u64 = 0;
    for &w in words {
        h = (h.rotate_left(5) ^ w).wrapping_mul(K);
    }
    // final avalanche so that the low bits used as the bucket index depend on every input bit
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^ (h >> 32)
}

/// An open-addressing table from keys of `N` machine words to dense vertex numbers.
struct Table<const N: usize> {
    keys: Vec<[u64; N]>,
    slots: Vec<u32>, // u32::MAX = empty, else index into `keys`
    mask: usize,
}

impl<const N: usize> Table<N> {
    fn with_capacity(n: usize) -> Self {
        let cap = (n.max(4) * 2).next_power_of_two();
        Table { keys: Vec::with_capacity(n), slots: vec![u32::MAX; cap], mask: cap - 1 }
    }

    /// The vertex number of `key`, inserting it when new.
    #[inline(always)]
    fn index(&mut self, key: [u64; N]) -> u32 {
        let mut i = mix(&key) as usize & self.mask;
        loop {
            let s = self.slots[i];
            if s == u32::MAX {
                let id = self.keys.len() as u32;
                self.keys.push(key);
                self.slots[i] = id;
                if self.keys.len() * 2 > self.slots.len() {
                    self.grow();
                }
                return id;
            }
            if self.keys[s as usize] == key {
                return s;
            }
            i = (i + 1) & self.mask;
        }
    }

    fn grow(&mut self) {
        let cap = self.slots.len() * 2;
        self.slots = vec![u32::MAX; cap];
        self.mask = cap - 1;
        for (id, k) in self.keys.iter().enumerate() {
            let mut i = mix(k) as usize & self.mask;
            while self.slots[i] != u32::MAX {
                i = (i + 1) & self.mask;
            }
            self.slots[i] = id as u32;
        }
    }
}

/// Bit pattern of an `f32` with `-0.0` mapped to `+0.0`.
#[inline(always)]
fn bits32(x: f32) -> u32 {
    if x == 0.0 {
        0
    } else {
        x.to_bits()
    }
}

/// Bit pattern of an `f64` with `-0.0` mapped to `+0.0`.
#[inline(always)]
fn bits64(x: f64) -> u64 {
    if x == 0.0 {
        0
    } else {
        x.to_bits()
    }
}

/// Welds a triangle soup (three corners per triangle, `f32` as in STL) exactly into an
/// indexed [`Mesh`]: one vertex per distinct bit pattern, numbered in order of first
/// appearance; triangle `f` of the soup is triangle `f` of the mesh (nothing is dropped, not
/// even degenerate triangles: triage decides about those).
///
/// # Performance
/// O(#F) expected; see the module docs.
pub fn weld_exact(soup: &[[[f32; 3]; 3]]) -> Mesh {
    let mut table = Table::<2>::with_capacity(soup.len() / 2 + 8);
    let mut triangles = Vec::with_capacity(soup.len());
    for tri in soup {
        let mut t = [0u32; 3];
        for (k, p) in tri.iter().enumerate() {
            let key = [(bits32(p[0]) as u64) << 32 | bits32(p[1]) as u64, bits32(p[2]) as u64];
            t[k] = table.index(key);
        }
        triangles.push(t);
    }
    let positions = table
        .keys
        .iter()
        .map(|k| {
            [
                f32::from_bits((k[0] >> 32) as u32) as f64,
                f32::from_bits(k[0] as u32) as f64,
                f32::from_bits(k[1] as u32) as f64,
            ]
        })
        .collect();
    Mesh { positions, triangles }
}

/// Welds an indexed mesh exactly: vertices with bit-identical `f64` coordinates become one
/// (numbered in order of first use by the triangles); vertices no triangle uses are dropped.
/// Triangle `f` of the input is triangle `f` of the output. Indices must be in range (as
/// [`Mesh::validate`] checks).
///
/// # Performance
/// O(#V + #F) expected.
pub fn weld_indexed(mesh: &Mesh) -> Mesh {
    let mut table = Table::<3>::with_capacity(mesh.positions.len() + 8);
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    for t in &mesh.triangles {
        let mut o = [0u32; 3];
        for k in 0..3 {
            let v = t[k] as usize;
            if remap[v] == u32::MAX {
                let p = mesh.positions[v];
                remap[v] = table.index([bits64(p[0]), bits64(p[1]), bits64(p[2])]);
            }
            o[k] = remap[v];
        }
        triangles.push(o);
    }
    let positions =
        table.keys.iter().map(|k| [f64::from_bits(k[0]), f64::from_bits(k[1]), f64::from_bits(k[2])]).collect();
    Mesh { positions, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soup_of_a_tetrahedron_welds_to_four_vertices() {
        let p = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let faces = [[0usize, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let soup: Vec<[[f32; 3]; 3]> = faces.iter().map(|f| [p[f[0]], p[f[1]], p[f[2]]]).collect();
        let m = weld_exact(&soup);
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [2, 1, 3]]);
        assert_eq!(m.positions[1], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn welding_is_exact_not_approximate() {
        let a = 1.0f32;
        let b = f32::from_bits(a.to_bits() + 1); // one ulp apart: must stay two vertices
        let soup = vec![[[a, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [[b, 0.0, 0.0], [0.0, 1.0, 0.0], [-0.0, 0.0, 1.0]]];
        let m = weld_exact(&soup);
        assert_eq!(m.positions.len(), 4, "{:?}", m.positions);
        assert_eq!(m.triangles[1], [3, 1, 2], "-0.0 welds with +0.0, the 1-ulp neighbour does not");
    }

    #[test]
    fn many_vertices_force_table_growth() {
        // a 300 x 300 grid of quads, soup with every corner repeated: (n+1)^2 distinct vertices
        let n = 300;
        let mut soup = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let q = |di: usize, dj: usize| [(i + di) as f32 * 0.1, (j + dj) as f32 * 0.1, 0.5f32];
                soup.push([q(0, 0), q(1, 0), q(1, 1)]);
                soup.push([q(0, 0), q(1, 1), q(0, 1)]);
            }
        }
        let m = weld_exact(&soup);
        assert_eq!(m.positions.len(), (n + 1) * (n + 1));
        for (f, t) in m.triangles.iter().enumerate() {
            for k in 0..3 {
                let p = soup[f][k];
                assert_eq!(m.positions[t[k] as usize], [p[0] as f64, p[1] as f64, p[2] as f64]);
            }
        }
        let again = weld_indexed(&m);
        assert_eq!(again, m, "welding a welded mesh changes nothing");
    }

    #[test]
    fn indexed_duplicates_merge_and_unused_drop() {
        let m = Mesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [9.0, 9.0, 9.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
            triangles: vec![[0, 1, 3], [0, 3, 4]],
        };
        let w = weld_indexed(&m);
        assert_eq!(w.positions, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(w.triangles, vec![[0, 1, 2], [0, 2, 1]]);
    }
}
