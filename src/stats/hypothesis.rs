//! Hypothesis tests of the thesis (4.4.1–4.4.2, 5.2.3, appendix C): normality (D'Agostino K²,
//! Shapiro–Wilk), Spearman rank correlation, and the mutual-information independence test.
//!
//! Each test is written from its published definition (the formulas scipy and scikit-learn
//! document), and checked against them on fixed data in the integration tests:
//! * [`dagostino_k2`]: D'Agostino & Pearson's omnibus `K² = Z_s² + Z_k²` from the skewness test
//!   (D'Agostino 1970) and the kurtosis test (Anscombe & Glynn 1983); `p = P(χ²₂ > K²)`
//!   (scipy's `normaltest`). Needs n ≥ 8.
//! * [`shapiro_wilk`]: W with Royston's (1992, 1995; algorithm AS R94) approximation of the
//!   coefficients and of the p-value (scipy's `shapiro`). 3 ≤ n ≤ 5000.
//! * [`spearman`]: Pearson correlation of the mid-ranks; two-sided p from Student's t with
//!   n − 2 degrees of freedom, `t = ρ √((n − 2)/(1 − ρ²))` (scipy's `spearmanr`).
//! * [`mutual_information`]: Kraskov, Stögbauer & Grassberger's estimator 1 with k neighbours in
//!   the max-norm after scaling each variable by its standard deviation (scikit-learn's
//!   `mutual_info_regression`, nats, clipped at 0).
//! * [`mi_independence_test`]: the MI of the data against B values under H0 made by permuting
//!   one variable (the marginals kept, the pairing broken); `p = (1 + #{MI_b ≥ MI})/(B + 1)`.
//!   The thesis resamples by bootstrap; permutation is used here because bootstrap
//!   duplicates give zero k-NN distances, and the `+1` keeps p a valid p-value (never 0).
//! * [`bonferroni_rejections`]: the count of p-values below α / (number of tests).

use crate::error::{Error, Result};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};
use statrs::function::gamma::digamma;

/// A test's statistic and p-value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestResult {
    /// The statistic (K², W, ρ or MI).
    pub statistic: f64,
    /// The p-value.
    pub p_value: f64,
}

fn check(x: &[f64], min: usize, what: &str) -> Result<()> {
    if x.len() < min {
        return Err(Error::Empty(format!("{what} needs at least {min} samples, got {}", x.len())));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::Numeric(format!("{what}: sample {i} = {} is not finite", x[i])));
    }
    Ok(())
}

fn moments(x: &[f64]) -> (f64, f64, f64, f64) {
    let n = x.len() as f64;
    let mu = x.iter().sum::<f64>() / n;
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for v in x {
        let d = v - mu;
        m2 += d * d;
        m3 += d * d * d;
        m4 += d * d * d * d;
    }
    (mu, m2 / n, m3 / n, m4 / n)
}

fn std_normal() -> Normal {
    Normal::new(0.0, 1.0).expect("standard normal")
}

/// D'Agostino's skewness z-score.
fn skew_z(n: f64, b2: f64) -> f64 {
    let y = b2 * ((n + 1.0) * (n + 3.0) / (6.0 * (n - 2.0))).sqrt();
    let beta2 = 3.0 * (n * n + 27.0 * n - 70.0) * (n + 1.0) * (n + 3.0) / ((n - 2.0) * (n + 5.0) * (n + 7.0) * (n + 9.0));
    let w2 = -1.0 + (2.0 * (beta2 - 1.0)).sqrt();
    let delta = 1.0 / (0.5 * w2.ln()).sqrt();
    let alpha = (2.0 / (w2 - 1.0)).sqrt();
    let y = if y == 0.0 { 1.0 } else { y };
    delta * (y / alpha + ((y / alpha).powi(2) + 1.0).sqrt()).ln()
}

/// Anscombe & Glynn's kurtosis z-score.
fn kurt_z(n: f64, b2: f64) -> f64 {
    let e = 3.0 * (n - 1.0) / (n + 1.0);
    let varb2 = 24.0 * n * (n - 2.0) * (n - 3.0) / ((n + 1.0).powi(2) * (n + 3.0) * (n + 5.0));
    let x = (b2 - e) / varb2.sqrt();
    let sqrtbeta1 =
        6.0 * (n * n - 5.0 * n + 2.0) / ((n + 7.0) * (n + 9.0)) * (6.0 * (n + 3.0) * (n + 5.0) / (n * (n - 2.0) * (n - 3.0))).sqrt();
    let a = 6.0 + 8.0 / sqrtbeta1 * (2.0 / sqrtbeta1 + (1.0 + 4.0 / (sqrtbeta1 * sqrtbeta1)).sqrt());
    let term1 = 1.0 - 2.0 / (9.0 * a);
    let denom = 1.0 + x * (2.0 / (a - 4.0)).sqrt();
    let term2 = if denom == 0.0 { f64::INFINITY } else { denom.signum() * ((1.0 - 2.0 / a) / denom.abs()).cbrt() };
    (term1 - term2) / (2.0 / (9.0 * a)).sqrt()
}

