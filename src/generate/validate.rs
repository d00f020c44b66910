//! Held-out validation of a generative model on a real population (`shgrain validate`,
//! issue 14): seeded split into a training and a held-out part, [`fit_model`] on the training
//! part (the code path of `shgrain model fit`), [`super::model::Model::sample`] `ratio × |held-out|` virtual
//! grains, and the two-sample statistics of [`super::compare`] between the virtual and the
//! held-out grains, each beside the same statistic between the training and the held-out
//! grains (two real samples: the floor).
//!
//! # Protocol
//! 1. Split: the grains are shuffled by `ChaCha8` (seed `S`, stream `u64::MAX`); the first
//!    `round(split·N)` are the training part, the rest held out. Both need ≥ 2 grains.
//! 2. Fit on the training part with `opts.fit` (its seed is the fit's seed) and the clusters.
//! 3. Sample `round(ratio·|held|)` grains with seed `S` ([`super::model::Model::sample`]).
//! 4. Descriptors of the three sets by [`describe_population`] (the eight of
//!    [`SH_DESCRIPTOR_NAMES`], [`crate::descriptors::describe_sh`] with `opts.describe`, by
//!    default `describe --repr sh`'s grid). A virtual grain whose `describe_sh` reports
//!    [`crate::Error::Numeric`] (`r ≤ 0` somewhere on the descriptor grid, or no positive
//!    volume) is *invalid* and left out of the statistics; the invalid-draw rate is
//!    `invalid / sampled`.
//! 5. Per descriptor: KS and W1, virtual vs held-out, and the floor (train vs held-out). Target
//!    (issue 14, volume, EI, FI, sphericity, convexity, roundness): `KS ≤ max(1.5·floor,
//!    floor + 0.02)`.
//! 6. Classifier two-sample test ([`knn_accuracy`], k = 5, 5 folds, balanced, standardised
//!    descriptors): virtual vs held-out, target ≤ 0.60; the same between train and held-out is
//!    reported as its floor.
//! 7. Precision and recall ([`precision_recall`], k = 3) of the virtual grains against the
//!    held-out ones, on descriptors standardised by the held-out set (floor: train vs held-out).
//! 8. Memorisation ([`memorisation`]) on [`spectrum_features`] (rotation invariant): virtual →
//!    train against held-out → train. "No copies": `copy_fraction ≤` [`copy_fraction_bound`]
//!    (fresh draws give ≈ 0.05) and `ratio ≥ 0.9`.
//! 9. Invalid draws ≤ 0.1 %.
//!
//! Nothing here reads or writes files; timings are wall-clock seconds of the steps.

use super::compare::{
    describe_population, knn_accuracy, ks_null_mean, ks_statistic, memorisation, precision_recall, spectrum_features, wasserstein1,
    Memorisation, PopulationDescriptors, Standardizer, SH_DESCRIPTOR_NAMES,
};
use super::labels::{fit_model, Clusters};
use super::model::FitOptions;
use crate::descriptors::ShOptions;
use crate::error::{Error, Result};
use crate::sh::Conventions;
use nalgebra::DMatrix;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Descriptors (indices into [`SH_DESCRIPTOR_NAMES`]) that carry the issue's KS target.
pub const TARGET_DESCRIPTORS: [usize; 6] = [0, 1, 2, 3, 4, 5];
/// Classifier accuracy target.
pub const CLASSIFIER_TARGET: f64 = 0.60;
/// Invalid-draw rate target.
pub const INVALID_TARGET: f64 = 0.001;
/// Largest copy fraction that counts as "no copies" for `n_held` held-out and `n_virtual`
/// virtual grains: `0.05 + 2·√(0.05·0.95·(1/n_held + 1/n_virtual))`, the expected 0.05 of fresh
/// draws plus two binomial standard errors (of the held-out 5 % quantile and of the virtual
/// fraction): 0.128 for 47/94 grains, 0.078 for 375/750.
pub fn copy_fraction_bound(n_held: usize, n_virtual: usize) -> f64 {
    0.05 + 2.0 * (0.05 * 0.95 * (1.0 / n_held.max(1) as f64 + 1.0 / n_virtual.max(1) as f64)).sqrt()
}
/// Smallest virtual/held-out median distance ratio that counts as "no copies".
pub const COPY_RATIO_MIN: f64 = 0.9;

