//! The form–texture KDE (`ftkde`, the default model): a density of grains in the log-radius
//! representation ([`super::logradius`]) that keeps what real grains' roughness looks like.
//!
//! # Model
//! A grain is `g`, the SH coefficients of `ln r` (so every draw has `r > 0`). It is split at
//! the **form degree** `L1` (default [`DEFAULT_FORM_DEGREE`]):
//! * size `g_0` (`= √(4π)·mean ln r`);
//! * **form**: `g_lm` for `1 ≤ l ≤ L1` — with the default `L1 = 2`, elongation and flatness
//!   (the equivalent ellipsoid) — reduced by a PCA to the components holding
//!   [`FitOptions::form_variance`] of its variance;
//! * **texture**: for `L1 < l ≤ lmax`, the per-degree log energy `t_l = ln Σ_m g_lm²`
//!   (rotation invariant: how rough, at which scale) reduced by a PCA to
//!   [`FitOptions::texture_variance`], and the per-degree **direction** `g_l/‖g_l‖` of each
//!   training grain (where its edges, corners and dents sit relative to its form).
//!
//! The joint vector `z = [g_0, form scores, texture scores]`, each coordinate first mapped to
//! its marginal normal score ([`NormalScores`]), gets a KDE whose kernel, in each
//! block (size, form, texture) whitened by that block's covariance `Σ_b = L_b L_bᵀ`, is
//! isotropic with the block's own bandwidth `h_b` (K-fold cross-validated likelihood of the
//! block's whitened points, [`super::kde::Kde::fit`]; one bandwidth for all would be set by
//! the ~40-dimensional texture block and over-smooth size and form), with Silverman's variance
//! correction per block: `z_b = μ_b + (z_jb − μ_b + h_b L_b ξ_b)/√(1 + h_b²)` (`j` uniform and
//! shared by the blocks, which keeps size, form and texture tied; `ξ ~ N(0, I)`). Each block's
//! mean and covariance are those of the population. The
//! virtual grain takes its form and its per-degree energies from `z` and its texture
//! directions from the parent `j`. The form and texture bandwidths are then scaled down to
//! the smallest factor at which the draws are still as novel as fresh real grains
//! (`FormTexture::calibrate_novelty`). Parents whose kernels give invalid grains are left out
//! (`FormTexture::screen_parents`); when the draws' descriptors differ detectably from the
//! training grains', the parents are weighted so that they match ([`super::raking`],
//! `FormTexture::rake_parents`; `j` is then drawn with the weights, dealt in proportion to
//! them by [`super::parents`]); a draw's volume is reflected into the training grains' range
//! ([`FormTexture::reflect_volume`]).
//!
//! # Why (measured, docs/gen.md)
//! A KDE of all SH components adds kernel noise to every degree, which roughens every virtual
//! surface (sphericity and convexity far below the real grains'); independent random phases
//! with the right energies (the random-phase generators of the SHPSG kind) lose the coherence
//! of real edges and corners (convexity too high, roundness off); rotating a parent's texture
//! away from its form did the same on a smaller scale. Keeping the parent's directions with a
//! new form and new energies fixed sphericity and convexity; a new degree-3–4 block shape under
//! a parent's edges (`L1 = 4`) left cement grains less convex than real ones, and the
//! likelihood-optimal kernels blurred flatness and roundness: `L1 = 2`, normal scores and the
//! novelty calibration pass the held-out targets on fdot57 and sika-cement07.
//!
//! Size and shape are modelled jointly (`g_0` is a coordinate), so size–shape dependence is
//! kept; [`FormTexture::sample_given_size`] draws the conditional density at a given `g_0`.

use super::compare::quantile;
use super::kde::{BandwidthReport, Kde};
use super::logradius::LogRadius;
use crate::error::{Error, Result};
use crate::stats::pca::Pca;
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Default form degree `L1`: the form is the equivalent-ellipsoid part (degrees 1–2); every
/// higher degree is texture, which keeps the parent's coherent block shape (docs/gen.md:
/// `L1 = 4` put new degree-3–4 faces under a parent's edges and made virtual cement grains
/// less convex than real ones).
pub const DEFAULT_FORM_DEGREE: usize = 2;

/// Floor of a degree's energy before its logarithm, relative to the grain's `g_0²`.
const ENERGY_FLOOR: f64 = 1e-24;

/// Options of [`FormTexture::fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Form degree `L1` (capped at lmax).
    pub form_degree: usize,
    /// Fraction of the form block's variance its PCA keeps.
    pub form_variance: f64,
    /// Fraction of the texture log-energy block's variance its PCA keeps.
    pub texture_variance: f64,
    /// Folds of the bandwidth cross-validation.
    pub folds: usize,
    /// Seed of the fold shuffle.
    pub seed: u64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions { form_degree: DEFAULT_FORM_DEGREE, form_variance: 0.999, texture_variance: 0.99, folds: 4, seed: 0 }
    }
}

/// A fitted form–texture KDE (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FormTexture {
    /// Degree of the series.
    pub lmax: usize,
    /// Form degree `L1`.
    pub form_degree: usize,
    /// Mean of the form block `g_1 … g_{(L1+1)²−1}`.
    pub form_mean: Vec<f64>,
    /// Form principal axes (rows).
    pub form_axes: Vec<Vec<f64>>,
    /// Mean of the texture log energies `t_{L1+1} … t_lmax`.
    pub texture_mean: Vec<f64>,
    /// Texture principal axes (rows).
    pub texture_axes: Vec<Vec<f64>>,
    /// Mean `μ` of `z`.
    pub mean: Vec<f64>,
    /// Lower Cholesky factor `L` of the covariance of `z` (rows).
    pub chol: Vec<Vec<f64>>,
    /// KDE of the whitened points `L⁻¹(z_j − μ)` (its `h` is the texture block's).
    pub kde: Kde,
    /// Bandwidth of each coordinate of `z`: one per block (size, form, texture), each chosen by
    /// the cross-validated likelihood of that block's whitened points.
    pub bandwidths: Vec<f64>,
    /// Per training grain, the texture directions: `g_l/‖g_l‖` for `L1 < l ≤ lmax`,
    /// concatenated (length `(lmax+1)² − (L1+1)²`).
    pub directions: Vec<Vec<f64>>,
    /// The marginal normal-score transform of `z` ([`NormalScores`]); empty in model files
    /// written before it (their density is in `z` itself).
    #[serde(default)]
    pub scores: NormalScores,
    /// The factor `α_f` applied to the cross-validated form bandwidth (already in
    /// [`FormTexture::bandwidths`]) by the novelty calibration; 1 in files before it. In files
    /// without `texture_scale` it was applied to the texture bandwidth too.
    #[serde(default = "one")]
    pub novelty_scale: f64,
    /// The factor `α_t` applied to the cross-validated texture bandwidth by the novelty
    /// calibration (already in [`FormTexture::bandwidths`]); absent in files before
    /// 2026-12-18's second calibration, where `novelty_scale` was both factors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture_scale: Option<f64>,
    /// Training grains left out as parents by the support screening
    /// (`FormTexture::screen_parents`): their kernels gave invalid grains (`r ≤ 0`
    /// somewhere in the emitted series) in more than [`SCREEN_MAX_INVALID`] of the screening
    /// draws. The normal-score knots keep every training grain, so `kde.points` and
    /// `directions` hold `screened` fewer rows than the knots; 0 in files before it.
    #[serde(default)]
    pub screened: usize,
    /// Kernel weight of each parent (row of `kde.points`), mean 1, from
    /// `FormTexture::rake_parents`; empty = equal weights (files before it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parent_weights: Vec<f64>,
    /// The least and greatest volume of the training grains (`(1/3)∫r³dΩ` of `exp(g·Y)`,
    /// [`LogRadius::from_log_with_volume`]): a draw outside is reflected into it in `ln V`
    /// ([`FormTexture::reflect_volume`]); absent in files before it (no reflection).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume_range: Option<[f64; 2]>,
    /// What the raking found (`FormTexture::rake_parents`): `None` when it was not done (the
    /// draws did not differ detectably from the training grains, or files before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raking: Option<RakeReport>,
    /// Cumulative sums of `parent_weights`, built on first use.
    #[serde(skip)]
    cumulative: std::sync::OnceLock<Vec<f64>>,
}