/// D'Agostino–Pearson K² normality test (scipy's `normaltest`).
///
/// # Errors
/// [`Error::Empty`] for n < 8, [`Error::Numeric`] for non-finite data or zero variance.
pub fn dagostino_k2(x: &[f64]) -> Result<TestResult> {
    check(x, 8, "D'Agostino's K² test")?;
    let n = x.len() as f64;
    let (_, m2, m3, m4) = moments(x);
    if m2 <= 0.0 {
        return Err(Error::Numeric("D'Agostino's K² test: the data are constant".into()));
    }
    let zs = skew_z(n, m3 / m2.powf(1.5));
    let zk = kurt_z(n, m4 / (m2 * m2));
    let k2 = zs * zs + zk * zk;
    Ok(TestResult { statistic: k2, p_value: (-k2 / 2.0).exp() }) // χ² with 2 dof: sf = e^{−x/2}
}

fn poly(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &v| acc * x + v)
}

/// Shapiro–Wilk W and Royston's p-value (scipy's `shapiro`).
///
/// # Errors
/// [`Error::Empty`] for n < 3, [`Error::Param`] for n > 5000 (outside Royston's fit),
/// [`Error::Numeric`] for non-finite or constant data.
pub fn shapiro_wilk(x: &[f64]) -> Result<TestResult> {
    check(x, 3, "the Shapiro–Wilk test")?;
    let n = x.len();
    if n > 5000 {
        return Err(Error::Param(format!("the Shapiro–Wilk p-value approximation holds for n ≤ 5000, got {n}")));
    }
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    let range = s[n - 1] - s[0];
    if range <= 0.0 {
        return Err(Error::Numeric("the Shapiro–Wilk test: the data are constant".into()));
    }
    let nn2 = n / 2;
    let an = n as f64;
    let mut a = vec![0.0; nn2];
    if n == 3 {
        a[0] = 0.5f64.sqrt();
    } else {
        let nd = std_normal();
        let m: Vec<f64> = (1..=nn2).map(|i| nd.inverse_cdf((i as f64 - 0.375) / (an + 0.25))).collect();
        let summ2 = 2.0 * m.iter().map(|v| v * v).sum::<f64>();
        let ssumm2 = summ2.sqrt();
        let rsn = 1.0 / an.sqrt();
        const C1: [f64; 6] = [0.0, 0.221157, -0.147981, -2.071190, 4.434685, -2.706056];
        const C2: [f64; 6] = [0.0, 0.042981, -0.293762, -1.752461, 5.682633, -3.582633];
        let a1 = poly(&C1, rsn) - m[0] / ssumm2;
        let (i1, fac) = if n > 5 {
            let a2 = -m[1] / ssumm2 + poly(&C2, rsn);
            a[1] = a2;
            (2, ((summ2 - 2.0 * m[0] * m[0] - 2.0 * m[1] * m[1]) / (1.0 - 2.0 * a1 * a1 - 2.0 * a2 * a2)).sqrt())
        } else {
            (1, ((summ2 - 2.0 * m[0] * m[0]) / (1.0 - 2.0 * a1 * a1)).sqrt())
        };
        a[0] = a1;
        for i in i1..nn2 {
            a[i] = -m[i] / fac;
        }
    }
    let mean = s.iter().sum::<f64>() / an;
    let ssq: f64 = s.iter().map(|v| (v - mean).powi(2)).sum();
    let num: f64 = (0..nn2).map(|i| a[i] * (s[n - 1 - i] - s[i])).sum();
    let w = (num * num / ssq).min(1.0);
    let w1 = 1.0 - w;
    let p = if n == 3 {
        (6.0 / std::f64::consts::PI * (w.sqrt().asin() - std::f64::consts::PI / 3.0)).max(0.0)
    } else if w1 <= 0.0 {
        1.0
    } else {
        let y = w1.ln();
        let xx = an.ln();
        let nd = std_normal();
        if n <= 11 {
            let gamma = poly(&[-2.273, 0.459], an);
            if y >= gamma {
                1e-99
            } else {
                let y = -(gamma - y).ln();
                let m = poly(&[0.5440, -0.39978, 0.025054, -6.714e-4], an);
                let sd = poly(&[1.3822, -0.77857, 0.062767, -0.0020322], an).exp();
                nd.sf((y - m) / sd)
            }
        } else {
            let m = poly(&[-1.5861, -0.31082, -0.083751, 0.0038915], xx);
            let sd = poly(&[-0.4803, -0.082676, 0.0030302], xx).exp();
            nd.sf((y - m) / sd)
        }
    };
    Ok(TestResult { statistic: w, p_value: p })
}

