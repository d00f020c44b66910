//! The integration tests' mesh corpus (libigl's `all_meshes()` idea), built on the public
//! API: typed builders grouped by the property a test relies on, and [`all_meshes`], every
//! fixture with its property, which `io::every_corpus_mesh_round_trips_every_format_and_triages`
//! runs through every writer, reader and triage. The unit tests' corpus is `src/testing.rs`.
//!
//! Every mesh here has coordinates exactly representable in `f32` and vertices numbered in
//! order of first use by the triangles (as every reader numbers them), so that each format
//! gives it back bit for bit.

use shgrain::mesh::sphere::geodesic_sphere;
use shgrain::mesh::weld::weld_indexed;
use shgrain::sh::analytic::Shape;
use shgrain::Mesh;

/// What a fixture is, as triage sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Property {
    /// One closed, outward, manifold, genus-0 body.
    ClosedGenus0,
    /// A closed body with every triangle turned inward.
    InsideOut,
    /// A closed body with a hole (boundary edges).
    Open,
    /// Two disjoint closed bodies of similar size (glued or mixed grains).
    MultiBody,
}

/// A named test mesh and its property.
pub struct Fixture {
    /// File stem.
    pub name: &'static str,
    /// What triage must find.
    pub property: Property,
    /// The mesh.
    pub mesh: Mesh,
}

/// `m` with its coordinates rounded to `f32` and its vertices renumbered in order of first use.
pub fn f32_exact(m: &Mesh) -> Mesh {
    let rounded = Mesh { positions: m.positions.iter().map(|p| p.map(|x| x as f32 as f64)).collect(), triangles: m.triangles.clone() };
    weld_indexed(&rounded)
}

/// `shape`'s surface sampled at the vertices of the geodesic sphere with `20 n²` faces
/// ([`Shape::mesh`]), coordinates rounded to `f32` (vertex order unchanged).
pub fn radial_mesh(shape: Shape, n: usize) -> Mesh {
    let mut m = shape.mesh(n).unwrap();
    for p in &mut m.positions {
        *p = p.map(|x| x as f32 as f64);
    }
    m
}

/// The geodesic unit sphere of resolution `n` scaled to semi-axes `a, b, c` along x, y, z.
pub fn ellipsoid(a: f64, b: f64, c: f64, n: usize) -> Mesh {
    let mut m = geodesic_sphere(n);
    for p in &mut m.positions {
        *p = [p[0] * a, p[1] * b, p[2] * c];
    }
    m
}

/// A closed outward grain (an ellipsoid-like icosphere of resolution 5, stretched and moved),
/// exact in every format.
pub fn f32_grain() -> Mesh {
    let mut m = geodesic_sphere(5);
    for p in &mut m.positions {
        *p = [(1.5 * p[0]) as f32 as f64, (0.7 * p[1] + 2.0) as f32 as f64, (p[2] - 0.25) as f32 as f64];
    }
    weld_indexed(&m)
}

/// The geodesic unit sphere of resolution `n` without its last `holes` triangles: open.
pub fn open_sphere(n: usize, holes: usize) -> Mesh {
    let mut m = geodesic_sphere(n);
    m.triangles.truncate(m.triangles.len() - holes);
    m
}

/// `m` with every triangle's orientation reversed.
pub fn inside_out(m: &Mesh) -> Mesh {
    Mesh { positions: m.positions.clone(), triangles: m.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect() }
}

/// Two geodesic spheres of resolution `n`: the unit one at the origin and one of radius
/// `scale` centred at `(3, 0, 0)`.
pub fn two_spheres(n: usize, scale: f64) -> Mesh {
    let one = geodesic_sphere(n);
    let nv = one.positions.len() as u32;
    let mut m = one.clone();
    m.positions.extend(one.positions.iter().map(|p| [scale * p[0] + 3.0, scale * p[1], scale * p[2]]));
    m.triangles.extend(one.triangles.iter().map(|t| t.map(|v| v + nv)));
    m
}

/// Every fixture, grouped by property, each exact in every format ([`f32_exact`]).
pub fn all_meshes() -> Vec<Fixture> {
    use Property::*;
    let f = |name, property, mesh: Mesh| Fixture { name, property, mesh: f32_exact(&mesh) };
    vec![
        f("grain", ClosedGenus0, f32_grain()),
        f("icosahedron", ClosedGenus0, geodesic_sphere(1)),
        f("ellipsoid", ClosedGenus0, ellipsoid(1.0, 1.5, 2.0, 10)),
        f("superquadric-box", ClosedGenus0, radial_mesh(Shape::Superquadric { a: 1.0, re: 1.3, rf: 1.4, e1: 0.5, e2: 0.6 }, 12)),
        f("smooth-cube", ClosedGenus0, radial_mesh(Shape::SmoothCube { eps: 0.4 }, 12)),
        f("inside-out-sphere", InsideOut, inside_out(&geodesic_sphere(6))),
        f("open-sphere", Open, open_sphere(6, 1)),
        f("two-spheres", MultiBody, two_spheres(4, 0.9)),
    ]
}