fn one() -> f64 {
    1.0
}

/// Least number of draws of the novelty calibration (a multiple of the training grains).
pub const CALIBRATION_DRAWS: usize = 2000;

/// Least number of screening draws per parent (`FormTexture::screen_parents`; more when
/// there are few parents, so that at least [`SCREEN_TOTAL`] are drawn in all).
pub const SCREEN_DRAWS: usize = 64;

/// Least number of screening draws in all.
pub const SCREEN_TOTAL: usize = 8000;

/// A parent whose screening draws are invalid more often than this fraction is left out.
pub const SCREEN_MAX_INVALID: f64 = 1.0 / 32.0;

/// Least number of raking draws per parent (`FormTexture::rake_parents`).
pub const RAKE_DRAWS: usize = 4;

/// Least number of raking draws in all.
pub const RAKE_TOTAL: usize = 2000;

/// The descriptors raked: the first six of [`super::compare::SH_DESCRIPTOR_NAMES`] (volume,
/// EI, FI, sphericity, convexity, roundness: the held-out targets).
pub const RAKE_DESCRIPTORS: usize = 6;

/// `c(α) = √(−ln(α/2)/2)` of the two-sample KS test at `α = 0.01`: raking is done only when
/// some raked descriptor's draws differ from the training grains beyond it.
pub const RAKE_KS_C: f64 = 1.627_6;

/// Bandwidth factors the novelty calibration tries, smallest first.
pub const NOVELTY_SCALES: &[f64] = &[0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

/// The raking of a form–texture model's parents ([`super::raking`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RakeReport {
    /// The largest two-sample KS distance, over the raked descriptors, between the unweighted
    /// draws and the training grains.
    pub ks: f64,
    /// Its critical value at 1 % ([`RAKE_KS_C`]`·√((n+m)/(nm))`); raking was done because `ks`
    /// exceeded it.
    pub critical: f64,
    /// Kish's effective number of parents of the weights.
    pub effective_parents: f64,
}

/// Marginal normal-score transform: each coordinate `z_i` is mapped through its empirical
/// distribution to a standard normal score, `u = Φ⁻¹(F̂_i(z))`, before the KDE, and back after a
/// draw. The knots are the training values in increasing order against the normal quantiles of
/// the plotting positions `(k + ½)/n`; between knots the map is linear, beyond the end knots it
/// continues with the end segments' slopes.
///
/// Why (docs/gen.md): a Gaussian kernel blurs a skewed or bounded marginal (the flatness of
/// grains whose two larger axes are nearly equal, the energy of a smooth degree); in normal
/// scores the blur with Silverman's variance correction keeps each marginal's shape.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NormalScores {
    /// Per coordinate, the training values in increasing order (`n` each).
    pub sorted: Vec<Vec<f64>>,
    /// The normal quantiles `Φ⁻¹((k + ½)/n)`, `k = 0 … n−1`.
    pub quantiles: Vec<f64>,
}

impl NormalScores {
    /// Fits the transform to the rows of `z` (`n × dim`) and returns it with the transformed
    /// matrix (each training value replaced by the normal quantile of its rank).
    fn fit(z: &DMatrix<f64>) -> (NormalScores, DMatrix<f64>) {
        use statrs::distribution::{ContinuousCDF, Normal};
        let (n, dim) = z.shape();
        let std = Normal::new(0.0, 1.0).expect("the standard normal");
        let quantiles: Vec<f64> = (0..n).map(|k| std.inverse_cdf((k as f64 + 0.5) / n as f64)).collect();
        let mut u = DMatrix::zeros(n, dim);
        let mut sorted = Vec::with_capacity(dim);
        for i in 0..dim {
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| z[(a, i)].total_cmp(&z[(b, i)]));
            for (k, &j) in order.iter().enumerate() {
                u[(j, i)] = quantiles[k];
            }
            sorted.push(order.iter().map(|&j| z[(j, i)]).collect());
        }
        (NormalScores { sorted, quantiles }, u)
    }

    /// Whether the transform is in use (model files before it have none).
    fn is_active(&self) -> bool {
        !self.sorted.is_empty()
    }

    /// Normal score of value `x` of coordinate `i`.
    fn score_of(&self, i: usize, x: f64) -> f64 {
        interp(x, &self.sorted[i], &self.quantiles)
    }

    /// Value of coordinate `i` at normal score `u`.
    fn value_at_score(&self, i: usize, u: f64) -> f64 {
        interp(u, &self.quantiles, &self.sorted[i])
    }

    /// Checks the shapes against `dim` coordinates and `n` training grains.
    fn validate(&self, dim: usize, n: usize) -> std::result::Result<(), String> {
        if !self.is_active() {
            return if self.quantiles.is_empty() { Ok(()) } else { Err("normal-score quantiles without knots".into()) };
        }
        let increasing = |v: &[f64]| v.iter().all(|x| x.is_finite()) && v.windows(2).all(|w| w[0] <= w[1]);
        if self.sorted.len() != dim || self.quantiles.len() != n || self.sorted.iter().any(|s| s.len() != n) {
            return Err(format!(
                "normal-score knots: {} coordinates of {} values for dim {dim}, n {n}",
                self.sorted.len(),
                self.quantiles.len()
            ));
        }
        if !(increasing(&self.quantiles) && self.quantiles.windows(2).all(|w| w[0] < w[1]) && self.sorted.iter().all(|s| increasing(s))) {
            return Err("normal-score knots are not finite and increasing".into());
        }
        Ok(())
    }
}

/// Piecewise-linear map through the knots `(xs[k], ys[k])` (`xs` non-decreasing), continued
/// beyond the end knots with the end segments' slopes; a single knot maps everything to `ys[0]`.
fn interp(x: f64, xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len();
    if n < 2 {
        return ys.first().copied().unwrap_or(x);
    }
    let k = xs.partition_point(|v| *v <= x).clamp(1, n - 1) - 1;
    let dx = xs[k + 1] - xs[k];
    if dx > 0.0 {
        ys[k] + (x - xs[k]) * (ys[k + 1] - ys[k]) / dx
    } else {
        0.5 * (ys[k] + ys[k + 1])
    }
}

