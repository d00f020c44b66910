//! Comparing virtual with real grains: two-sample statistics of descriptors, the MMD between
//! normalised coefficient sets, the copy check and the coverage.
//!
//! * [`ks_statistic`]: two-sample Kolmogorov–Smirnov `D = sup_x |F_a(x) − F_b(x)|` of the
//!   empirical CDFs (scipy's `ks_2samp` statistic).
//! * [`wasserstein1`]: `W1 = ∫ |F_a − F_b| dx` (scipy's `wasserstein_distance`).
//! * [`mmd2`]: unbiased squared maximum mean discrepancy (Gretton et al. 2012, eq. 3) with the
//!   Gaussian kernel `exp(−|x − y|²/(2ℓ²))`.
//! * [`nearest_distances`], [`copy_check`], [`coverage`]: Euclidean nearest-neighbour
//!   distances in the space of relative perturbations `ĉ1..ĉ{d−1}` (thesis eq. 4.29: this
//!   distance is the L² distance of `r/⟨r⟩` over the sphere, up to √(4π)).
//! * [`descriptors`]: volume, equivalent-ellipsoid EI and FI, sphericity of a coefficient set
//!   (exact integrals only, cheap); [`sh_descriptors`] / [`describe_population`]: the eight
//!   descriptors of [`SH_DESCRIPTOR_NAMES`] from [`crate::descriptors::describe_sh`] (the
//!   function `describe --repr sh` calls).
//! * [`Standardizer`], [`knn_accuracy`] / [`knn_cv_accuracy`] (classifier two-sample test),
//!   [`precision_recall`] (k-NN manifold estimate, Kynkäänniemi et al. 2019),
//!   [`spectrum_features`] and [`memorisation`] (rotation-invariant copy check): shared by
//!   `shgrain compare` and `shgrain validate` ([`super::validate`]).
//!
//! Nearest neighbours are exact ([`super::nearest::NnIndex`]).

use super::nearest::NnIndex;
use crate::descriptors::ellipsoid::principal_moments;
#[cfg(doc)]
use crate::descriptors::sh_integrals::ShSurface;
use crate::descriptors::sh_integrals::{SurfaceGrid, SurfacePlan};
use crate::descriptors::sphericity::sphericity;
use crate::descriptors::{describe_sh, describe_sh_with, sh_plan, ShOptions};
use crate::error::{Error, Result};
use crate::sh::{Coeffs, Conventions, FrameKind};
use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

fn sorted_finite(v: &[f64], what: &str) -> Result<Vec<f64>> {
    if v.is_empty() {
        return Err(Error::Empty(format!("{what}: empty sample")));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Error::Numeric(format!("{what}: value {x}")));
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    Ok(s)
}

/// Two-sample Kolmogorov–Smirnov statistic.
///
/// # Errors
/// [`Error::Empty`] for an empty sample, [`Error::Numeric`] for a non-finite value.
pub fn ks_statistic(a: &[f64], b: &[f64]) -> Result<f64> {
    let (a, b) = (sorted_finite(a, "KS")?, sorted_finite(b, "KS")?);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / na - j as f64 / nb).abs());
    }
    Ok(d)
}

/// Wasserstein-1 distance between two empirical distributions on the line.
///
/// # Errors
/// As [`ks_statistic`].
pub fn wasserstein1(a: &[f64], b: &[f64]) -> Result<f64> {
    let (a, b) = (sorted_finite(a, "Wasserstein")?, sorted_finite(b, "Wasserstein")?);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let mut all: Vec<f64> = a.iter().chain(&b).copied().collect();
    all.sort_by(f64::total_cmp);
    let (mut i, mut j, mut w) = (0usize, 0usize, 0.0);
    for k in 0..all.len() - 1 {
        let x = all[k];
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        w += (i as f64 / na - j as f64 / nb).abs() * (all[k + 1] - x);
    }
    Ok(w)
}

/// Squared Euclidean distances of the pairs `i < j` of a sample, row by row (row `i` holds
/// `j = i+1..n`): computed once, in parallel and in pair order, for the bandwidth and both
/// within-sample MMD sums. `sq_dist` is symmetric bit for bit (`x − y = −(y − x)` exactly), so
/// a stored `d(i, j)` is the `d(j, i)` a full double loop would compute.
struct PairSq {
    n: usize,
    d: Vec<f64>,
}

impl PairSq {
    fn new(x: &[Vec<f64>]) -> Self {
        let n = x.len();
        let d = (0..n).into_par_iter().flat_map_iter(|i| (i + 1..n).map(move |j| super::sq_dist(&x[i], &x[j]))).collect();
        PairSq { n, d }
    }

