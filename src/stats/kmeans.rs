//! K-Means clustering (thesis 4.3, eq. 4.32) with greedy k-means++ seeding, Lloyd
//! iterations and `n_init` restarts; the average inertia of eq. 4.37.
//!
//! Conventions follow scikit-learn's `KMeans` where the thesis is silent: greedy k-means++
//! (2 + ⌊ln k⌋ candidates per step, the one lowering the potential most is kept), at most
//! `max_iter` Lloyd steps, stop when the squared centre shift is ≤ `tol` × the mean
//! per-feature variance of the data, keep the restart of lowest inertia. Restart r draws from
//! the ChaCha8 stream `(seed, r)`: same seed, same result on any thread count.

use crate::error::{Error, Result};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Options of [`kmeans`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KMeansOptions {
    /// Number of restarts (the thesis uses 10).
    pub n_init: usize,
    /// Maximum Lloyd iterations per restart.
    pub max_iter: usize,
    /// Relative tolerance on the centre shift (see the module doc).
    pub tol: f64,
    /// Seed of the initialisations.
    pub seed: u64,
}

impl Default for KMeansOptions {
    fn default() -> Self {
        KMeansOptions { n_init: 10, max_iter: 300, tol: 1e-4, seed: 0 }
    }
}

/// A K-Means result.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeans {
    /// Centres, one row per cluster.
    pub centroids: DMatrix<f64>,
    /// Cluster of each sample (0-based).
    pub labels: Vec<usize>,
    /// Sum of squared distances of the samples to their centres.
    pub inertia: f64,
    /// Lloyd iterations of the kept restart.
    pub n_iter: usize,
}

pub(crate) fn sq_dist_row(x: &DMatrix<f64>, j: usize, c: &DMatrix<f64>, k: usize) -> f64 {
    (0..x.ncols()).map(|i| (x[(j, i)] - c[(k, i)]).powi(2)).sum()
}

fn check(x: &DMatrix<f64>, k: usize) -> Result<()> {
    if k == 0 {
        return Err(Error::Param("number of clusters must be at least 1".into()));
    }
    if x.nrows() < k {
        return Err(Error::Empty(format!("{} samples cannot form {k} clusters", x.nrows())));
    }
    if x.ncols() == 0 {
        return Err(Error::Empty("samples have no features".into()));
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numeric("clustering input has a non-finite entry".into()));
    }
    Ok(())
}

/// Greedy k-means++ centres.
fn init_pp(x: &DMatrix<f64>, k: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    let n = x.nrows();
    let trials = 2 + (k as f64).ln().floor() as usize;
    let mut c = DMatrix::zeros(k, x.ncols());
    let first = rng.gen_range(0..n);
    c.row_mut(0).copy_from(&x.row(first));
    let mut closest: Vec<f64> = (0..n).map(|j| sq_dist_row(x, j, &c, 0)).collect();
    for ci in 1..k {
        let pot: f64 = closest.iter().sum();
        let mut best: Option<(f64, usize, Vec<f64>)> = None;
        for _ in 0..trials {
            // draw a candidate with probability ∝ D²
            let mut t = rng.gen::<f64>() * pot;
            let mut cand = n - 1;
            for (j, &d) in closest.iter().enumerate() {
                if t < d {
                    cand = j;
                    break;
                }
                t -= d;
            }
            let newd: Vec<f64> = (0..n).map(|j| closest[j].min((0..x.ncols()).map(|i| (x[(j, i)] - x[(cand, i)]).powi(2)).sum())).collect();
            let p: f64 = newd.iter().sum();
            if best.as_ref().is_none_or(|b| p < b.0) {
                best = Some((p, cand, newd));
            }
        }
        let (_, cand, newd) = best.expect("at least 2 trials");
        c.row_mut(ci).copy_from(&x.row(cand));
        closest = newd;
    }
    c
}

fn assign(x: &DMatrix<f64>, c: &DMatrix<f64>, labels: &mut [usize]) -> f64 {
    let mut inertia = 0.0;
    for (j, l) in labels.iter_mut().enumerate() {
        let (mut bk, mut bd) = (0, f64::INFINITY);
        for k in 0..c.nrows() {
            let d = sq_dist_row(x, j, c, k);
            if d < bd {
                bd = d;
                bk = k;
            }
        }
        *l = bk;
        inertia += bd;
    }
    inertia
}

fn lloyd(x: &DMatrix<f64>, mut c: DMatrix<f64>, o: &KMeansOptions, tol_abs: f64) -> KMeans {
    let (n, m, k) = (x.nrows(), x.ncols(), c.nrows());
    let mut labels = vec![0; n];
    let mut it = 0;
    loop {
        assign(x, &c, &mut labels);
        let mut sum = DMatrix::zeros(k, m);
        let mut cnt = vec![0usize; k];
        for j in 0..n {
            cnt[labels[j]] += 1;
            for i in 0..m {
                sum[(labels[j], i)] += x[(j, i)];
            }
        }
        for (kk, ck) in cnt.iter_mut().enumerate() {
            if *ck == 0 {
                // an empty cluster takes the sample farthest from its centre
                let far =
                    (0..n).max_by(|&a, &b| sq_dist_row(x, a, &c, labels[a]).total_cmp(&sq_dist_row(x, b, &c, labels[b]))).unwrap_or(0);
                sum.row_mut(kk).copy_from(&x.row(far));
                *ck = 1;
            }
        }
        let mut newc = sum;
        for (kk, &ck) in cnt.iter().enumerate() {
            newc.row_mut(kk).scale_mut(1.0 / ck as f64);
        }
        let shift = (&newc - &c).norm_squared();
        c = newc;
        it += 1;
        if shift <= tol_abs || it >= o.max_iter {
            break;
        }
    }
    let inertia = assign(x, &c, &mut labels);
    KMeans { centroids: c, labels, inertia, n_iter: it }
}

