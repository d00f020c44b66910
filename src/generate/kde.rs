//! Gaussian-kernel density estimation with per-component bandwidths (thesis eq. 4.46–4.48).
//!
//! `φ(x) = (1/N) Σ_j Π_i (1/(h σ_i)) K((x_i − x_i^(j)) / (h σ_i))`, `K` the standard normal
//! density (eq. 4.47), `σ_i` the standard deviation of component `i` of the training points
//! (divisor `N − 1`), `h` the dimensionless bandwidth. [`Kde::fit`] starts from Scott's rule
//! `h = N^(−1/(m+4))` (eq. 4.48) and refines it by maximising the K-fold cross-validated
//! log-likelihood: a grid of 29 values `h_Scott · 2^(−5 … +2)` (ratio 2^¼), then a
//! golden-section search between the neighbours of the best grid value (thesis 4.4.3: "Scott's
//! estimator used as a starting value for the linesearch").
//!
//! The same type in one dimension is the size model and the Nataf marginal (with Scott's
//! `h`, no cross-validation): [`Kde::cdf_1d`] and [`Kde::quantile_1d`] serve those.

use super::{log_sum_exp, mean_std, normal_vec, LN_2PI};
use crate::error::{Error, Result};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use statrs::function::erf::erfc;

/// A Gaussian KDE with per-component kernel widths `h·σ_i`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kde {
    /// Training points (rows), each of length `dim`.
    pub points: Vec<Vec<f64>>,
    /// `σ_i`: per-component standard deviation of the training points (floored at a tiny
    /// positive value so that a constant component does not divide by zero).
    pub sigma: Vec<f64>,
    /// The dimensionless bandwidth `h`.
    pub h: f64,
}

/// How the bandwidth was chosen: Scott's value, the cross-validation curve and the choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandwidthReport {
    /// Scott's rule `N^(−1/(m+4))` (eq. 4.48).
    pub scott: f64,
    /// `(h, mean held-out log-likelihood per point)` for every value tried, in order tried.
    pub cv: Vec<(f64, f64)>,
    /// The chosen `h`.
    pub chosen: f64,
    /// Number of folds.
    pub folds: usize,
}

/// Checks a point set: at least `min` points, equal lengths ≥ 1, all finite.
/// Checks that every row has `dim` finite values (`what`: the model part, `row`: what a row is).
pub(crate) fn check_rows(rows: &[Vec<f64>], dim: usize, row: &str, what: &str) -> Result<()> {
    for (j, p) in rows.iter().enumerate() {
        if p.len() != dim {
            return Err(Error::Parse(format!("{what}: {row} {j} has {} values, the density has dimension {dim}", p.len())));
        }
        if let Some(x) = p.iter().find(|x| !x.is_finite()) {
            return Err(Error::Parse(format!("{what}: {row} {j} holds {x}")));
        }
    }
    Ok(())
}

pub(crate) fn check_points(points: &[Vec<f64>], min: usize, what: &str) -> Result<usize> {
    if points.len() < min {
        return Err(Error::Empty(format!("{what} needs at least {min} points, got {}", points.len())));
    }
    let dim = points[0].len();
    if dim == 0 {
        return Err(Error::Param(format!("{what}: points of dimension 0")));
    }
    for (j, p) in points.iter().enumerate() {
        if p.len() != dim {
            return Err(Error::Mismatch(format!("{what}: point {j} has {} components, point 0 has {dim}", p.len())));
        }
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numeric(format!("{what}: point {j} component {i} is {}", p[i])));
        }
    }
    Ok(dim)
}

/// Fold of every point for K-fold cross-validation: a seeded shuffle dealt round-robin.
pub(crate) fn fold_of(n: usize, folds: usize, seed: u64) -> Vec<usize> {
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x6b64_655f_666f_6c64));
    let mut f = vec![0; n];
    for (r, &i) in idx.iter().enumerate() {
        f[i] = r % folds;
    }
    f
}