    /// Index of pair `(i, j)`, `i < j`.
    fn at(&self, i: usize, j: usize) -> usize {
        i * (2 * self.n - i - 1) / 2 + (j - i - 1)
    }

    /// The median pairwise distance: element `len/2` of the distances in order (√ is monotone,
    /// so it is the root of that element of the squared ones).
    fn median_distance(&self) -> f64 {
        if self.d.is_empty() {
            return 0.0;
        }
        let mut d = self.d.clone();
        let k = d.len() / 2;
        d.select_nth_unstable_by(k, f64::total_cmp);
        d[k].sqrt()
    }

    /// `Σ_i Σ_{j ≠ i} k(x_i, x_j) / (n(n − 1))` with `k = exp(g·d²)`, each row summed in `j`
    /// order (each kernel value computed once, used for both `(i, j)` and `(j, i)`).
    fn within(&self, g: f64) -> f64 {
        let k: Vec<f64> = self.d.par_iter().map(|d| (g * d).exp()).collect();
        let n = self.n;
        let t: f64 = (0..n)
            .into_par_iter()
            .map(|i| (0..n).filter(|&j| j != i).map(|j| k[if j < i { self.at(j, i) } else { self.at(i, j) }]).sum::<f64>())
            .collect::<Vec<_>>()
            .iter()
            .sum();
        t / (n as f64 * (n as f64 - 1.0))
    }
}

/// Median of the pairwise Euclidean distances of `x` (the MMD bandwidth heuristic).
pub fn median_distance(x: &[Vec<f64>]) -> f64 {
    PairSq::new(x).median_distance()
}

/// Unbiased squared MMD between samples `x` and `y` with a Gaussian kernel of length `ell`.
///
/// # Errors
/// [`Error::Empty`] unless both samples have at least 2 points; [`Error::Param`] for
/// `ell ≤ 0`.
pub fn mmd2(x: &[Vec<f64>], y: &[Vec<f64>], ell: f64) -> Result<f64> {
    mmd2_of(x, &PairSq::new(x), y, ell)
}

/// The kernel length `max(median_distance(x), 1e-300)` and the MMD² of `x` against `y` with it
/// (NaN when `y` has fewer than 2 points): the values of [`median_distance`] and [`mmd2`],
/// with the pairwise distances of `x` computed once for both.
///
/// # Errors
/// As [`mmd2`] (for `y` of 2 points or more).
pub fn bandwidth_and_mmd2(x: &[Vec<f64>], y: &[Vec<f64>]) -> Result<(f64, f64)> {
    let px = PairSq::new(x);
    let ell = px.median_distance().max(1e-300);
    let mmd = if y.len() >= 2 { mmd2_of(x, &px, y, ell)? } else { f64::NAN };
    Ok((ell, mmd))
}

fn mmd2_of(x: &[Vec<f64>], px: &PairSq, y: &[Vec<f64>], ell: f64) -> Result<f64> {
    if x.len() < 2 || y.len() < 2 {
        return Err(Error::Empty(format!("MMD needs at least 2 points per sample, got {} and {}", x.len(), y.len())));
    }
    if !(ell.is_finite() && ell > 0.0) {
        return Err(Error::Param(format!("MMD kernel length {ell} must be positive")));
    }
    let g = -0.5 / (ell * ell);
    let k = |a: &[f64], b: &[f64]| (g * super::sq_dist(a, b)).exp();
    let cross: f64 =
        (0..x.len()).into_par_iter().map(|i| y.iter().map(|b| k(&x[i], b)).sum::<f64>()).collect::<Vec<_>>().iter().sum::<f64>()
            / (x.len() * y.len()) as f64;
    Ok(px.within(g) + PairSq::new(y).within(g) - 2.0 * cross)
}

/// For each point of `from`, the Euclidean distance to its nearest point of `to`; with
/// `leave_one_out`, `from` and `to` are the same set and a point is not its own neighbour.
///
/// # Performance
/// Exact, through [`NnIndex`] (a projection bound prunes most distances): 10,000 × 10,000
/// grains at lmax 20 take seconds instead of the brute force's minutes.
pub fn nearest_distances(from: &[Vec<f64>], to: &[Vec<f64>], leave_one_out: bool) -> Vec<f64> {
    NnIndex::new(to).kth_distances(from, 1, leave_one_out)
}