/// Options of [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidateOptions {
    /// The model fit (kind, components, size mode, folds, fit seed).
    pub fit: FitOptions,
    /// Clustering of the training part (ignored when `labels` is given).
    pub clusters: Clusters,
    /// Cluster labels per input grain (the training part's are used).
    pub labels: Option<Vec<usize>>,
    /// Training fraction in (0, 1).
    pub split: f64,
    /// Seed of the split, the sampling and the classifier folds.
    pub seed: u64,
    /// Virtual grains per held-out grain.
    pub ratio: f64,
    /// Descriptor grid (default: `describe --repr sh`'s).
    pub describe: ShOptions,
    /// Neighbours of the classifier.
    pub k: usize,
    /// Folds of the classifier's cross-validation.
    pub folds: usize,
    /// Neighbour of the precision/recall radii.
    pub pr_k: usize,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions {
            fit: FitOptions::default(),
            clusters: Clusters::None,
            labels: None,
            split: 0.5,
            seed: 0,
            ratio: 2.0,
            describe: ShOptions::default(),
            k: 5,
            folds: 5,
            pr_k: 3,
        }
    }
}

/// One descriptor's row of `validation.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DescriptorRow {
    /// Descriptor name ([`SH_DESCRIPTOR_NAMES`]).
    pub descriptor: String,
    /// KS, virtual vs held-out.
    pub ks: f64,
    /// KS, train vs held-out (the floor).
    pub ks_floor: f64,
    /// Mean KS of two samples of the virtual and held-out sizes from one distribution
    /// ([`ks_null_mean`]), for reading `ks` against sampling noise.
    pub ks_null: f64,
    /// W1, virtual vs held-out (units of the descriptor).
    pub w1: f64,
    /// W1, train vs held-out.
    pub w1_floor: f64,
    /// `max(1.5·ks_floor, ks_floor + 0.02)` for the descriptors with a target.
    pub target: Option<f64>,
    /// `ks ≤ target`.
    pub pass: Option<bool>,
}

/// Classifier two-sample test results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassifierResult {
    /// Accuracy virtual vs held-out (0.5 = indistinguishable).
    pub accuracy: f64,
    /// Accuracy train vs held-out (two real samples).
    pub floor: f64,
    /// Grains per class (virtual vs held-out).
    pub n_per_class: usize,
    /// Neighbours.
    pub k: usize,
    /// Folds.
    pub folds: usize,
    /// Target.
    pub target: f64,
    /// `accuracy ≤ target`.
    pub pass: bool,
}

/// Precision/recall results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrecisionRecall {
    /// Fraction of virtual grains inside the held-out manifold.
    pub precision: f64,
    /// Fraction of held-out grains inside the virtual manifold.
    pub recall: f64,
    /// Precision of the training grains against the held-out ones.
    pub precision_floor: f64,
    /// Recall of the held-out grains by the training ones.
    pub recall_floor: f64,
    /// Neighbour of the radii.
    pub k: usize,
    /// Virtual grains used (as many as held-out, evenly spaced).
    pub n_virtual: usize,
}

/// Invalid draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InvalidDraws {
    /// Virtual grains sampled.
    pub sampled: usize,
    /// Of those, not valid star-shaped solids (`r ≤ 0` on the descriptor grid).
    pub invalid: usize,
    /// `(invalid + sampler_rejections) / (sampled + sampler_rejections)`: every draw that was not
    /// a valid grain, of all draws.
    pub rate: f64,
    /// Virtual grains whose descriptors failed for another reason (left out, not counted invalid).
    pub failed: usize,
    /// Draws the sampler itself refused and redrew ([`super::model::Sampled::rejected`]).
    pub sampler_rejections: Option<u64>,
    /// Training grains the model keeps out of its parents ([`super::model::Model::screened_parents`]):
    /// not draws, so not in `rate`; reported beside it.
    #[serde(default)]
    pub screened_parents: usize,
    /// Target rate.
    pub target: f64,
    /// `rate ≤ target`.
    pub pass: bool,
    /// First failure message, if any.
    pub first_error: Option<String>,
}

/// Pass/fail against issue 14's target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// Every targeted descriptor's KS within its bound.
    pub descriptors: bool,
    /// Classifier accuracy ≤ 0.60.
    pub classifier: bool,
    /// Invalid draws ≤ 0.1 %.
    pub invalid: bool,
    /// No copies.
    pub no_copies: bool,
    /// All of the above.
    pub all: bool,
}

/// Wall-clock seconds of the steps.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Model fit.
    pub fit: f64,
    /// Sampling.
    pub sample: f64,
    /// Descriptors of the three sets.
    pub describe: f64,
    /// Statistics.
    pub statistics: f64,
}

