//! Roundness (thesis eqs. 3.19–3.20, after Wadell and Zheng & Hryciw):
//! `R = κ_is ∬_Δ |κ2|⁻¹ dS / ∬_Δ dS` over the corner set `Δ = {p : |κ2(p)| ≥ κ_is}`, where
//! `κ_is = 1/ρ` is the curvature of the largest inscribed sphere and `κ2` the larger principal
//! curvature. A surface with no corner (`Δ` empty, e.g. a sphere up to rounding) has
//! roundness 1: nowhere is it sharper than its inscribed sphere.

/// Area-weighted roundness of surface samples: `k2[i]` is the larger principal curvature at
/// sample `i`, `w[i] ≥ 0` its area, `kappa_is = 1/ρ_inscribed`.
///
/// Returns NaN for a non-positive or non-finite `kappa_is` or mismatched lengths.
pub fn roundness(k2: &[f64], w: &[f64], kappa_is: f64) -> f64 {
    if k2.len() != w.len() || !(kappa_is > 0.0) || !kappa_is.is_finite() {
        return f64::NAN;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for (&k, &a) in k2.iter().zip(w) {
        let k = k.abs();
        if k >= kappa_is {
            num += a * kappa_is / k;
            den += a;
        }
    }
    if den > 0.0 {
        num / den
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_mean_over_corners_only() {
        // two corner samples with κ2 = 2 and 4 (areas 1 and 3), one flat sample ignored
        let r = roundness(&[2.0, 4.0, 0.1], &[1.0, 3.0, 10.0], 1.0);
        assert!((r - (0.5 + 3.0 * 0.25) / 4.0).abs() < 1e-15);
        // sphere: κ2 = κ_is everywhere
        assert!((roundness(&[0.5; 5], &[1.0; 5], 0.5) - 1.0).abs() < 1e-15);
        assert_eq!(roundness(&[0.1], &[1.0], 1.0), 1.0);
        assert!(roundness(&[1.0], &[1.0], 0.0).is_nan());
    }
}
