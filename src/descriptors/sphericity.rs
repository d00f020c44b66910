//! Sphericity (thesis eq. 3.18): `ζ = ∛(36π V²) / S`, 1 for a sphere, < 1 otherwise
//! (isoperimetric inequality).

use std::f64::consts::PI;

/// `∛(36π V²) / S` for volume `V > 0` and area `S > 0`; NaN otherwise (flagged by the
/// caller, never a silent number).
pub fn sphericity(volume: f64, area: f64) -> f64 {
    if volume > 0.0 && area > 0.0 {
        (36.0 * PI * volume * volume).cbrt() / area
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_is_one_cube_is_known() {
        let r: f64 = 1.7;
        assert!((sphericity(4.0 / 3.0 * PI * r.powi(3), 4.0 * PI * r * r) - 1.0).abs() < 1e-15);
        // unit cube: ∛(36π)/6 = (π/6)^(1/3)
        assert!((sphericity(1.0, 6.0) - (PI / 6.0).cbrt()).abs() < 1e-15);
        assert!(sphericity(0.0, 1.0).is_nan());
    }
}
