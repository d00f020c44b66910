//! The unit tests' mesh corpus (libigl's `all_meshes()` idea): typed builders grouped by the
//! property a test relies on, and [`all_meshes`], every fixture with its property, which the
//! triage test below runs end to end. Test-only (`#[cfg(test)]`); the integration tests have
//! their own corpus in `tests/common/corpus.rs`, built on the public API.
//!
//! Conventions: counter-clockwise triangles seen from outside (outward) unless the name says
//! otherwise; lengths in the mesh's units.

use crate::mesh::sphere::geodesic_sphere;
use crate::mesh::Mesh;

/// What a fixture is, as triage sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Property {
    /// One closed, outward, manifold, genus-0 body.
    ClosedGenus0,
    /// A closed body with every triangle turned inward.
    InsideOut,
    /// A closed body with a hole (boundary edges).
    Open,
    /// A closed body with a fin: one edge shared by three faces.
    NonManifold,
    /// Two disjoint closed bodies of equal size.
    MultiBody,
}

/// A named test mesh and its property.
pub(crate) struct Fixture {
    /// Short name for messages.
    pub name: &'static str,
    /// What triage must find.
    pub property: Property,
    /// The mesh.
    pub mesh: Mesh,
}

/// The tetrahedron with corners at the origin and the three unit points (volume 1/6).
pub(crate) fn tetrahedron() -> Mesh {
    Mesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}

/// The axis-aligned box `[0, lx] × [0, ly] × [0, lz]` as 12 outward triangles (vertex `i` at
/// `(lx·bit0, ly·bit1, lz·bit2)`).
pub(crate) fn cuboid(lx: f64, ly: f64, lz: f64) -> Mesh {
    let p = (0..8).map(|i| [lx * (i & 1) as f64, ly * ((i >> 1) & 1) as f64, lz * ((i >> 2) & 1) as f64]).collect();
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    Mesh::new(p, t).expect("the box's indices are in range")
}

/// The geodesic unit sphere of resolution `n` (`20 n²` faces) scaled to semi-axes `a, b, c`
/// along x, y, z (vertex by vertex: `(a x, b y, c z)`).
pub(crate) fn ellipsoid(a: f64, b: f64, c: f64, n: usize) -> Mesh {
    let mut m = geodesic_sphere(n);
    for p in &mut m.positions {
        *p = [p[0] * a, p[1] * b, p[2] * c];
    }
    m
}

/// A smooth asymmetric grain: the unit sphere scaled to 1 × 1.3 × 1.7 after the radial factor
/// `1 + 0.1 s + 0.05 s²`, `s = x + 0.5y + 0.3z` (every third moment non-zero; analytic, so its
/// SH spectrum decays fast), on a geodesic sphere of resolution `n`.
pub(crate) fn bumped_ellipsoid(n: usize) -> Mesh {
    let mut m = geodesic_sphere(n);
    for p in &mut m.positions {
        let s = p[0] + 0.5 * p[1] + 0.3 * p[2];
        let f = 1.0 + 0.1 * s + 0.05 * s * s;
        *p = [p[0] * f, 1.3 * p[1] * f, 1.7 * p[2] * f];
    }
    m
}

/// The geodesic unit sphere of resolution `n` without its last `holes` triangles: open.
pub(crate) fn open_sphere(n: usize, holes: usize) -> Mesh {
    let mut m = geodesic_sphere(n);
    m.triangles.truncate(m.triangles.len() - holes);
    m
}

/// `m` with every triangle's orientation reversed.
pub(crate) fn inside_out(m: &Mesh) -> Mesh {
    Mesh { positions: m.positions.clone(), triangles: m.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect() }
}

/// The geodesic unit sphere of resolution `n` with a fin: one extra triangle on the edge of
/// its first triangle's first two corners, to a new vertex outside, so that edge has three faces.
pub(crate) fn sphere_with_fin(n: usize) -> Mesh {
    let mut m = geodesic_sphere(n);
    let [a, b, _] = m.triangles[0];
    let (pa, pb) = (m.positions[a as usize], m.positions[b as usize]);
    m.positions.push([1.5 * (pa[0] + pb[0]), 1.5 * (pa[1] + pb[1]), 1.5 * (pa[2] + pb[2])]);
    m.triangles.push([a, b, m.positions.len() as u32 - 1]);
    m
}