/// The novelty test of [`FormTexture::calibrate_novelty`]: the median distance of `draws` to
/// their nearest indexed grain is at least `reference`, and at most 5 % are nearer than `near`.
fn novel(index: &super::nearest::NnIndex, draws: &[Vec<f64>], reference: f64, near: f64) -> bool {
    let d = index.kth_distances(draws, 1, false);
    let copies = d.iter().filter(|&&v| v < near).count() as f64 / d.len() as f64;
    quantile(&d, 0.5) >= reference && copies <= 0.05
}

/// The training grains in the radius spectrum `E(l)/c_0` of their series (`validate`'s copy
/// features), with the leave-one-out median and 5 % quantile.
struct RadiusCheck {
    plan: LogRadius,
    index: super::nearest::NnIndex,
    reference: f64,
    near: f64,
}

impl RadiusCheck {
    fn new(g: &[Vec<f64>]) -> Option<RadiusCheck> {
        let plan = LogRadius::new(crate::sh::lmax_of_len(g.first()?.len())?).ok()?;
        let train: Option<Vec<Vec<f64>>> =
            g.par_iter().map(|x| plan.from_log(x).ok().and_then(|c| super::compare::spectrum_features(&c).ok())).collect();
        let train = train?;
        let index = super::nearest::NnIndex::new(&train);
        let loo = index.kth_distances(&train, 1, true);
        Some(RadiusCheck { plan, index, reference: quantile(&loo, 0.5), near: quantile(&loo, 0.05) })
    }
}

/// Per-degree log energies `t_l`, `L1 < l ≤ lmax`, and unit directions of `g`.
fn texture_of(g: &[f64], l1: usize, lmax: usize) -> (Vec<f64>, Vec<f64>) {
    let floor = ENERGY_FLOOR * g[0] * g[0] + f64::MIN_POSITIVE;
    let mut t = Vec::with_capacity(lmax - l1);
    let mut dir = Vec::with_capacity((lmax + 1) * (lmax + 1) - (l1 + 1) * (l1 + 1));
    for l in l1 + 1..=lmax {
        let s = &g[l * l..(l + 1) * (l + 1)];
        let e: f64 = s.iter().map(|v| v * v).sum();
        t.push((e + floor).ln());
        let n = e.sqrt();
        dir.extend(s.iter().map(|v| if n > 0.0 { v / n } else { 0.0 }));
    }
    (t, dir)
}

/// PCA of the rows keeping `fraction` of the variance: (mean, axes as rows, scores).
#[allow(clippy::type_complexity)] // a private helper's three results, named in its doc line
fn reduce(rows: &[Vec<f64>], fraction: f64) -> Result<(Vec<f64>, Vec<Vec<f64>>, DMatrix<f64>)> {
    let n = rows.len();
    let dim = rows.first().map_or(0, Vec::len);
    if dim == 0 {
        return Ok((vec![], vec![], DMatrix::zeros(n, 0)));
    }
    let x = DMatrix::from_fn(n, dim, |j, i| rows[j][i]);
    let pca = Pca::fit(&x)?;
    let m = if pca.total_variance() > 0.0 { pca.components_for_variance(fraction)? } else { 0 };
    let scores = if m > 0 { pca.project(&x, m)? } else { DMatrix::zeros(n, 0) };
    let axes = (0..m).map(|k| pca.components.column(k).iter().copied().collect()).collect();
    Ok((pca.mean.iter().copied().collect(), axes, scores))
}

/// The lower Cholesky factor of the block-diagonal part of the covariance `full` (blocks:
/// size, form, texture), with a jitter of 1e-12 of the mean variance on the diagonal.
fn block_cholesky(full: &DMatrix<f64>, blocks: &[std::ops::Range<usize>; 3]) -> Result<DMatrix<f64>> {
    let dim = full.nrows();
    let mut cov = DMatrix::zeros(dim, dim);
    for b in blocks {
        for i in b.clone() {
            for k in b.clone() {
                cov[(i, k)] = full[(i, k)];
            }
        }
    }
    let jitter = 1e-12 * cov.trace().max(f64::MIN_POSITIVE) / dim as f64;
    for i in 0..dim {
        cov[(i, i)] += jitter;
    }
    Ok(nalgebra::Cholesky::new(cov)
        .ok_or_else(|| {
            Error::Numeric("form-texture model: the covariance of the size, form and texture scores is not positive definite".into())
        })?
        .l())
}

/// Each non-empty block's cross-validated KDE bandwidth on the whitened points (the block's
/// index added to the seed), per coordinate, and the report of the texture block (of the
/// size block when there is no texture block).
fn block_bandwidths(white: &[Vec<f64>], blocks: &[std::ops::Range<usize>; 3], opts: &FitOptions) -> Result<(Vec<f64>, BandwidthReport)> {
    let mut bandwidths = vec![0.0; white[0].len()];
    let mut report = None;
    for (bi, b) in blocks.iter().enumerate() {
        if b.is_empty() {
            continue;
        }
        let pts: Vec<Vec<f64>> = white.iter().map(|w| w[b.clone()].to_vec()).collect();
        let (_, r) = Kde::fit(pts, opts.folds, opts.seed.wrapping_add(bi as u64))?;
        bandwidths[b.clone()].iter_mut().for_each(|h| *h = r.chosen);
        if bi == 2 || report.is_none() {
            report = Some(r);
        }
    }
    Ok((bandwidths, report.expect("the size block is never empty")))
}

