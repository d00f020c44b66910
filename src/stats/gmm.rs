//! Gaussian mixture clustering by expectation–maximisation with full covariances
//! (thesis 4.3, eq. 4.33) and the Bayesian information criterion (eq. 4.38).
//!
//! Conventions follow scikit-learn's `GaussianMixture(covariance_type="full")` where the
//! thesis is silent: each restart starts from the responsibilities of a one-restart K-Means
//! (seeded), adds `reg_covar` to every covariance diagonal, iterates until the mean
//! log-likelihood per sample changes by less than `tol` (or `max_iter` steps), and the
//! restart with the highest final mean log-likelihood is kept. Restart r uses the ChaCha8
//! stream `(seed, r)`.
//!
//! `BIC = p ln N − 2 Σ_j ln f(x_j; Θ)` with `p = (k − 1) + k m + k m(m + 1)/2` free parameters.

use super::kmeans::{kmeans, KMeansOptions};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Options of [`gmm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmmOptions {
    /// Restarts (the thesis uses 10).
    pub n_init: usize,
    /// Maximum EM iterations per restart.
    pub max_iter: usize,
    /// Convergence threshold on the change of the mean log-likelihood.
    pub tol: f64,
    /// Added to covariance diagonals (keeps them positive definite).
    pub reg_covar: f64,
    /// Seed of the initialisations.
    pub seed: u64,
}

impl Default for GmmOptions {
    fn default() -> Self {
        GmmOptions { n_init: 10, max_iter: 100, tol: 1e-3, reg_covar: 1e-6, seed: 0 }
    }
}

/// A fitted Gaussian mixture.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    /// Mixing weights (sum 1).
    pub weights: Vec<f64>,
    /// Means, one row per component.
    pub means: DMatrix<f64>,
    /// Full covariances, one per component.
    pub covariances: Vec<DMatrix<f64>>,
    /// Mean log-likelihood per sample of the training data at the fit.
    pub mean_log_likelihood: f64,
    /// Whether EM met `tol` before `max_iter`.
    pub converged: bool,
    /// EM iterations of the kept restart.
    pub n_iter: usize,
}

/// Per-component Cholesky factor and log-determinant.
struct Comp {
    linv: DMatrix<f64>,
    half_logdet: f64,
}

fn factor(c: &DMatrix<f64>, i: usize) -> Result<Comp> {
    let m = c.nrows();
    let ch = c
        .clone()
        .cholesky()
        .ok_or_else(|| Error::Numeric(format!("GMM: covariance of component {i} is not positive definite; raise reg_covar")))?;
    let l = ch.l();
    let half_logdet = l.diagonal().iter().map(|v| v.ln()).sum::<f64>();
    let linv = l.solve_lower_triangular(&DMatrix::identity(m, m)).ok_or_else(|| Error::Numeric(format!("GMM: singular covariance {i}")))?;
    Ok(Comp { linv, half_logdet })
}

/// `ln(w_k N(x_j; μ_k, Σ_k))` for all j, k (N × K).
fn weighted_log_prob(x: &DMatrix<f64>, g: &Gmm) -> Result<DMatrix<f64>> {
    let (n, m) = x.shape();
    let k = g.weights.len();
    let mut out = DMatrix::zeros(n, k);
    for kk in 0..k {
        let c = factor(&g.covariances[kk], kk)?;
        let mut xc = x.transpose();
        for j in 0..n {
            for i in 0..m {
                xc[(i, j)] -= g.means[(kk, i)];
            }
        }
        let y = &c.linv * xc;
        let base = g.weights[kk].ln() - 0.5 * m as f64 * (2.0 * PI).ln() - c.half_logdet;
        for j in 0..n {
            out[(j, kk)] = base - 0.5 * y.column(j).norm_squared();
        }
    }
    Ok(out)
}

/// Row-wise log-sum-exp: `ln Σ_k exp(a_jk)`.
fn logsumexp_rows(a: &DMatrix<f64>) -> DVector<f64> {
    DVector::from_fn(a.nrows(), |j, _| {
        let mx = a.row(j).max();
        if !mx.is_finite() {
            return mx;
        }
        mx + a.row(j).iter().map(|v| (v - mx).exp()).sum::<f64>().ln()
    })
}

/// M-step from responsibilities `r` (N × K).
fn m_step(x: &DMatrix<f64>, r: &DMatrix<f64>, reg: f64) -> Gmm {
    let (n, m) = x.shape();
    let k = r.ncols();
    let nk: Vec<f64> = (0..k).map(|kk| r.column(kk).sum() + 10.0 * f64::EPSILON).collect();
    let means = DMatrix::from_fn(k, m, |kk, i| (0..n).map(|j| r[(j, kk)] * x[(j, i)]).sum::<f64>() / nk[kk]);
    let mut covs = Vec::with_capacity(k);
    for kk in 0..k {
        let mut d = x.clone();
        for j in 0..n {
            let s = r[(j, kk)].sqrt();
            for i in 0..m {
                d[(j, i)] = (d[(j, i)] - means[(kk, i)]) * s;
            }
        }
        let mut c = d.transpose() * d / nk[kk];
        for i in 0..m {
            c[(i, i)] += reg;
        }
        covs.push(c);
    }
    Gmm {
        weights: nk.iter().map(|v| v / n as f64).collect(),
        means,
        covariances: covs,
        mean_log_likelihood: f64::NEG_INFINITY,
        converged: false,
        n_iter: 0,
    }
}

/// Fits a `k`-component Gaussian mixture to `x` (rows = samples).
///
/// # Errors
/// [`Error::Param`] for k = 0, [`Error::Empty`] for fewer samples than components,
/// [`Error::Numeric`] for non-finite input or a degenerate covariance.
///
/// # Performance
/// `O(n_init · iterations · N k m²)`.
pub fn gmm(x: &DMatrix<f64>, k: usize, o: &GmmOptions) -> Result<Gmm> {
    if k == 0 {
        return Err(Error::Param("a Gaussian mixture needs at least 1 component".into()));
    }
    if x.nrows() < k.max(2) {
        return Err(Error::Empty(format!("{} samples cannot fit {k} Gaussian components", x.nrows())));
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numeric("GMM input has a non-finite entry".into()));
    }
    let n = x.nrows();
    let mut best: Option<Gmm> = None;
    for r in 0..o.n_init.max(1) {
        let km = kmeans(
            x,
            k,
            &KMeansOptions {
                n_init: 1,
                seed: o.seed.wrapping_add(0x9e37_79b9_7f4a_7c15).wrapping_add(r as u64),
                ..KMeansOptions::default()
            },
        )?;
        let mut resp = DMatrix::zeros(n, k);
        for (j, &l) in km.labels.iter().enumerate() {
            resp[(j, l)] = 1.0;
        }
        let mut g = m_step(x, &resp, o.reg_covar);
        let mut prev = f64::NEG_INFINITY;
        let mut converged = false;
        let mut it = 0;
        let mut ll = prev;
        while it < o.max_iter {
            it += 1;
            // E step
            let wlp = weighted_log_prob(x, &g)?;
            let lse = logsumexp_rows(&wlp);
            ll = lse.sum() / n as f64;
            for j in 0..n {
                for kk in 0..k {
                    resp[(j, kk)] = (wlp[(j, kk)] - lse[j]).exp();
                }
            }
            // M step
            g = m_step(x, &resp, o.reg_covar);
            if (ll - prev).abs() < o.tol {
                converged = true;
                break;
            }
            prev = ll;
        }
        // the likelihood of the final parameters (as scikit-learn's score)
        let final_ll = logsumexp_rows(&weighted_log_prob(x, &g)?).sum() / n as f64;
        let _ = ll;
        g.mean_log_likelihood = final_ll;
        g.converged = converged;
        g.n_iter = it;
        if best.as_ref().is_none_or(|b| final_ll > b.mean_log_likelihood) {
            best = Some(g);
        }
    }
    Ok(best.expect("n_init ≥ 1"))
}

impl Gmm {
    /// Number of components.
    pub fn n_components(&self) -> usize {
        self.weights.len()
    }

    /// Dimension of the data.
    pub fn dim(&self) -> usize {
        self.means.ncols()
    }

    /// Free parameters `p = (k − 1) + k m + k m(m + 1)/2`.
    pub fn n_parameters(&self) -> usize {
        let (k, m) = (self.n_components(), self.dim());
        k - 1 + k * m + k * m * (m + 1) / 2
    }

    /// `ln f(x_j; Θ)` per sample.
    ///
    /// # Errors
    /// [`Error::Mismatch`] for a wrong column count; [`Error::Numeric`] as [`gmm`].
    pub fn log_density(&self, x: &DMatrix<f64>) -> Result<DVector<f64>> {
        if x.ncols() != self.dim() {
            return Err(Error::Mismatch(format!("data have {} columns, the mixture {}", x.ncols(), self.dim())));
        }
        Ok(logsumexp_rows(&weighted_log_prob(x, self)?))
    }

    /// Most probable component of each sample (eq. 4.33).
    ///
    /// # Errors
    /// As [`Gmm::log_density`].
    pub fn predict(&self, x: &DMatrix<f64>) -> Result<Vec<usize>> {
        if x.ncols() != self.dim() {
            return Err(Error::Mismatch(format!("data have {} columns, the mixture {}", x.ncols(), self.dim())));
        }
        let w = weighted_log_prob(x, self)?;
        Ok((0..x.nrows()).map(|j| w.row(j).transpose().argmax().0).collect())
    }

    /// `BIC = p ln N − 2 Σ ln f(x_j; Θ)` (eq. 4.38) on `x`.
    ///
    /// # Errors
    /// As [`Gmm::log_density`].
    pub fn bic(&self, x: &DMatrix<f64>) -> Result<f64> {
        let ll = self.log_density(x)?.sum();
        Ok(self.n_parameters() as f64 * (x.nrows() as f64).ln() - 2.0 * ll)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn recovers_two_known_gaussians() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 4000;
        let mut rows = Vec::new();
        let mut truth = Vec::new();
        for j in 0..n {
            let (a, b): (f64, f64) = (StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng));
            if j % 4 == 0 {
                rows.extend([8.0 + 0.5 * a, 1.0 + 2.0 * b]);
                truth.push(1);
            } else {
                // correlated: x = a, y = 0.8 a + 0.6 b (var 1, cov 0.8)
                rows.extend([a, 0.8 * a + 0.6 * b]);
                truth.push(0);
            }
        }
        let x = DMatrix::from_row_slice(n, 2, &rows);
        let g = gmm(&x, 2, &GmmOptions::default()).unwrap();
        let big = if g.weights[0] > g.weights[1] { 0 } else { 1 };
        // sampling errors at N = 4000 are ~2–3%: bounds of 0.03 and 10%
        assert!((g.weights[big] - 0.75).abs() < 0.03);
        let c = &g.covariances[big];
        assert!((c[(0, 1)] - 0.8).abs() < 0.08 && (c[(0, 0)] - 1.0).abs() < 0.1 && (c[(1, 1)] - 1.0).abs() < 0.1, "{c}");
        let o = &g.covariances[1 - big];
        assert!((o[(0, 0)] - 0.25).abs() < 0.025 && (o[(1, 1)] - 4.0).abs() < 0.4, "{o}");
        let labels = g.predict(&x).unwrap();
        let ari = crate::stats::silhouette::adjusted_rand_index(&labels, &truth).unwrap();
        assert!(ari > 0.99, "ARI {ari}");
        // BIC by its definition
        let bic = g.bic(&x).unwrap();
        assert_eq!(g.n_parameters(), 11);
        assert!((bic - (11.0 * (n as f64).ln() - 2.0 * n as f64 * g.mean_log_likelihood)).abs() < 1e-6 * bic.abs());
    }

    #[test]
    fn one_component_is_the_sample_gaussian() {
        let x = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 2.0, 1.0]);
        let g = gmm(&x, 1, &GmmOptions { reg_covar: 0.0, ..GmmOptions::default() }).unwrap();
        assert!((g.means[(0, 0)] - 1.0).abs() < 1e-15 && (g.means[(0, 1)] - 0.5).abs() < 1e-15);
        let c = &g.covariances[0];
        assert!((c[(0, 0)] - 1.0).abs() < 1e-15 && (c[(1, 1)] - 0.25).abs() < 1e-15 && c[(0, 1)].abs() < 1e-15);
        // log density of the sample mean: −ln(2π) − ½ ln det Σ
        let ld = g.log_density(&DMatrix::from_row_slice(1, 2, &[1.0, 0.5])).unwrap()[0];
        assert!((ld - (-(2.0 * PI).ln() - 0.5 * 0.25f64.ln())).abs() < 1e-14);
    }

    #[test]
    fn bad_input() {
        assert!(gmm(&DMatrix::zeros(1, 2), 1, &GmmOptions::default()).is_err());
        assert!(gmm(&DMatrix::zeros(5, 2), 0, &GmmOptions::default()).is_err());
        let mut x = DMatrix::from_element(5, 2, 1.0);
        x[(0, 0)] = f64::NAN;
        assert!(matches!(gmm(&x, 1, &GmmOptions::default()), Err(Error::Numeric(_))));
    }
}
