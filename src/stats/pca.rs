//! Principal component analysis (thesis 4.2): the affine subspace that minimises the
//! reconstruction loss (eq. 4.20).
//!
//! Input: a data matrix with one row per sample (for the thesis, the relative perturbations
//! `ĉ1..ĉ{d−1}` of each grain: see [`crate::stats::normalize`]). Conventions:
//! * the mean is `μ = (1/N) Σ x⁽ʲ⁾` (eq. 4.21);
//! * the covariance is `Σ = (1/N) Σ (x⁽ʲ⁾ − μ)(x⁽ʲ⁾ − μ)ᵀ` (eq. 4.22, divisor **N**, not N − 1
//!   as scikit-learn's `explained_variance_`; ratios such as CV(q) are the same);
//! * the principal axes are the eigenvectors of Σ, stored as the **columns** of
//!   [`Pca::components`], in descending order of their eigenvalues σ²ᵢ ([`Pca::variances`]);
//! * the sign of each axis is fixed so that its entry of largest magnitude is positive
//!   (deterministic output, independent of the eigen-solver's choice);
//! * principal components (scores) are `z = Qᵀ(x − μ)` (eq. 4.18), a row per sample.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// A fitted PCA.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// Mean `μ` (length d).
    pub mean: DVector<f64>,
    /// Principal axes as columns (d × d, orthonormal), by descending variance.
    pub components: DMatrix<f64>,
    /// Eigenvalues `σ²ᵢ` of the covariance (divisor N), descending, clamped at 0.
    pub variances: DVector<f64>,
    /// Number of samples the fit used.
    pub n_samples: usize,
}

