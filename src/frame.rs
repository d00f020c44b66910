//! The principal frame of a grain (thesis 3.1.2) and its equivalent ellipsoid.
//!
//! # Conventions
//! * Origin at the centroid; axes are the eigenvectors of the inertia tensor about the
//!   centroid. The rows of [`Frame::rotation`] are the axes in world coordinates, so a world
//!   point `p` has local coordinates `R·(p − centroid)`.
//! * Order: local x carries the **largest** principal inertia and local z the **smallest**, so
//!   the equivalent-ellipsoid semi-axes satisfy `a ≤ b ≤ c` along x, y, z (the thesis's
//!   convention: the longest axis is z).
//! * Signs (deterministic): each axis `u` is oriented so that the third central moment
//!   `S3(u) = ∫ ((x − x̄)·u)³ dV` is `≥ 0`; if the result is left-handed, the axis with the
//!   smallest normalised skewness `|S3|/(V σ³)` is reversed, so the frame is always a rotation.
//! * Where two principal inertias are (nearly) equal the axes in their plane are not unique;
//!   [`Frame::moment_gaps`] reports the relative gaps so callers can flag such grains.

use crate::error::{Error, Result};
use crate::mesh::mass::{cross, dot, mass_properties, sub};
use crate::mesh::Mesh;
use nalgebra::{Matrix3, SymmetricEigen};

/// A grain's principal frame and mass summary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Centre of mass in world coordinates.
    pub centroid: [f64; 3],
    /// Rows: the local x, y, z axes in world coordinates (a proper rotation).
    pub rotation: [[f64; 3]; 3],
    /// Principal inertias about local x, y, z: `I1 ≥ I2 ≥ I3` (density 1, length⁵).
    pub moments: [f64; 3],
    /// Volume (positive; length³).
    pub volume: f64,
    /// Equivalent-ellipsoid semi-axes `a ≤ b ≤ c` (length).
    pub semi_axes: [f64; 3],
    /// Third central moments `S3` along local x, y, z after the sign rule (all ≥ 0 except
    /// possibly the one reversed for handedness).
    pub third_moments: [f64; 3],
}

impl Frame {
    /// World point → local coordinates `R·(p − c)`.
    #[inline]
    pub fn to_local(&self, p: [f64; 3]) -> [f64; 3] {
        let d = sub(p, self.centroid);
        let r = &self.rotation;
        [dot(r[0], d), dot(r[1], d), dot(r[2], d)]
    }

    /// Local point → world coordinates `Rᵀ·q + c`.
    #[inline]
    pub fn to_world(&self, q: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let mut p = self.centroid;
        for i in 0..3 {
            p[i] += r[0][i] * q[0] + r[1][i] * q[1] + r[2][i] * q[2];
        }
        p
    }

    /// The mesh expressed in this frame (a copy).
    pub fn apply(&self, mesh: &Mesh) -> Mesh {
        Mesh { positions: mesh.positions.iter().map(|&p| self.to_local(p)).collect(), triangles: mesh.triangles.clone() }
    }

    /// A local-frame mesh moved back to world coordinates (a copy).
    pub fn unapply(&self, mesh: &Mesh) -> Mesh {
        Mesh { positions: mesh.positions.iter().map(|&p| self.to_world(p)).collect(), triangles: mesh.triangles.clone() }
    }

    /// Relative gaps `(I1 − I2)/I1` and `(I2 − I3)/I1`: near 0, the axes are ill-defined.
    pub fn moment_gaps(&self) -> [f64; 2] {
        let [i1, i2, i3] = self.moments;
        [(i1 - i2) / i1, (i2 - i3) / i1]
    }
}

/// The principal frame of a closed, outward mesh.
///
/// # Errors
/// [`Error::Mesh`] when the volume is not positive (open or inside-out mesh: run triage
/// first) or the inertia tensor is not positive definite.
///
/// # Performance
/// Two passes over the triangles, O(#F).
pub fn principal_frame(mesh: &Mesh) -> Result<Frame> {
    mesh.validate()?;
    let mp = mass_properties(mesh);
    if !(mp.volume > 0.0) || !mp.volume.is_finite() {
        return Err(Error::Mesh(format!(
            "signed volume {:e} is not positive: the mesh is open, inside-out or flat (triage it first)",
            mp.volume
        )));
    }
    // third central moments along each axis: Σ over tetrahedra (c, a, b, c') of V·h3(s)/20
    let c = mp.centroid;
    let third = |axes: &[[f64; 3]; 3]| {
        let mut s3 = [0.0; 3];
        for f in 0..mesh.triangles.len() {
            let [pa, pb, pc] = mesh.corners(f);
            let (a, b, cc) = (sub(pa, c), sub(pb, c), sub(pc, c));
            let v6 = dot(a, cross(b, cc));
            for k in 0..3 {
                let (x, y, z) = (dot(a, axes[k]), dot(b, axes[k]), dot(cc, axes[k]));
                s3[k] += v6 * ((x * x + y * y + z * z) * (x + y + z) + x * y * z);
            }
        }
        s3.map(|s| s / 120.0)
    };
    frame_from_moments(mp.volume, c, &mp.inertia, third)
}