/// Everything [`run`] measured (serialised as `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidationReport {
    /// Model kind.
    pub model: String,
    /// Principal components of the fitted model.
    pub components: usize,
    /// Clusters of the fitted model.
    pub clusters: usize,
    /// Degree of the coefficients.
    pub lmax: usize,
    /// Training fraction asked.
    pub split: f64,
    /// Seed.
    pub seed: u64,
    /// Grains given.
    pub n_input: usize,
    /// Training grains.
    pub n_train: usize,
    /// Held-out grains.
    pub n_held: usize,
    /// Virtual grains sampled.
    pub n_virtual: usize,
    /// Input rows of the training part.
    pub train_index: Vec<usize>,
    /// Input rows of the held-out part.
    pub held_index: Vec<usize>,
    /// Real grains whose descriptors failed (left out), training and held-out.
    pub real_failed: [usize; 2],
    /// Per descriptor.
    pub descriptors: Vec<DescriptorRow>,
    /// Classifier test.
    pub classifier: ClassifierResult,
    /// Precision and recall.
    pub precision_recall: PrecisionRecall,
    /// Memorisation on the spectrum features.
    pub memorisation: Memorisation,
    /// The copy-fraction bound of the check ([`copy_fraction_bound`]).
    pub copy_fraction_bound: f64,
    /// Whether the memorisation check passes.
    pub no_copies: bool,
    /// Invalid draws.
    pub invalid: InvalidDraws,
    /// Pass/fail.
    pub verdict: Verdict,
    /// Wall times.
    pub timings: Timings,
    /// Descriptor values of the training, held-out and virtual grains (for plots; not
    /// serialised).
    #[serde(skip)]
    pub values: [Vec<[f64; 8]>; 3],
}

/// The KS target of one descriptor: `max(1.5·floor, floor + 0.02)`.
pub fn ks_target(floor: f64) -> f64 {
    (1.5 * floor).max(floor + 0.02)
}

/// Training and held-out row indices of a seeded split of `n` grains.
///
/// # Errors
/// [`Error::Param`] for a fraction outside (0, 1); [`Error::Empty`] when either part has fewer
/// than 2 grains.
pub fn split_indices(n: usize, split: f64, seed: u64) -> Result<(Vec<usize>, Vec<usize>)> {
    if !(split > 0.0 && split < 1.0) {
        return Err(Error::Param(format!("--split {split}: the training fraction must be in (0, 1)")));
    }
    let n_train = (split * n as f64).round() as usize;
    if n_train < 2 || n - n_train.min(n) < 2 {
        return Err(Error::Empty(format!(
            "{n} grains split {split}: {n_train} for training and {} held out; each part needs at least 2 grains",
            n.saturating_sub(n_train)
        )));
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut super::sample_rng(seed, u64::MAX));
    let (mut train, mut held) = (order[..n_train].to_vec(), order[n_train..].to_vec());
    train.sort_unstable();
    held.sort_unstable();
    Ok((train, held))
}

fn rows_of(c: &DMatrix<f64>, idx: &[usize]) -> Vec<Vec<f64>> {
    idx.iter().map(|&j| c.row(j).iter().copied().collect()).collect()
}

fn as_rows(d: &PopulationDescriptors) -> Vec<Vec<f64>> {
    d.values.iter().map(|v| v.to_vec()).collect()
}

/// The training and held-out rows and the number of virtual grains, after the checks of the
/// options against `n` grains.
fn split_and_count(n: usize, opts: &ValidateOptions) -> Result<(Vec<usize>, Vec<usize>, usize)> {
    if !(opts.ratio.is_finite() && opts.ratio > 0.0) {
        return Err(Error::Param(format!("--ratio {}: must be a positive number", opts.ratio)));
    }
    let (train_i, held_i) = split_indices(n, opts.split, opts.seed)?;
    let n_virtual = (opts.ratio * held_i.len() as f64).round() as usize;
    if n_virtual == 0 {
        return Err(Error::Param(format!("--ratio {} with {} held-out grains gives no virtual grain", opts.ratio, held_i.len())));
    }
    if let Some(l) = &opts.labels {
        if l.len() != n {
            return Err(Error::Mismatch(format!("{} cluster labels for {} grains", l.len(), n)));
        }
    }
    Ok((train_i, held_i, n_virtual))
}

/// Each set needs `need` grains with descriptors.
fn check_described(sets: [(&str, &PopulationDescriptors); 3], need: usize) -> Result<()> {
    for (what, d) in sets {
        if d.values.len() < need {
            return Err(Error::Empty(format!(
                "only {} {what} grains have descriptors (at least {need} needed){}",
                d.values.len(),
                d.first_error.as_ref().map(|e| format!("; first failure: {e}")).unwrap_or_default()
            )));
        }
    }
    Ok(())
}