/// Maximises `f` over `log h` in `[lo, hi]` by golden section (`iters` steps); every value
/// evaluated is pushed to `trace`. Returns the best `h` seen.
pub(crate) fn golden_max(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, iters: usize, trace: &mut Vec<(f64, f64)>) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo.ln(), hi.ln());
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let mut fc = f(c.exp());
    trace.push((c.exp(), fc));
    let mut fd = f(d.exp());
    trace.push((d.exp(), fd));
    for _ in 0..iters {
        if fc >= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c.exp());
            trace.push((c.exp(), fc));
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d.exp());
            trace.push((d.exp(), fd));
        }
    }
    trace.iter().copied().filter(|p| p.1.is_finite()).fold((f64::NAN, f64::NEG_INFINITY), |b, p| if p.1 > b.1 { p } else { b }).0
}

impl Kde {
    /// A KDE of `points` with a given bandwidth `h`.
    ///
    /// # Errors
    /// [`Error::Empty`] for no points, [`Error::Mismatch`]/[`Error::Numeric`] for ragged or
    /// non-finite points, [`Error::Param`] for `h ≤ 0`.
    pub fn with_bandwidth(points: Vec<Vec<f64>>, h: f64) -> Result<Kde> {
        let dim = check_points(&points, 1, "KDE")?;
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::Param(format!("KDE bandwidth h = {h} must be positive and finite")));
        }
        let sigma = (0..dim)
            .map(|i| {
                let (_, s) = mean_std(points.iter().map(|p| p[i]));
                s
            })
            .collect::<Vec<_>>();
        let floor = sigma.iter().cloned().fold(0.0, f64::max).max(1.0) * 1e-12;
        let sigma = sigma.into_iter().map(|s| s.max(floor)).collect();
        Ok(Kde { points, sigma, h })
    }

    /// Scott's rule `h = N^(−1/(m+4))` (thesis eq. 4.48) for `n` points in `dim` dimensions.
    pub fn scott(n: usize, dim: usize) -> f64 {
        (n as f64).powf(-1.0 / (dim as f64 + 4.0))
    }

    /// A KDE with `h` by Scott's rule refined by `folds`-fold cross-validated log-likelihood
    /// (folds dealt by a shuffle seeded with `seed`); with fewer than 4 points, or `folds < 2`,
    /// Scott's `h` is kept.
    ///
    /// # Errors
    /// As [`Kde::with_bandwidth`]; [`Error::Numeric`] when no bandwidth gives a finite
    /// likelihood.
    ///
    /// # Performance
    /// `O(N² m)` per bandwidth tried (about 45), parallel over held-out points.
    pub fn fit(points: Vec<Vec<f64>>, folds: usize, seed: u64) -> Result<(Kde, BandwidthReport)> {
        let dim = check_points(&points, 1, "KDE")?;
        let n = points.len();
        let scott = Kde::scott(n, dim);
        let mut kde = Kde::with_bandwidth(points, scott)?;
        let folds = folds.min(n);
        if n < 4 || folds < 2 {
            return Ok((kde, BandwidthReport { scott, cv: vec![], chosen: scott, folds: 0 }));
        }
        let fold = fold_of(n, folds, seed);
        // scaled squared distances between every held-out point and the training points of
        // the other folds (computed once; every h reuses them)
        let z: Vec<Vec<f64>> = kde.points.iter().map(|p| p.iter().zip(&kde.sigma).map(|(v, s)| v / s).collect()).collect();
        let d2: Vec<Vec<f64>> = (0..n)
            .into_par_iter()
            .map(|t| (0..n).filter(|&j| fold[j] != fold[t]).map(|j| super::sq_dist(&z[t], &z[j])).collect())
            .collect();
        let log_sigma: f64 = kde.sigma.iter().map(|s| s.ln()).sum();
        let ntrain: Vec<f64> = (0..folds).map(|f| (n - fold.iter().filter(|&&g| g == f).count()) as f64).collect();
        let cv = |h: f64| -> f64 {
            let c = -(dim as f64) * (h.ln() + 0.5 * LN_2PI) - log_sigma;
            let inv = -0.5 / (h * h);
            // collect, then sum in index order: the same bits on any thread count
            let per: Vec<f64> =
                (0..n).into_par_iter().map(|t| log_sum_exp(d2[t].iter().map(|&d| d * inv)) - ntrain[fold[t]].ln() + c).collect();
            per.iter().sum::<f64>() / n as f64
        };
        let mut trace = Vec::new();
        let grid: Vec<f64> = (-20..=8).map(|e| scott * 2f64.powf(e as f64 / 4.0)).collect();
        for &h in &grid {
            trace.push((h, cv(h)));
        }
        let best = (0..grid.len()).filter(|&i| trace[i].1.is_finite()).max_by(|&a, &b| trace[a].1.total_cmp(&trace[b].1));
        let Some(best) = best else {
            return Err(Error::Numeric("KDE cross-validation: no bandwidth gives a finite likelihood".into()));
        };
        let lo = grid[best.saturating_sub(1)];
        let hi = grid[(best + 1).min(grid.len() - 1)];
        let chosen = if hi > lo { golden_max(&cv, lo, hi, 12, &mut trace) } else { grid[best] };
        kde.h = chosen;
        Ok((kde, BandwidthReport { scott, cv: trace, chosen, folds }))
    }

    /// Dimension of the points.
    pub fn dim(&self) -> usize {
        self.sigma.len()
    }

    /// Checks a KDE read from a file: at least one point, every point and `sigma` of length
    /// `dim`, finite values, `σ_i > 0` and `h > 0` (so every kernel is a proper Gaussian).
    ///
    /// # Errors
    /// [`Error::Parse`] saying which field of `what` is wrong.
    pub fn validate(&self, dim: usize, what: &str) -> Result<()> {
        let bad = |m: String| Err(Error::Parse(format!("{what}: {m}")));
        if self.points.is_empty() {
            return bad("no points".into());
        }
        if self.sigma.len() != dim {
            return bad(format!("sigma has {} entries, the density has dimension {dim}", self.sigma.len()));
        }
        if let Some(s) = self.sigma.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            return bad(format!("sigma {s} must be positive and finite"));
        }
        if !(self.h.is_finite() && self.h > 0.0) {
            return bad(format!("bandwidth h = {} must be positive and finite", self.h));
        }
        check_rows(&self.points, dim, "point", what)
    }

    /// [`Kde::validate`] for a one-dimensional KDE (a Nataf marginal, the size model), whose
    /// points must also be sorted ascending ([`Kde::quantile_1d`] needs it).
    ///
    /// # Errors
    /// As [`Kde::validate`].
    pub fn validate_1d(&self, what: &str) -> Result<()> {
        self.validate(1, what)?;
        if let Some(j) = self.points.windows(2).position(|w| w[1][0] < w[0][0]) {
            return Err(Error::Parse(format!("{what}: points {j} and {} are not in ascending order", j + 1)));
        }
        Ok(())
    }

    /// `ln φ(x)` (eq. 4.46), exact (every kernel, log-sum-exp).
    pub fn log_density(&self, x: &[f64]) -> f64 {
        let dim = self.dim();
        let w: Vec<f64> = self.sigma.iter().map(|s| self.h * s).collect();
        let c = -(dim as f64) * 0.5 * LN_2PI - w.iter().map(|v| v.ln()).sum::<f64>() - (self.points.len() as f64).ln();
        log_sum_exp(self.points.iter().map(|p| -0.5 * p.iter().zip(x).zip(&w).map(|((a, b), w)| ((a - b) / w).powi(2)).sum::<f64>())) + c
    }

    /// One draw: a training point chosen uniformly, plus `h σ_i ξ_i`, `ξ ~ N(0, I)`.
    pub fn sample_into(&self, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        self.sample_with_parent(rng, out);
    }

    /// As [`Kde::sample_into`] (the same random stream), returning the index of the training
    /// point whose kernel was drawn.
    pub fn sample_with_parent(&self, rng: &mut ChaCha8Rng, out: &mut [f64]) -> usize {
        let j = rng.gen_range(0..self.points.len());
        normal_vec(rng, out);
        for ((o, p), s) in out.iter_mut().zip(&self.points[j]).zip(&self.sigma) {
            *o = p + self.h * s * *o;
        }
        j
    }

    /// Kernel width of a one-dimensional KDE.
    fn width_1d(&self) -> f64 {
        self.h * self.sigma[0]
    }

    /// CDF `F(x) = (1/N) Σ_j Φ((x − x_j)/w)` of a one-dimensional KDE (`w = h σ`).
    pub fn cdf_1d(&self, x: f64) -> f64 {
        let w = self.width_1d();
        self.points.iter().map(|p| 0.5 * erfc(-(x - p[0]) / (w * std::f64::consts::SQRT_2))).sum::<f64>() / self.points.len() as f64
    }

    /// Density of a one-dimensional KDE.
    pub fn pdf_1d(&self, x: f64) -> f64 {
        let w = self.width_1d();
        let c = 1.0 / (w * (2.0 * std::f64::consts::PI).sqrt() * self.points.len() as f64);
        self.points.iter().map(|p| (-0.5 * ((x - p[0]) / w).powi(2)).exp()).sum::<f64>() * c
    }

    /// A one-dimensional KDE of `values` (sorted ascending inside) with bandwidth `h`.
    ///
    /// # Errors
    /// As [`Kde::with_bandwidth`].
    pub fn sorted_1d(mut values: Vec<f64>, h: f64) -> Result<Kde> {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(Error::Numeric(format!("1-D KDE: value {v}")));
        }
        values.sort_by(f64::total_cmp);
        Kde::with_bandwidth(values.into_iter().map(|x| vec![x]).collect(), h)
    }

    /// Inverse CDF of a one-dimensional KDE at `u ∈ (0, 1)` (bisection-safeguarded Newton,
    /// to 1e-12 relative to the kernel width). The points must be sorted ascending (as
    /// [`Kde::sorted_1d`] makes them); the starting guess is the empirical quantile.
    pub fn quantile_1d(&self, u: f64) -> f64 {
        let w = self.width_1d();
        let sorted = &self.points;
        let n = sorted.len();
        let u = u.clamp(1e-300, 1.0 - 1e-16);
        let (mut lo, mut hi) = (sorted[0][0] - 40.0 * w, sorted[n - 1][0] + 40.0 * w);
        let mut x = sorted[((u * n as f64) as usize).min(n - 1)][0];
        for _ in 0..100 {
            let f = self.cdf_1d(x) - u;
            if f > 0.0 {
                hi = x;
            } else {
                lo = x;
            }
            let d = self.pdf_1d(x);
            let mut nx = if d > 0.0 { x - f / d } else { 0.5 * (lo + hi) };
            if !(nx > lo && nx < hi) {
                nx = 0.5 * (lo + hi);
            }
            if (nx - x).abs() <= 1e-12 * w || hi - lo <= 1e-12 * w {
                return nx;
            }
            x = nx;
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn gauss_points(n: usize, sig: &[f64], seed: u64) -> Vec<Vec<f64>> {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let mut v = vec![0.0; sig.len()];
                normal_vec(&mut r, &mut v);
                v.iter().zip(sig).map(|(a, s)| a * s).collect()
            })
            .collect()
    }

    #[test]
    fn log_density_matches_direct_sum() {
        // two points, hand formula
        let k = Kde { points: vec![vec![0.0, 0.0], vec![1.0, 2.0]], sigma: vec![1.0, 2.0], h: 0.5 };
        let x = [0.3, 0.4];
        let g = |p: &[f64]| {
            let (w0, w1) = (0.5, 1.0);
            (-0.5 * ((x[0] - p[0]) / w0).powi(2) - 0.5 * ((x[1] - p[1]) / w1).powi(2)).exp() / (2.0 * std::f64::consts::PI * w0 * w1)
        };
        let want = 0.5 * (g(&[0.0, 0.0]) + g(&[1.0, 2.0]));
        assert!((k.log_density(&x) - want.ln()).abs() < 1e-13);
    }

    #[test]
    fn scott_rule_is_eq_4_48() {
        assert!((Kde::scott(1000, 6) - 1000f64.powf(-0.1)).abs() < 1e-15);
        assert!((Kde::scott(81, 0) - 81f64.powf(-0.25)).abs() < 1e-15);
    }

    #[test]
    fn cross_validation_on_gaussian_data_lands_near_the_amise_optimum() {
        // For N(0, I) data and a Gaussian kernel, the AMISE-optimal h (in units of σ) is
        // (4/(m+2))^(1/(m+4)) N^(−1/(m+4)); likelihood CV is known to land near it. In 2-D
        // with N = 800 this is 800^(−1/6) = 0.328; accept a factor 1.5 either way.
        let pts = gauss_points(800, &[1.0, 3.0], 7);
        let (k, rep) = Kde::fit(pts, 5, 1).unwrap();
        let amise = (4.0f64 / 4.0).powf(1.0 / 6.0) * 800f64.powf(-1.0 / 6.0);
        assert!(k.h > amise / 1.5 && k.h < amise * 1.5, "h = {} vs AMISE {amise}", k.h);
        assert_eq!(rep.folds, 5);
        assert!(rep.cv.len() > 29);
        // the chosen value beats every grid value
        let best = rep.cv.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let at = rep.cv.iter().find(|p| p.0 == k.h).unwrap().1;
        assert_eq!(at, best);
    }

    #[test]
    fn samples_have_the_kde_variance() {
        // Var of a KDE sample = sample variance (divisor N) + (h σ)²
        let pts = gauss_points(300, &[2.0], 3);
        let k = Kde::with_bandwidth(pts.clone(), 0.4).unwrap();
        let (m, s) = mean_std(pts.iter().map(|p| p[0]));
        let want = s * s * (299.0 / 300.0) + (0.4 * k.sigma[0]).powi(2);
        let mut r = ChaCha8Rng::seed_from_u64(9);
        let n = 200_000;
        let mut xs = vec![0.0; n];
        for x in xs.iter_mut() {
            let mut o = [0.0];
            k.sample_into(&mut r, &mut o);
            *x = o[0];
        }
        let (mm, ss) = mean_std(xs.iter().copied());
        assert!((mm - m).abs() < 4.0 * (want / n as f64).sqrt() + 1e-3, "{mm} vs {m}");
        assert!((ss * ss / want - 1.0).abs() < 0.02, "{} vs {want}", ss * ss);
    }

    #[test]
    fn quantile_inverts_cdf_and_cdf_integrates_pdf() {
        let pts = gauss_points(50, &[1.5], 4);
        let k = Kde::sorted_1d(pts.iter().map(|p| p[0]).collect(), Kde::scott(50, 1)).unwrap();
        for u in [1e-9, 0.01, 0.3, 0.5, 0.77, 0.999, 1.0 - 1e-9] {
            let x = k.quantile_1d(u);
            assert!((k.cdf_1d(x) - u).abs() < 1e-10 * u.max(1e-3), "u {u}: F(x) = {}", k.cdf_1d(x));
        }
        // trapezoid ∫ pdf from a to b = F(b) − F(a)
        let (a, b) = (-1.0, 2.0);
        let nstep = 20000;
        let hs = (b - a) / nstep as f64;
        let mut s = 0.5 * (k.pdf_1d(a) + k.pdf_1d(b));
        for i in 1..nstep {
            s += k.pdf_1d(a + i as f64 * hs);
        }
        assert!((s * hs - (k.cdf_1d(b) - k.cdf_1d(a))).abs() < 1e-8);
    }

    #[test]
    fn bad_input_is_refused() {
        assert!(matches!(Kde::fit(vec![], 4, 0), Err(Error::Empty(_))));
        assert!(matches!(Kde::fit(vec![vec![1.0], vec![f64::NAN]], 4, 0), Err(Error::Numeric(_))));
        assert!(matches!(Kde::fit(vec![vec![1.0], vec![1.0, 2.0]], 4, 0), Err(Error::Mismatch(_))));
        assert!(Kde::with_bandwidth(vec![vec![1.0]], 0.0).is_err());
    }
}