/// Quantile `q ∈ [0, 1]` of `v` (linear interpolation between order statistics, numpy's
/// default).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let p = q * (s.len() - 1) as f64;
    let (lo, hi) = (p.floor() as usize, p.ceil() as usize);
    s[lo] + (s[hi] - s[lo]) * (p - lo as f64)
}

/// The copy check: are virtual grains copies of real ones?
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CopyCheck {
    /// Median distance of a virtual grain to its nearest real grain.
    pub virtual_median: f64,
    /// Median leave-one-out nearest-neighbour distance among the real grains.
    pub real_median: f64,
    /// 5% quantile of the real leave-one-out distances.
    pub real_q05: f64,
    /// Fraction of virtual grains nearer to a real grain than `real_q05`. A model drawing new
    /// grains from the real distribution gives about 0.05; copies push it towards 1.
    pub copy_fraction: f64,
    /// Smallest virtual-to-real distance.
    pub min_distance: f64,
}

/// The copy check of `virt` against `real` (both relative perturbations).
///
/// # Errors
/// [`Error::Empty`] for fewer than 2 real or no virtual grains.
pub fn copy_check(real: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<CopyCheck> {
    enough_for("copy check", real, virt)?;
    let idx = NnIndex::new(real);
    Ok(copy_check_of(&idx.kth_distances(virt, 1, false), &idx.kth_distances(real, 1, true)))
}

/// Coverage: the fraction of real grains whose nearest virtual grain is closer than their
/// own nearest real neighbour.
///
/// # Errors
/// [`Error::Empty`] for fewer than 2 real or no virtual grains.
pub fn coverage(real: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<f64> {
    enough_for("coverage", real, virt)?;
    Ok(coverage_of(&nearest_distances(real, virt, false), &nearest_distances(real, real, true)))
}

/// [`copy_check`] and [`coverage`] together, the same values: the real set's index and its
/// leave-one-out distances (which both need) are made once.
///
/// # Errors
/// As [`copy_check`].
///
/// # Performance
/// Two index builds and three exact nearest-neighbour passes instead of four and four.
pub fn copy_check_and_coverage(real: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<(CopyCheck, f64)> {
    enough_for("copy check", real, virt)?;
    let idx = NnIndex::new(real);
    let (dv, dr) = (idx.kth_distances(virt, 1, false), idx.kth_distances(real, 1, true));
    let to_v = nearest_distances(real, virt, false);
    Ok((copy_check_of(&dv, &dr), coverage_of(&to_v, &dr)))
}

fn enough_for(what: &str, real: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<()> {
    if real.len() < 2 || virt.is_empty() {
        return Err(Error::Empty(format!("{what} needs ≥ 2 real and ≥ 1 virtual grains ({} and {})", real.len(), virt.len())));
    }
    Ok(())
}

/// The copy check from virtual→real (`dv`) and real leave-one-out (`dr`) distances.
fn copy_check_of(dv: &[f64], dr: &[f64]) -> CopyCheck {
    let q05 = quantile(dr, 0.05);
    CopyCheck {
        virtual_median: quantile(dv, 0.5),
        real_median: quantile(dr, 0.5),
        real_q05: q05,
        copy_fraction: dv.iter().filter(|&&d| d < q05).count() as f64 / dv.len() as f64,
        min_distance: dv.iter().cloned().fold(f64::INFINITY, f64::min),
    }
}

/// Coverage from real→virtual (`to_v`) and real leave-one-out (`to_r`) distances.
fn coverage_of(to_v: &[f64], to_r: &[f64]) -> f64 {
    to_v.iter().zip(to_r).filter(|(a, b)| a < b).count() as f64 / to_v.len() as f64
}

/// Relative perturbations `ĉ1..ĉ{d−1}` of coefficient rows (eq. 4.9).
///
/// # Errors
/// [`Error::Numeric`] for non-finite values, [`Error::Param`] for `c0 ≤ 0`.
pub fn relative(rows: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    rows.iter()
        .enumerate()
        .map(|(j, c)| {
            if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                return Err(Error::Numeric(format!("grain {j}: coefficient c{i} = {}", c[i])));
            }
            if c[0] <= 0.0 {
                return Err(Error::Param(format!("grain {j}: c0 = {} must be positive", c[0])));
            }
            Ok(c[1..].iter().map(|v| v / c[0]).collect())
        })
        .collect()
}

/// Shape descriptors of one grain from its coefficients (thesis 3.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Descriptors {
    /// Volume `V = (1/3) ∫ r³ dΩ`.
    pub volume: f64,
    /// Elongation index `b/c` of the equivalent ellipsoid (eq. 3.16).
    pub ei: f64,
    /// Flatness index `a/b` (eq. 3.16).
    pub fi: f64,
    /// Sphericity `∛(36π V²)/S` (eq. 3.18).
    pub sphericity: f64,
}

/// Names of the descriptors, in the order of [`Descriptors::values`].
pub const DESCRIPTOR_NAMES: [&str; 4] = ["volume", "EI", "FI", "sphericity"];

impl Descriptors {
    /// `[volume, EI, FI, sphericity]`.
    pub fn values(&self) -> [f64; 4] {
        [self.volume, self.ei, self.fi, self.sphericity]
    }
}

/// The quadrature [`descriptors`] uses for degree `lmax`: the descriptors module's grid
/// ([`SurfaceGrid::for_lmax`] with oversampling 3: exact for volume and inertia), prepared once
/// for every grain ([`SurfacePlan`]).
///
/// # Errors
/// As [`SurfaceGrid::for_lmax`] and [`SurfacePlan::new`].
pub fn descriptor_plan(lmax: usize) -> Result<SurfacePlan> {
    SurfacePlan::new(SurfaceGrid::for_lmax(lmax, 3.0)?)
}

/// Volume, EI = b/c, FI = a/b and sphericity of a star-shaped grain `r(θ, φ) = Σ c_i Y_i`,
/// computed by [`crate::descriptors`] (the same integrals `shgrain describe --repr sh` uses):
/// [`SurfacePlan::mass_and_area`] (the values of [`ShSurface::mass_properties`] and
/// [`ShSurface::area`]), the principal inertias of [`principal_moments`],
/// [`crate::frame::equivalent_ellipsoid`] and [`sphericity`].
///
/// # Errors
/// [`Error::Mismatch`] for a coefficient count that is not `(lmax+1)²` of the plan's degree or
/// below, [`Error::Numeric`] for a grain whose `r` is not positive everywhere on the grid or that
/// is flat (no equivalent ellipsoid).
pub fn descriptors(c: &[f64], plan: &SurfacePlan) -> Result<Descriptors> {
    let lmax = crate::sh::lmax_of_len(c.len()).ok_or_else(|| Error::Mismatch(format!("{} coefficients is not (lmax+1)^2", c.len())))?;
    let coeffs = Coeffs::new(c.to_vec(), Conventions::new(lmax, FrameKind::Input))?;
    let (mp, area) = plan.mass_and_area(&coeffs)?;
    let (moments, _) = principal_moments(&mp.inertia)?;
    let [a, b, cc] = crate::frame::equivalent_ellipsoid(mp.volume, moments)?;
    Ok(Descriptors { volume: mp.volume, ei: b / cc, fi: a / b, sphericity: sphericity(mp.volume, area) })
}

/// Names of the descriptors of [`sh_descriptors`] (the `describe` CSV's column names), in
/// order: volume, EI, FI, sphericity, convexity, roundness, mean curvature `⟨H⟩` (1/length),
/// corner fraction.
pub const SH_DESCRIPTOR_NAMES: [&str; 8] = ["volume", "EI", "FI", "sphericity", "convexity", "roundness", "mean_H", "corner_fraction"];

/// The eight descriptors of [`SH_DESCRIPTOR_NAMES`] of one coefficient row, from
/// [`describe_sh`] with `opt` (the function and defaults of `describe --repr sh`).
///
/// # Errors
/// [`Error::Mismatch`] for a row that is not `(lmax+1)²` long; the errors of [`describe_sh`]
/// ([`Error::Numeric`] for `r ≤ 0` somewhere on its grid).
pub fn sh_descriptors(c: &[f64], opt: &ShOptions) -> Result<[f64; 8]> {
    let lmax = crate::sh::lmax_of_len(c.len()).ok_or_else(|| Error::Mismatch(format!("{} coefficients is not (lmax+1)^2", c.len())))?;
    let d = describe_sh(&Coeffs::new(c.to_vec(), Conventions::new(lmax, FrameKind::Input))?, opt)?;
    Ok(eight(&d))
}

/// The eight values of [`SH_DESCRIPTOR_NAMES`] of a descriptor row.
fn eight(d: &crate::descriptors::Descriptors) -> [f64; 8] {
    [d.volume, d.ei, d.fi, d.sphericity, d.convexity, d.roundness, d.mean_h, d.corner_fraction]
}

/// Descriptors of a population ([`sh_descriptors`], in parallel, input order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PopulationDescriptors {
    /// Descriptors of the grains that have them, in input order.
    pub values: Vec<[f64; 8]>,
    /// Index of each row of `values` in the input.
    pub index: Vec<usize>,
    /// Grains that are not valid star-shaped solids (`r ≤ 0` somewhere on the descriptor grid,
    /// or no positive volume): [`Error::Numeric`] from [`describe_sh`], the check `compare`
    /// has always counted.
    pub invalid: usize,
    /// Grains whose descriptors failed otherwise (hull, inscribed sphere), with the first
    /// message.
    pub failed: usize,
    /// The first failure message (invalid or failed), for the report.
    pub first_error: Option<String>,
}

impl PopulationDescriptors {
    /// Column `k` (descriptor `SH_DESCRIPTOR_NAMES[k]`) over the described grains.
    pub fn column(&self, k: usize) -> Vec<f64> {
        self.values.iter().map(|d| d[k]).collect()
    }
}

/// [`sh_descriptors`] of every row, in parallel (one grid plan for the rows of the first row's
/// degree, [`describe_sh_with`]: the same values).
pub fn describe_population(rows: &[Vec<f64>], opt: &ShOptions) -> PopulationDescriptors {
    let lmax = rows.first().and_then(|c| crate::sh::lmax_of_len(c.len()));
    let plan = lmax.and_then(|l| sh_plan(l, opt).ok().map(|p| (l, p)));
    let one = |c: &Vec<f64>| -> Result<[f64; 8]> {
        match &plan {
            Some((l, p)) if crate::sh::lmax_of_len(c.len()) == Some(*l) => {
                let d = describe_sh_with(&Coeffs::new(c.to_vec(), Conventions::new(*l, FrameKind::Input))?, p)?;
                Ok(eight(&d))
            }
            _ => sh_descriptors(c, opt),
        }
    };
    let all: Vec<Result<[f64; 8]>> = rows.par_iter().map(one).collect();
    let mut out = PopulationDescriptors::default();
    for (i, r) in all.into_iter().enumerate() {
        match r {
            Ok(d) if d.iter().all(|v| v.is_finite()) => {
                out.values.push(d);
                out.index.push(i);
            }
            Ok(_) => {
                out.failed += 1;
                out.first_error.get_or_insert_with(|| format!("grain {i}: a descriptor is not finite"));
            }
            Err(e) => {
                if matches!(e, Error::Numeric(_)) {
                    out.invalid += 1;
                } else {
                    out.failed += 1;
                }
                out.first_error.get_or_insert_with(|| format!("grain {i}: {e}"));
            }
        }
    }
    out
}

/// Per-feature standardisation `z = (x − mean)/sd` (sd with divisor N − 1; a feature with
/// sd = 0 is only centred).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Feature means.
    pub mean: Vec<f64>,
    /// Feature standard deviations (1 where the sample's is 0).
    pub sd: Vec<f64>,
}