/// KS and W1 per descriptor, virtual vs held-out beside train vs held-out (step 5).
fn descriptor_rows(dt: &PopulationDescriptors, dh: &PopulationDescriptors, dv: &PopulationDescriptors) -> Result<Vec<DescriptorRow>> {
    let mut rows = Vec::with_capacity(SH_DESCRIPTOR_NAMES.len());
    for (k, name) in SH_DESCRIPTOR_NAMES.iter().enumerate() {
        let (a, h, v) = (dt.column(k), dh.column(k), dv.column(k));
        let ks = ks_statistic(&v, &h)?;
        let ks_floor = ks_statistic(&a, &h)?;
        let target = TARGET_DESCRIPTORS.contains(&k).then(|| ks_target(ks_floor));
        rows.push(DescriptorRow {
            descriptor: name.to_string(),
            ks,
            ks_floor,
            ks_null: ks_null_mean(v.len(), h.len()),
            w1: wasserstein1(&v, &h)?,
            w1_floor: wasserstein1(&a, &h)?,
            target,
            pass: target.map(|tg| ks <= tg),
        });
    }
    Ok(rows)
}

/// The classifier two-sample test on the descriptor rows of the training, held-out and
/// virtual grains (step 6).
fn classifier_test(xt: &[Vec<f64>], xh: &[Vec<f64>], xv: &[Vec<f64>], opts: &ValidateOptions) -> Result<ClassifierResult> {
    let accuracy = knn_accuracy(xv, xh, opts.k, opts.folds, opts.seed)?;
    let floor = knn_accuracy(xt, xh, opts.k, opts.folds, opts.seed)?;
    Ok(ClassifierResult {
        accuracy,
        floor,
        n_per_class: xv.len().min(xh.len()),
        k: opts.k,
        folds: opts.folds,
        target: CLASSIFIER_TARGET,
        pass: accuracy <= CLASSIFIER_TARGET,
    })
}

/// Precision and recall against the held-out grains, standardised by them (step 7).
fn precision_recall_test(xt: &[Vec<f64>], xh: &[Vec<f64>], xv: &[Vec<f64>], pr_k: usize) -> Result<PrecisionRecall> {
    let st = Standardizer::fit(xh)?;
    let zh = st.apply(xh);
    let zv = st.apply(&super::compare::evenly_spaced(xv, xh.len()));
    let zt = st.apply(xt);
    let (precision, recall) = precision_recall(&zh, &zv, pr_k)?;
    let (precision_floor, recall_floor) = precision_recall(&zh, &zt, pr_k)?;
    Ok(PrecisionRecall { precision, recall, precision_floor, recall_floor, k: pr_k, n_virtual: zv.len() })
}

