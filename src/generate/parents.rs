//! Balanced parents: which training grain's kernel each virtual grain is drawn from.
//!
//! A kernel density sample picks a kernel (a training grain, the *parent*) at random for
//! every draw, so a sample of `n` grains uses each of the `N` training grains a multinomial
//! number of times: some twice as often as others at `n = 2N`. That noise is added to every
//! distribution the virtual grains have (for 1,230 draws from 615 grains the parents' own
//! size distribution is off by a KS distance of about 0.02 from the training one before any
//! kernel noise). Here the indices are dealt out in cycles instead: virtual grains
//! `cN … cN + N − 1` (cycle `c`) take the training grains in the order of a seeded random
//! permutation `σ_c` of `0 … N−1`, so that every training grain is the parent of `⌊n/N⌋` or
//! `⌈n/N⌉` of `n` consecutive grains. Each draw is still a draw from the kernel density (its
//! parent is uniform over the training grains), the draws of one cycle are not independent
//! (they are a stratified sample: every stratum, a training grain, once).
//!
//! Grain `i`'s parent depends on `(seed, i)` alone, like its random stream
//! ([`super::sample_rng`]): the same on any number of threads and for any chunking.

use rand::Rng;

use super::sample_rng;

/// Stream tag of the permutations, kept apart from the grains' own streams (which use the
/// run's seed on stream `i`).
const TAG: u64 = 0x7061_7265_6e74_7331;

/// The parents of grains `start … start + n − 1` of a run, for `total` training grains.
#[derive(Debug, Clone)]
pub struct BalancedParents {
    total: usize,
    first_cycle: usize,
    perms: Vec<Vec<u32>>,
}

impl BalancedParents {
    /// Deals the parents of grains `start … start + n − 1` of the run seeded with `seed`, out
    /// of `total ≥ 1` training grains. `O(n + total)` time and memory.
    pub fn new(total: usize, start: usize, n: usize, seed: u64) -> Self {
        assert!(total >= 1 && total <= u32::MAX as usize, "1 to 2^32 − 1 training grains");
        let first_cycle = start / total;
        let last_cycle = (start + n.max(1) - 1) / total;
        let perms = (first_cycle..=last_cycle).map(|c| permutation(total, seed, c as u64)).collect();
        BalancedParents { total, first_cycle, perms }
    }

    /// The training grain (index in `0 … total − 1`) that is grain `i`'s parent; `i` must lie
    /// in the range given to [`BalancedParents::new`].
    pub fn parent(&self, i: usize) -> usize {
        self.perms[i / self.total - self.first_cycle][i % self.total] as usize
    }
}

/// Fisher–Yates permutation of `0 … total − 1` from the stream of cycle `c`.
fn permutation(total: usize, seed: u64, c: u64) -> Vec<u32> {
    let mut rng = sample_rng(seed ^ TAG, c);
    let mut p: Vec<u32> = (0..total as u32).collect();
    for k in (1..total).rev() {
        p.swap(k, rng.gen_range(0..=k));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_grain_is_a_parent_once_per_cycle_and_chunks_agree() {
        let (total, n, seed) = (37, 200, 9);
        let all = BalancedParents::new(total, 0, n, seed);
        let mut counts = vec![0usize; total];
        for i in 0..n {
            counts[all.parent(i)] += 1;
        }
        // 200 = 5·37 + 15: every grain 5 or 6 times
        assert!(counts.iter().all(|&c| c == 5 || c == 6), "{counts:?}");
        for cycle in 0..5 {
            let mut seen: Vec<usize> = (cycle * total..(cycle + 1) * total).map(|i| all.parent(i)).collect();
            seen.sort_unstable();
            assert_eq!(seen, (0..total).collect::<Vec<_>>(), "cycle {cycle} is a permutation");
        }
        // a chunk starting mid-cycle gives the same parents as the whole run
        let chunk = BalancedParents::new(total, 50, 100, seed);
        assert!((50..150).all(|i| chunk.parent(i) == all.parent(i)));
        // another seed, another order; cycles differ from each other
        let other = BalancedParents::new(total, 0, n, seed + 1);
        assert!((0..total).any(|i| other.parent(i) != all.parent(i)));
        assert!((0..total).any(|i| all.parent(i) != all.parent(i + total)));
    }

    #[test]
    fn one_training_grain_is_everyones_parent() {
        let p = BalancedParents::new(1, 3, 4, 0);
        assert!((3..7).all(|i| p.parent(i) == 0));
    }
}
