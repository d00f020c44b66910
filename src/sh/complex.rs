//! Conversion between our real coefficients and complex SH coefficients.
//!
//! The complex basis is the usual one with the Condon–Shortley phase,
//! `Y_l^m = (−1)^m C(l,m) P_l^m(cos φ) e^{imθ}` (`P_l^m` without the phase, as in
//! [`crate::sh`]), `Y_l^{−m} = (−1)^m conj(Y_l^m)`. A real function has
//! `a_{l,−m} = (−1)^m conj(a_{l,m})`. This is the convention of the NIST/Garboczi `.anm`
//! files (checked against their bounding boxes in the tests). With our real basis:
//! `c_l^0 = a_{l,0}`, and for m > 0 `c_l^m = (−1)^m √2 Re a_{l,m}`,
//! `c_l^{−m} = −(−1)^m √2 Im a_{l,m}`.

use std::f64::consts::SQRT_2;

/// Complex coefficients `a_{l,m}` as `(re, im)`, indexed like the real ones (`i = l²+l+m`).
pub type ComplexCoeffs = Vec<(f64, f64)>;

/// Real coefficients from complex ones of a real function (only `m ≥ 0` entries are read;
/// the `m < 0` entries are implied by symmetry).
pub fn complex_to_real(a: &[(f64, f64)]) -> Vec<f64> {
    let lmax = super::lmax_of_len(a.len()).unwrap_or(0);
    let mut c = vec![0.0; a.len()];
    for l in 0..=lmax {
        c[l * l + l] = a[l * l + l].0;
        for m in 1..=l {
            let (re, im) = a[l * l + l + m];
            let s = if m % 2 == 0 { 1.0 } else { -1.0 };
            c[l * l + l + m] = s * SQRT_2 * re;
            c[l * l + l - m] = -s * SQRT_2 * im;
        }
    }
    c
}

/// Complex coefficients (all m, both signs) of the real series `c`.
pub fn real_to_complex(c: &[f64]) -> ComplexCoeffs {
    let lmax = super::lmax_of_len(c.len()).unwrap_or(0);
    let mut a = vec![(0.0, 0.0); c.len()];
    for l in 0..=lmax {
        a[l * l + l] = (c[l * l + l], 0.0);
        for m in 1..=l {
            let s = if m % 2 == 0 { 1.0 } else { -1.0 };
            let re = s * c[l * l + l + m] / SQRT_2;
            let im = -s * c[l * l + l - m] / SQRT_2;
            a[l * l + l + m] = (re, im);
            a[l * l + l - m] = (s * re, -s * im); // (−1)^m conj(a)
        }
    }
    a
}

/// `Σ a_{l,m} Y_l^m(θ, φ)` in the complex basis above (real part; the imaginary part of a
/// real function's series is 0). Independent of the real basis code: tests compare both.
pub fn eval_complex(a: &[(f64, f64)], theta: f64, phi: f64) -> f64 {
    let lmax = super::lmax_of_len(a.len()).unwrap_or(0);
    let lg = super::legendre::Legendre::new(lmax);
    let mut p = vec![0.0; super::legendre::n_tri(lmax)];
    lg.eval(phi.cos(), phi.sin(), &mut p);
    let mut r = 0.0;
    for l in 0..=lmax {
        for m in -(l as isize)..=(l as isize) {
            let am = m.unsigned_abs();
            // Y_l^m = (−1)^m N_l^|m| e^{imθ} for m ≥ 0; Y_l^{−m} = (−1)^m conj(Y_l^m)
            let n = p[super::legendre::tri(l, am)];
            let (s, c) = (m as f64 * theta).sin_cos();
            let phase = if m >= 0 && am % 2 == 1 { -1.0 } else { 1.0 };
            let (yr, yi) = (phase * n * c, phase * n * s);
            let (ar, ai) = a[super::index(l, m)];
            r += ar * yr - ai * yi;
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::transform::PointEval;
    use rand::{Rng, SeedableRng};

    #[test]
    fn round_trip_and_same_function() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let lmax = 9;
        let c: Vec<f64> = (0..crate::sh::n_coeffs(lmax)).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let a = real_to_complex(&c);
        let back = complex_to_real(&a);
        for (x, y) in c.iter().zip(&back) {
            assert!((x - y).abs() < 1e-15);
        }
        let mut pe = PointEval::new(lmax);
        for (t, p) in [(0.1, 0.2), (2.0, 1.0), (5.0, 2.9)] {
            let (u, v) = (pe.eval(&c, t, p), eval_complex(&a, t, p));
            assert!((u - v).abs() < 1e-12, "{u} vs {v}");
        }
        // symmetry of a real function
        for l in 1..=lmax {
            for m in 1..=l {
                let (p, n) = (a[l * l + l + m], a[l * l + l - m]);
                let s = if m % 2 == 0 { 1.0 } else { -1.0 };
                assert!((n.0 - s * p.0).abs() < 1e-15 && (n.1 + s * p.1).abs() < 1e-15);
            }
        }
    }
}
