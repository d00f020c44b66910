//! Cluster quality: the silhouette (thesis 4.3.1, eqs. 4.34–4.36) and the adjusted Rand index.
//!
//! `s(j) = (b(j) − a(j)) / max{a(j), b(j)}` with `a(j)` the mean distance from j to the other
//! members of its cluster (eq. 4.34) and `b(j)` the smallest mean distance to another cluster
//! (eq. 4.35). The printed eq. 4.36 has the numerator as `a − b`; with it a well-placed point
//! would score −1, against the text's reading (1 = right cluster), so the sign here is
//! Rousseeuw's. A member of a singleton cluster scores 0 (Rousseeuw; scikit-learn).
//!
//! Two distances: Euclidean `‖x_j − x_k‖₂` (for K-Means, scikit-learn's
//! `silhouette_score`), and the thesis's volume-free cluster metric for the Gaussian
//! mixture: `d(j, k) = (x_j − x_k)ᵀ (A*_i)⁻¹ (x_j − x_k)` with
//! `A*_i = det(Σ_i)^{−1/m} Σ_i`, `Σ_i` the covariance of the cluster i that j belongs to and m
//! the dimension (the thesis's `d − 1`): a squared norm, not symmetric in j and k.

use crate::error::{Error, Result};
use nalgebra::DMatrix;
use rayon::prelude::*;

fn n_clusters(labels: &[usize], n: usize) -> Result<usize> {
    if labels.len() != n {
        return Err(Error::Mismatch(format!("{} labels for {n} samples", labels.len())));
    }
    Ok(labels.iter().max().map_or(0, |&l| l + 1))
}

/// Mean silhouette from a per-sample distance row function `dist(j, out)` filling `out[k]`.
fn mean_silhouette<F>(n: usize, labels: &[usize], k: usize, dist: F) -> f64
where
    F: Fn(usize, &mut [f64]) + Sync,
{
    let mut size = vec![0usize; k];
    for &l in labels {
        size[l] += 1;
    }
    let s: Vec<f64> = (0..n)
        .into_par_iter()
        .map_init(
            || (vec![0.0; n], vec![0.0; k]),
            |(row, acc), j| {
                dist(j, row);
                acc.iter_mut().for_each(|v| *v = 0.0);
                for (kk, &l) in labels.iter().enumerate() {
                    if kk != j {
                        acc[l] += row[kk];
                    }
                }
                let own = labels[j];
                if size[own] <= 1 {
                    return 0.0;
                }
                let a = acc[own] / (size[own] - 1) as f64;
                let b = (0..k).filter(|&c| c != own && size[c] > 0).map(|c| acc[c] / size[c] as f64).fold(f64::INFINITY, f64::min);
                if !b.is_finite() {
                    return 0.0;
                }
                let den = a.max(b);
                if den > 0.0 {
                    (b - a) / den
                } else {
                    0.0
                }
            },
        )
        .collect();
    s.iter().sum::<f64>() / n as f64
}

/// Mean Euclidean silhouette of a labelling (scikit-learn's `silhouette_score`).
///
/// # Errors
/// [`Error::Mismatch`] for a wrong label count, [`Error::Param`] for fewer than 2 non-empty
/// clusters (the silhouette is undefined for Nc = 1).
///
/// # Performance
/// `O(N² m)` time, `O(N)` memory per thread.
pub fn silhouette_euclidean(x: &DMatrix<f64>, labels: &[usize]) -> Result<f64> {
    let n = x.nrows();
    let k = n_clusters(labels, n)?;
    check_two(labels, k)?;
    let m = x.ncols();
    let flat = row_major(x);
    Ok(mean_silhouette(n, labels, k, |j, row| {
        let xj = &flat[j * m..(j + 1) * m];
        for (kk, r) in row.iter_mut().enumerate() {
            let xk = &flat[kk * m..(kk + 1) * m];
            *r = xj.iter().zip(xk).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        }
    }))
}

/// Samples as contiguous rows (sample j at `j·m..(j+1)·m`).
fn row_major(x: &DMatrix<f64>) -> Vec<f64> {
    x.transpose().as_slice().to_vec()
}

fn check_two(labels: &[usize], k: usize) -> Result<()> {
    let mut seen = vec![false; k];
    labels.iter().for_each(|&l| seen[l] = true);
    if seen.iter().filter(|&&s| s).count() < 2 {
        return Err(Error::Param("the silhouette needs at least 2 non-empty clusters".into()));
    }
    Ok(())
}