/// The principal frame from a body's volume, centroid and inertia tensor about the centroid:
/// the one axis, order and sign rule behind every caller (meshes in [`principal_frame`], SH
/// series in [`crate::sh::principal`]). See the module conventions: eigenvectors of the inertia
/// tensor, largest inertia on x and smallest on z, each axis turned so that its third central
/// moment is `≥ 0`, and, if that leaves the frame left-handed, the axis of smallest normalised
/// skewness reversed.
///
/// # Arguments
/// * `inertia`: the inertia tensor about the centroid (thesis eq. 3.7), row-major.
/// * `third_moments`: given the three unit axes (rows, unoriented), returns
///   `S3(u) = ∫ ((x − x̄)·u)³ dV` along each.
///
/// # Errors
/// [`Error::Mesh`] when the inertia tensor is not positive definite; [`Error::Numeric`] from
/// [`equivalent_ellipsoid`].
pub fn frame_from_moments(
    volume: f64,
    centroid: [f64; 3],
    inertia: &[[f64; 3]; 3],
    third_moments: impl FnOnce(&[[f64; 3]; 3]) -> [f64; 3],
) -> Result<Frame> {
    let m = Matrix3::from_fn(|i, j| inertia[i][j]);
    let eig = SymmetricEigen::new(m);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i])); // descending
    let mut axes = [[0.0; 3]; 3];
    let mut moments = [0.0; 3];
    for (k, &i) in order.iter().enumerate() {
        moments[k] = eig.eigenvalues[i];
        let v = eig.eigenvectors.column(i);
        axes[k] = [v[0], v[1], v[2]];
    }
    if !(moments[2] > 0.0) {
        return Err(Error::Mesh(format!("inertia tensor is not positive definite (moments {moments:?})")));
    }
    let mut s3 = third_moments(&axes);
    for k in 0..3 {
        if s3[k] < 0.0 {
            axes[k] = axes[k].map(|v| -v);
            s3[k] = -s3[k];
        }
    }
    if dot(cross(axes[0], axes[1]), axes[2]) < 0.0 {
        // variance along axis k: σ² = (tr(I)/2 − I_k)/V
        let tr = moments.iter().sum::<f64>();
        let skew = |k: usize| s3[k] / (volume * ((tr / 2.0 - moments[k]) / volume).max(1e-300).powf(1.5));
        let k = (0..3).min_by(|&i, &j| skew(i).abs().total_cmp(&skew(j).abs())).unwrap_or(0);
        axes[k] = axes[k].map(|v| -v);
        s3[k] = -s3[k];
    }
    let semi_axes = equivalent_ellipsoid(volume, moments)?;
    Ok(Frame { centroid, rotation: axes, moments, volume, semi_axes, third_moments: s3 })
}

