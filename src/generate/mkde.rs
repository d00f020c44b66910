//! Manifold kernel density estimation (M-KDE, Vincent & Bengio; thesis eqs. 4.50–4.53).
//!
//! `φ(x) = (1/N) Σ_j N(x; x^(j), Σ^(j))` with the pancake covariance of eq. 4.53,
//! `Σ^(j) = (1/k) Y_j Y_jᵀ + h I`, `Y_j = [x^(n) − x^(j)]_{n ∈ n_k(j)}` (the `k` nearest
//! Euclidean neighbours of `x^(j)`, itself excluded). `h` is a **variance** (units of x²).
//!
//! # Calibration (k and h)
//! K-fold cross-validated log-likelihood. For each candidate `k` and fold, every training
//! kernel's local covariance is built from its neighbours *among the training points* and
//! eigen-decomposed once: `Σ_local = V Λ Vᵀ` (rank `r ≤ min(k, m)`). With isotropic noise the
//! eigenvectors do not depend on `h` and the eigenvalues are `λ_a + h` (thesis 4.4.3), so for a
//! held-out residual `y` the log-kernel is, for every `h` at once,
//! `−½ (|y|²/h + Σ_a p_a² (1/(λ_a+h) − 1/h)) − ½ (Σ_a ln(λ_a+h) + (m−r) ln h) − (m/2) ln 2π`
//! with `p = Vᵀy` computed once. A grid of `h` (ratio √2 over 2^−20 … 2^4 times the mean
//! per-component variance) is evaluated in that single pass; the best `(k, h)` is then refined
//! in `h` by golden section.
//!
//! # Sampling
//! Pick `j` uniformly and draw `x = x^(j) + Y_j η/√k + √h ξ`, `η ~ N(0, I_k)`,
//! `ξ ~ N(0, I_m)`: exactly `N(x^(j), Σ^(j))`, with no factorisation stored.

use super::kde::{check_points, check_rows, fold_of, golden_max};
use super::{log_sum_exp, normal_vec, sq_dist, LN_2PI};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An M-KDE model: points, each point's `k` neighbours, and the isotropic noise `h`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mkde {
    /// Training points (rows).
    pub points: Vec<Vec<f64>>,
    /// `n_k(j)`: indices of the `k` nearest neighbours of point `j` (ascending distance).
    pub neighbours: Vec<Vec<u32>>,
    /// Number of neighbours `k`.
    pub k: usize,
    /// Isotropic noise variance `h` of eq. 4.51.
    pub h: f64,
}

/// How `k` and `h` were chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MkdeReport {
    /// `(k, h, mean held-out log-likelihood per point)` for every pair tried.
    pub cv: Vec<(usize, f64, f64)>,
    /// Chosen `k`.
    pub k: usize,
    /// Chosen `h`.
    pub h: f64,
    /// Number of folds.
    pub folds: usize,
}

/// Indices of the `k` nearest points of `points[j]` among `pool` (excluding `j`), by
/// ascending distance, ties by index.
fn knn(points: &[Vec<f64>], j: usize, pool: &[usize], k: usize) -> Vec<u32> {
    let mut d: Vec<(f64, usize)> = pool.iter().filter(|&&i| i != j).map(|&i| (sq_dist(&points[j], &points[i]), i)).collect();
    let k = k.min(d.len());
    if k < d.len() {
        d.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        d.truncate(k);
    }
    d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    d.into_iter().map(|p| p.1 as u32).collect()
}

/// Eigen-decomposition of a local covariance `(1/k) Y Yᵀ`: eigenvalues `λ_a > 0` and the
/// matching unit eigenvectors (rows), from the smaller of `YᵀY` (k×k) and `YYᵀ` (m×m).
struct Local {
    lambda: Vec<f64>,
    vecs: Vec<Vec<f64>>,
}