impl Pca {
    /// Fits a PCA to `x` (rows = samples).
    ///
    /// # Errors
    /// [`Error::Empty`] for fewer than 2 rows or no columns; [`Error::Numeric`] for a
    /// non-finite entry (named by row and column).
    ///
    /// # Performance
    /// `O(N d² + d³)`: the covariance by one matrix product, then a symmetric eigen-solve.
    pub fn fit(x: &DMatrix<f64>) -> Result<Pca> {
        let (n, d) = x.shape();
        if n < 2 || d == 0 {
            return Err(Error::Empty(format!("PCA needs at least 2 samples and 1 feature, got {n}×{d}")));
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numeric(format!("PCA input: entry at row {}, column {} is not finite", k % n, k / n)));
        }
        let mean = DVector::from_fn(d, |i, _| x.column(i).sum() / n as f64);
        let mut xc = x.clone();
        for i in 0..d {
            xc.column_mut(i).add_scalar_mut(-mean[i]);
        }
        let cov = (xc.transpose() * &xc) / n as f64;
        let eig = SymmetricEigen::new(cov);
        let mut order: Vec<usize> = (0..d).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let mut components = DMatrix::zeros(d, d);
        let mut variances = DVector::zeros(d);
        for (k, &o) in order.iter().enumerate() {
            let mut v = eig.eigenvectors.column(o).into_owned();
            let imax = v.iamax();
            if v[imax] < 0.0 {
                v.neg_mut();
            }
            components.set_column(k, &v);
            variances[k] = eig.eigenvalues[o].max(0.0);
        }
        Ok(Pca { mean, components, variances, n_samples: n })
    }

    /// Dimension d of the data.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Sum of all variances `Σ σ²ᵢ` (the trace of Σ).
    pub fn total_variance(&self) -> f64 {
        self.variances.sum()
    }

    /// `CV(q) = Σ_{i≤q} σ²ᵢ / Σ σ²ᵢ` for q = 1..d (eq. 4.26); entry `q − 1` is CV(q).
    /// All ones when the data have no variance at all.
    pub fn cumulative_variance(&self) -> Vec<f64> {
        let total = self.total_variance();
        let mut acc = 0.0;
        self.variances
            .iter()
            .map(|v| {
                acc += v;
                if total > 0.0 {
                    (acc / total).min(1.0)
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// The smallest m with `CV(m) ≥ fraction` (the thesis's selection rule, 5.1.1).
    ///
    /// # Errors
    /// [`Error::Param`] unless `0 < fraction ≤ 1`.
    pub fn components_for_variance(&self, fraction: f64) -> Result<usize> {
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(Error::Param(format!("variance fraction {fraction} must be in (0, 1]")));
        }
        let cv = self.cumulative_variance();
        // a relative slack of 1e-12 so that CV(d) = 1 − ε still meets fraction = 1
        Ok(cv.iter().position(|&c| c >= fraction * (1.0 - 1e-12)).map_or(cv.len(), |k| k + 1))
    }

    fn check_m(&self, m: usize) -> Result<()> {
        if m == 0 || m > self.dim() {
            return Err(Error::Param(format!("number of components m = {m} must be in 1..={}", self.dim())));
        }
        Ok(())
    }

    /// Scores `Z = (X − 1μᵀ) Q_m` (eq. 4.18; rows = samples, m columns).
    ///
    /// # Errors
    /// [`Error::Param`] for m outside 1..=d, [`Error::Mismatch`] for a wrong column count.
    pub fn project(&self, x: &DMatrix<f64>, m: usize) -> Result<DMatrix<f64>> {
        self.check_m(m)?;
        if x.ncols() != self.dim() {
            return Err(Error::Mismatch(format!("data have {} columns, the PCA was fitted on {}", x.ncols(), self.dim())));
        }
        let mut xc = x.clone();
        for i in 0..self.dim() {
            xc.column_mut(i).add_scalar_mut(-self.mean[i]);
        }
        Ok(xc * self.components.columns(0, m))
    }

    /// Back-projection `Ŵ = Z Q_mᵀ + 1μᵀ` (eq. 4.19) of scores with m = `z.ncols()` columns.
    ///
    /// # Errors
    /// [`Error::Param`] when `z` has 0 or more than d columns.
    pub fn back_project(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let m = z.ncols();
        self.check_m(m)?;
        let mut w = z * self.components.columns(0, m).transpose();
        for i in 0..self.dim() {
            w.column_mut(i).add_scalar_mut(self.mean[i]);
        }
        Ok(w)
    }

    /// Reconstruction loss `R = (1/N) ‖X − Ŵ‖²_F` (eq. 4.20) of `x` with m components.
    /// On the fitting data it equals `Σ_{i>m} σ²ᵢ = (1 − CV(m)) Σ σ²ᵢ` (thesis A.2).
    ///
    /// # Errors
    /// As [`Pca::project`].
    pub fn reconstruction_loss(&self, x: &DMatrix<f64>, m: usize) -> Result<f64> {
        let w = self.back_project(&self.project(x, m)?)?;
        Ok((x - w).norm_squared() / x.nrows() as f64)
    }

    /// The same PCA keeping only the first m axes (for storage in a model).
    ///
    /// # Errors
    /// [`Error::Param`] for m outside 1..=d.
    pub fn truncated(&self, m: usize) -> Result<Pca> {
        self.check_m(m)?;
        Ok(Pca {
            mean: self.mean.clone(),
            components: self.components.columns(0, m).into_owned(),
            variances: self.variances.rows(0, m).into_owned(),
            n_samples: self.n_samples,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    /// Samples of a Gaussian with known axes and variances: x = μ + R diag(s) g.
    fn known(n: usize) -> (DMatrix<f64>, DMatrix<f64>, Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (a, b) = (0.6f64, 0.3f64);
        // a rotation about z by a then about x by b
        let rz = DMatrix::from_row_slice(3, 3, &[a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0]);
        let rx = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, b.cos(), -b.sin(), 0.0, b.sin(), b.cos()]);
        let r = rx * rz;
        let s = vec![3.0, 1.0, 0.2];
        let mu = vec![1.0, -2.0, 0.5];
        let mut x = DMatrix::zeros(n, 3);
        for j in 0..n {
            let g = DVector::from_fn(3, |i, _| s[i] * rng.sample::<f64, _>(StandardNormal));
            let v = &r * g;
            for i in 0..3 {
                x[(j, i)] = v[i] + mu[i];
            }
        }
        (x, r, s, mu)
    }

    #[test]
    fn recovers_known_axes_and_variances() {
        let (x, r, s, mu) = known(20000);
        let p = Pca::fit(&x).unwrap();
        for i in 0..3 {
            // sampling error of a variance estimate ~ σ²·√(2/N) ≈ 1% at N = 20000: 4% bound
            assert!((p.variances[i] / (s[i] * s[i]) - 1.0).abs() < 0.04, "σ²_{i} = {}", p.variances[i]);
            let dot = p.components.column(i).dot(&r.column(i)).abs();
            assert!(dot > 0.999, "axis {i}: |cos| = {dot}");
            assert!((p.mean[i] - mu[i]).abs() < 4.0 * s[0] / (20000f64).sqrt());
        }
        // orthonormal axes
        let g = p.components.transpose() * &p.components;
        assert!((g - DMatrix::identity(3, 3)).abs().max() < 1e-12);
    }

    #[test]
    fn loss_is_the_discarded_variance_and_full_back_projection_is_exact() {
        let (x, _, _, _) = known(500);
        let p = Pca::fit(&x).unwrap();
        let cv = p.cumulative_variance();
        for m in 1..=3 {
            let loss = p.reconstruction_loss(&x, m).unwrap();
            let expect = (1.0 - cv[m - 1]) * p.total_variance(); // thesis A.2
            assert!((loss - expect).abs() < 1e-10 * p.total_variance(), "m={m}: {loss} vs {expect}");
        }
        let back = p.back_project(&p.project(&x, 3).unwrap()).unwrap();
        assert!((back - &x).abs().max() < 1e-12);
        assert!((cv[2] - 1.0).abs() < 1e-15);
        assert_eq!(p.components_for_variance(1.0).unwrap(), 3);
        assert_eq!(p.components_for_variance(cv[0]).unwrap(), 1);
        assert_eq!(p.components_for_variance(cv[0] + 1e-9).unwrap(), 2);
    }

    #[test]
    fn matches_the_direct_covariance_definition() {
        // eigenpairs satisfy Σ q = σ² q with Σ computed entry by entry (eq. 4.22)
        let (x, _, _, _) = known(300);
        let p = Pca::fit(&x).unwrap();
        let n = x.nrows() as f64;
        let mut cov = DMatrix::zeros(3, 3);
        for a in 0..3 {
            for b in 0..3 {
                cov[(a, b)] = (0..x.nrows()).map(|j| (x[(j, a)] - p.mean[a]) * (x[(j, b)] - p.mean[b])).sum::<f64>() / n;
            }
        }
        for k in 0..3 {
            let q = p.components.column(k);
            assert!((&cov * q - q * p.variances[k]).norm() < 1e-10);
        }
    }

    #[test]
    fn bad_input() {
        assert!(matches!(Pca::fit(&DMatrix::zeros(1, 3)), Err(Error::Empty(_))));
        let mut x = DMatrix::from_element(3, 2, 1.0);
        x[(2, 1)] = f64::INFINITY;
        assert!(matches!(Pca::fit(&x), Err(Error::Numeric(ref m)) if m.contains("row 2, column 1")));
        let p = Pca::fit(&DMatrix::from_row_slice(3, 2, &[0.0, 1.0, 1.0, 0.0, 2.0, 2.0])).unwrap();
        assert!(p.project(&DMatrix::zeros(1, 3), 1).is_err());
        assert!(p.project(&DMatrix::zeros(1, 2), 3).is_err());
        assert!(p.components_for_variance(0.0).is_err());
    }
}