impl Standardizer {
    /// Mean and sd of the rows of `x` (at least one row, all of one length).
    ///
    /// # Errors
    /// [`Error::Empty`] for no rows.
    pub fn fit(x: &[Vec<f64>]) -> Result<Self> {
        let d = x.first().ok_or_else(|| Error::Empty("standardisation of an empty sample".into()))?.len();
        let (mut mean, mut sd) = (Vec::with_capacity(d), Vec::with_capacity(d));
        for k in 0..d {
            let (m, s) = super::mean_std(x.iter().map(|r| r[k]));
            mean.push(m);
            sd.push(if s > 0.0 && s.is_finite() { s } else { 1.0 });
        }
        Ok(Standardizer { mean, sd })
    }

    /// The standardised rows.
    pub fn apply(&self, x: &[Vec<f64>]) -> Vec<Vec<f64>> {
        x.iter().map(|r| r.iter().zip(&self.mean).zip(&self.sd).map(|((v, m), s)| (v - m) / s).collect()).collect()
    }
}

/// Cross-validated accuracy of a k-nearest-neighbour classifier (Euclidean, majority vote; a
/// tied vote, possible only for even `k`, goes to class `false`) with given folds: each point
/// `i` is predicted from the points of the other folds. Neighbours with equal distance are
/// taken in index order.
///
/// # Errors
/// [`Error::Mismatch`] for lengths that differ; [`Error::Param`] for `k = 0` or a fold with no
/// training points.
pub fn knn_cv_accuracy(x: &[Vec<f64>], y: &[bool], folds: &[usize], k: usize) -> Result<f64> {
    if x.len() != y.len() || x.len() != folds.len() {
        return Err(Error::Mismatch(format!("classifier: {} points, {} labels, {} fold numbers", x.len(), y.len(), folds.len())));
    }
    if k == 0 || x.is_empty() {
        return Err(Error::Param(format!("classifier: k = {k} with {} points", x.len())));
    }
    let nf = folds.iter().max().map_or(0, |m| m + 1);
    let mut correct = 0usize;
    for f in 0..nf {
        let train: Vec<usize> = (0..x.len()).filter(|&i| folds[i] != f).collect();
        let test: Vec<usize> = (0..x.len()).filter(|&i| folds[i] == f).collect();
        if test.is_empty() {
            continue;
        }
        if train.len() < k {
            return Err(Error::Param(format!("classifier: fold {f} leaves {} training points for k = {k}", train.len())));
        }
        let pts: Vec<Vec<f64>> = train.iter().map(|&i| x[i].clone()).collect();
        let idx = NnIndex::new(&pts);
        correct += test
            .par_iter()
            .map(|&i| {
                let nb = idx.knn(&x[i], k, None);
                let ones = nb.iter().filter(|(_, j)| y[train[*j]]).count();
                usize::from((2 * ones > nb.len()) == y[i])
            })
            .collect::<Vec<_>>()
            .iter()
            .sum::<usize>();
    }
    Ok(correct as f64 / x.len() as f64)
}

