//! Lanczos σ filter (thesis eq. 2.24), energy spectrum (eq. 2.18) and L² error (eq. 2.25).

use super::{degree_order, Coeffs, FilterKind};
use crate::error::{Error, Result};

/// The Lanczos factor of degree `l` for a filter from `l0` to `lmax`:
/// `sinc((l − l0)π / (lmax − l0))` for `l0 ≤ l ≤ lmax`, 1 below `l0`
/// (`sinc x = sin x / x`; the factor is 0 at `l = lmax`, as eq. 2.24 is written).
pub fn lanczos_factor(l: usize, l0: usize, lmax: usize) -> f64 {
    if l < l0 || lmax <= l0 {
        return 1.0;
    }
    let x = (l - l0) as f64 * std::f64::consts::PI / (lmax - l0) as f64;
    if x == 0.0 {
        1.0
    } else {
        x.sin() / x
    }
}

/// Applies the Lanczos filter from degree `l0` (thesis eq. 2.24) and records it in the
/// conventions.
///
/// # Errors
/// [`Error::Param`] when `l0 > lmax`; [`Error::Mismatch`] when the set is already filtered.
pub fn lanczos(c: &Coeffs, l0: usize) -> Result<Coeffs> {
    let lmax = c.lmax();
    if l0 > lmax {
        return Err(Error::Param(format!("Lanczos l0 = {l0} is above lmax = {lmax}")));
    }
    if c.conventions.filter != FilterKind::None {
        return Err(Error::Mismatch(format!("coefficients are already filtered ({:?})", c.conventions.filter)));
    }
    let mut out = c.clone();
    for (i, v) in out.values.iter_mut().enumerate() {
        *v *= lanczos_factor(degree_order(i).0, l0, lmax);
    }
    out.conventions.filter = FilterKind::Lanczos { l0 };
    Ok(out)
}

/// Energy per degree `E(l) = √(Σ_m c_l^m²)`, `l = 0..=lmax` (thesis eq. 2.18). Invariant under
/// rotations of the grain.
pub fn energy_spectrum(values: &[f64]) -> Vec<f64> {
    let lmax = super::lmax_of_len(values.len()).unwrap_or(0);
    (0..=lmax).map(|l| values[l * l..(l + 1) * (l + 1)].iter().map(|v| v * v).sum::<f64>().sqrt()).collect()
}

/// The squared L² error `‖I − Σ c_i Y_i‖²` over the sphere (thesis eq. 2.25) between samples
/// `samples` of the input on a transform's grid and the series `values`.
///
/// # Errors
/// As [`super::transform::Transform::synthesize`], and [`Error::Mismatch`] for a wrong
/// sample count.
pub fn l2_error(t: &super::transform::Transform, samples: &[f64], values: &[f64]) -> Result<f64> {
    let s = t.synthesize(values)?;
    if s.len() != samples.len() {
        return Err(Error::Mismatch(format!("{} samples for a grid of {}", samples.len(), s.len())));
    }
    let d: Vec<f64> = s.iter().zip(samples).map(|(a, b)| (a - b) * (a - b)).collect();
    Ok(t.grid().integrate(&d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::{Conventions, FrameKind};

    #[test]
    fn lanczos_factors() {
        assert_eq!(lanczos_factor(3, 5, 20), 1.0);
        assert_eq!(lanczos_factor(5, 5, 20), 1.0);
        assert!(lanczos_factor(20, 5, 20).abs() < 1e-15);
        let mid = lanczos_factor(10, 0, 20); // sinc(pi/2) = 2/pi
        assert!((mid - 2.0 / std::f64::consts::PI).abs() < 1e-15);
        let c = Coeffs::new(vec![1.0; 9], Conventions::new(2, FrameKind::Input)).unwrap();
        let f = lanczos(&c, 1).unwrap();
        assert_eq!(f.values[0], 1.0);
        assert!(f.values[8].abs() < 1e-15);
        assert!(lanczos(&f, 1).is_err(), "double filtering must be refused");
        assert!(lanczos(&c, 3).is_err());
    }

    #[test]
    fn spectrum() {
        let e = energy_spectrum(&[2.0, 3.0, 0.0, 4.0]);
        assert_eq!(e, vec![2.0, 5.0]);
    }
}
