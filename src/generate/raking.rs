//! Parent weights of a kernel density by **raking**: the weights `w_j` of the kernels (the
//! training grains, "parents") that make the weighted draws' marginal distributions of a few
//! descriptors match the training grains' own, bin by bin.
//!
//! # Why
//! A kernel draw is its parent plus noise, and on real grains the noise is not neutral:
//! every perturbation of a faceted grain's degree energies makes it less convex than its
//! parent (docs/gen.md, "Where cement133's convexity miss comes from"), so the draws' whole
//! convexity distribution sits above the data's. No bandwidth fixes that without failing the
//! novelty criterion. Weighting the parents corrects the draws where they are measured
//! (descriptors of the emitted grains) while every draw stays a kernel draw of a training
//! grain: the density is still a KDE, with unequal kernel weights.
//!
//! # Method
//! Descriptor `k` of the training grains gives `B` quantile bins and their target fractions
//! (the training fractions, about `1/B` each). Each parent has a few draws, each draw its bin
//! per descriptor. Starting from `w = 1`, one sweep visits every descriptor: the weighted
//! fraction of draws in each bin (a draw weighs its parent's `w`) is compared with the
//! target, `ρ_kb = target_kb / fraction_kb`, and each parent's weight is multiplied by the
//! geometric mean of `ρ` over its draws (iterative proportional fitting with the parent as
//! the unit); the weights are then clipped to `[1/R, R]` times their mean. After
//! [`RakeOptions::sweeps`] sweeps the weights are returned with mean 1.
//!
//! Nothing here reads or writes files; the descriptors are the caller's.

use crate::error::{Error, Result};

/// Options of [`rake`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RakeOptions {
    /// Quantile bins per descriptor.
    pub bins: usize,
    /// Sweeps over the descriptors.
    pub sweeps: usize,
    /// Largest ratio of a weight to the mean weight (and of the mean to a weight).
    pub max_ratio: f64,
}

impl RakeOptions {
    /// The default for `n` training grains: `B = clamp(n/40, 3, 12)` bins (at least ~40
    /// training grains a bin, so that a bin's target is not one grain's luck), 30 sweeps,
    /// `R = 2`.
    pub fn for_training(n: usize) -> RakeOptions {
        RakeOptions { bins: (n / 40).clamp(3, 12), sweeps: 30, max_ratio: 2.0 }
    }
}

/// Bin of `x` among the increasing `edges` (`edges.len() + 1` bins).
fn bin_of(x: f64, edges: &[f64]) -> usize {
    edges.partition_point(|&e| e <= x)
}

/// The weights (mean 1) of `n_parents` parents that make the draws' descriptor marginals
/// match the training grains', bin by bin (module documentation). `train` and `draws` are
/// rows of the same descriptors; `parent[i]` is the parent of draw `i`. A parent without
/// draws keeps weight 1.
///
/// # Errors
/// [`Error::Empty`] for no training grains or no draws; [`Error::Mismatch`] for rows of
/// unequal length, a parent list of another length than the draws or a parent index out of
/// range; [`Error::Param`] for fewer than 2 bins, `R < 1` or a non-finite descriptor.
pub fn rake(train: &[Vec<f64>], draws: &[Vec<f64>], parent: &[usize], n_parents: usize, opts: &RakeOptions) -> Result<Vec<f64>> {
    if train.is_empty() || draws.is_empty() || n_parents == 0 {
        return Err(Error::Empty("raking needs training grains, draws and parents".into()));
    }
    let k = train[0].len();
    if train.iter().chain(draws).any(|r| r.len() != k) {
        return Err(Error::Mismatch(format!("raking: descriptor rows must all have {k} values")));
    }
    if parent.len() != draws.len() || parent.iter().any(|&p| p >= n_parents) {
        return Err(Error::Mismatch("raking: one parent index in range per draw".into()));
    }
    if opts.bins < 2 || !(opts.max_ratio >= 1.0) {
        return Err(Error::Param(format!("raking: {} bins and ratio {} (need ≥ 2 bins, ratio ≥ 1)", opts.bins, opts.max_ratio)));
    }
    if train.iter().chain(draws).flatten().any(|v| !v.is_finite()) {
        return Err(Error::Param("raking: a descriptor is not finite".into()));
    }
    // per descriptor: edges, training fractions, each draw's bin
    let mut targets = Vec::with_capacity(k);
    let mut bins = Vec::with_capacity(k);
    for c in 0..k {
        let mut v: Vec<f64> = train.iter().map(|r| r[c]).collect();
        v.sort_by(f64::total_cmp);
        let mut edges: Vec<f64> = (1..opts.bins).map(|b| v[b * v.len() / opts.bins]).collect();
        edges.dedup();
        let mut t = vec![0.0; edges.len() + 1];
        for x in &v {
            t[bin_of(*x, &edges)] += 1.0 / v.len() as f64;
        }
        bins.push(draws.iter().map(|r| bin_of(r[c], &edges)).collect::<Vec<usize>>());
        targets.push(t);
    }
    let mut count = vec![0usize; n_parents];
    for &p in parent {
        count[p] += 1;
    }
    let mut w = vec![1.0; n_parents];
    let mut log_step = vec![0.0; n_parents];
    for _ in 0..opts.sweeps {
        for c in 0..k {
            let mut f = vec![0.0; targets[c].len()];
            for (&b, &p) in bins[c].iter().zip(parent) {
                f[b] += w[p];
            }
            let total: f64 = f.iter().sum();
            let ln_rho: Vec<f64> =
                f.iter().zip(&targets[c]).map(|(&fb, &tb)| if fb > 0.0 && tb > 0.0 { (tb * total / fb).ln() } else { 0.0 }).collect();
            log_step.iter_mut().for_each(|s| *s = 0.0);
            for (&b, &p) in bins[c].iter().zip(parent) {
                log_step[p] += ln_rho[b];
            }
            for j in 0..n_parents {
                if count[j] > 0 {
                    w[j] *= (log_step[j] / count[j] as f64).exp();
                }
            }
            clip(&mut w, opts.max_ratio);
        }
    }
    let mean = w.iter().sum::<f64>() / n_parents as f64;
    Ok(w.iter().map(|x| x / mean).collect())
}