/// Classifier two-sample test: seeded, stratified `folds`-fold cross-validated accuracy of a
/// `k`-NN classifier telling `a` (class 0) from `b` (class 1) on features standardised over
/// both samples together. Classes are balanced first: the larger sample is cut to the size of
/// the smaller by taking evenly spaced rows. 0.5 means indistinguishable, 1 fully separated.
/// Fold of point `j` of a class: its position in a `ChaCha8`-shuffled order (seed `seed`,
/// stream = class) modulo `folds`.
///
/// # Errors
/// [`Error::Empty`] when a sample has fewer than `folds` points; as [`knn_cv_accuracy`].
pub fn knn_accuracy(a: &[Vec<f64>], b: &[Vec<f64>], k: usize, folds: usize, seed: u64) -> Result<f64> {
    let n = a.len().min(b.len());
    if folds < 2 || n < folds {
        return Err(Error::Empty(format!("classifier test: {} and {} points for {folds} folds", a.len(), b.len())));
    }
    let mut x: Vec<Vec<f64>> = evenly_spaced(a, n);
    x.extend(evenly_spaced(b, n));
    let y: Vec<bool> = (0..2 * n).map(|i| i >= n).collect();
    let mut fold = vec![0usize; 2 * n];
    for class in 0..2 {
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut super::sample_rng(seed, class as u64));
        for (pos, &j) in order.iter().enumerate() {
            fold[class * n + j] = pos % folds;
        }
    }
    let z = Standardizer::fit(&x)?.apply(&x);
    knn_cv_accuracy(&z, &y, &fold, k)
}

