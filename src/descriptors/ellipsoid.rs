//! Principal inertias and the equivalent ellipsoid (thesis §3.1.2, eq. 3.12).
//!
//! The principal inertias are the eigenvalues of the inertia tensor (thesis eq. 3.9), sorted
//! descending `I1 ≥ I2 ≥ I3`. A solid ellipsoid with semi-axes `a, b, c` has inertias
//! `V(b²+c²)/5, V(a²+c²)/5, V(a²+b²)/5`, so `a² ∝ I2+I3−I1`, `b² ∝ I1+I3−I2`,
//! `c² ∝ I1+I2−I3`; the equivalent ellipsoid takes those proportions and the grain's volume
//! (`4π/3·abc = V`), hence `a ≤ b ≤ c`: [`crate::frame::equivalent_ellipsoid`], the one
//! implementation, which the descriptors call.

use crate::error::{Error, Result};

/// Eigenvalues (descending, `I1 ≥ I2 ≥ I3`) and unit eigenvectors (`axes[i]` belongs to
/// `moments[i]`, a right-handed set) of a symmetric 3×3 matrix.
///
/// # Errors
/// [`Error::Numeric`] for a non-finite matrix.
pub fn principal_moments(inertia: &[[f64; 3]; 3]) -> Result<([f64; 3], [[f64; 3]; 3])> {
    if inertia.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::Numeric(format!("inertia tensor is not finite: {inertia:?}")));
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| 0.5 * (inertia[i][j] + inertia[j][i]));
    let e = nalgebra::SymmetricEigen::new(m);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let moments = [e.eigenvalues[idx[0]], e.eigenvalues[idx[1]], e.eigenvalues[idx[2]]];
    let mut axes = [[0.0; 3]; 3];
    for (k, &i) in idx.iter().enumerate() {
        for r in 0..3 {
            axes[k][r] = e.eigenvectors[(r, i)];
        }
    }
    let c = crate::mesh::mass::cross(axes[0], axes[1]);
    axes[2] = c;
    Ok((moments, axes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::equivalent_ellipsoid;
    use std::f64::consts::PI;

    #[test]
    fn ellipsoid_inertias_give_back_the_semi_axes() {
        let (a, b, c) = (1.0, 2.0, 3.5);
        let v = 4.0 / 3.0 * PI * a * b * c;
        let m = [v * (b * b + c * c) / 5.0, v * (a * a + c * c) / 5.0, v * (a * a + b * b) / 5.0];
        let s = equivalent_ellipsoid(v, m).unwrap();
        for (x, e) in s.iter().zip([a, b, c]) {
            assert!((x - e).abs() < 1e-14 * e, "{x} vs {e}");
        }
    }

    #[test]
    fn eigen_of_a_rotated_diagonal() {
        // R diag(5,3,1) Rᵀ with R a rotation about z by 30°
        let (s, c) = (0.5f64, 0.75f64.sqrt());
        let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let d = [1.0, 5.0, 3.0];
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = (0..3).map(|k| r[i][k] * d[k] * r[j][k]).sum();
            }
        }
        let (mo, ax) = principal_moments(&m).unwrap();
        assert!((mo[0] - 5.0).abs() < 1e-13 && (mo[1] - 3.0).abs() < 1e-13 && (mo[2] - 1.0).abs() < 1e-13);
        // the axis of 5 is R e_y = (-s, c, 0)
        assert!((ax[0][0].abs() - s).abs() < 1e-12 && (ax[0][1].abs() - c).abs() < 1e-12);
        let det = crate::mesh::mass::dot(ax[0], crate::mesh::mass::cross(ax[1], ax[2]));
        assert!((det - 1.0).abs() < 1e-12);
    }
}
