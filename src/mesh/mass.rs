//! Exact mass properties of a closed triangle mesh (density 1).
//!
//! Divergence theorem on a fan of signed tetrahedra `(o, a, b, c)` from a reference point `o`
//! (the first vertex, which keeps the numbers small): with `D = (a−o)·((b−o)×(c−o))`,
//! a tetrahedron has `V = D/6`, `∫x dV = D/24 (a+b+c)` and
//! `∫x xᵀ dV = D/120 (aaᵀ + bbᵀ + ccᵀ + ssᵀ)`, `s = a+b+c` (coordinates relative to `o`).
//! These are exact for triangle meshes, so the only error is floating-point rounding.
//!
//! The inertia tensor is about the centroid, in the mesh's own axes, with the engineering sign
//! convention of thesis eq. 3.7: `I = ∫ (|x|² 𝟙 − x xᵀ) dV` (positive diagonal, negated
//! products of inertia).

use super::Mesh;

/// Volume, centroid and inertia of a closed mesh (units: length³, length, length⁵).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Signed volume: negative for an inside-out (inward-oriented) closed mesh.
    pub volume: f64,
    /// Centre of mass (the centroid of the solid).
    pub centroid: [f64; 3],
    /// Inertia tensor about the centroid, density 1 (thesis eq. 3.7), row-major.
    pub inertia: [[f64; 3]; 3],
    /// Second moments about the centroid, `∫ (x−x̄)(x−x̄)ᵀ dV`, row-major.
    pub second_moment: [[f64; 3]; 3],
}

/// Exact volume, centroid and inertia tensor of a closed mesh.
///
/// The mesh must be closed for the numbers to mean anything; this function does not check
/// it (triage does). An inside-out mesh gives a negative volume and negated moments; the
/// centroid is still right.
///
/// # Performance
/// One pass over the triangles, O(#F).
pub fn mass_properties(mesh: &Mesh) -> MassProperties {
    let o = mesh.positions.first().copied().unwrap_or([0.0; 3]);
    let mut d6 = 0.0; // Σ D
    let mut s1 = [0.0; 3]; // Σ D s
    let mut s2 = [[0.0; 3]; 3]; // Σ D (aaᵀ+bbᵀ+ccᵀ+ssᵀ)
    for f in 0..mesh.triangles.len() {
        let [pa, pb, pc] = mesh.corners(f);
        let a = sub(pa, o);
        let b = sub(pb, o);
        let c = sub(pc, o);
        let d = dot(a, cross(b, c));
        let s = [a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2]];
        d6 += d;
        for i in 0..3 {
            s1[i] += d * s[i];
            for j in i..3 {
                s2[i][j] += d * (a[i] * a[j] + b[i] * b[j] + c[i] * c[j] + s[i] * s[j]);
            }
        }
    }
    let volume = d6 / 6.0;
    let mut centroid = o;
    let mut rel = [0.0; 3];
    if volume != 0.0 {
        for i in 0..3 {
            rel[i] = s1[i] / 24.0 / volume;
            centroid[i] += rel[i];
        }
    }
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in i..3 {
            let v = s2[i][j] / 120.0 - volume * rel[i] * rel[j];
            m[i][j] = v;
            m[j][i] = v;
        }
    }
    MassProperties { volume, centroid, inertia: inertia_from_second_moment(&m), second_moment: m }
}

/// `I = tr(M) 𝟙 − M` for the second-moment matrix `M = ∫ x xᵀ dV`.
pub fn inertia_from_second_moment(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let tr = m[0][0] + m[1][1] + m[2][2];
    let mut i3 = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            i3[i][j] = if i == j { tr - m[i][j] } else { -m[i][j] };
        }
    }
    i3
}

/// Total area of the triangles (length²).
pub fn surface_area(mesh: &Mesh) -> f64 {
    (0..mesh.triangles.len()).map(|f| triangle_area(mesh.corners(f))).sum()
}

/// Area of one triangle.
#[inline]
pub fn triangle_area([a, b, c]: [[f64; 3]; 3]) -> f64 {
    let n = cross(sub(b, a), sub(c, a));
    0.5 * dot(n, n).sqrt()
}

#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub(crate) fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::cuboid;

    #[test]
    fn cuboid_mass_properties_are_exact() {
        let (lx, ly, lz) = (2.0, 3.0, 5.0);
        let mp = mass_properties(&cuboid(lx, ly, lz));
        let v = lx * ly * lz;
        assert!((mp.volume - v).abs() < 1e-13 * v);
        for (c, e) in mp.centroid.iter().zip([lx / 2.0, ly / 2.0, lz / 2.0]) {
            assert!((c - e).abs() < 1e-14, "{c} vs {e}");
        }
        let ixx = v / 12.0 * (ly * ly + lz * lz);
        let iyy = v / 12.0 * (lx * lx + lz * lz);
        let izz = v / 12.0 * (lx * lx + ly * ly);
        for (i, e) in [ixx, iyy, izz].iter().enumerate() {
            assert!((mp.inertia[i][i] - e).abs() < 1e-12 * e, "I{i}{i} {} vs {e}", mp.inertia[i][i]);
        }
        for i in 0..3 {
            for j in 0..3 {
                if i != j {
                    assert!(mp.inertia[i][j].abs() < 1e-12, "off-diagonal {i}{j}");
                }
            }
        }
        assert!((surface_area(&cuboid(lx, ly, lz)) - 2.0 * (lx * ly + ly * lz + lx * lz)).abs() < 1e-12);
    }

    #[test]
    fn inside_out_gives_negative_volume() {
        let mut m = cuboid(1.0, 1.0, 1.0);
        m.flip();
        let mp = mass_properties(&m);
        assert!((mp.volume + 1.0).abs() < 1e-14);
        assert!((mp.centroid[0] - 0.5).abs() < 1e-14);
    }
}