/// Mid-ranks (1-based; ties share the mean of their ranks).
pub fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

fn check_pair(x: &[f64], y: &[f64], min: usize, what: &str) -> Result<()> {
    if x.len() != y.len() {
        return Err(Error::Mismatch(format!("{what}: samples of {} and {} values", x.len(), y.len())));
    }
    check(x, min, what)?;
    check(y, min, what)
}

/// Spearman's ρ with a two-sided p-value (scipy's `spearmanr`).
///
/// # Errors
/// [`Error::Mismatch`] for different lengths, [`Error::Empty`] for n < 3,
/// [`Error::Numeric`] for non-finite or constant data.
pub fn spearman(x: &[f64], y: &[f64]) -> Result<TestResult> {
    check_pair(x, y, 3, "Spearman's test")?;
    let rho = pearson(&ranks(x), &ranks(y));
    if !rho.is_finite() {
        return Err(Error::Numeric("Spearman's test: a variable is constant".into()));
    }
    let n = x.len() as f64;
    let dof = n - 2.0;
    let p = if rho.abs() >= 1.0 {
        0.0
    } else {
        let t = rho * (dof / ((1.0 + rho) * (1.0 - rho))).sqrt();
        let st = StudentsT::new(0.0, 1.0, dof).map_err(|e| Error::Numeric(format!("Student t: {e}")))?;
        2.0 * st.sf(t.abs())
    };
    Ok(TestResult { statistic: rho, p_value: p })
}

/// Population standard deviation (divisor n).
fn std_pop(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// Count of `v` in sorted `s` with `|v − c| < r` (strict, evaluated as `|v − c|` so that the
/// neighbour that defines `r` is never counted through rounding of `c ± r`).
fn count_within(s: &[f64], c: f64, r: f64) -> usize {
    let mut lo = s.partition_point(|&v| v < c - r);
    while lo > 0 && (s[lo - 1] - c).abs() < r {
        lo -= 1;
    }
    while lo < s.len() && (s[lo] - c).abs() >= r && s[lo] < c {
        lo += 1;
    }
    let mut hi = s.partition_point(|&v| v <= c + r);
    while hi < s.len() && (s[hi] - c).abs() < r {
        hi += 1;
    }
    while hi > lo && (s[hi - 1] - c).abs() >= r && s[hi - 1] > c {
        hi -= 1;
    }
    hi - lo
}

/// The KSG estimate on standardised data.
fn ksg(x: &[f64], y: &[f64], k: usize) -> f64 {
    let n = x.len();
    // sort by x; for each point scan outwards until |dx| exceeds the current k-th distance
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let xs: Vec<f64> = order.iter().map(|&i| x[i]).collect();
    let ys: Vec<f64> = order.iter().map(|&i| y[i]).collect();
    let mut xsorted = xs.clone();
    xsorted.sort_by(f64::total_cmp);
    let mut ysorted = y.to_vec();
    ysorted.sort_by(f64::total_cmp);
    let sum: f64 = (0..n)
        .into_par_iter()
        .map_init(
            || Vec::with_capacity(k + 1),
            |best: &mut Vec<f64>, p| {
                best.clear();
                let (px, py) = (xs[p], ys[p]);
                let kth = |b: &Vec<f64>| if b.len() < k { f64::INFINITY } else { b[k - 1] };
                let push = |b: &mut Vec<f64>, d: f64| {
                    if b.len() < k || d < b[b.len() - 1] {
                        let at = b.partition_point(|&v| v <= d);
                        b.insert(at, d);
                        b.truncate(k);
                    }
                };
                let (mut lo, mut hi) = (p, p + 1);
                loop {
                    let dl = if lo > 0 { px - xs[lo - 1] } else { f64::INFINITY };
                    let dh = if hi < n { xs[hi] - px } else { f64::INFINITY };
                    let dx = dl.min(dh);
                    if !dx.is_finite() || dx > kth(best) {
                        break;
                    }
                    let q = if dl <= dh {
                        lo -= 1;
                        lo
                    } else {
                        hi += 1;
                        hi - 1
                    };
                    push(best, dx.max((ys[q] - py).abs()));
                }
                // strict: points closer than the k-th neighbour (scikit-learn's nextafter)
                let eps = kth(best);
                let nx = count_within(&xsorted, px, eps) - 1;
                let ny = count_within(&ysorted, py, eps) - 1;
                digamma(nx as f64 + 1.0) + digamma(ny as f64 + 1.0)
            },
        )
        .collect::<Vec<f64>>()
        .iter()
        .sum(); // summed in order: the same bits on any thread count
    (digamma(n as f64) + digamma(k as f64) - sum / n as f64).max(0.0)
}

/// Mutual information (nats) of two continuous variables by the KSG k-NN estimator
/// (scikit-learn's `mutual_info_regression` with `n_neighbors = k`, without its 1e-10 jitter).
///
/// # Errors
/// [`Error::Mismatch`], [`Error::Empty`] for n ≤ k, [`Error::Param`] for k = 0,
/// [`Error::Numeric`] for non-finite or constant data.
///
/// # Performance
/// About `O(n √n)` for continuous data (a sorted sweep), parallel over samples.
pub fn mutual_information(x: &[f64], y: &[f64], k: usize) -> Result<f64> {
    if k == 0 {
        return Err(Error::Param("the k-NN estimator needs k ≥ 1".into()));
    }
    check_pair(x, y, k + 1, "the mutual-information estimator")?;
    let (sx, sy) = (std_pop(x), std_pop(y));
    if sx <= 0.0 || sy <= 0.0 {
        return Err(Error::Numeric("mutual information: a variable is constant".into()));
    }
    let xs: Vec<f64> = x.iter().map(|v| v / sx).collect();
    let ys: Vec<f64> = y.iter().map(|v| v / sy).collect();
    Ok(ksg(&xs, &ys, k))
}

/// The MI independence test: MI of the data and its permutation p-value with B resamples
/// (module doc). Resample b permutes y with the ChaCha8 stream `(seed, b)`.
///
/// # Errors
/// As [`mutual_information`]; [`Error::Param`] for B = 0.
pub fn mi_independence_test(x: &[f64], y: &[f64], k: usize, b: usize, seed: u64) -> Result<TestResult> {
    if b == 0 {
        return Err(Error::Param("the MI test needs B ≥ 1 resamples".into()));
    }
    let mi = mutual_information(x, y, k)?;
    let (sx, sy) = (std_pop(x), std_pop(y));
    let xs: Vec<f64> = x.iter().map(|v| v / sx).collect();
    let ys: Vec<f64> = y.iter().map(|v| v / sy).collect();
    let ge = (0..b)
        .map(|r| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(r as u64);
            let mut yp = ys.clone();
            yp.shuffle(&mut rng);
            ksg(&xs, &yp, k)
        })
        .filter(|&v| v >= mi)
        .count();
    Ok(TestResult { statistic: mi, p_value: (1 + ge) as f64 / (b + 1) as f64 })
}