impl FormTexture {
    /// Fits the model to log-radius coefficient sets `g` (one per grain, all of degree `lmax`).
    ///
    /// # Errors
    /// [`Error::Empty`] for fewer than 2 grains; [`Error::Mismatch`] for ragged sets;
    /// [`Error::Param`] for variance fractions outside `(0, 1]`; the errors of the PCA and of
    /// [`Kde::fit`].
    ///
    /// # Performance
    /// `O(N d + N² k)` (`d` coefficients, `k = dim z`) and the KDE's cross-validation.
    pub fn fit(g: &[Vec<f64>], opts: &FitOptions) -> Result<(FormTexture, BandwidthReport)> {
        let n = g.len();
        if n < 2 {
            return Err(Error::Empty(format!("the form-texture model needs at least 2 grains, got {n}")));
        }
        let d = g[0].len();
        let lmax = crate::sh::lmax_of_len(d).ok_or_else(|| Error::Mismatch(format!("{d} coefficients is not (lmax+1)^2")))?;
        if let Some(j) = g.iter().position(|r| r.len() != d) {
            return Err(Error::Mismatch(format!("grain {j} has {} coefficients, grain 0 has {d}", g[j].len())));
        }
        for (what, f) in [("form", opts.form_variance), ("texture", opts.texture_variance)] {
            if !(f > 0.0 && f <= 1.0) {
                return Err(Error::Param(format!("{what} variance fraction {f} must be in (0, 1]")));
            }
        }
        let l1 = opts.form_degree.min(lmax);
        let nf = (l1 + 1) * (l1 + 1);
        let form: Vec<Vec<f64>> = g.iter().map(|r| r[1..nf].to_vec()).collect();
        let (tex, directions): (Vec<Vec<f64>>, Vec<Vec<f64>>) = g.par_iter().map(|r| texture_of(r, l1, lmax)).unzip();
        let (form_mean, form_axes, fs) = reduce(&form, opts.form_variance)?;
        let (texture_mean, texture_axes, ts) = reduce(&tex, opts.texture_variance)?;
        let (k1, k2) = (form_axes.len(), texture_axes.len());
        let dim = 1 + k1 + k2;
        let z = DMatrix::from_fn(n, dim, |j, i| match i {
            0 => g[j][0],
            i if i <= k1 => fs[(j, i - 1)],
            i => ts[(j, i - 1 - k1)],
        });
        let (scores, z) = NormalScores::fit(&z);
        let mu: DVector<f64> = DVector::from_fn(dim, |i, _| z.column(i).iter().sum::<f64>() / n as f64);
        let centred = DMatrix::from_fn(n, dim, |j, i| z[(j, i)] - mu[i]);
        let full = centred.transpose() * &centred / n as f64;
        // block-diagonal whitening (size, form, texture) so that each block gets its own
        // cross-validated bandwidth; the blocks stay tied through the shared parent
        let blocks = [0..1, 1..1 + k1, 1 + k1..dim];
        let chol = block_cholesky(&full, &blocks)?;
        let white: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                let x = chol.solve_lower_triangular(&centred.row(j).transpose()).expect("a Cholesky factor has a non-zero diagonal");
                x.iter().copied().collect()
            })
            .collect();
        let (bandwidths, report) = block_bandwidths(&white, &blocks, opts)?;
        let kde = Kde::with_bandwidth(white, report.chosen)?;
        let mut model = FormTexture {
            lmax,
            form_degree: l1,
            form_mean,
            form_axes,
            texture_mean,
            texture_axes,
            mean: mu.iter().copied().collect(),
            chol: (0..dim).map(|i| (0..=i).map(|k| chol[(i, k)]).collect()).collect(),
            kde,
            bandwidths,
            directions,
            scores,
            novelty_scale: 1.0,
            texture_scale: Some(1.0),
            screened: 0,
            parent_weights: vec![],
            volume_range: None,
            raking: None,
            cumulative: Default::default(),
        };
        model.volume_range = volume_range(g)?;
        let cv_bandwidths = model.bandwidths.clone();
        model.calibrate_novelty(g, opts.seed);
        model.screen_parents(opts.seed)?;
        if model.rake_parents(g, opts.seed)? {
            // the weights move draws between parents: the novelty criterion again, with them
            model.bandwidths = cv_bandwidths;
            model.calibrate_novelty(g, opts.seed);
        }
        Ok((model, report))
    }

    /// Scales the texture and form bandwidths by the factors `(α_t, α_f)` of
    /// [`NOVELTY_SCALES`]² with the least texture noise — the smallest `α_t`, then the smallest
    /// `α_f` — at which virtual grains are as novel as fresh real grains, in the
    /// rotation-invariant spectrum `‖g_l‖, l ≥ 1`: the median distance from a draw to its
    /// nearest training grain is at least the median leave-one-out distance of the training
    /// grains (what a held-out grain gives), and at most 5 % of the draws are nearer than the
    /// 5 % quantile of those distances (no more near-copies than fresh grains give), and the
    /// same in the radius spectrum of the emitted series ([`FormTexture::novel_in_radius`]). The draws:
    /// every training grain the parent of the same number of them (in proportion to the parent
    /// weights once raked: `FormTexture::spread_parent`; [`FormTexture::sample_from`]),
    /// at least [`CALIBRATION_DRAWS`] in all (with 48 training grains, one draw each left the
    /// 5 % criterion to 2 draws, and the chosen pair to luck), the same random streams for every
    /// pair.
    ///
    /// Why this order (docs/gen.md): the cross-validated bandwidths maximise a likelihood in
    /// 5–30 dimensions and blur every descriptor beyond what novelty needs; and the two kinds
    /// of noise are not alike. Texture noise changes a parent's degree energies under its own
    /// directions, so that the edges and faces its degrees build together no longer line up:
    /// every texture draw is rougher, less convex than its parent. Form noise gives the
    /// parent's texture another equivalent ellipsoid, which real grains also have. So novelty
    /// is bought with form noise first. `(1, 1)` when no pair reaches the reference. The size
    /// bandwidth is left as cross-validated. Seeded by `seed`;
    /// `O(|scales|²·N·(N·lmax + d))`.
    fn calibrate_novelty(&mut self, g: &[Vec<f64>], seed: u64) {
        let spectrum = |c: &[f64]| -> Vec<f64> { crate::sh::filter::energy_spectrum(c)[1..].to_vec() };
        let train: Vec<Vec<f64>> = g.iter().map(|c| spectrum(c)).collect();
        let index = super::nearest::NnIndex::new(&train);
        let loo = index.kth_distances(&train, 1, true);
        let (reference, near) = (quantile(&loo, 0.5), quantile(&loo, 0.05));
        let cv = self.bandwidths.clone();
        let k1 = self.form_axes.len();
        let n = self.n_parents();
        let n_draws = n * CALIBRATION_DRAWS.div_ceil(n);
        let radius = RadiusCheck::new(g);
        for &at in NOVELTY_SCALES {
            for &af in NOVELTY_SCALES {
                for (k, h) in self.bandwidths.iter_mut().enumerate().skip(1) {
                    *h = cv[k] * if k <= k1 { af } else { at };
                }
                let draws: Vec<Vec<f64>> =
                    (0..n_draws)
                        .into_par_iter()
                        .map(|i| {
                            spectrum(&self.sample_from(
                                &mut super::sample_rng(seed ^ 0x6e6f_7665_6c74_7900, i as u64),
                                self.spread_parent(i, n_draws),
                            ))
                        })
                        .collect();
                if novel(&index, &draws, reference, near) && self.novel_in_radius(radius.as_ref(), seed, n_draws) {
                    self.novelty_scale = af;
                    self.texture_scale = Some(at);
                    return;
                }
            }
        }
        self.bandwidths = cv;
        self.novelty_scale = 1.0;
        self.texture_scale = Some(1.0);
    }

    /// The novelty criterion again, in the radius spectrum `E(l)/c_0` of the series the
    /// sampler emits (`validate`'s copy check): the same draws as the log-radius test. A pair
    /// that passes in the log spectrum but not here is not taken (on FDOT-57's 48 training
    /// grains the two spaces disagreed). `true` without a radius plan (a degree the log-radius
    /// grid refuses).
    fn novel_in_radius(&self, radius: Option<&RadiusCheck>, seed: u64, n_draws: usize) -> bool {
        let Some(rc) = radius else { return true };
        let draws: Option<Vec<Vec<f64>>> = (0..n_draws)
            .into_par_iter()
            .map(|i| {
                let g = self.sample_from(&mut super::sample_rng(seed ^ 0x6e6f_7665_6c74_7900, i as u64), self.spread_parent(i, n_draws));
                rc.plan.from_log(&g).ok().and_then(|c| super::compare::spectrum_features(&c).ok())
            })
            .collect();
        draws.is_some_and(|d| novel(&rc.index, &d, rc.reference, rc.near))
    }

    /// Leaves out, as parents, the training grains at the edge of the valid grains: draws
    /// from each parent's kernel ([`FormTexture::sample_from`], [`SCREEN_DRAWS`] each, at least
    /// [`SCREEN_TOTAL`] in all, seeded per parent) go through the sampler's own validity test
    /// ([`LogRadius::is_valid`] of the emitted series), and a parent with more than
    /// [`SCREEN_MAX_INVALID`] of them invalid loses its kernel (its row of `kde.points` and
    /// `directions`; counted in [`FormTexture::screened`]). Kept when fewer than 2 parents
    /// would remain. Returns the number left out.
    ///
    /// Why (docs/gen.md): the sampler's refusals are not spread over the population. On
    /// cement133 (585 training grains, 40 draws each) 10 parents gave every refusal, one of them
    /// 31 of its 40 draws: grains whose series comes near `r = 0` (a deep re-entrant corner
    /// near the centroid), where any kernel noise crosses it. Their kernels make invalid grains
    /// and the refusal step only hides them; left out, the rate falls below the 0.1 %
    /// while the descriptors of the other draws stay the same.
    ///
    /// # Errors
    /// The errors of [`LogRadius::new`] for the model's degree.
    fn screen_parents(&mut self, seed: u64) -> Result<usize> {
        let plan = LogRadius::new(self.lmax)?;
        let n = self.n_parents();
        let per = SCREEN_DRAWS.max(SCREEN_TOTAL.div_ceil(n));
        let invalid: Vec<usize> = (0..n)
            .into_par_iter()
            .map_init(super::logradius::ValidityScratch::default, |scratch, j| {
                let mut rng = super::sample_rng(seed ^ 0x7375_7070_6f72_7400, j as u64);
                (0..per)
                    .filter(|_| {
                        let g = self.sample_from(&mut rng, j);
                        !matches!(plan.from_log(&g).and_then(|c| plan.is_valid(&c, scratch)), Ok(true))
                    })
                    .count()
            })
            .collect();
        let limit = SCREEN_MAX_INVALID * per as f64;
        let keep: Vec<usize> = (0..n).filter(|&j| invalid[j] as f64 <= limit).collect();
        if keep.len() == n || keep.len() < 2 {
            return Ok(0);
        }
        self.kde.points = keep.iter().map(|&j| self.kde.points[j].clone()).collect();
        self.directions = keep.iter().map(|&j| self.directions[j].clone()).collect();
        let out = n - keep.len();
        self.screened += out;
        Ok(out)
    }

    /// Weights the parents by raking ([`super::raking`]): [`RAKE_DRAWS`] draws per parent
    /// (at least [`RAKE_TOTAL`] in all, seeded per parent) and the training grains are
    /// described ([`super::compare::sh_descriptors`] at oversampling 1, the grid `compare`
    /// uses for its descriptor subset), and the parents get the weights that make the valid
    /// draws' marginals of volume, EI, FI, sphericity, convexity and roundness match the
    /// training grains' ([`super::raking::rake`]). Left unweighted when fewer than 2 parents
    /// or training grains can be described.
    ///
    /// # Errors
    /// The errors of [`LogRadius::new`] and of [`super::raking::rake`].
    fn rake_parents(&mut self, g: &[Vec<f64>], seed: u64) -> Result<bool> {
        use super::raking;
        let plan = LogRadius::new(self.lmax)?;
        let opt = crate::descriptors::ShOptions { oversampling: 1.0 };
        // a draw is described as the sampler emits it
        let describe = |x: &[f64]| -> Option<Vec<f64>> {
            let c = self.radius_series(&plan, x).ok()?;
            let d = super::compare::sh_descriptors(&c, &opt).ok()?;
            let v = d[..RAKE_DESCRIPTORS].to_vec();
            v.iter().all(|x| x.is_finite()).then_some(v)
        };
        let train: Vec<Vec<f64>> = g.par_iter().filter_map(|x| describe(x)).collect();
        let n = self.n_parents();
        let per = RAKE_DRAWS.max(RAKE_TOTAL.div_ceil(n));
        let draws: Vec<(usize, Option<Vec<f64>>)> = (0..n * per)
            .into_par_iter()
            .map(|i| {
                let j = i / per;
                let mut rng = super::sample_rng(seed ^ 0x7261_6b65_0000_0000, i as u64);
                (j, describe(&self.sample_from(&mut rng, j)))
            })
            .collect();
        let (parent, rows): (Vec<usize>, Vec<Vec<f64>>) = draws.into_iter().filter_map(|(j, d)| d.map(|d| (j, d))).unzip();
        if train.len() < 2 || rows.len() < 2 {
            return Ok(false);
        }
        // only a difference the training grains can detect is corrected: two-sample KS per
        // descriptor against its critical value at 1 %
        let crit = RAKE_KS_C * ((train.len() + rows.len()) as f64 / (train.len() * rows.len()) as f64).sqrt();
        let worst = (0..RAKE_DESCRIPTORS)
            .map(|k| {
                let a: Vec<f64> = train.iter().map(|r| r[k]).collect();
                let b: Vec<f64> = rows.iter().map(|r| r[k]).collect();
                super::compare::ks_statistic(&a, &b).unwrap_or(0.0)
            })
            .fold(0.0, f64::max);
        if worst <= crit {
            return Ok(false);
        }
        let ro = raking::RakeOptions::for_training(train.len());
        self.parent_weights = raking::rake(&train, &rows, &parent, n, &ro)?;
        self.raking = Some(RakeReport { ks: worst, critical: crit, effective_parents: raking::effective_parents(&self.parent_weights) });
        self.cumulative = Default::default();
        Ok(true)
    }

    /// Dimension of `z` (size, form and texture scores).
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Checks every inner size and value of a model read from a file.
    ///
    /// # Errors
    /// [`Error::Parse`] naming the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |s: String| Err(Error::Parse(format!("form-texture model: {s}")));
        let (l, l1) = (self.lmax, self.form_degree);
        if l1 > l || l > 2000 {
            return bad(format!("form degree {l1} and lmax {l}"));
        }
        let nf = (l1 + 1) * (l1 + 1);
        let nt = (l + 1) * (l + 1) - nf;
        let dim = self.dim();
        if self.form_mean.len() != nf - 1 || self.form_axes.iter().any(|a| a.len() != nf - 1) {
            return bad("form mean/axes lengths".into());
        }
        if self.texture_mean.len() != l - l1 || self.texture_axes.iter().any(|a| a.len() != l - l1) {
            return bad("texture mean/axes lengths".into());
        }
        if dim != 1 + self.form_axes.len() + self.texture_axes.len() {
            return bad(format!("mean of length {dim} for {} form and {} texture axes", self.form_axes.len(), self.texture_axes.len()));
        }
        if self.chol.len() != dim || self.chol.iter().enumerate().any(|(i, r)| r.len() != i + 1 || !(r[i] > 0.0)) {
            return bad("Cholesky factor shape or diagonal".into());
        }
        if self.kde.points.is_empty() || self.kde.points.iter().any(|p| p.len() != dim) || self.kde.sigma.len() != dim {
            return bad("KDE points".into());
        }
        if !(self.kde.h.is_finite() && self.kde.h > 0.0) {
            return bad(format!("bandwidth {}", self.kde.h));
        }
        if self.bandwidths.len() != dim || self.bandwidths.iter().any(|h| !(h.is_finite() && *h > 0.0)) {
            return bad("per-coordinate bandwidths".into());
        }
        if self.directions.len() != self.kde.points.len() || self.directions.iter().any(|d| d.len() != nt) {
            return bad("texture directions".into());
        }
        if !self.parent_weights.is_empty()
            && (self.parent_weights.len() != self.kde.points.len() || self.parent_weights.iter().any(|w| !(w.is_finite() && *w > 0.0)))
        {
            return bad("parent weights".into());
        }
        if let Err(e) = self.scores.validate(dim, self.kde.points.len() + self.screened) {
            return bad(e);
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&self.form_mean)
            && finite(&self.texture_mean)
            && finite(&self.mean)
            && self
                .form_axes
                .iter()
                .chain(&self.texture_axes)
                .chain(&self.chol)
                .chain(&self.kde.points)
                .chain(&self.directions)
                .all(|v| finite(v)))
        {
            return bad("a value is not finite".into());
        }
        Ok(())
    }

    /// The log-radius series of whitened draw `w` (before the variance correction) with the
    /// texture directions of training grain `parent`.
    fn assemble(&self, w: &[f64], parent: usize) -> Vec<f64> {
        let dim = self.dim();
        let ws: Vec<f64> = (0..dim).map(|k| w[k] / (1.0 + self.bandwidths[k] * self.bandwidths[k]).sqrt()).collect();
        let mut z: Vec<f64> = (0..dim).map(|i| self.mean[i] + (0..=i).map(|k| self.chol[i][k] * ws[k]).sum::<f64>()).collect();
        if self.scores.is_active() {
            for (i, zi) in z.iter_mut().enumerate() {
                *zi = self.scores.value_at_score(i, *zi);
            }
        }
        let (l, l1) = (self.lmax, self.form_degree);
        let nf = (l1 + 1) * (l1 + 1);
        let k1 = self.form_axes.len();
        let mut g = vec![0.0; (l + 1) * (l + 1)];
        g[0] = z[0];
        g[1..nf].copy_from_slice(&self.form_mean);
        for (zk, axis) in z[1..=k1].iter().zip(&self.form_axes) {
            for (gi, q) in g[1..nf].iter_mut().zip(axis) {
                *gi += zk * q;
            }
        }
        let mut t = self.texture_mean.clone();
        for (zk, axis) in z[1 + k1..].iter().zip(&self.texture_axes) {
            for (ti, q) in t.iter_mut().zip(axis) {
                *ti += zk * q;
            }
        }
        let dir = &self.directions[parent];
        for (li, ll) in (l1 + 1..=l).enumerate() {
            let amp = (0.5 * t[li]).exp();
            let (a, b) = (ll * ll, (ll + 1) * (ll + 1));
            for (gi, u) in g[a..b].iter_mut().zip(&dir[a - nf..b - nf]) {
                *gi = amp * u;
            }
        }
        g
    }

    /// One draw: the log-radius series of a virtual grain (its parent drawn at random).
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let j = match self.weighted_cumulative() {
            None => rng.gen_range(0..self.kde.points.len()),
            Some(cum) => pick(cum, rng.gen::<f64>()),
        };
        self.sample_from(rng, j)
    }

    /// The parent of draw `i` of `n_draws` spread over the parents in proportion to their
    /// weights (systematic: the parent whose share of the cumulative weight holds
    /// `(i + ½)/n_draws`); `i mod n` for equal weights.
    fn spread_parent(&self, i: usize, n_draws: usize) -> usize {
        match self.weighted_cumulative() {
            None => i % self.n_parents(),
            Some(cum) => pick(cum, (i as f64 + 0.5) / n_draws as f64),
        }
    }

    /// The radius series the sampler emits for draw `g`: `exp(g·Y)` mapped by `plan`
    /// ([`LogRadius::from_log_with_volume`]), scaled by [`FormTexture::reflect_volume`].
    ///
    /// # Errors
    /// As [`LogRadius::from_log`].
    pub fn radius_series(&self, plan: &LogRadius, g: &[f64]) -> Result<Vec<f64>> {
        let (mut c, v) = plan.from_log_with_volume(g)?;
        let k = self.reflect_volume(v);
        if k != 1.0 {
            c.iter_mut().for_each(|x| *x *= k);
        }
        Ok(c)
    }

    /// The factor by which a draw of volume `v` is scaled so that its volume is reflected
    /// into [`FormTexture::volume_range`] in `ln V` (`V' = V_min²/V` below the least,
    /// `V_max²/V` above the greatest): `(V'/v)^(1/3)`; 1 inside the range or without one.
    ///
    /// Why (docs/gen.md): real sets are cut at a least grain volume (cement133: no grain
    /// under 1,676 voxel units), and kernel noise in size and shape spills draws below it
    /// (5 % of cement133's virtual grains, down to half the least real volume); reflection
    /// is the boundary correction of a kernel density on a bounded support.
    pub fn reflect_volume(&self, v: f64) -> f64 {
        let Some([lo, hi]) = self.volume_range else { return 1.0 };
        if !(v > 0.0) || (v >= lo && v <= hi) || !(hi > lo) {
            return 1.0;
        }
        let (a, b, x) = (lo.ln(), hi.ln(), v.ln());
        let mut y = x;
        for _ in 0..64 {
            if y < a {
                y = 2.0 * a - y;
            } else if y > b {
                y = 2.0 * b - y;
            } else {
                break;
            }
        }
        ((y.clamp(a, b) - x) / 3.0).exp()
    }

    /// The running sums of the parent weights; `None` for equal weights.
    pub fn weighted_cumulative(&self) -> Option<&[f64]> {
        if self.parent_weights.is_empty() {
            return None;
        }
        Some(self.cumulative.get_or_init(|| cumulative(&self.parent_weights)))
    }

    /// Number of training grains (kernels, parents).
    pub fn n_parents(&self) -> usize {
        self.kde.points.len()
    }

    /// One draw from the kernel of training grain `j` (`j < n_parents()`): a virtual grain whose
    /// parent is `j`.
    pub fn sample_from(&self, rng: &mut ChaCha8Rng, j: usize) -> Vec<f64> {
        let mut w = vec![0.0; self.dim()];
        super::normal_vec(rng, &mut w);
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = self.kde.points[j][i] + self.bandwidths[i] * self.kde.sigma[i] * *wi;
        }
        self.assemble(&w, j)
    }

    /// One draw from the density conditioned on `g_0 = g0` (the size coordinate): the parent
    /// is chosen with its kernel's weight at `g0`, and the other coordinates come from that
    /// kernel's conditional (the whitening is lower triangular, so coordinate 0 of the whitened
    /// draw fixes `g_0` alone).
    ///
    /// # Errors
    /// [`Error::Param`] when no kernel has weight at `g0` (a size far outside the data).
    pub fn sample_given_size(&self, rng: &mut ChaCha8Rng, g0: f64) -> Result<Vec<f64>> {
        let s = (1.0 + self.bandwidths[0] * self.bandwidths[0]).sqrt();
        let u0 = if self.scores.is_active() { self.scores.score_of(0, g0) } else { g0 };
        let w0 = (u0 - self.mean[0]) / self.chol[0][0] * s;
        let width = self.bandwidths[0] * self.kde.sigma[0];
        let logw: Vec<f64> = self.kde.points.iter().map(|p| -0.5 * ((w0 - p[0]) / width).powi(2)).collect();
        let mx = logw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !(mx > -700.0) {
            return Err(Error::Param(format!(
                "size coordinate g0 = {g0:.4} is more than 37 kernel widths from every training grain: outside the model's sizes"
            )));
        }
        let wts: Vec<f64> =
            logw.iter().enumerate().map(|(j, v)| (v - mx).exp() * self.parent_weights.get(j).copied().unwrap_or(1.0)).collect();
        let total: f64 = wts.iter().sum();
        let u: f64 = rng.gen::<f64>() * total;
        let mut acc = 0.0;
        let mut j = wts.len() - 1;
        for (i, wi) in wts.iter().enumerate() {
            acc += wi;
            if u < acc {
                j = i;
                break;
            }
        }
        let mut w = vec![0.0; self.dim()];
        super::normal_vec(rng, &mut w);
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = self.kde.points[j][i] + self.bandwidths[i] * self.kde.sigma[i] * *wi;
        }
        w[0] = w0;
        Ok(self.assemble(&w, j))
    }
}