/// `n ≤ v.len()` evenly spaced rows of `v` (rows `⌊k·len/n⌋`).
pub fn evenly_spaced(v: &[Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    if n >= v.len() {
        return v.to_vec();
    }
    (0..n).map(|k| v[k * v.len() / n].clone()).collect()
}

/// Improved precision and recall (Kynkäänniemi et al. 2019, eqs. 1–3): the manifold of a set
/// is the union of balls around its points with radius the distance to their `k`-th nearest
/// neighbour in the set (itself excluded). Precision = fraction of `fake` points inside the
/// manifold of `real`; recall = fraction of `real` points inside the manifold of `fake`. A point
/// on a ball's boundary is inside.
///
/// # Errors
/// [`Error::Empty`] when a set has `k` points or fewer.
pub fn precision_recall(real: &[Vec<f64>], fake: &[Vec<f64>], k: usize) -> Result<(f64, f64)> {
    if k == 0 || real.len() <= k || fake.len() <= k {
        return Err(Error::Empty(format!("precision/recall with k = {k}: {} real and {} virtual points", real.len(), fake.len())));
    }
    let inside = |set: &[Vec<f64>], pts: &[Vec<f64>]| -> f64 {
        let radii = NnIndex::new(set).kth_distances(set, k, true);
        let r2: Vec<f64> = radii.iter().map(|r| r * r).collect();
        let hits: usize = pts
            .par_iter()
            .map(|p| usize::from(set.iter().zip(&r2).any(|(s, r2)| super::sq_dist(p, s) <= *r2)))
            .collect::<Vec<_>>()
            .iter()
            .sum();
        hits as f64 / pts.len() as f64
    };
    Ok((inside(real, fake), inside(fake, real)))
}

/// The rotation-invariant shape features of a coefficient row: `E(l)/c0` for `l = 1..=lmax`,
/// with `E(l) = √(Σ_m c_lm²)` the energy per degree (thesis eq. 2.18,
/// [`crate::sh::filter::energy_spectrum`]). A rotation mixes coefficients only within a degree
/// and keeps each `E(l)`, so these features do not depend on the frame the grains are given in.
///
/// # Errors
/// [`Error::Param`] for `c0 ≤ 0`, [`Error::Numeric`] for non-finite coefficients.
pub fn spectrum_features(c: &[f64]) -> Result<Vec<f64>> {
    if let Some(i) = c.iter().position(|v| !v.is_finite()) {
        return Err(Error::Numeric(format!("coefficient c{i} = {}", c[i])));
    }
    if !(c.first().copied().unwrap_or(0.0) > 0.0) {
        return Err(Error::Param(format!("c0 = {:?} must be positive", c.first())));
    }
    let e = crate::sh::filter::energy_spectrum(c);
    Ok(e[1..].iter().map(|v| v / c[0]).collect())
}

/// Memorisation check: distances of virtual and held-out grains to their nearest training
/// grain, in some feature space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Memorisation {
    /// Median held-out → train nearest-neighbour distance (what a fresh real grain gives).
    pub held_median: f64,
    /// Median virtual → train nearest-neighbour distance.
    pub virtual_median: f64,
    /// `virtual_median / held_median` (≈ 1 for a model that draws fresh grains; ≪ 1 for copies).
    pub ratio: f64,
    /// 5 % quantile of the held-out → train distances.
    pub held_q05: f64,
    /// Fraction of virtual grains nearer to a training grain than `held_q05` (≈ 0.05 or less for
    /// fresh draws, → 1 for copies).
    pub copy_fraction: f64,
    /// Smallest virtual → train distance.
    pub virtual_min: f64,
    /// Smallest held-out → train distance.
    pub held_min: f64,
}