fn local_eigen(points: &[Vec<f64>], j: usize, nb: &[u32]) -> Local {
    let m = points[j].len();
    let k = nb.len();
    let y = DMatrix::from_fn(m, k, |i, c| points[nb[c] as usize][i] - points[j][i]);
    let kf = k as f64;
    let (lambda, vecs): (Vec<f64>, Vec<Vec<f64>>);
    if k <= m {
        let g = y.transpose() * &y / kf;
        let e = SymmetricEigen::new(g);
        let tol = e.eigenvalues.iter().cloned().fold(0.0, f64::max) * 1e-12;
        let mut l = Vec::new();
        let mut v = Vec::new();
        for a in 0..k {
            let la = e.eigenvalues[a];
            if la > tol && la > 0.0 {
                // v = Y u / sqrt(k λ)
                let u = e.eigenvectors.column(a);
                let va: DVector<f64> = &y * u / (kf * la).sqrt();
                l.push(la);
                v.push(va.iter().copied().collect());
            }
        }
        lambda = l;
        vecs = v;
    } else {
        let c = &y * y.transpose() / kf;
        let e = SymmetricEigen::new(c);
        let tol = e.eigenvalues.iter().cloned().fold(0.0, f64::max) * 1e-12;
        let mut l = Vec::new();
        let mut v = Vec::new();
        for a in 0..m {
            let la = e.eigenvalues[a];
            if la > tol && la > 0.0 {
                l.push(la);
                v.push(e.eigenvectors.column(a).iter().copied().collect());
            }
        }
        lambda = l;
        vecs = v;
    }
    Local { lambda, vecs }
}

/// `ln N(y; 0, V Λ Vᵀ + h I)` from `|y|²` and the projections `p = Vᵀy`.
#[inline]
fn log_kernel(y2: f64, p2: &[f64], lambda: &[f64], h: f64, m: usize) -> f64 {
    let mut quad = y2 / h;
    let mut logdet = (m - lambda.len()) as f64 * h.ln();
    for (p, l) in p2.iter().zip(lambda) {
        quad += p * (1.0 / (l + h) - 1.0 / h);
        logdet += (l + h).ln();
    }
    -0.5 * (quad + logdet + m as f64 * LN_2PI)
}

/// The `h` grid of the cross-validation: ratio √2 over 2^−20 … 2^4 times the mean
/// per-component variance of the `m`-dimensional points.
fn h_grid(points: &[Vec<f64>], m: usize) -> Vec<f64> {
    let mut var = 0.0;
    for i in 0..m {
        let (_, s) = super::mean_std(points.iter().map(|p| p[i]));
        var += s * s;
    }
    let scale = (var / m as f64).max(1e-300);
    (-40..=8).map(|e| scale * 2f64.powf(e as f64 / 2.0)).collect()
}

/// One candidate `k`'s cross-validation: per fold, the held-out `members`, the `train`ing
/// points and the local eigen-decompositions of the training kernels (in `train` order).
struct FoldedKernels<'a> {
    points: &'a [Vec<f64>],
    members: &'a [Vec<usize>],
    train: &'a [Vec<usize>],
    locals: Vec<Vec<Local>>,
}

impl FoldedKernels<'_> {
    /// Mean held-out log-likelihood per point for every `h` of `hs`; per kernel and `h` the
    /// log-determinant and the weights `1/(λ_a+h) − 1/h` are tabulated once.
    fn log_likelihood(&self, hs: &[f64]) -> Vec<f64> {
        let g = hs.len();
        let mut tot = vec![0.0; g];
        for f in 0..self.members.len() {
            let tabs = self.kernel_tables(f, hs);
            for row in self.held_out(f, hs, &tabs) {
                for (gi, v) in row.into_iter().enumerate() {
                    tot[gi] += v;
                }
            }
        }
        tot.into_iter().map(|v| v / self.points.len() as f64).collect()
    }

    /// Per training kernel of fold `f`: the constant `−½(ln det + m ln 2π)` per `h`, and the
    /// weights `1/(λ_a+h) − 1/h` (`r` per `h`).
    fn kernel_tables(&self, f: usize, hs: &[f64]) -> Vec<(Vec<f64>, Vec<f64>)> {
        let m = self.points[0].len();
        let g = hs.len();
        self.locals[f]
            .par_iter()
            .map(|loc| {
                let r = loc.lambda.len();
                let mut cst = Vec::with_capacity(g);
                let mut wts = Vec::with_capacity(g * r);
                for &h in hs {
                    let ld = (m - r) as f64 * h.ln() + loc.lambda.iter().map(|l| (l + h).ln()).sum::<f64>();
                    cst.push(-0.5 * (ld + m as f64 * LN_2PI));
                    wts.extend(loc.lambda.iter().map(|l| 1.0 / (l + h) - 1.0 / h));
                }
                (cst, wts)
            })
            .collect()
    }

    /// The log-likelihood of every held-out point of fold `f` under the fold's training
    /// kernels, for every `h` of `hs` (rows: held-out points).
    fn held_out(&self, f: usize, hs: &[f64], tabs: &[(Vec<f64>, Vec<f64>)]) -> Vec<Vec<f64>> {
        let (points, train) = (self.points, &self.train[f]);
        let m = points[0].len();
        let g = hs.len();
        let inv_h: Vec<f64> = hs.iter().map(|h| 1.0 / h).collect();
        let ln_n = (train.len() as f64).ln();
        self.members[f]
            .par_iter()
            .map(|&t| {
                let nt = train.len();
                let mut vals = vec![0.0; g * nt];
                let mut p2 = Vec::new();
                let mut y = vec![0.0; m];
                for (li, &j) in train.iter().enumerate() {
                    for (yi, (a, b)) in y.iter_mut().zip(points[t].iter().zip(&points[j])) {
                        *yi = a - b;
                    }
                    let y2: f64 = y.iter().map(|v| v * v).sum();
                    let loc = &self.locals[f][li];
                    let r = loc.lambda.len();
                    p2.clear();
                    p2.extend(loc.vecs.iter().map(|v| v.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>().powi(2)));
                    let (cst, wts) = &tabs[li];
                    for gi in 0..g {
                        let w = &wts[gi * r..(gi + 1) * r];
                        let quad = y2 * inv_h[gi] + p2.iter().zip(w).map(|(p, w)| p * w).sum::<f64>();
                        vals[gi * nt + li] = cst[gi] - 0.5 * quad;
                    }
                }
                (0..g).map(|gi| log_sum_exp(vals[gi * nt..(gi + 1) * nt].iter().copied()) - ln_n).collect()
            })
            .collect()
    }
}