/// The least and greatest volume of `exp(g·Y)` over the grains `g` (`None` if none is finite).
///
/// # Errors
/// As [`LogRadius::new`].
fn volume_range(g: &[Vec<f64>]) -> Result<Option<[f64; 2]>> {
    let Some(lmax) = g.first().and_then(|x| crate::sh::lmax_of_len(x.len())) else { return Ok(None) };
    let plan = LogRadius::new(lmax)?;
    let v: Vec<f64> =
        g.par_iter().filter_map(|x| plan.from_log_with_volume(x).ok().map(|(_, v)| v)).filter(|v| v.is_finite() && *v > 0.0).collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(0.0, f64::max);
    Ok((lo <= hi).then_some([lo, hi]))
}

/// The index whose share of the running sums `cum` holds the fraction `u ∈ [0, 1)` of the total.
fn pick(cum: &[f64], u: f64) -> usize {
    let x = u * cum[cum.len() - 1];
    cum.partition_point(|&c| c <= x).min(cum.len() - 1)
}

/// Running sums of `w`.
fn cumulative(w: &[f64]) -> Vec<f64> {
    w.iter()
        .scan(0.0, |acc, x| {
            *acc += x;
            Some(*acc)
        })
        .collect()
}

/// Log-radius coefficients of each grain (parallel, in input order); a grain whose series
/// has `r ≤ 0` somewhere gets its error.
pub fn log_coefficients(rows: &[Vec<f64>], plan: &LogRadius) -> Vec<Result<Vec<f64>>> {
    rows.par_iter().map(|c| plan.to_log(c)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::sample_rng;
    use rand::SeedableRng;
    use rand_distr::StandardNormal;

    /// Log-radius grains at lmax 8: size, one elongation mode, and a texture whose energy
    /// varies from grain to grain (a rough and a smooth sub-population).
    fn population(n: usize) -> Vec<Vec<f64>> {
        let mut r = ChaCha8Rng::seed_from_u64(5);
        (0..n)
            .map(|j| {
                let mut g = vec![0.0; 81];
                g[0] = 3.5 + 0.2 * r.sample::<f64, _>(StandardNormal);
                g[6] = 0.3 + 0.05 * r.sample::<f64, _>(StandardNormal);
                let rough = if j % 2 == 0 { 0.05 } else { 0.01 };
                for l in 5..=8 {
                    for m in 0..2 * l + 1 {
                        g[l * l + m] = rough * r.sample::<f64, _>(StandardNormal) / l as f64;
                    }
                }
                g
            })
            .collect()
    }

    #[test]
    fn support_screening_keeps_out_a_parent_whose_draws_are_invalid() {
        // 60 ordinary grains and one whose texture is so strong that its own radius series (the
        // truncated expansion of exp(g·Y)) has r ≤ 0 somewhere: its kernel makes invalid grains
        // and must leave the parents (it also widens the texture block's covariance, so a few
        // grains next to it in the normal scores go with it: 5 here)
        let mut g = population(60);
        let mut r = ChaCha8Rng::seed_from_u64(9);
        let mut wild = g[0].clone();
        for l in 5..=8 {
            for m in 0..2 * l + 1 {
                wild[l * l + m] = 0.6 * r.sample::<f64, _>(StandardNormal);
            }
        }
        g.push(wild.clone());
        let plan = LogRadius::new(8).unwrap();
        let mut scratch = crate::generate::logradius::ValidityScratch::default();
        let mut valid = |x: &[f64]| plan.is_valid(&plan.from_log(x).unwrap(), &mut scratch).unwrap();
        assert!(!valid(&wild), "the wild grain's own series must be invalid");
        let (f, _) = FormTexture::fit(&g, &FitOptions::default()).unwrap();
        assert!((1..=6).contains(&f.screened), "{} screened", f.screened);
        assert_eq!(f.n_parents() + f.screened, 61);
        assert!(!f.directions.contains(&texture_of(&wild, 2, 8).1), "the wild grain's directions are gone");
        f.validate().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let bad = (0..2000).filter(|_| !valid(&f.sample(&mut rng))).count();
        println!("screened {}, {bad} of 2000 draws invalid after the screening", f.screened);
        assert!(bad as f64 <= 0.5 * SCREEN_MAX_INVALID * 2000.0, "{bad} of 2000 draws invalid after the screening");
        let back: FormTexture = serde_json::from_str(&serde_json::to_string(&f).unwrap()).unwrap();
        assert_eq!(back, f);
        back.validate().unwrap();
        // the knots still hold the screened grain: a count that disagrees is refused
        let mut off = f.clone();
        off.screened = 0;
        assert!(off.validate().is_err());
    }

    #[test]
    fn draws_keep_the_mean_and_covariance_of_size_and_form() {
        let g = population(400);
        let (m, _) = FormTexture::fit(&g, &FitOptions::default()).unwrap();
        assert!(m.kde.h > 0.0);
        let draws: Vec<Vec<f64>> = (0..20_000).map(|i| m.sample(&mut sample_rng(3, i))).collect();
        for idx in [0usize, 6] {
            let (mu_d, sd_d) = crate::generate::mean_std(draws.iter().map(|x| x[idx]));
            let (mu_r, sd_r) = crate::generate::mean_std(g.iter().map(|x| x[idx]));
            assert!((mu_d - mu_r).abs() < 0.03 * sd_r, "coefficient {idx}: mean {mu_d} vs {mu_r}");
            assert!((sd_d / sd_r - 1.0).abs() < 0.03, "coefficient {idx}: sd {sd_d} vs {sd_r}");
        }
    }

    #[test]
    fn texture_energy_keeps_its_two_populations() {
        // the rough/smooth split of degree-5..8 energy survives (a KDE of the components or
        // random phases with a mean spectrum would blur it into one)
        let g = population(400);
        let (m, _) = FormTexture::fit(&g, &FitOptions::default()).unwrap();
        let e = |x: &Vec<f64>| (25..81).map(|i| x[i] * x[i]).sum::<f64>().ln();
        let real: Vec<f64> = g.iter().map(e).collect();
        let virt: Vec<f64> = (0..4000).map(|i| e(&m.sample(&mut sample_rng(9, i)))).collect();
        // both modes keep their share and the gap between them stays nearly empty (measured:
        // 0.49 below the midpoint against 0.50, 4 % of draws in the gap against 0 %; the kernel
        // widens each mode, KS 0.16 against the 400 training values)
        let mut sorted = real.clone();
        sorted.sort_by(f64::total_cmp);
        let mid = 0.5 * (sorted[100] + sorted[300]);
        let below = virt.iter().filter(|&&x| x < mid).count() as f64 / virt.len() as f64;
        let gap = virt.iter().filter(|&&x| (x - mid).abs() < 0.5).count() as f64 / virt.len() as f64;
        assert!((below - 0.5).abs() < 0.03, "share of the smooth mode {below}");
        assert!(gap < 0.08, "{gap} of the draws fall between the two modes (none of the real grains do)");
        assert_eq!(real.iter().filter(|&&x| (x - mid).abs() < 0.5).count(), 0, "the toy population has a gap");
        // and the directions are the parents': degree 8 of a draw is parallel to a training grain's
        let v = m.sample(&mut sample_rng(1, 0));
        let s8 = &v[64..81];
        let n8 = s8.iter().map(|x| x * x).sum::<f64>().sqrt();
        let best = g
            .iter()
            .map(|x| {
                let t = &x[64..81];
                t.iter().zip(s8).map(|(a, b)| a * b).sum::<f64>() / (t.iter().map(|a| a * a).sum::<f64>().sqrt() * n8)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((best - 1.0).abs() < 1e-12, "{best}");
    }

    #[test]
    fn normal_scores_invert_and_keep_a_skewed_marginal() {
        // the elongation coefficient g[6] exponential (skewness 2): the draws keep its skew,
        // which a Gaussian kernel on the raw values shrinks towards 0
        let mut g = population(400);
        let mut r = ChaCha8Rng::seed_from_u64(11);
        for x in g.iter_mut() {
            x[6] = 0.2 - 0.1 * (1.0 - r.gen::<f64>()).ln();
        }
        let (m, _) = FormTexture::fit(&g, &FitOptions::default()).unwrap();
        let ns = &m.scores;
        for i in 0..m.dim() {
            for x in [-3.0, -0.3, 0.0, 0.41, 2.5, 9.0] {
                let back = ns.value_at_score(i, ns.score_of(i, x));
                assert!((back - x).abs() < 1e-9 * (1.0 + x.abs()), "coordinate {i}: {x} -> {back}");
            }
        }
        let skew = |v: &[f64]| {
            let (mu, sd) = crate::generate::mean_std(v.iter().copied());
            v.iter().map(|x| ((x - mu) / sd).powi(3)).sum::<f64>() / v.len() as f64
        };
        let real: Vec<f64> = g.iter().map(|x| x[6]).collect();
        let virt: Vec<f64> = (0..20_000).map(|i| m.sample(&mut sample_rng(4, i))[6]).collect();
        let (sr, sv) = (skew(&real), skew(&virt));
        assert!(sr > 1.5, "the toy population is skewed: {sr}");
        // measured 0.92 of the training skewness (the kernel smooths the tail a little)
        assert!((sv / sr - 1.0).abs() < 0.2, "skewness {sv} of the draws against {sr}");
    }

    #[test]
    fn novelty_calibration_meets_its_criterion() {
        let g = population(300);
        let (m, _) = FormTexture::fit(&g, &FitOptions::default()).unwrap();
        let (a, at) = (m.novelty_scale, m.texture_scale.expect("a new fit records its texture factor"));
        assert!(NOVELTY_SCALES.contains(&a) && NOVELTY_SCALES.contains(&at), "{a} {at}");
        let spectrum = |c: &[f64]| -> Vec<f64> { crate::sh::filter::energy_spectrum(c)[1..].to_vec() };
        let train: Vec<Vec<f64>> = g.iter().map(|c| spectrum(c)).collect();
        let index = crate::generate::nearest::NnIndex::new(&train);
        let loo = index.kth_distances(&train, 1, true);
        let draws: Vec<Vec<f64>> = (0..2000).map(|i| spectrum(&m.sample(&mut sample_rng(8, i)))).collect();
        let d = index.kth_distances(&draws, 1, false);
        // when a scale below 1 was chosen, fresh draws (another seed than the calibration's) are
        // as far from the training grains as left-out training grains, within the sampling
        // error of a median; at 1 (no smaller scale met the criterion) the CV kernels are kept
        // as they are (measured on this population: ratio 0.89 at alpha 1)
        let ratio = quantile(&d, 0.5) / quantile(&loo, 0.5);
        let copies = d.iter().filter(|&&v| v < quantile(&loo, 0.05)).count() as f64 / d.len() as f64;
        if a < 1.0 || at < 1.0 {
            assert!(ratio > 0.9, "median distance ratio {ratio} at factors {at}, {a}");
            assert!(copies < 0.08, "{copies} of the draws are near-copies at factors {at}, {a}");
        }
        // a population of near-duplicate pairs: left-out grains have a twin, so the smallest
        // scale is already as novel as a fresh grain
        let mut r = ChaCha8Rng::seed_from_u64(21);
        let twins: Vec<Vec<f64>> = population(150)
            .into_iter()
            .flat_map(|x| {
                let y: Vec<f64> = x.iter().map(|v| v + 1e-7 * r.sample::<f64, _>(StandardNormal)).collect();
                [x, y]
            })
            .collect();
        let (mt, _) = FormTexture::fit(&twins, &FitOptions::default()).unwrap();
        assert_eq!((mt.texture_scale, mt.novelty_scale), (Some(NOVELTY_SCALES[0]), NOVELTY_SCALES[0]));
        // and a smaller scale would have been chosen if it met the criterion: the CV bandwidths
        // times alpha are what the model holds
        let mut cv = m.clone();
        let k1 = m.form_axes.len();
        cv.bandwidths.iter_mut().enumerate().skip(1).for_each(|(k, h)| *h /= if k <= k1 { a } else { at });
        cv.calibrate_novelty(&g, 0);
        assert_eq!((cv.novelty_scale, cv.texture_scale), (a, Some(at)));
        for (h, h0) in cv.bandwidths.iter().zip(&m.bandwidths) {
            assert!((h / h0 - 1.0).abs() < 1e-12, "{h} {h0}");
        }
    }

    #[test]
    fn conditional_draws_hit_the_size_and_json_round_trips() {
        let g = population(200);
        let (m, _) = FormTexture::fit(&g, &FitOptions::default()).unwrap();
        let x = m.sample_given_size(&mut sample_rng(2, 5), 3.61).unwrap();
        assert!((x[0] - 3.61).abs() < 1e-12, "{}", x[0]);
        assert!(m.sample_given_size(&mut sample_rng(2, 5), 400.0).is_err());
        let back: FormTexture = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        assert_eq!(back, m);
        back.validate().unwrap();
        let mut broken = m.clone();
        broken.directions.pop();
        assert!(broken.validate().is_err());
        assert!(FormTexture::fit(&g[..1], &FitOptions::default()).is_err());
    }
}