/// Memorisation on the spectrum features, its copy-fraction bound and whether it finds no
/// copies (step 8).
fn copy_test(train: &[Vec<f64>], held: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<(Memorisation, f64, bool)> {
    let feats = |rows: &[Vec<f64>]| -> Result<Vec<Vec<f64>>> { rows.iter().map(|r| spectrum_features(r)).collect() };
    let mem = memorisation(&feats(train)?, &feats(held)?, &feats(virt)?)?;
    let cf_bound = copy_fraction_bound(held.len(), virt.len());
    let no_copies = mem.copy_fraction <= cf_bound && mem.ratio >= COPY_RATIO_MIN;
    Ok((mem, cf_bound, no_copies))
}

/// The invalid draws of `sampled` virtual grains described as `dv`, the sampler having refused
/// and redrawn `refused`, from a model that kept `screened` training grains out of its parents
/// (step 9).
fn invalid_draws(dv: &PopulationDescriptors, sampled: usize, refused: usize, screened: usize) -> InvalidDraws {
    // every draw the sampler refused (r ≤ 0 somewhere, redrawn) counts as an invalid draw,
    // beside any grain that still failed the descriptors' own grid
    let rate = (dv.invalid + refused) as f64 / (sampled + refused) as f64;
    InvalidDraws {
        sampled,
        invalid: dv.invalid,
        rate,
        failed: dv.failed,
        sampler_rejections: Some(refused as u64),
        screened_parents: screened,
        target: INVALID_TARGET,
        pass: rate <= INVALID_TARGET,
        first_error: dv.first_error.clone(),
    }
}

/// Runs the validation protocol (module docs) on the coefficient rows `c` (one grain per row,
/// `(lmax+1)²` columns in `conventions`).
///
/// # Errors
/// As [`split_indices`], [`fit_model`], [`super::model::Model::sample`]; [`Error::Param`] for a ratio that
/// gives no virtual grain; [`Error::Empty`] when too few grains of a part have descriptors
/// for the statistics.
pub fn run(c: &DMatrix<f64>, conventions: &Conventions, opts: &ValidateOptions) -> Result<ValidationReport> {
    let (train_i, held_i, n_virtual) = split_and_count(c.nrows(), opts)?;
    let mut t = Timings::default();
    let clock = Instant::now();
    let train_c = DMatrix::from_fn(train_i.len(), c.ncols(), |j, i| c[(train_i[j], i)]);
    let given: Option<Vec<usize>> = opts.labels.as_ref().map(|l| train_i.iter().map(|&j| l[j]).collect());
    let model = fit_model(&train_c, conventions, &opts.fit, opts.clusters, given.as_deref())?;
    t.fit = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let drawn = model.sample_checked(0, n_virtual, opts.seed, None)?;
    let (virt, refused) = (drawn.rows, drawn.rejected);
    t.sample = clock.elapsed().as_secs_f64();
    let (train_rows, held_rows) = (rows_of(c, &train_i), rows_of(c, &held_i));
    let clock = Instant::now();
    let dt = describe_population(&train_rows, &opts.describe);
    let dh = describe_population(&held_rows, &opts.describe);
    let dv = describe_population(&virt, &opts.describe);
    t.describe = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    check_described([("training", &dt), ("held-out", &dh), ("virtual", &dv)], opts.folds.max(opts.pr_k + 1).max(2))?;
    let rows = descriptor_rows(&dt, &dh, &dv)?;
    let (xt, xh, xv) = (as_rows(&dt), as_rows(&dh), as_rows(&dv));
    let classifier = classifier_test(&xt, &xh, &xv, opts)?;
    let pr = precision_recall_test(&xt, &xh, &xv, opts.pr_k)?;
    let virt_ok: Vec<Vec<f64>> = dv.index.iter().map(|&i| virt[i].clone()).collect();
    let (mem, cf_bound, no_copies) = copy_test(&train_rows, &held_rows, &virt_ok)?;
    let invalid = invalid_draws(&dv, n_virtual, refused, model.screened_parents());
    t.statistics = clock.elapsed().as_secs_f64();
    let descriptors_pass = rows.iter().all(|r| r.pass != Some(false));
    let verdict = Verdict {
        descriptors: descriptors_pass,
        classifier: classifier.pass,
        invalid: invalid.pass,
        no_copies,
        all: descriptors_pass && classifier.pass && invalid.pass && no_copies,
    };
    Ok(ValidationReport {
        model: model.kind.name().to_string(),
        components: model.components(),
        clusters: model.clusters.len(),
        lmax: conventions.lmax,
        split: opts.split,
        seed: opts.seed,
        n_input: c.nrows(),
        n_train: train_i.len(),
        n_held: held_i.len(),
        n_virtual,
        train_index: train_i,
        held_index: held_i,
        real_failed: [dt.invalid + dt.failed, dh.invalid + dh.failed],
        descriptors: rows,
        classifier,
        precision_recall: pr,
        memorisation: mem,
        copy_fraction_bound: cf_bound,
        no_copies,
        invalid,
        verdict,
        timings: t,
        values: [dt.values, dh.values, dv.values],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_is_seeded_disjoint_and_complete() {
        let (a, b) = split_indices(95, 0.5, 3).unwrap();
        assert_eq!((a.len(), b.len()), (48, 47));
        let mut all: Vec<usize> = a.iter().chain(&b).copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..95).collect::<Vec<_>>());
        assert_eq!(split_indices(95, 0.5, 3).unwrap(), (a.clone(), b));
        assert_ne!(split_indices(95, 0.5, 4).unwrap().0, a);
        assert!(split_indices(3, 0.5, 0).is_err());
        assert!(split_indices(1, 0.5, 0).is_err());
        assert!(split_indices(10, 1.0, 0).is_err());
        assert!(split_indices(10, f64::NAN, 0).is_err());
    }

    #[test]
    fn copy_bound_is_two_standard_errors() {
        assert!((copy_fraction_bound(47, 94) - (0.05 + 2.0 * (0.0475f64 * (1.0 / 47.0 + 1.0 / 94.0)).sqrt())).abs() < 1e-15);
        assert!((copy_fraction_bound(375, 750) - 0.0776).abs() < 1e-3);
    }

    #[test]
    fn ks_target_is_the_issue_bound() {
        assert!((ks_target(0.1) - 0.15).abs() < 1e-15);
        assert!((ks_target(0.02) - 0.04).abs() < 1e-15);
        assert!((ks_target(0.04) - 0.06).abs() < 1e-15);
    }
}