/// Semi-axes `a ≤ b ≤ c` of the ellipsoid with volume `volume` whose principal inertias are
/// proportional to `moments = [I1, I2, I3]` (`I1 ≥ I2 ≥ I3`, about the a, b, c axes).
///
/// An ellipsoid has `I_a = V(b²+c²)/5`, so `a² ∝ I2 + I3 − I1`, `b² ∝ I1 + I3 − I2`,
/// `c² ∝ I1 + I2 − I3`; the factor follows from `V = 4π abc/3`. For a true ellipsoid this
/// returns its semi-axes exactly.
///
/// Scale-invariant: the combinations are divided by the largest before their product is
/// taken, and `∛V` is taken before it is multiplied, so any finite volume and inertias give
/// finite semi-axes (grains of 10²¹ length units included, whose three inertias multiplied
/// overflow `f64`): `s_i = ∛(3/4π) · ∛V · √q̂_i / (√q̂_1 √q̂_2 √q̂_3)^{1/3}`, `q̂ = q / max q`.
///
/// # Errors
/// [`Error::Numeric`] when a combination is not positive (a flat body), a body so flat that
/// the normalised combinations underflow, or inputs that are not finite and positive.
pub fn equivalent_ellipsoid(volume: f64, moments: [f64; 3]) -> Result<[f64; 3]> {
    let [i1, i2, i3] = moments;
    let q = [i2 + i3 - i1, i1 + i3 - i2, i1 + i2 - i3];
    let bad = || Error::Numeric(format!("no equivalent ellipsoid for volume {volume:e} and inertias {moments:?} (flat or invalid body)"));
    if !(volume > 0.0 && volume.is_finite()) || q.iter().any(|&v| !(v > 0.0 && v.is_finite())) {
        return Err(bad());
    }
    let qmax = q[0].max(q[1]).max(q[2]);
    let r = q.map(|v| (v / qmax).sqrt());
    let g = (r[0] * r[1] * r[2]).cbrt();
    if !(g > 0.0) {
        return Err(bad());
    }
    let k = (3.0 / (4.0 * std::f64::consts::PI)).cbrt() * volume.cbrt() / g;
    let mut s = r.map(|v| k * v);
    s.sort_by(f64::total_cmp);
    if s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(bad());
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;
    use crate::testing::{ellipsoid as ellipsoid_mesh, rotation as rot};

    #[test]
    fn equivalent_ellipsoid_of_an_ellipsoid_is_itself() {
        let (a, b, c) = (1.0, 1.7, 2.9);
        let v = 4.0 / 3.0 * std::f64::consts::PI * a * b * c;
        let m = [v * (b * b + c * c) / 5.0, v * (a * a + c * c) / 5.0, v * (a * a + b * b) / 5.0];
        let s = equivalent_ellipsoid(v, m).unwrap();
        for (x, e) in s.iter().zip([a, b, c]) {
            assert!((x - e).abs() < 1e-14 * e, "{s:?}");
        }
        assert!(equivalent_ellipsoid(v, [2.0, 1.0, 0.5]).is_err()); // I1 > I2 + I3: impossible
    }

    #[test]
    fn axes_are_ordered_and_the_frame_is_a_rotation() {
        // an ellipsoid with its long axis along world x, middle along z
        let m = ellipsoid_mesh(3.0, 1.0, 2.0, 12);
        let f = principal_frame(&m).unwrap();
        assert!(f.moments[0] >= f.moments[1] && f.moments[1] >= f.moments[2]);
        assert!(f.semi_axes[0] <= f.semi_axes[1] && f.semi_axes[1] <= f.semi_axes[2]);
        // local z = world ±x (longest), local x = world ±y (shortest)
        assert!(f.rotation[2][0].abs() > 1.0 - 1e-9, "{:?}", f.rotation);
        assert!(f.rotation[0][1].abs() > 1.0 - 1e-9, "{:?}", f.rotation);
        let r = &f.rotation;
        assert!((dot(cross(r[0], r[1]), r[2]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn frame_is_invariant_under_rigid_motion() {
        // an asymmetric body: ellipsoid with a bump so every third moment is non-zero
        let mut m = ellipsoid_mesh(1.0, 1.5, 2.5, 10);
        for p in &mut m.positions {
            let bump = 1.0 + 0.15 * (p[0] + 0.5 * p[1] + 0.3 * p[2]).max(0.0);
            *p = p.map(|v| v * bump);
        }
        let f0 = principal_frame(&m).unwrap();
        let r = rot(0.3, -1.1, 2.0);
        let mut m2 = m.clone();
        m2.transform(&r, [5.0, -3.0, 7.5]);
        let f1 = principal_frame(&m2).unwrap();
        // local coordinates of corresponding vertices agree
        for (p, q) in m.positions.iter().zip(&m2.positions).step_by(97) {
            let (a, b) = (f0.to_local(*p), f1.to_local(*q));
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-10, "{a:?} vs {b:?}");
            }
        }
        for k in 0..3 {
            assert!((f0.moments[k] - f1.moments[k]).abs() < 1e-12 * f0.moments[0]);
        }
        let q = f1.to_world(f1.to_local([1.0, 2.0, 3.0]));
        assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 2.0).abs() < 1e-12 && (q[2] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn inside_out_is_refused() {
        let mut m = geodesic_sphere(3);
        m.flip();
        let e = principal_frame(&m).unwrap_err();
        assert!(e.to_string().contains("inside-out"), "{e}");
    }

    /// Issue #18 case 5: a grain of 10²¹ length units (three inertias multiplied overflow)
    /// gives the semi-axes scaled by exactly that factor, to 1e-14 relative.
    #[test]
    fn equivalent_ellipsoid_is_scale_invariant() {
        let (a, b, c) = (1.0f64, 2.0f64, 3.0f64);
        let v = 4.0 / 3.0 * std::f64::consts::PI * a * b * c;
        let m = [v * (b * b + c * c) / 5.0, v * (a * a + c * c) / 5.0, v * (a * a + b * b) / 5.0];
        let s1 = equivalent_ellipsoid(v, m).unwrap();
        for (k, want) in s1.iter().zip([a, b, c]) {
            assert!((k - want).abs() <= 1e-14 * want, "{s1:?}");
        }
        for scale in [1e21f64, 1e-30, 1e60] {
            let s = equivalent_ellipsoid(v * scale.powi(3), m.map(|x| x * scale.powi(5))).unwrap();
            for (k, want) in s.iter().zip(s1) {
                assert!((k / (want * scale) - 1.0).abs() <= 1e-14, "scale {scale}: {s:?}");
            }
        }
        assert!(equivalent_ellipsoid(f64::INFINITY, m).is_err());
        assert!(equivalent_ellipsoid(v, [1.0, 0.5, 0.5]).is_err(), "flat: I2 + I3 = I1");
    }
}