/// K-Means of `x` (rows = samples) into `k` clusters.
///
/// # Errors
/// [`Error::Param`] for k = 0, [`Error::Empty`] for fewer samples than clusters,
/// [`Error::Numeric`] for non-finite input.
///
/// # Performance
/// `O(n_init · iterations · N k m)`.
pub fn kmeans(x: &DMatrix<f64>, k: usize, o: &KMeansOptions) -> Result<KMeans> {
    check(x, k)?;
    let n = x.nrows() as f64;
    let mean_var = (0..x.ncols())
        .map(|i| {
            let c = x.column(i);
            let mu = c.sum() / n;
            c.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n
        })
        .sum::<f64>()
        / x.ncols() as f64;
    let tol_abs = o.tol * mean_var;
    let mut best: Option<KMeans> = None;
    for r in 0..o.n_init.max(1) {
        let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
        rng.set_stream(r as u64);
        let fit = lloyd(x, init_pp(x, k, &mut rng), o, tol_abs);
        if best.as_ref().is_none_or(|b| fit.inertia < b.inertia) {
            best = Some(fit);
        }
    }
    Ok(best.expect("n_init ≥ 1"))
}

/// Average inertia `I(Nc) = (1/Nc) Σ_i (1/|K_i|) Σ_{x∈K_i} ‖x − μ_i‖²` (eq. 4.37), with
/// `μ_i` the mean of cluster i. Empty clusters are skipped in the sum but counted in Nc.
///
/// # Errors
/// [`Error::Mismatch`] when `labels` and `x` differ in length.
pub fn average_inertia(x: &DMatrix<f64>, labels: &[usize]) -> Result<f64> {
    if labels.len() != x.nrows() {
        return Err(Error::Mismatch(format!("{} labels for {} samples", labels.len(), x.nrows())));
    }
    let k = labels.iter().max().map_or(0, |&l| l + 1);
    let m = x.ncols();
    let mut sum = DMatrix::zeros(k, m);
    let mut cnt = vec![0usize; k];
    for (j, &l) in labels.iter().enumerate() {
        cnt[l] += 1;
        for i in 0..m {
            sum[(l, i)] += x[(j, i)];
        }
    }
    for (kk, &ck) in cnt.iter().enumerate() {
        if ck > 0 {
            sum.row_mut(kk).scale_mut(1.0 / ck as f64);
        }
    }
    let mut per = vec![0.0; k];
    for (j, &l) in labels.iter().enumerate() {
        per[l] += sq_dist_row(x, j, &sum, l);
    }
    Ok((0..k).filter(|&kk| cnt[kk] > 0).map(|kk| per[kk] / cnt[kk] as f64).sum::<f64>() / k.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blobs() -> (DMatrix<f64>, Vec<usize>) {
        // three tight blobs on a grid of offsets (deterministic)
        let centres = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]];
        let mut rows = Vec::new();
        let mut truth = Vec::new();
        for (c, ctr) in centres.iter().enumerate() {
            for a in 0..5 {
                for b in 0..4 {
                    rows.push(ctr[0] + 0.1 * a as f64);
                    rows.push(ctr[1] + 0.1 * b as f64);
                    truth.push(c);
                }
            }
        }
        (DMatrix::from_row_slice(truth.len(), 2, &rows), truth)
    }

    #[test]
    fn separated_blobs_are_found_exactly() {
        let (x, truth) = blobs();
        let r = kmeans(&x, 3, &KMeansOptions::default()).unwrap();
        assert_eq!(crate::stats::silhouette::adjusted_rand_index(&r.labels, &truth).unwrap(), 1.0);
        // each blob: 5×4 grid of spacing 0.1; per-axis variance 0.02 and 0.0125 → inertia 20·0.0325 per blob
        assert!((r.inertia - 3.0 * 20.0 * 0.0325).abs() < 1e-12, "{}", r.inertia);
        assert!((average_inertia(&x, &r.labels).unwrap() - 0.0325).abs() < 1e-12);
        // same seed, same answer
        assert_eq!(kmeans(&x, 3, &KMeansOptions::default()).unwrap(), r);
    }

    #[test]
    fn bad_input() {
        let (x, _) = blobs();
        assert!(kmeans(&x, 0, &KMeansOptions::default()).is_err());
        assert!(kmeans(&DMatrix::zeros(2, 2), 3, &KMeansOptions::default()).is_err());
        assert!(average_inertia(&x, &[0, 1]).is_err());
    }
}