/// Two unit geodesic spheres of resolution `n`, centred at the origin and at `(3, 0, 0)`.
pub(crate) fn two_spheres(n: usize) -> Mesh {
    let one = geodesic_sphere(n);
    let nv = one.positions.len() as u32;
    let mut m = one.clone();
    m.positions.extend(one.positions.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
    m.triangles.extend(one.triangles.iter().map(|t| t.map(|v| v + nv)));
    m
}

/// A rotation matrix from Euler angles (radians): `R = Rz(az) Ry(ay) Rx(ax)`.
pub(crate) fn rotation(ax: f64, ay: f64, az: f64) -> [[f64; 3]; 3] {
    use nalgebra::Matrix3;
    let (sx, cx) = ax.sin_cos();
    let (sy, cy) = ay.sin_cos();
    let (sz, cz) = az.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let ry = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    let r = rz * ry * rx;
    [[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]]
}

/// Every fixture, grouped by property.
pub(crate) fn all_meshes() -> Vec<Fixture> {
    use Property::*;
    let f = |name, property, mesh| Fixture { name, property, mesh };
    vec![
        f("tetrahedron", ClosedGenus0, tetrahedron()),
        f("unit cube", ClosedGenus0, cuboid(1.0, 1.0, 1.0)),
        f("box 1x2x3", ClosedGenus0, cuboid(1.0, 2.0, 3.0)),
        f("icosahedron", ClosedGenus0, geodesic_sphere(1)),
        f("icosphere n=8", ClosedGenus0, geodesic_sphere(8)),
        f("ellipsoid 1x1.5x2", ClosedGenus0, ellipsoid(1.0, 1.5, 2.0, 8)),
        f("bumped ellipsoid", ClosedGenus0, bumped_ellipsoid(8)),
        f("inside-out cube", InsideOut, inside_out(&cuboid(1.0, 1.0, 1.0))),
        f("inside-out icosphere", InsideOut, inside_out(&geodesic_sphere(6))),
        f("icosphere with a missing face", Open, open_sphere(6, 1)),
        f("icosphere with a fin", NonManifold, sphere_with_fin(6)),
        f("two spheres", MultiBody, two_spheres(4)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::triage::{triage, TriageRules, Verdict};

    /// Each property gives its verdict and the reason that names it, under the default rules.
    #[test]
    fn every_fixture_triages_as_its_property() {
        for fx in all_meshes() {
            let r = triage(&fx.mesh, &TriageRules::default());
            let (verdict, reason) = match fx.property {
                Property::ClosedGenus0 => (Verdict::Usable, "clean closed outward shell"),
                Property::InsideOut => (Verdict::Usable, "inside-out shell turned outward"),
                Property::Open => (Verdict::Defective, "outer shell is open: 3 boundary edges"),
                Property::NonManifold => (Verdict::Defective, "non-manifold edges"),
                Property::MultiBody => (Verdict::Defective, "several large bodies: 1 set-aside body"),
            };
            assert_eq!(r.verdict, verdict, "{}: {}", fx.name, r.reason);
            assert!(r.reason.contains(reason), "{}: {:?} should say {reason:?}", fx.name, r.reason);
            let want_outward = fx.property != Property::InsideOut; // the shell's signed volume is positive
            assert_eq!(r.outward, want_outward, "{}: {}", fx.name, r.reason);
        }
    }

    /// The builders' volumes against closed forms (a fixture with a wrong orientation or a
    /// missing face would change them).
    #[test]
    fn fixture_volumes_are_the_closed_forms() {
        let v = |m: &Mesh| crate::mesh::mass::mass_properties(m).volume;
        assert!((v(&tetrahedron()) - 1.0 / 6.0).abs() < 1e-15);
        assert!((v(&cuboid(1.0, 2.0, 3.0)) - 6.0).abs() < 1e-14);
        assert!((v(&inside_out(&cuboid(1.0, 1.0, 1.0))) + 1.0).abs() < 1e-15);
        // the ellipsoid's icosphere volume is abc times the unit icosphere's
        let unit = v(&geodesic_sphere(8));
        assert!((v(&ellipsoid(1.0, 1.5, 2.0, 8)) / unit - 3.0).abs() < 1e-13);
        assert!((v(&two_spheres(4)) / v(&geodesic_sphere(4)) - 2.0).abs() < 1e-13);
    }
}
