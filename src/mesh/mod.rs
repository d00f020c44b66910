//! Triangle meshes: the one in-memory layout shared by every part of shgrain.
//!
//! A [`Mesh`] is `#V` vertex positions (`f64`, any length unit, kept as given) and `#F`
//! triangles, each three indices into the positions. Orientation: a triangle `[a, b, c]` has
//! the outward normal `(b − a) × (c − a)` on a correctly oriented closed surface (counter-
//! clockwise seen from outside). Across the C ABI the same data travels flat: positions
//! `double[3·nv]`, triangles `uint32_t[3·nf]`.

pub mod closest;
pub mod distance;
pub mod mass;
pub mod overlap;
pub mod selfintersect;
pub mod sphere;
pub mod topology;
pub mod triage;
pub mod weld;

use crate::error::{Error, Result};

/// A triangle mesh: vertex positions and triangles (indices into the positions).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions, `#V × 3`.
    pub positions: Vec<[f64; 3]>,
    /// Triangles, `#F × 3` indices into `positions`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// A mesh from positions and triangles, checking that every index is in range and every
    /// coordinate finite.
    ///
    /// # Errors
    /// [`Error::Mesh`] naming the first bad vertex or triangle.
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self> {
        let m = Mesh { positions, triangles };
        m.validate()?;
        Ok(m)
    }

    /// A mesh from the flat layout: positions `[x0,y0,z0,x1,…]` and triangles `[a0,b0,c0,…]`.
    ///
    /// # Errors
    /// [`Error::Mesh`] when a length is not a multiple of 3, or as [`Mesh::new`].
    pub fn from_flat(positions: &[f64], triangles: &[u32]) -> Result<Self> {
        if !positions.len().is_multiple_of(3) || !triangles.len().is_multiple_of(3) {
            return Err(Error::Mesh(format!(
                "flat arrays must have lengths divisible by 3 (positions {}, triangles {})",
                positions.len(),
                triangles.len()
            )));
        }
        let p = positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let t = triangles.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Mesh::new(p, t)
    }

    /// Positions as one flat slice `[x0,y0,z0,x1,…]` (no copy).
    pub fn positions_flat(&self) -> &[f64] {
        self.positions.as_flattened()
    }

    /// Triangles as one flat slice `[a0,b0,c0,…]` (no copy).
    pub fn triangles_flat(&self) -> &[u32] {
        self.triangles.as_flattened()
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `f`.
    #[inline]
    pub fn corners(&self, f: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[f];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Checks indices and coordinates.
    ///
    /// # Errors
    /// [`Error::Mesh`] naming the first vertex with a NaN/infinite coordinate or the first
    /// triangle with an out-of-range index; also an empty mesh.
    pub fn validate(&self) -> Result<()> {
        if self.triangles.is_empty() {
            return Err(Error::Mesh("mesh has no triangles".into()));
        }
        if let Some((i, p)) = self.positions.iter().enumerate().find(|(_, p)| !p.iter().all(|x| x.is_finite())) {
            return Err(Error::Mesh(format!("vertex {i} has a non-finite coordinate {p:?}")));
        }
        let n = self.positions.len() as u64;
        if let Some((i, t)) = self.triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&v| v as u64 >= n)) {
            return Err(Error::Mesh(format!("triangle {i} {t:?} indexes past the {n} vertices")));
        }
        Ok(())
    }

    /// Reverses the orientation of every triangle (turns an inside-out mesh outward).
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }

    /// Applies `p ↦ R·p + t` to every vertex (`r` row-major). A reflection (`det R < 0`)
    /// also flips the triangles so that the mesh stays outward.
    pub fn transform(&mut self, r: &[[f64; 3]; 3], t: [f64; 3]) {
        for p in &mut self.positions {
            let q = *p;
            for i in 0..3 {
                p[i] = r[i][0] * q[0] + r[i][1] * q[1] + r[i][2] * q[2] + t[i];
            }
        }
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        if det < 0.0 {
            self.flip();
        }
    }
}