/// [`Memorisation`] of `virt` and `held` against `train` (feature rows).
///
/// # Errors
/// [`Error::Empty`] for an empty set.
pub fn memorisation(train: &[Vec<f64>], held: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<Memorisation> {
    if train.is_empty() || held.is_empty() || virt.is_empty() {
        return Err(Error::Empty(format!("memorisation check: {} train, {} held-out, {} virtual", train.len(), held.len(), virt.len())));
    }
    let idx = NnIndex::new(train);
    let dh = idx.kth_distances(held, 1, false);
    let dv = idx.kth_distances(virt, 1, false);
    let (hm, vm, q05) = (quantile(&dh, 0.5), quantile(&dv, 0.5), quantile(&dh, 0.05));
    Ok(Memorisation {
        held_median: hm,
        virtual_median: vm,
        ratio: vm / hm,
        held_q05: q05,
        copy_fraction: dv.iter().filter(|&&d| d < q05).count() as f64 / dv.len() as f64,
        virtual_min: dv.iter().cloned().fold(f64::INFINITY, f64::min),
        held_min: dh.iter().cloned().fold(f64::INFINITY, f64::min),
    })
}

/// Asymptotic mean of the two-sample KS statistic of samples of sizes `n1`, `n2` from one
/// distribution: `√(π/2)·ln 2·√((n1 + n2)/(n1 n2))` (the mean of the Kolmogorov distribution
/// is `√(π/2) ln 2 ≈ 0.8687`). For reading KS values against sampling noise.
pub fn ks_null_mean(n1: usize, n2: usize) -> f64 {
    let (a, b) = (n1.max(1) as f64, n2.max(1) as f64);
    (std::f64::consts::FRAC_PI_2).sqrt() * std::f64::consts::LN_2 * ((a + b) / (a * b)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::analytic::Shape;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn ks_and_wasserstein_match_hand_values() {
        // scipy: ks_2samp([1,2,3],[2.5,4]).statistic = 2/3; wasserstein_distance = 1.25
        let (a, b) = ([1.0, 2.0, 3.0], [2.5, 4.0]);
        assert!((ks_statistic(&a, &b).unwrap() - 2.0 / 3.0).abs() < 1e-15);
        // W1 = ∫|F_a − F_b|: [1,2]: 1/3, [2,2.5]: 1/3, [2.5,3]: 2/3−1/2 = 1/6, [3,4]: 1/2
        let want = 1.25;
        assert!((wasserstein1(&a, &b).unwrap() - want).abs() < 1e-15);
        // shift: W1 of x and x + 0.3 is 0.3; KS of identical samples is 0
        let x: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let y: Vec<f64> = x.iter().map(|v| v + 0.3).collect();
        assert!((wasserstein1(&x, &y).unwrap() - 0.3).abs() < 1e-12);
        assert_eq!(ks_statistic(&x, &x).unwrap(), 0.0);
        assert!(ks_statistic(&[], &x).is_err());
        assert!(wasserstein1(&[f64::NAN], &x).is_err());
    }

    #[test]
    fn mmd_separates_shifted_samples() {
        let mut r = ChaCha8Rng::seed_from_u64(1);
        let mut draw = |s: f64| -> Vec<Vec<f64>> { (0..300).map(|_| vec![r.gen::<f64>() + s, r.gen::<f64>()]).collect() };
        let (a, b, c) = (draw(0.0), draw(0.0), draw(0.5));
        let ell = median_distance(&a);
        let same = mmd2(&a, &b, ell).unwrap();
        let diff = mmd2(&a, &c, ell).unwrap();
        assert!(same.abs() < 0.01 && diff > 0.05, "{same} {diff}");
        // identical one-point-apart sets: exact value for 2+2 points
        let x = vec![vec![0.0], vec![1.0]];
        let y = vec![vec![0.0], vec![1.0]];
        let k1 = (-0.5f64).exp();
        // within = k1 (each), cross = (2 + 2 k1)/4
        assert!((mmd2(&x, &y, 1.0).unwrap() - (2.0 * k1 - (1.0 + k1))).abs() < 1e-15);
    }

    #[test]
    fn copies_are_caught_and_coverage_is_a_fraction() {
        let mut r = ChaCha8Rng::seed_from_u64(2);
        let real: Vec<Vec<f64>> = (0..200).map(|_| vec![r.gen(), r.gen(), r.gen()]).collect();
        let copies: Vec<Vec<f64>> = real.iter().map(|p| p.iter().map(|v| v + 1e-9).collect()).collect();
        let fresh: Vec<Vec<f64>> = (0..200).map(|_| vec![r.gen(), r.gen(), r.gen()]).collect();
        assert!(copy_check(&real, &copies).unwrap().copy_fraction > 0.99);
        let f = copy_check(&real, &fresh).unwrap().copy_fraction;
        assert!(f < 0.15, "fresh draws flagged as copies: {f}");
        assert_eq!(coverage(&real, &copies).unwrap(), 1.0);
        let cv = coverage(&real, &fresh).unwrap();
        assert!(cv > 0.2 && cv < 0.8, "{cv}");
        // the shared computation gives the same values
        for v in [&copies, &fresh] {
            assert_eq!(copy_check_and_coverage(&real, v).unwrap(), (copy_check(&real, v).unwrap(), coverage(&real, v).unwrap()));
        }
        assert!(copy_check_and_coverage(&real[..1], &fresh).is_err());
    }

    #[test]
    fn descriptors_of_an_ellipsoid_are_exact() {
        // a = 1, b = 1.5, c = 2: EI = 0.75, FI = 2/3, volume 4π, and Knud Thomsen's
        // area formula is 1% accurate, so compare the area against a fine quadrature instead
        let s = Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 };
        let c = s.coefficients(24, 4.0).unwrap();
        let d = descriptors(&c.values, &descriptor_plan(24).unwrap()).unwrap();
        assert!((d.volume / s.volume() - 1.0).abs() < 1e-6, "{}", d.volume);
        assert!((d.ei - 0.75).abs() < 1e-5 && (d.fi - 2.0 / 3.0).abs() < 1e-5, "{d:?}");
        // sphere: sphericity 1
        let sp = Shape::Sphere { r: 2.0 }.coefficients(4, 2.0).unwrap();
        let ds = descriptors(&sp.values, &descriptor_plan(4).unwrap()).unwrap();
        assert!((ds.sphericity - 1.0).abs() < 1e-12 && (ds.volume / (32.0 / 3.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12);
        // the prolate spheroid a = b = 1, c = 2 has the closed-form area
        // 2π(1 + c·asin(e)/e), e = √(1 − 1/c²)
        let pr = Shape::Ellipsoid { a: 1.0, b: 1.0, c: 2.0 };
        let e = (1.0f64 - 0.25).sqrt();
        let area = 2.0 * std::f64::consts::PI * (1.0 + 2.0 * e.asin() / e);
        let dp = descriptors(&pr.coefficients(24, 4.0).unwrap().values, &descriptor_plan(24).unwrap()).unwrap();
        let want = (36.0 * std::f64::consts::PI * pr.volume().powi(2)).cbrt() / area;
        assert!((dp.sphericity / want - 1.0).abs() < 1e-6, "{} vs {want}", dp.sphericity);
    }
}