/// Mean silhouette with the thesis's volume-free cluster metric `A*_i` (module doc);
/// `covariances[i]` is cluster i's covariance (m × m, positive definite).
///
/// # Errors
/// As [`silhouette_euclidean`]; [`Error::Mismatch`] for a covariance count or size that does
/// not fit; [`Error::Numeric`] for a covariance that is not positive definite.
pub fn silhouette_volume_free(x: &DMatrix<f64>, labels: &[usize], covariances: &[DMatrix<f64>]) -> Result<f64> {
    let (n, m) = x.shape();
    let k = n_clusters(labels, n)?;
    check_two(labels, k)?;
    if covariances.len() < k || covariances.iter().any(|c| c.shape() != (m, m)) {
        return Err(Error::Mismatch(format!("{} covariances of size m = {m} needed for {k} clusters", k)));
    }
    // whitening W_i = L_i⁻¹ scaled so that ‖W_i v‖² = vᵀ (A*_i)⁻¹ v, A*_i⁻¹ = det(Σ_i)^{1/m} Σ_i⁻¹
    let mut white = Vec::with_capacity(k);
    for (i, c) in covariances.iter().take(k).enumerate() {
        let ch = c.clone().cholesky().ok_or_else(|| Error::Numeric(format!("covariance of cluster {i} is not positive definite")))?;
        let l = ch.l();
        let logdet: f64 = 2.0 * l.diagonal().iter().map(|v| v.ln()).sum::<f64>();
        let linv = l
            .solve_lower_triangular(&DMatrix::identity(m, m))
            .ok_or_else(|| Error::Numeric(format!("singular covariance of cluster {i}")))?;
        let scale = (logdet / (2.0 * m as f64)).exp();
        // samples in cluster i's whitened coordinates, one contiguous column per sample
        white.push(((linv * x.transpose()) * scale).as_slice().to_vec());
    }
    Ok(mean_silhouette(n, labels, k, |j, row| {
        let w = &white[labels[j]];
        let wj = &w[j * m..(j + 1) * m];
        for (kk, r) in row.iter_mut().enumerate() {
            let wk = &w[kk * m..(kk + 1) * m];
            *r = wj.iter().zip(wk).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        }
    }))
}

/// Adjusted Rand index of two labellings (Hubert & Arabie 1985): 1 for identical partitions
/// up to renaming, about 0 for independent ones.
///
/// # Errors
/// [`Error::Mismatch`] for different lengths, [`Error::Empty`] for empty labellings.
pub fn adjusted_rand_index(a: &[usize], b: &[usize]) -> Result<f64> {
    if a.len() != b.len() {
        return Err(Error::Mismatch(format!("labellings of {} and {} samples", a.len(), b.len())));
    }
    if a.is_empty() {
        return Err(Error::Empty("no samples to compare".into()));
    }
    let ka = a.iter().max().unwrap() + 1;
    let kb = b.iter().max().unwrap() + 1;
    let mut t = vec![0u64; ka * kb];
    for (&x, &y) in a.iter().zip(b) {
        t[x * kb + y] += 1;
    }
    let c2 = |v: u64| (v * v.saturating_sub(1)) as f64 / 2.0;
    let sum_ij: f64 = t.iter().map(|&v| c2(v)).sum();
    let sa: f64 = (0..ka).map(|i| c2((0..kb).map(|j| t[i * kb + j]).sum())).sum();
    let sb: f64 = (0..kb).map(|j| c2((0..ka).map(|i| t[i * kb + j]).sum())).sum();
    let total = c2(a.len() as u64);
    let expected = sa * sb / total.max(1.0);
    let max = 0.5 * (sa + sb);
    if (max - expected).abs() < 1e-300 {
        return Ok(1.0); // both partitions trivial (scikit-learn's convention)
    }
    Ok((sum_ij - expected) / (max - expected))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silhouette_by_hand() {
        // points 0, 1 in cluster 0 and 4, 6 in cluster 1 on a line
        let x = DMatrix::from_column_slice(4, 1, &[0.0, 1.0, 4.0, 6.0]);
        let l = [0, 0, 1, 1];
        // s0: a=1, b=(4+6)/2=5 → 0.8; s1: a=1, b=4 → 0.75; s2: a=2, b=3.5 → 3/7; s3: a=2, b=5.5 → 7/11
        let expect = (0.8 + 0.75 + 1.5 / 3.5 + 3.5 / 5.5) / 4.0;
        assert!((silhouette_euclidean(&x, &l).unwrap() - expect).abs() < 1e-15);
        // identity covariances: the volume-free metric is the squared distance
        let id = vec![DMatrix::identity(1, 1), DMatrix::identity(1, 1)];
        // s0: a=1, b=(16+36)/2=26; s1: a=1, b=(9+25)/2=17; s2: a=4, b=(16+9)/2; s3: a=4, b=(36+25)/2
        let e2 = ((26.0 - 1.0) / 26.0 + 16.0 / 17.0 + (12.5 - 4.0) / 12.5 + (30.5 - 4.0) / 30.5) / 4.0;
        assert!((silhouette_volume_free(&x, &l, &id).unwrap() - e2).abs() < 1e-15);
        // scaling a covariance does not change A* (volume-free)
        let big = vec![DMatrix::from_element(1, 1, 9.0), DMatrix::from_element(1, 1, 0.01)];
        assert!((silhouette_volume_free(&x, &l, &big).unwrap() - e2).abs() < 1e-12);
        assert!(silhouette_euclidean(&x, &[0, 0, 0, 0]).is_err());
    }

    #[test]
    fn ari_by_hand() {
        assert_eq!(adjusted_rand_index(&[0, 0, 1, 1], &[1, 1, 0, 0]).unwrap(), 1.0);
        // scikit-learn: adjusted_rand_score([0,0,1,1],[0,0,1,2]) = 0.5714285714285715
        assert!((adjusted_rand_index(&[0, 0, 1, 1], &[0, 0, 1, 2]).unwrap() - 0.5714285714285715).abs() < 1e-15);
        assert!(adjusted_rand_index(&[0], &[0, 1]).is_err());
    }
}
