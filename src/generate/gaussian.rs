//! The multivariate Gaussian model (thesis 4.4.2): independent normal principal components.
//!
//! On the whole population the PCA components are uncorrelated, so the fitted covariance is
//! diagonal and the model is the geology literature's "independent normal PCs". Inside a
//! cluster (or with the size coordinate appended) the covariance is full; the model then
//! samples independent normals along *that* covariance's own principal axes,
//! `x = μ + V Λ^½ ξ`, which is the same distribution. The factor `A = V Λ^½` (eigenvalues
//! clipped at 0) is stored, so a singular covariance (fewer points than dimensions) is fine.

use super::kde::{check_points, check_rows};
use super::normal_vec;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, SymmetricEigen};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// `N(μ, A Aᵀ)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gaussian {
    /// Mean `μ`.
    pub mean: Vec<f64>,
    /// Factor `A` (rows), `Σ = A Aᵀ`, `A = V Λ^½`.
    pub factor: Vec<Vec<f64>>,
}

impl Gaussian {
    /// Fits mean and covariance (divisor `N − 1`, as numpy's `cov`) to `points`.
    ///
    /// # Errors
    /// [`crate::Error::Empty`] for fewer than 2 points; ragged or non-finite points.
    pub fn fit(points: &[Vec<f64>]) -> Result<Gaussian> {
        let m = check_points(points, 2, "Gaussian model")?;
        let n = points.len() as f64;
        let mean: Vec<f64> = (0..m).map(|i| points.iter().map(|p| p[i]).sum::<f64>() / n).collect();
        let mut c = DMatrix::<f64>::zeros(m, m);
        for p in points {
            for a in 0..m {
                let da = p[a] - mean[a];
                for b in 0..=a {
                    c[(a, b)] += da * (p[b] - mean[b]);
                }
            }
        }
        for a in 0..m {
            for b in 0..a {
                c[(b, a)] = c[(a, b)];
            }
        }
        c /= n - 1.0;
        Ok(Gaussian::from_covariance(mean, c))
    }

    /// `N(mean, cov)`.
    pub fn from_covariance(mean: Vec<f64>, cov: DMatrix<f64>) -> Gaussian {
        let m = mean.len();
        let e = SymmetricEigen::new(cov);
        let factor = (0..m).map(|i| (0..m).map(|a| e.eigenvectors[(i, a)] * e.eigenvalues[a].max(0.0).sqrt()).collect()).collect();
        Gaussian { mean, factor }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Checks a Gaussian read from a file: `mean` of length `dim` and a `dim × dim` factor,
    /// all finite.
    ///
    /// # Errors
    /// [`Error::Parse`] saying which field of `what` is wrong.
    pub fn validate(&self, dim: usize, what: &str) -> Result<()> {
        if self.mean.len() != dim || self.factor.len() != dim {
            return Err(Error::Parse(format!(
                "{what}: mean of {} and factor of {} rows, the density has dimension {dim}",
                self.mean.len(),
                self.factor.len()
            )));
        }
        check_rows(std::slice::from_ref(&self.mean), dim, "mean", what)?;
        check_rows(&self.factor, dim, "factor row", what)
    }

    /// The covariance `A Aᵀ`.
    pub fn covariance(&self) -> DMatrix<f64> {
        let m = self.dim();
        let a = DMatrix::from_fn(m, m, |i, j| self.factor[i][j]);
        &a * a.transpose()
    }

    /// One draw `μ + A ξ`; `scratch` has length `dim`.
    pub fn sample_into(&self, rng: &mut ChaCha8Rng, out: &mut [f64], scratch: &mut [f64]) {
        normal_vec(rng, scratch);
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.mean[i] + self.factor[i].iter().zip(scratch.iter()).map(|(a, x)| a * x).sum::<f64>();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn recovers_mean_and_covariance() {
        let truth = Gaussian::from_covariance(
            vec![1.0, -2.0, 0.5],
            DMatrix::from_row_slice(3, 3, &[2.0, 0.6, 0.0, 0.6, 1.0, -0.3, 0.0, -0.3, 0.5]),
        );
        let mut r = ChaCha8Rng::seed_from_u64(1);
        let mut s = [0.0; 3];
        let pts: Vec<Vec<f64>> = (0..100_000)
            .map(|_| {
                let mut o = vec![0.0; 3];
                truth.sample_into(&mut r, &mut o, &mut s);
                o
            })
            .collect();
        let g = Gaussian::fit(&pts).unwrap();
        let (c, t) = (g.covariance(), truth.covariance());
        for i in 0..3 {
            assert!((g.mean[i] - truth.mean[i]).abs() < 0.02);
            for j in 0..3 {
                assert!((c[(i, j)] - t[(i, j)]).abs() < 0.03, "cov[{i}][{j}] {} vs {}", c[(i, j)], t[(i, j)]);
            }
        }
    }

    #[test]
    fn singular_covariance_is_fine() {
        // 2 points in 3-D: rank-1 covariance; draws stay on the line through them
        let g = Gaussian::fit(&[vec![0.0, 0.0, 0.0], vec![1.0, 2.0, 3.0]]).unwrap();
        let mut r = ChaCha8Rng::seed_from_u64(2);
        let (mut o, mut s) = ([0.0; 3], [0.0; 3]);
        for _ in 0..100 {
            g.sample_into(&mut r, &mut o, &mut s);
            let t = o[0] - 0.5;
            assert!((o[1] - 1.0 - 2.0 * t).abs() < 1e-6 && (o[2] - 1.5 - 3.0 * t).abs() < 1e-6, "{o:?}");
        }
    }
}