/// Clips the weights to `[mean/R, mean·R]` (repeated: clipping moves the mean; a pass
/// moves it less each time, and 100 passes leave it within rounding).
fn clip(w: &mut [f64], r: f64) {
    for _ in 0..100 {
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        let (lo, hi) = (mean / r, mean * r);
        if w.iter().all(|&x| x >= lo * (1.0 - 1e-12) && x <= hi * (1.0 + 1e-12)) {
            return;
        }
        w.iter_mut().for_each(|x| *x = x.clamp(lo, hi));
    }
}

/// Kish's effective number of parents `(Σw)²/Σw²` (`n` for equal weights).
pub fn effective_parents(w: &[f64]) -> f64 {
    let s: f64 = w.iter().sum();
    let s2: f64 = w.iter().map(|x| x * x).sum();
    if s2 > 0.0 {
        s * s / s2
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Training grains uniform on [0, 1], parents (and their draws) skewed to low values
    /// (`u^1.3`): raking must move weight to the high parents so that the weighted draws'
    /// fraction below the training median is one half again (0.59 unweighted).
    #[test]
    fn raking_undoes_a_skew_of_the_draws() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 400;
        let train: Vec<Vec<f64>> = (0..n).map(|_| vec![rng.gen::<f64>()]).collect();
        let (mut draws, mut parent) = (vec![], vec![]);
        for j in 0..n {
            let v = rng.gen::<f64>().powf(1.3);
            for _ in 0..4 {
                draws.push(vec![v + 0.02 * (rng.gen::<f64>() - 0.5)]);
                parent.push(j);
            }
        }
        let opts = RakeOptions::for_training(n);
        assert_eq!((opts.bins, opts.max_ratio), (10, 2.0));
        let med = {
            let mut v: Vec<f64> = train.iter().map(|r| r[0]).collect();
            v.sort_by(f64::total_cmp);
            v[n / 2]
        };
        let frac = |w: &dyn Fn(usize) -> f64| {
            let t: f64 = parent.iter().map(|&p| w(p)).sum();
            draws.iter().zip(&parent).filter(|(d, _)| d[0] < med).map(|(_, &p)| w(p)).sum::<f64>() / t
        };
        let before = frac(&|_| 1.0);
        assert!((before - 0.59).abs() < 0.05, "unweighted fraction {before}");
        let w = rake(&train, &draws, &parent, n, &opts).unwrap();
        let mean = w.iter().sum::<f64>() / n as f64;
        assert!((mean - 1.0).abs() < 1e-12);
        assert!(w.iter().all(|&v| (0.5 * (1.0 - 1e-6)..=2.0 * (1.0 + 1e-6)).contains(&v)), "weights clipped to [1/2, 2]");
        let after = frac(&|p| w[p]);
        assert!((after - 0.5).abs() < 0.02, "weighted fraction {after} (unweighted {before})");
    }

    /// Draws distributed like the training grains: the weights stay near 1.
    #[test]
    fn raking_leaves_matching_draws_nearly_alone() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 600;
        let train: Vec<Vec<f64>> = (0..n).map(|_| vec![rng.gen::<f64>(), rng.gen::<f64>()]).collect();
        let (mut draws, mut parent) = (vec![], vec![]);
        for (j, t) in train.iter().enumerate() {
            for _ in 0..4 {
                draws.push(vec![t[0] + 0.01 * (rng.gen::<f64>() - 0.5), t[1] + 0.01 * (rng.gen::<f64>() - 0.5)]);
                parent.push(j);
            }
        }
        let w = rake(&train, &draws, &parent, n, &RakeOptions::for_training(n)).unwrap();
        assert!(effective_parents(&w) > 0.97 * n as f64, "effective parents {}", effective_parents(&w));
    }

    #[test]
    fn raking_refuses_bad_input() {
        let t = vec![vec![0.0], vec![1.0]];
        let o = RakeOptions::for_training(2);
        assert!(matches!(rake(&[], &t, &[0, 0], 1, &o), Err(Error::Empty(_))));
        assert!(matches!(rake(&t, &t, &[0], 1, &o), Err(Error::Mismatch(_))));
        assert!(matches!(rake(&t, &t, &[0, 2], 2, &o), Err(Error::Mismatch(_))));
        assert!(matches!(rake(&t, &[vec![f64::NAN], vec![0.0]], &[0, 1], 2, &o), Err(Error::Param(_))));
        assert!(matches!(rake(&t, &t, &[0, 1], 2, &RakeOptions { bins: 1, ..o }), Err(Error::Param(_))));
    }
}