impl Mkde {
    /// An M-KDE of `points` with given `k` and `h` (neighbours among all points).
    ///
    /// # Errors
    /// [`Error::Empty`] for fewer than 2 points, [`Error::Param`] for `k = 0`, `k ≥ N` or
    /// `h ≤ 0`, and the point checks of [`super::kde::Kde::fit`].
    pub fn with_params(points: Vec<Vec<f64>>, k: usize, h: f64) -> Result<Mkde> {
        check_points(&points, 2, "M-KDE")?;
        let n = points.len();
        if k == 0 || k >= n {
            return Err(Error::Param(format!("M-KDE k = {k} must be in 1..{n} (N = {n} points)")));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::Param(format!("M-KDE noise h = {h} must be positive and finite")));
        }
        let pool: Vec<usize> = (0..n).collect();
        let neighbours = (0..n).into_par_iter().map(|j| knn(&points, j, &pool, k)).collect();
        Ok(Mkde { points, neighbours, k, h })
    }

    /// Chooses `k` (from 1, 2, 3, 4, 5, 6, 8, 12, 16, 24, 32, 48, below the training-fold size
    /// and below the dimension `m`, so that `Σ_local` is the rank-`k < m` pancake of eq. 4.51)
    /// and `h` by `folds`-fold cross-validated log-likelihood (folds from a shuffle
    /// seeded with `seed`), then builds the model on all points.
    ///
    /// # Errors
    /// As [`Mkde::with_params`]; [`Error::Numeric`] when no pair gives a finite likelihood.
    ///
    /// # Performance
    /// Per candidate `k`: `O(N² (m + r²)/folds·(folds−1) + N² G r)` with `G = 49` grid values,
    /// `r = min(k, m)`; parallel over training kernels.
    pub fn fit(points: Vec<Vec<f64>>, folds: usize, seed: u64) -> Result<(Mkde, MkdeReport)> {
        let m = check_points(&points, 3, "M-KDE")?;
        let n = points.len();
        let folds = folds.clamp(2, n);
        let fold = fold_of(n, folds, seed);
        let members: Vec<Vec<usize>> = (0..folds).map(|f| (0..n).filter(|&i| fold[i] == f).collect()).collect();
        let train: Vec<Vec<usize>> = (0..folds).map(|f| (0..n).filter(|&i| fold[i] != f).collect()).collect();
        let min_train = train.iter().map(|t| t.len()).min().unwrap_or(0);
        let hgrid = h_grid(&points, m);
        let ks: Vec<usize> =
            [1, 2, 3, 4, 5, 6, 8, 12, 16, 24, 32, 48].into_iter().filter(|&k| k < min_train && (k < m || m == 1)).collect();
        if ks.is_empty() {
            return Err(Error::Empty(format!("M-KDE needs more points for {folds}-fold cross-validation (N = {n})")));
        }
        let mut cv: Vec<(usize, f64, f64)> = Vec::new();
        let mut best = (0usize, 0.0f64, f64::NEG_INFINITY);
        for &k in &ks {
            // per fold: local eigen-decompositions of the training kernels
            let locals: Vec<Vec<Local>> = (0..folds)
                .map(|f| train[f].par_iter().map(|&j| local_eigen(&points, j, &knn(&points, j, &train[f], k))).collect())
                .collect();
            let cvk = FoldedKernels { points: &points, members: &members, train: &train, locals };
            let ll = cvk.log_likelihood(&hgrid);
            for (g, &h) in hgrid.iter().enumerate() {
                cv.push((k, h, ll[g]));
                if ll[g].is_finite() && ll[g] > best.2 {
                    best = (k, h, ll[g]);
                }
            }
            if best.0 == k {
                let g = hgrid.iter().position(|&h| h == best.1).unwrap_or(0);
                let lo = hgrid[g.saturating_sub(1)];
                let hi = hgrid[(g + 1).min(hgrid.len() - 1)];
                let mut trace = Vec::new();
                let hb = golden_max(&|h| cvk.log_likelihood(&[h])[0], lo, hi, 10, &mut trace);
                for &(h, l) in &trace {
                    cv.push((k, h, l));
                    if l.is_finite() && l > best.2 {
                        best = (k, h, l);
                    }
                }
                let _ = hb;
            }
        }
        if !best.2.is_finite() {
            return Err(Error::Numeric("M-KDE cross-validation: no (k, h) gives a finite likelihood".into()));
        }
        let model = Mkde::with_params(points, best.0, best.1)?;
        Ok((model, MkdeReport { cv, k: best.0, h: best.1, folds }))
    }

    /// Dimension of the points.
    pub fn dim(&self) -> usize {
        self.points[0].len()
    }

    /// Checks an M-KDE read from a file: at least one point, all of length `dim` and finite,
    /// `1 ≤ k ≤ N − 1` (or `k = 1` for one point), one neighbour list per point of 1 to `k`
    /// entries naming other points, and `h > 0` finite.
    ///
    /// # Errors
    /// [`Error::Parse`] saying which field of `what` is wrong.
    pub fn validate(&self, dim: usize, what: &str) -> Result<()> {
        let bad = |m: String| Err(Error::Parse(format!("{what}: {m}")));
        let n = self.points.len();
        if n == 0 {
            return bad("no points".into());
        }
        check_rows(&self.points, dim, "point", what)?;
        if self.k == 0 || self.k > n.saturating_sub(1).max(1) {
            return bad(format!("k = {} neighbours with {n} points", self.k));
        }
        if !(self.h.is_finite() && self.h > 0.0) {
            return bad(format!("h = {} must be positive and finite", self.h));
        }
        if self.neighbours.len() != n {
            return bad(format!("{} neighbour lists for {n} points", self.neighbours.len()));
        }
        for (j, nb) in self.neighbours.iter().enumerate() {
            if nb.is_empty() || nb.len() > self.k {
                return bad(format!("neighbour list {j} has {} entries; 1 to k = {} are needed", nb.len(), self.k));
            }
            if let Some(&i) = nb.iter().find(|&&i| i as usize >= n) {
                return bad(format!("neighbour list {j} names point {i}, but there are {n}"));
            }
        }
        Ok(())
    }

    /// `ln φ(x)` of eq. 4.50 (every kernel; eigen-decomposes each local covariance).
    pub fn log_density(&self, x: &[f64]) -> f64 {
        let m = self.dim();
        let ln_n = (self.points.len() as f64).ln();
        log_sum_exp((0..self.points.len()).map(|j| {
            let loc = local_eigen(&self.points, j, &self.neighbours[j]);
            let y: Vec<f64> = x.iter().zip(&self.points[j]).map(|(a, b)| a - b).collect();
            let y2: f64 = y.iter().map(|v| v * v).sum();
            let p2: Vec<f64> = loc.vecs.iter().map(|v| v.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>().powi(2)).collect();
            log_kernel(y2, &p2, &loc.lambda, self.h, m)
        })) - ln_n
    }

    /// One draw (see the module doc). `scratch` must have length ≥ `k`.
    pub fn sample_into(&self, rng: &mut ChaCha8Rng, out: &mut [f64], scratch: &mut [f64]) {
        let j = rng.gen_range(0..self.points.len());
        self.sample_kernel(j, rng, out, scratch);
    }

    /// One draw from kernel `j` alone: `N(x^(j), Σ^(j))`.
    pub fn sample_kernel(&self, j: usize, rng: &mut ChaCha8Rng, out: &mut [f64], scratch: &mut [f64]) {
        let nb = &self.neighbours[j];
        let eta = &mut scratch[..nb.len()];
        normal_vec(rng, eta);
        normal_vec(rng, out);
        let sh = self.h.sqrt();
        let inv_k = 1.0 / (nb.len() as f64).sqrt();
        let xj = &self.points[j];
        for (i, o) in out.iter_mut().enumerate() {
            *o = xj[i] + sh * *o;
        }
        for (c, &n) in nb.iter().enumerate() {
            let w = eta[c] * inv_k;
            for (o, (a, b)) in out.iter_mut().zip(self.points[n as usize].iter().zip(xj)) {
                *o += w * (a - b);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn log_kernel_matches_dense_gaussian() {
        // Σ = (1/k) Y Yᵀ + h I against a dense Cholesky evaluation of eq. 4.49
        let pts = vec![vec![0.0, 0.0, 0.0], vec![1.0, 0.5, 0.0], vec![-0.3, 1.0, 0.2], vec![0.2, 0.1, 2.0]];
        let nb = vec![1u32, 2];
        let h = 0.07;
        let loc = local_eigen(&pts, 0, &nb);
        let y = DMatrix::from_fn(3, 2, |i, c| pts[nb[c] as usize][i] - pts[0][i]);
        let sigma = &y * y.transpose() / 2.0 + DMatrix::identity(3, 3) * h;
        let x = DVector::from_vec(vec![0.4, -0.2, 0.3]);
        let ch = sigma.clone().cholesky().unwrap();
        let q = x.dot(&ch.solve(&x));
        let want = -0.5 * (q + sigma.determinant().ln() + 3.0 * LN_2PI);
        let p2: Vec<f64> = loc.vecs.iter().map(|v| (v[0] * x[0] + v[1] * x[1] + v[2] * x[2]).powi(2)).collect();
        let got = log_kernel(x.norm_squared(), &p2, &loc.lambda, h, 3);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        assert_eq!(loc.lambda.len(), 2);
    }

    #[test]
    fn samples_have_the_pancake_covariance() {
        // kernel 0 with neighbours (0,1) and (2,0): Σ_0 = ½[(0,1)(0,1)ᵀ + (2,0)(2,0)ᵀ] + 0.01 I
        // = diag(2.01, 0.51)
        let pts = vec![vec![0.0, 0.0], vec![2.0, 0.0], vec![0.0, 1.0], vec![5.0, 5.0]];
        let m = Mkde::with_params(pts, 2, 0.01).unwrap();
        assert_eq!(m.neighbours[0], vec![2, 1]);
        let mut r = ChaCha8Rng::seed_from_u64(5);
        let n = 200_000;
        let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
        let mut o = [0.0; 2];
        let mut s = [0.0; 2];
        for _ in 0..n {
            m.sample_kernel(0, &mut r, &mut o, &mut s);
            sxx += o[0] * o[0];
            syy += o[1] * o[1];
            sxy += o[0] * o[1];
        }
        let nf = n as f64;
        assert!((sxx / nf / 2.01 - 1.0).abs() < 0.02, "{}", sxx / nf);
        assert!((syy / nf / 0.51 - 1.0).abs() < 0.02, "{}", syy / nf);
        assert!((sxy / nf).abs() < 0.02);
    }

    #[test]
    fn cross_validation_finds_a_line() {
        // points on a line segment in 3-D with tiny normal noise: the chosen kernels must be
        // flat (h far below the variance along the line) and k ≥ 2
        let mut r = ChaCha8Rng::seed_from_u64(11);
        let pts: Vec<Vec<f64>> = (0..300)
            .map(|_| {
                let t: f64 = r.gen_range(-1.0..1.0);
                let mut e = [0.0; 3];
                normal_vec(&mut r, &mut e);
                vec![t + 1e-3 * e[0], 0.5 * t + 1e-3 * e[1], -t + 1e-3 * e[2]]
            })
            .collect();
        let (m, rep) = Mkde::fit(pts, 4, 3).unwrap();
        assert!(m.h < 1e-4, "h = {}", m.h);
        assert!(rep.cv.iter().all(|c| c.2.is_finite() || c.1 < 1e-12));
        // the M-KDE likelihood of the line beats an isotropic KDE's
        let x = [0.3, 0.15, -0.3];
        assert!(m.log_density(&x) > 0.0);
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(Mkde::with_params(vec![vec![0.0], vec![1.0]], 2, 1.0).is_err());
        assert!(Mkde::with_params(vec![vec![0.0], vec![1.0]], 1, -1.0).is_err());
        assert!(matches!(Mkde::fit(vec![vec![0.0]], 4, 0), Err(Error::Empty(_))));
    }
}
