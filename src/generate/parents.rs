//! Parents dealt in proportion to their weights: which training grain's kernel each virtual
//! grain of a weighted form–texture model is drawn from.
//!
//! A kernel density sample picks a kernel (a training grain, the *parent*) at random for
//! every draw, so each parent's share of `n` draws is multinomial: for 1,230 draws from 615
//! grains the parents' own size distribution is off by a KS distance of about 0.02 from the
//! training one before any kernel noise. Raked weights ([`super::raking`]) are fitted so that
//! the weighted parents' draws match the training grains' marginals; drawing the parents at
//! random would add that noise back. Here virtual grains `cN … cN + N − 1` (cycle `c`, `N`
//! parents) take the parents of a **systematic sample** of the cumulative weights, `N`
//! points `(k + u_c)/N`, `u_c` uniform, in the order of a seeded random permutation: every
//! parent is drawn `⌊N w_j/Σw⌋` or `⌈N w_j/Σw⌉` times per cycle. Each draw's parent is still
//! distributed as the weights say (the stratified sample of survey sampling).
//!
//! Grain `i`'s parent depends on `(seed, i)` alone, like its random stream
//! ([`super::sample_rng`]): the same on any number of threads and for any chunking.

use rand::Rng;

use super::sample_rng;

/// Stream tag of the cycles, kept apart from the grains' own streams (the run's seed on
/// stream `i`).
const TAG: u64 = 0x7061_7265_6e74_7332;

/// The parents of grains `start … start + n − 1` of a run.
#[derive(Debug, Clone)]
pub struct DealtParents {
    total: usize,
    first_cycle: usize,
    cycles: Vec<Vec<u32>>,
}

impl DealtParents {
    /// Deals the parents of grains `start … start + n − 1` of the run seeded with `seed`,
    /// from the running sums `cumulative` of the parents' positive weights (at least one,
    /// fewer than 2³²). `O(n + N log N)` time per cycle touched.
    pub fn new(cumulative: &[f64], start: usize, n: usize, seed: u64) -> Self {
        let total = cumulative.len();
        assert!(total >= 1 && total <= u32::MAX as usize, "1 to 2^32 − 1 parents");
        let first_cycle = start / total;
        let last_cycle = (start + n.max(1) - 1) / total;
        let cycles = (first_cycle..=last_cycle).map(|c| cycle(cumulative, seed, c as u64)).collect();
        DealtParents { total, first_cycle, cycles }
    }

    /// The parent of grain `i` (in the range given to [`DealtParents::new`]).
    pub fn parent(&self, i: usize) -> usize {
        self.cycles[i / self.total - self.first_cycle][i % self.total] as usize
    }
}

/// The parents of cycle `c`: a systematic sample of `N` points of the cumulative weights,
/// shuffled (Fisher–Yates), from the cycle's own stream.
fn cycle(cumulative: &[f64], seed: u64, c: u64) -> Vec<u32> {
    let n = cumulative.len();
    let sum = cumulative[n - 1];
    let mut rng = sample_rng(seed ^ TAG, c);
    let u: f64 = rng.gen();
    let mut p: Vec<u32> = (0..n).map(|k| cumulative.partition_point(|&s| s <= (k as f64 + u) / n as f64 * sum).min(n - 1) as u32).collect();
    for k in (1..n).rev() {
        p.swap(k, rng.gen_range(0..=k));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn running(w: &[f64]) -> Vec<f64> {
        w.iter()
            .scan(0.0, |a, x| {
                *a += x;
                Some(*a)
            })
            .collect()
    }

    #[test]
    fn equal_weights_give_every_parent_once_per_cycle_and_chunks_agree() {
        let (total, n, seed) = (37, 200, 9);
        let cum = running(&vec![1.0; total]);
        let all = DealtParents::new(&cum, 0, n, seed);
        for cycle in 0..5 {
            let mut seen: Vec<usize> = (cycle * total..(cycle + 1) * total).map(|i| all.parent(i)).collect();
            seen.sort_unstable();
            assert_eq!(seen, (0..total).collect::<Vec<_>>(), "cycle {cycle} is a permutation");
        }
        let part = DealtParents::new(&cum, 50, 101, seed);
        assert!((50..151).all(|i| part.parent(i) == all.parent(i)), "a sub-range deals the same parents");
    }

    #[test]
    fn unequal_weights_are_dealt_in_proportion() {
        // weights 1, 2, 3, 4 of 10 over 4 parents: per cycle of 4, a parent of weight w is
        // drawn ⌊0.4w⌋ or ⌈0.4w⌉ times; over 1,000 cycles the shares are w/10 within 4 sd
        // (a per-cycle count varies by at most 1/4: sd of a share ≤ √(1000/4)/4000 = 0.004)
        let w = [1.0, 2.0, 3.0, 4.0];
        let cum = running(&w);
        let n = 4000;
        let d = DealtParents::new(&cum, 0, n, 3);
        let mut count = [0usize; 4];
        for c in 0..n / 4 {
            let mut per = [0usize; 4];
            for i in 4 * c..4 * c + 4 {
                per[d.parent(i)] += 1;
            }
            for j in 0..4 {
                let e = 0.4 * w[j];
                assert!((per[j] as f64 - e).abs() < 1.0, "cycle {c}: parent {j} drawn {} times, expected {e}", per[j]);
                count[j] += per[j];
            }
        }
        for j in 0..4 {
            assert!((count[j] as f64 / n as f64 - w[j] / 10.0).abs() < 0.016, "share of {j}: {}", count[j]);
        }
    }
}
