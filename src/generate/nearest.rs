//! Exact Euclidean k-nearest-neighbour search for the two-sample statistics (copy check,
//! coverage, k-NN classifier, precision/recall).
//!
//! Brute force with a lower bound that prunes most exact distances: the reference points are
//! centred and projected on `P` orthonormal directions `B` (the leading principal axes of up to
//! 512 evenly spaced reference points, `P = min(16, dim)`), and with `r = ‖(I − BᵀB)(x − μ)‖`
//! the residual norm,
//!
//! `‖q − x‖² = ‖B(q − x)‖² + ‖(I − BᵀB)(q − x)‖² ≥ ‖Bq − Bx‖² + (r_q − r_x)²`
//!
//! (reverse triangle inequality in the complement). Per query every reference costs `P + 1`
//! multiply-adds; the exact distance (summed in index order, so the same as
//! `Σ (q_i − x_i)²`) is computed only where the bound, less a rounding margin of
//! `1e-9·(‖q − μ‖² + ‖x − μ‖²)`, is below the current k-th best. The result is exact, ties broken
//! by the lower index; queries run in parallel and do not depend on the thread count.

use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;

/// Projection dimension of the pruning bound.
const PROJ: usize = 16;

/// A reference set prepared for exact nearest-neighbour queries.
#[derive(Debug, Clone)]
pub struct NnIndex {
    points: Vec<Vec<f64>>,
    dim: usize,
    mean: Vec<f64>,
    /// `P` orthonormal rows of length `dim` (empty when the points are compared directly).
    basis: Vec<Vec<f64>>,
    /// `B(x_j − μ)`, `P` per point.
    proj: Vec<Vec<f64>>,
    /// `‖x_j − μ‖²`.
    norm2: Vec<f64>,
    /// Residual norms `r_j`.
    resid: Vec<f64>,
}

impl NnIndex {
    /// Prepares `points` (all of one dimension).
    pub fn new(points: &[Vec<f64>]) -> Self {
        let n = points.len();
        let dim = points.first().map_or(0, Vec::len);
        let mut mean = vec![0.0; dim];
        for p in points {
            for (m, v) in mean.iter_mut().zip(p) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n.max(1) as f64);
        let basis = if dim > PROJ && n > 1 { principal_rows(points, &mean, PROJ) } else { Vec::new() };
        let (proj, norm2, resid) = project_all(points, &mean, &basis);
        NnIndex { points: points.to_vec(), dim, mean, basis, proj, norm2, resid }
    }

    /// Number of reference points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the reference set is empty.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The `k` nearest reference points of `q` as `(squared distance, index)`, nearest first
    /// (fewer when the set is smaller); reference `skip` is left out (leave-one-out queries).
    pub fn knn(&self, q: &[f64], k: usize, skip: Option<usize>) -> Vec<(f64, usize)> {
        let n = self.points.len();
        if k == 0 || n == 0 {
            return Vec::new();
        }
        let better = |a: (f64, usize), b: (f64, usize)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
        let push = |best: &mut Vec<(f64, usize)>, c: (f64, usize)| {
            if best.len() == k && !better(c, best[k - 1]) {
                return;
            }
            let pos = best.iter().position(|&b| better(c, b)).unwrap_or(best.len());
            best.insert(pos, c);
            best.truncate(k);
        };
        if self.basis.is_empty() {
            for (j, x) in self.points.iter().enumerate() {
                if Some(j) != skip {
                    push(&mut best, (super::sq_dist(q, x), j));
                }
            }
            return best;
        }
        let (pq, nq, rq) = project(q, &self.mean, &self.basis);
        let lb: Vec<f64> = (0..n)
            .map(|j| {
                let d: f64 = pq.iter().zip(&self.proj[j]).map(|(a, b)| (a - b) * (a - b)).sum();
                let dr = rq - self.resid[j];
                d + dr * dr - 1e-9 * (nq + self.norm2[j])
            })
            .collect();
        // seed with the references of smallest bound, then scan the rest
        let mut order: Vec<usize> = (0..n).filter(|&j| Some(j) != skip).collect();
        let seed = (4 * k).min(order.len());
        if seed > 0 && seed < order.len() {
            order.select_nth_unstable_by(seed - 1, |&a, &b| lb[a].total_cmp(&lb[b]).then(a.cmp(&b)));
        }
        for &j in &order[..seed] {
            push(&mut best, (super::sq_dist(q, &self.points[j]), j));
        }
        for &j in &order[seed..] {
            if best.len() == k && lb[j] > best[k - 1].0 {
                continue;
            }
            push(&mut best, (super::sq_dist(q, &self.points[j]), j));
        }
        best
    }

    /// Distance (not squared) from each query to its `k`-th nearest reference (`k ≥ 1`), in
    /// parallel; with `leave_one_out`, query `i` is reference `i` and is not its own neighbour.
    /// `∞` where fewer than `k` references remain.
    pub fn kth_distances(&self, queries: &[Vec<f64>], k: usize, leave_one_out: bool) -> Vec<f64> {
        queries
            .par_iter()
            .enumerate()
            .map(|(i, q)| {
                let b = self.knn(q, k, leave_one_out.then_some(i));
                if b.len() < k {
                    f64::INFINITY
                } else {
                    b[k - 1].0.sqrt()
                }
            })
            .collect()
    }

