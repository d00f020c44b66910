//! The Nataf model (thesis 1.3): marginals transformed to normal, then PCA and independent
//! normals.
//!
//! Each component's marginal CDF `F_i` is a one-dimensional Gaussian KDE with Scott's
//! bandwidth (a smooth, strictly increasing estimate of the empirical CDF), and
//! `z_i = Φ⁻¹(F_i(x_i))`. The scores get a [`Gaussian`] `N(0, R)` with `R` their sample
//! correlation (the marginals of `z` are standard normal by construction; independent normals
//! along the principal axes of `R`); a draw is `z ~ N(0, R)`, `x_i = F_i⁻¹(Φ(z_i))`.
//! The correlation of `z` is estimated from the transformed data directly (not from the
//! Nataf integral equation on the correlation of `x`).

use super::gaussian::Gaussian;
use super::kde::{check_points, Kde};
use crate::error::{Error, Result};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use statrs::function::erf::{erfc, erfc_inv};
use std::f64::consts::SQRT_2;

/// Standard normal CDF `Φ`.
pub fn norm_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / SQRT_2)
}

/// Standard normal quantile `Φ⁻¹(u)`, `u ∈ (0, 1)`.
pub fn norm_quantile(u: f64) -> f64 {
    -SQRT_2 * erfc_inv(2.0 * u)
}

/// The Nataf model: per-component KDE marginals and a Gaussian in normal scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nataf {
    /// One-dimensional KDE of each component (points sorted ascending).
    pub marginals: Vec<Kde>,
    /// The Gaussian of the normal scores `z`.
    pub gaussian: Gaussian,
}

impl Nataf {
    /// Fits the marginals and the Gaussian of the normal scores.
    ///
    /// # Errors
    /// [`crate::Error::Empty`] for fewer than 2 points; ragged or non-finite points.
    pub fn fit(points: &[Vec<f64>]) -> Result<Nataf> {
        let m = check_points(points, 2, "Nataf model")?;
        let n = points.len();
        let marginals =
            (0..m).map(|i| Kde::sorted_1d(points.iter().map(|p| p[i]).collect(), Kde::scott(n, 1))).collect::<Result<Vec<_>>>()?;
        let z: Vec<Vec<f64>> = points
            .iter()
            .map(|p| p.iter().zip(&marginals).map(|(x, k)| norm_quantile(k.cdf_1d(*x).clamp(1e-300, 1.0 - 1e-16))).collect())
            .collect();
        // the scores are standard normal by construction: keep the correlation only
        let cov = Gaussian::fit(&z)?.covariance();
        let sd: Vec<f64> = (0..m).map(|i| cov[(i, i)].max(1e-300).sqrt()).collect();
        let corr = nalgebra::DMatrix::from_fn(m, m, |a, b| if a == b { 1.0 } else { cov[(a, b)] / (sd[a] * sd[b]) });
        Ok(Nataf { marginals, gaussian: Gaussian::from_covariance(vec![0.0; m], corr) })
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.marginals.len()
    }

    /// Checks a Nataf model read from a file: `dim` sorted one-dimensional marginals and a
    /// `dim`-dimensional Gaussian.
    ///
    /// # Errors
    /// [`Error::Parse`] saying which part of `what` is wrong.
    pub fn validate(&self, dim: usize, what: &str) -> Result<()> {
        if self.marginals.len() != dim {
            return Err(Error::Parse(format!("{what}: {} marginals, the density has dimension {dim}", self.marginals.len())));
        }
        for (i, k) in self.marginals.iter().enumerate() {
            k.validate_1d(&format!("{what} marginal {i}"))?;
        }
        self.gaussian.validate(dim, &format!("{what} Gaussian"))
    }

    /// One draw; `scratch` has length `dim`.
    pub fn sample_into(&self, rng: &mut ChaCha8Rng, out: &mut [f64], scratch: &mut [f64]) {
        self.gaussian.sample_into(rng, out, scratch);
        for (o, k) in out.iter_mut().zip(&self.marginals) {
            *o = k.quantile_1d(norm_cdf(*o));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::normal_vec;
    use rand::{Rng, SeedableRng};

    #[test]
    fn normal_quantile_round_trip() {
        for u in [1e-12, 0.025, 0.5, 0.9, 1.0 - 1e-10] {
            assert!((norm_cdf(norm_quantile(u)) / u - 1.0).abs() < 1e-9);
        }
        assert!((norm_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-12);
    }

    #[test]
    fn keeps_skewed_marginals_and_rank_correlation() {
        // x0 exponential, x1 = x0 + small noise (strong monotone dependence), x2 uniform
        let mut r = ChaCha8Rng::seed_from_u64(3);
        let pts: Vec<Vec<f64>> = (0..2000)
            .map(|_| {
                let e: f64 = -r.gen_range(1e-12f64..1.0).ln();
                let mut z = [0.0];
                normal_vec(&mut r, &mut z);
                vec![e, e + 0.1 * z[0], r.gen_range(0.0..1.0)]
            })
            .collect();
        let model = Nataf::fit(&pts).unwrap();
        let mut s = [0.0; 3];
        let mut o = [0.0; 3];
        let draws: Vec<[f64; 3]> = (0..4000)
            .map(|_| {
                model.sample_into(&mut r, &mut o, &mut s);
                o
            })
            .collect();
        // each marginal of the draws follows the fitted KDE marginal: KS distance to its CDF
        // below 1.63/√4000 = 0.026 (the 1% critical value)
        for i in 0..3 {
            let mut x: Vec<f64> = draws.iter().map(|d| d[i]).collect();
            x.sort_by(f64::total_cmp);
            let ks = x
                .iter()
                .enumerate()
                .map(|(j, &v)| {
                    let f = model.marginals[i].cdf_1d(v);
                    (f - j as f64 / 4000.0).abs().max((f - (j + 1) as f64 / 4000.0).abs())
                })
                .fold(0.0, f64::max);
            assert!(ks < 0.026, "marginal {i}: KS {ks}");
        }
        // and the exponential stays skewed: median below the mean
        let mut x0: Vec<f64> = draws.iter().map(|d| d[0]).collect();
        x0.sort_by(f64::total_cmp);
        assert!(x0[2000] < x0.iter().sum::<f64>() / 4000.0 - 0.15);
        // uniform marginal stays in [0, 1] up to the kernel width
        assert!(draws.iter().all(|d| d[2] > -0.2 && d[2] < 1.2));
        // dependence kept: x1 − x0 small
        let spread = draws.iter().map(|d| (d[1] - d[0]).powi(2)).sum::<f64>() / 4000.0;
        assert!(spread < 0.1, "mean (x1-x0)^2 = {spread}");
    }
}
