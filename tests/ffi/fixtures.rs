//! Meshes for the oracle tests: geodesic spheres and manufactured superquadric meshes (the
//! geodesic sphere's directions pushed out to the analytic radius, `common::corpus::radial_mesh`),
//! with coordinates rounded to `f32` so that every reader (OpenMesh's parses into floats, MeshLab's too) sees exactly the
//! numbers we hold; written as OBJ.

use crate::common::corpus::radial_mesh;
use shgrain::sh::analytic::Shape;
use shgrain::Mesh;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A named closed, outward, genus-0 test mesh and, where known, its analytic shape.
pub struct Case {
    /// File stem.
    pub name: String,
    /// The mesh.
    pub mesh: Mesh,
    /// The analytic shape whose surface the vertices lie on.
    pub shape: Shape,
}

/// The oracle corpus: icospheres (three radii, coarse to fine) and superquadrics (an
/// ellipsoid, a flat rounded box, a pinched one, a smooth cube).
pub fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for (n, r) in [(1usize, 1.0), (4, 0.37), (16, 2.5)] {
        v.push(Case { name: format!("icosphere-n{n}-r{r}"), mesh: radial_mesh(Shape::Sphere { r }, n), shape: Shape::Sphere { r } });
    }
    let sq = [
        ("ellipsoid", Shape::Superquadric { a: 1.5, re: 1.25, rf: 1.6, e1: 1.0, e2: 1.0 }),
        ("superquadric-box", Shape::Superquadric { a: 1.0, re: 1.3, rf: 1.4, e1: 0.5, e2: 0.6 }),
        ("superquadric-pinched", Shape::Superquadric { a: 2.0, re: 1.0, rf: 1.2, e1: 1.8, e2: 1.4 }),
        ("smooth-cube", Shape::SmoothCube { eps: 0.4 }),
    ];
    for (name, s) in sq {
        v.push(Case { name: format!("{name}-n20"), mesh: radial_mesh(s, 20), shape: s });
    }
    v
}

/// Writes `m` as Wavefront OBJ, which OpenMesh, MeshLab and shgrain all read (shortest
/// round-trip decimals, so the `f32` values parse back exactly in every reader).
pub fn write_obj(dir: &Path, name: &str, m: &Mesh) -> PathBuf {
    let p = dir.join(format!("{name}.obj"));
    let mut w = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    for q in &m.positions {
        writeln!(w, "v {:?} {:?} {:?}", q[0], q[1], q[2]).unwrap();
    }
    for t in &m.triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    w.flush().unwrap();
    p
}

/// Relative difference `|a − b| / |b|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
