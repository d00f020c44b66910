//! Principal inertias and the equivalent ellipsoid (thesis §3.1.2, eq. 3.12).
//!
//! The principal inertias are the eigenvalues of the inertia tensor (thesis eq. 3.9), sorted
//! descending `I1 ≥ I2 ≥ I3`. A solid ellipsoid with semi-axes `a, b, c` has inertias
//! `V(b²+c²)/5, V(a²+c²)/5, V(a²+b²)/5`, so `a² ∝ I2+I3−I1`, `b² ∝ I1+I3−I2`,
//! `c² ∝ I1+I2−I3`; the equivalent ellipsoid takes those proportions and the grain's volume
//! (`4π/3·abc = V`), hence `a ≤ b ≤ c`.

use crate::error::{Error, Result};
use std::f64::consts::PI;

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

/// Semi-axes `[a, b, c]`, `a ≤ b ≤ c`, of the ellipsoid with volume `volume` whose inertias
/// are proportional to `moments` (`I1 ≥ I2 ≥ I3`).
///
/// # Errors
/// [`Error::Numeric`] when the volume is not positive or the moments violate the triangle
/// inequality of a solid (`I2 + I3 < I1` beyond rounding), i.e. no ellipsoid exists.
pub fn equivalent_semi_axes(volume: f64, moments: [f64; 3]) -> Result<[f64; 3]> {
    let [i1, i2, i3] = moments;
    if !(volume > 0.0) || !volume.is_finite() {
        return Err(Error::Numeric(format!("equivalent ellipsoid of a solid with volume {volume}")));
    }
    let tol = 1e-12 * (i1.abs() + i2.abs() + i3.abs());
    let sq = [i2 + i3 - i1, i1 + i3 - i2, i1 + i2 - i3];
    if sq.iter().any(|&s| s < -tol || !s.is_finite()) || sq.iter().all(|&s| s <= 0.0) {
        return Err(Error::Numeric(format!("principal inertias {moments:?} belong to no solid ellipsoid")));
    }
    let u = sq.map(|s| s.max(0.0).sqrt());
    let k = (3.0 * volume / (4.0 * PI) / (u[0] * u[1] * u[2])).cbrt();
    if !k.is_finite() {
        return Err(Error::Numeric(format!("degenerate (flat) inertia {moments:?}: an equivalent semi-axis is 0")));
    }
    Ok(u.map(|x| x * k))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipsoid_inertias_give_back_the_semi_axes() {
        let (a, b, c) = (1.0, 2.0, 3.5);
        let v = 4.0 / 3.0 * PI * a * b * c;
        let m = [v * (b * b + c * c) / 5.0, v * (a * a + c * c) / 5.0, v * (a * a + b * b) / 5.0];
        let s = equivalent_semi_axes(v, m).unwrap();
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

    #[test]
    fn impossible_inertias_are_refused() {
        assert!(equivalent_semi_axes(1.0, [10.0, 1.0, 1.0]).is_err());
        assert!(equivalent_semi_axes(0.0, [2.0, 1.5, 1.0]).is_err());
        assert!(equivalent_semi_axes(-1.0, [2.0, 1.5, 1.0]).is_err());
    }
}