    /// Dimension of the points.
    pub fn dim(&self) -> usize {
        self.dim
    }
}

/// `(B(x − μ), ‖x − μ‖², residual norm)` of one point.
fn project(x: &[f64], mean: &[f64], basis: &[Vec<f64>]) -> (Vec<f64>, f64, f64) {
    let c: Vec<f64> = x.iter().zip(mean).map(|(a, m)| a - m).collect();
    let n2: f64 = c.iter().map(|v| v * v).sum();
    let p: Vec<f64> = basis.iter().map(|b| b.iter().zip(&c).map(|(u, v)| u * v).sum()).collect();
    let p2: f64 = p.iter().map(|v| v * v).sum();
    (p, n2, (n2 - p2).max(0.0).sqrt())
}

fn project_all(points: &[Vec<f64>], mean: &[f64], basis: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<f64>, Vec<f64>) {
    let v: Vec<(Vec<f64>, f64, f64)> = points.par_iter().map(|x| project(x, mean, basis)).collect();
    let mut out = (Vec::with_capacity(v.len()), Vec::with_capacity(v.len()), Vec::with_capacity(v.len()));
    for (p, n, r) in v {
        out.0.push(p);
        out.1.push(n);
        out.2.push(r);
    }
    out
}

/// Up to `p` orthonormal leading principal directions of up to 512 evenly spaced points (from
/// the eigenvectors of their Gram matrix, then Gram–Schmidt).
fn principal_rows(points: &[Vec<f64>], mean: &[f64], p: usize) -> Vec<Vec<f64>> {
    let s = points.len().min(512);
    let sub: Vec<Vec<f64>> = (0..s).map(|k| points[k * points.len() / s].iter().zip(mean).map(|(a, m)| a - m).collect()).collect();
    let g = DMatrix::from_fn(s, s, |a, b| sub[a].iter().zip(&sub[b]).map(|(x, y)| x * y).sum::<f64>());
    let e = SymmetricEigen::new(g);
    let mut idx: Vec<usize> = (0..s).collect();
    idx.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]).then(a.cmp(&b)));
    let dim = mean.len();
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(p);
    for &i in &idx {
        if rows.len() == p || !(e.eigenvalues[i] > 0.0) {
            break;
        }
        let mut v = vec![0.0; dim];
        for (a, x) in sub.iter().enumerate() {
            let w = e.eigenvectors[(a, i)];
            for (vi, xi) in v.iter_mut().zip(x) {
                *vi += w * xi;
            }
        }
        for r in &rows {
            let d: f64 = r.iter().zip(&v).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(r).for_each(|(vi, ri)| *vi -= d * ri);
        }
        let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if nv > 1e-12 * e.eigenvalues[idx[0]].sqrt() && nv.is_finite() {
            v.iter_mut().for_each(|x| *x /= nv);
            rows.push(v);
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute(refs: &[Vec<f64>], q: &[f64], k: usize, skip: Option<usize>) -> Vec<(f64, usize)> {
        let mut v: Vec<(f64, usize)> =
            refs.iter().enumerate().filter(|(j, _)| Some(*j) != skip).map(|(j, x)| (crate::generate::sq_dist(q, x), j)).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        v.truncate(k);
        v
    }

    #[test]
    fn pruned_search_equals_brute_force() {
        // anisotropic points in 60 dimensions (decaying spectrum like SH perturbations), a
        // duplicated point (a tie), low-dimensional points (no projection)
        let mut r = ChaCha8Rng::seed_from_u64(3);
        for dim in [60usize, 5] {
            let mut pts: Vec<Vec<f64>> = (0..700).map(|_| (0..dim).map(|i| r.gen_range(-1.0..1.0) / (1.0 + i as f64)).collect()).collect();
            pts[17] = pts[3].clone();
            let idx = NnIndex::new(&pts);
            assert_eq!(idx.basis.is_empty(), dim <= PROJ);
            let qs: Vec<Vec<f64>> = (0..60).map(|_| (0..dim).map(|i| r.gen_range(-1.0..1.0) / (1.0 + i as f64)).collect()).collect();
            for (i, q) in qs.iter().enumerate() {
                for k in [1, 5] {
                    assert_eq!(idx.knn(q, k, None), brute(&pts, q, k, None), "dim {dim} query {i} k {k}");
                }
            }
            for i in [0, 3, 17, 699] {
                assert_eq!(idx.knn(&pts[i], 3, Some(i)), brute(&pts, &pts[i], 3, Some(i)), "dim {dim} point {i}");
            }
            // the duplicate is at distance 0 from point 3, found leave-one-out
            assert_eq!(idx.knn(&pts[3], 1, Some(3)), vec![(0.0, 17)]);
        }
    }
}
