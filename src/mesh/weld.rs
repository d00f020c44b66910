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

/// A key of the welding table: coordinates as bit patterns.
trait Key: Copy + Eq {
    /// A fast, non-cryptographic hash (multiply–xor, in the style of FxHash/wyhash mixing),
    /// only used for in-memory tables.
    fn hash(&self) -> u64;
}

#[inline(always)]
fn finish(mut h: u64) -> u64 {
    // avalanche so that the low bits used as the bucket index depend on every input bit
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^ (h >> 32)
}

const K: u64 = 0x9E37_79B9_7F4A_7C15;

impl Key for [u32; 3] {
    #[inline(always)]
    fn hash(&self) -> u64 {
        let a = ((self[0] as u64) << 32 | self[1] as u64).wrapping_mul(K);
        finish((a.rotate_left(23) ^ self[2] as u64).wrapping_mul(K))
    }
}

impl Key for [u64; 3] {
    #[inline(always)]
    fn hash(&self) -> u64 {
        let a = self[0].wrapping_mul(K);
        let b = (a.rotate_left(23) ^ self[1]).wrapping_mul(K);
        finish((b.rotate_left(23) ^ self[2]).wrapping_mul(K))
    }
}

/// An open-addressing (linear probing) table from keys to dense vertex numbers; each slot
/// holds its key inline, so a lookup touches one cache line.
struct Table<T: Key> {
    slots: Vec<(T, u32)>, // id u32::MAX = empty
    keys: Vec<T>,         // keys in order of first appearance
    mask: usize,
}

impl<T: Key + Default> Table<T> {
    fn with_capacity(n: usize) -> Self {
        let cap = ((n.max(4) * 8) / 5).next_power_of_two();
        Table { slots: vec![(T::default(), u32::MAX); cap], keys: Vec::with_capacity(n), mask: cap - 1 }
    }

    /// Asks the CPU to fetch the slot of hash `h` into cache (a hint; no effect on results).
    #[inline(always)]
    fn prefetch(&self, h: u64) {
        #[cfg(target_arch = "x86_64")]
        {
            let p = self.slots.as_ptr().wrapping_add(h as usize & self.mask);
            // SAFETY: a prefetch is only a hint; it never faults, whatever the address, and
            // `p` points into `self.slots` anyway.
            unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8) };
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = h;
    }

    /// The vertex number of `key`, inserting it when new.
    #[inline(always)]
    fn index(&mut self, key: T) -> u32 {
        let h = key.hash();
        self.index_hashed(key, h)
    }

    /// [`Table::index`] with the hash of `key` already computed.
    #[inline(always)]
    fn index_hashed(&mut self, key: T, h: u64) -> u32 {
        let mut i = h as usize & self.mask;
        loop {
            let (k, id) = self.slots[i];
            if id == u32::MAX {
                let id = self.keys.len() as u32;
                self.keys.push(key);
                self.slots[i] = (key, id);
                if self.keys.len() * 10 > self.slots.len() * 7 {
                    self.grow();
                }
                return id;
            }
            if k == key {
                return id;
            }
            i = (i + 1) & self.mask;
        }
    }

    fn grow(&mut self) {
        let cap = self.slots.len() * 2;
        self.slots = vec![(T::default(), u32::MAX); cap];
        self.mask = cap - 1;
        for (id, k) in self.keys.iter().enumerate() {
            let mut i = k.hash() as usize & self.mask;
            while self.slots[i].1 != u32::MAX {
                i = (i + 1) & self.mask;
            }
            self.slots[i] = (*k, id as u32);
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
    // a closed triangle mesh has about half as many vertices as triangles
    let mut table = Table::<[u32; 3]>::with_capacity(soup.len() / 2 + 8);
    let key = |p: &[f32; 3]| [bits32(p[0]), bits32(p[1]), bits32(p[2])];
    let corners = soup.as_flattened();
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(soup.len());
    let mut t = [0u32; 3];
    // the table does not fit the cache: look ahead and prefetch the slot of the corner
    // `AHEAD` places on, so that the misses overlap instead of queueing
    const AHEAD: usize = 16;
    let mut hashes = [0u64; AHEAD];
    for (j, p) in corners.iter().take(AHEAD).enumerate() {
        hashes[j] = key(p).hash();
        table.prefetch(hashes[j]);
    }
    for (j, p) in corners.iter().enumerate() {
        let h = hashes[j % AHEAD];
        if let Some(q) = corners.get(j + AHEAD) {
            let hq = key(q).hash();
            table.prefetch(hq);
            hashes[j % AHEAD] = hq;
        }
        t[j % 3] = table.index_hashed(key(p), h);
        if j % 3 == 2 {
            triangles.push(t);
        }
    }
    let positions =
        table.keys.iter().map(|k| [f32::from_bits(k[0]) as f64, f32::from_bits(k[1]) as f64, f32::from_bits(k[2]) as f64]).collect();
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
    let mut table = Table::<[u64; 3]>::with_capacity(mesh.positions.len() + 8);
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
    let positions = table.keys.iter().map(|k| [f64::from_bits(k[0]), f64::from_bits(k[1]), f64::from_bits(k[2])]).collect();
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

    proptest::proptest! {
        /// Against a BTreeSet of bit patterns (an independent exact set): as many vertices as
        /// distinct corners, every corner mapped to its own position, first-appearance order.
        #[test]
        fn weld_matches_a_set_of_bit_patterns(picks in proptest::collection::vec((0usize..40, 0usize..40, 0usize..40), 1..200)) {
            let pool: Vec<[f32; 3]> = (0..40).map(|i| [(i % 7) as f32 * 0.5, (i / 7) as f32 - 2.0, if i % 5 == 0 { -0.0 } else { i as f32 }]).collect();
            let soup: Vec<[[f32; 3]; 3]> = picks.iter().map(|&(a, b, c)| [pool[a], pool[b], pool[c]]).collect();
            let m = weld_exact(&soup);
            let mut seen = std::collections::BTreeSet::new();
            let mut order = Vec::new();
            for p in soup.iter().flatten() {
                let k = p.map(|x| if x == 0.0 { 0u32 } else { x.to_bits() });
                if seen.insert(k) {
                    order.push(k);
                }
            }
            proptest::prop_assert_eq!(m.positions.len(), order.len());
            for (v, k) in m.positions.iter().zip(&order) {
                proptest::prop_assert_eq!(v.map(|x| (x as f32).to_bits()), *k);
            }
            for (f, t) in m.triangles.iter().enumerate() {
                for c in 0..3 {
                    proptest::prop_assert_eq!(m.positions[t[c] as usize], soup[f][c].map(|x| if x == 0.0 { 0.0 } else { x as f64 }));
                }
            }
        }
    }
}
