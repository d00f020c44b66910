//! Generative models of grain populations and the comparison of virtual with real grains
//! (thesis 4.4, 5.1.3, 5.2.3, 6.2).
//!
//! # Pipeline (thesis Fig. 4.1, eq. 4.39–4.41)
//! 1. Normalise: `ĉ0 = c0`, `ĉi = ci/c0` ([`crate::stats::normalize`]).
//! 2. PCA of the relative perturbations `ĉ1..ĉ{d−1}`, keep `m` components
//!    ([`crate::stats::pca`]): scores `x = Qᵀ(ĉ − μ)`.
//! 3. Optionally split the grains into clusters (labels from the caller, e.g. the Gaussian
//!    mixture of `stats`); one model per cluster, chosen with probability `N_c/N`.
//! 4. Per cluster, a density of the scores: [`gaussian`] (independent normal PCs), [`nataf`]
//!    (normal scores of KDE marginals), [`kde`] (eq. 4.46, Scott + cross-validation), [`mkde`]
//!    (manifold KDE, eqs. 4.50–4.53). The size is either independent (H0, eq. 4.41: a 1-D KDE
//!    of `ln ĉ0` per cluster) or a coordinate of the same density (`joint`).
//! 5. Sample, back-project (eq. 4.19) and scale (eq. 4.40): `c0 = ĉ0`, `ci = ĉ0 ŵi`.
//!
//! [`model`] holds the fitted [`model::Model`] (serialised as versioned JSON) and its
//! sampler; [`compare`] the two-sample statistics (KS, Wasserstein-1, MMD, copy check,
//! coverage, classifier test, precision/recall, memorisation), [`nearest`] the exact
//! nearest-neighbour search they use, [`manifold`] the distance of a grain to a manufactured
//! family and [`validate`] the held-out validation protocol of `shgrain validate`.
//!
//! # Reproducibility
//! Sample `i` of a run with seed `S` draws from its own `ChaCha8Rng` seeded with `S` on stream
//! `i` ([`sample_rng`]), so the output is the same, bit for bit, on any number of threads and
//! for any chunking of the indices.
//!
//! Nothing here reads or writes files.

pub mod compare;
pub mod gaussian;
pub mod kde;
pub mod labels;
pub mod logradius;
pub mod manifold;
pub mod mkde;
pub mod model;
pub mod nataf;
pub mod nearest;
pub mod parents;
pub mod raking;
pub mod texture;
pub mod validate;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// `ln 2π`.
pub(crate) const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The random stream of item `index` of a run seeded with `seed`: ChaCha8 with the seed
/// expanded by `seed_from_u64` and the stream number set to `index`.
pub fn sample_rng(seed: u64, index: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(index);
    r
}

/// Fills `out` with independent standard normal draws.
pub(crate) fn normal_vec(rng: &mut ChaCha8Rng, out: &mut [f64]) {
    for o in out.iter_mut() {
        *o = rng.sample(StandardNormal);
    }
}

/// `ln Σ exp(v)` without overflow; `−∞` for an empty or all-`−∞` input.
pub(crate) fn log_sum_exp(v: impl Iterator<Item = f64> + Clone) -> f64 {
    let mx = v.clone().fold(f64::NEG_INFINITY, f64::max);
    if !mx.is_finite() {
        return mx;
    }
    mx + v.map(|x| (x - mx).exp()).sum::<f64>().ln()
}

/// Squared Euclidean distance.
#[inline]
pub(crate) fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Mean and standard deviation (divisor `N − 1`; 0 for a single value).
pub(crate) fn mean_std(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.clone().count() as f64;
    let m = v.clone().sum::<f64>() / n;
    if n < 2.0 {
        return (m, 0.0);
    }
    let s = v.map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, s.sqrt())
}

/// Names of `n` sampled grains: `virtual_<i>` with `i` zero-padded to the digits of `n`
/// (`virtual_0` … `virtual_9` for 10), so that they sort in sampling order.
pub fn virtual_names(n: usize) -> Vec<String> {
    let width = n.to_string().len();
    (0..n).map(|i| format!("virtual_{i:0width$}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_independent_of_order() {
        let a: Vec<f64> = (0..5).map(|i| sample_rng(42, i).gen::<f64>()).collect();
        let b: Vec<f64> = (0..5).rev().map(|i| sample_rng(42, i).gen::<f64>()).collect::<Vec<_>>().into_iter().rev().collect();
        assert_eq!(a, b);
        assert_ne!(a[0], a[1]);
        assert_ne!(sample_rng(42, 0).gen::<u64>(), sample_rng(43, 0).gen::<u64>());
    }

    #[test]
    fn log_sum_exp_is_stable() {
        let v = [1000.0, 1000.0];
        assert!((log_sum_exp(v.iter().copied()) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(log_sum_exp([f64::NEG_INFINITY].iter().copied()), f64::NEG_INFINITY);
    }
}