/// Number of p-values below `alpha / p.len()` (Bonferroni; thesis 5.2.3).
pub fn bonferroni_rejections(p: &[f64], alpha: f64) -> usize {
    let t = alpha / p.len().max(1) as f64;
    p.iter().filter(|&&v| v < t).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_share_ties() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    #[test]
    fn spearman_of_a_monotone_map_is_one() {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.37).collect();
        let y: Vec<f64> = x.iter().map(|v| v.exp()).collect();
        let r = spearman(&x, &y).unwrap();
        assert_eq!(r.statistic, 1.0);
        assert_eq!(r.p_value, 0.0);
    }

    #[test]
    fn mi_of_independent_and_dependent() {
        // a deterministic low-discrepancy pair: y = frac(x·φ) is nearly independent of x
        let n = 2000;
        let x: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect();
        let y: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.618_033_988_75 * 7.0).fract()).collect();
        let yd: Vec<f64> = x.iter().map(|v| v * v).collect();
        assert!(mutual_information(&x, &y, 3).unwrap() < 0.05);
        // y = x² on a grid: MI is large (a noiseless function of x)
        assert!(mutual_information(&x, &yd, 3).unwrap() > 2.0);
    }

    #[test]
    fn bad_input() {
        assert!(dagostino_k2(&[1.0; 5]).is_err());
        assert!(dagostino_k2(&[1.0; 10]).is_err());
        assert!(shapiro_wilk(&[1.0, 2.0]).is_err());
        assert!(spearman(&[1.0, 2.0, 3.0], &[1.0, 2.0]).is_err());
        assert!(mutual_information(&[1.0, f64::NAN, 3.0, 4.0, 5.0], &[1.0, 2.0, 3.0, 4.0, 5.0], 3).is_err());
        assert!(mi_independence_test(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 1.0, 3.0, 5.0, 4.0], 3, 0, 0).is_err());
        assert_eq!(bonferroni_rejections(&[0.001, 0.02, 0.5], 0.05), 1);
    }
}
