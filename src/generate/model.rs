//! A fitted generative model of a grain population: PCA basis, per-cluster densities, size
//! model, and the sampler. Serialised as versioned JSON ([`Model::to_json`],
//! [`Model::from_json`]).
//!
//! # File format (`format_version` 1)
//! A JSON object with `format_version`, `generator` (the shgrain version that wrote it),
//! `kind` (`gaussian|nataf|kde|mkde`), `conventions` (the input coefficients' [`Conventions`],
//! `lmax` included), `fit_seed`, `size_mode` (`independent|joint`), `n_grains`, `basis` (the
//! PCA mean `μ` of the relative perturbations, the `m` axes as rows and their variances),
//! `size_coord` (the affine map of `ln ĉ0` used as a coordinate in joint mode) and
//! `clusters` (weight, grain count, size model, shape model, calibration report), `sizes`
//! (the equivalent-sphere diameters the model was fitted on) and `n_excluded`. A reader
//! refuses a newer `format_version` with [`Error::Mismatch`], and an older one (1: fitted
//! before models were put in the principal frame and checked for validity) with a message to
//! refit.
//!
//! # Validity
//! Every grain [`Model::sample_range`] returns has `r > 1e-3·c_0/√(4π)` at every node of the
//! grid `describe --repr sh` integrates on ([`super::logradius::LogRadius::check`]); a draw
//! that fails is redrawn from the same random stream and counted ([`Sampled::rejected`]).

use super::gaussian::Gaussian;
use super::kde::{BandwidthReport, Kde};
use super::logradius::{LogRadius, ValidityScratch};
use super::mkde::{Mkde, MkdeReport};
use super::nataf::Nataf;
use super::sample_rng;
use super::texture::{self, FormTexture};
use crate::error::{Error, Result};
use crate::psd::Gradation;
use crate::sh::Conventions;
use crate::stats::normalize::{normalize, split_size};
use crate::stats::pca::Pca;
use nalgebra::DMatrix;
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The model-file format this build writes and the newest it reads.
pub const FORMAT_VERSION: u32 = 2;

/// Draws tried for one grain before [`Model::sample_range`] gives up.
pub const MAX_ATTEMPTS: usize = 1000;

/// Which density of the PCA scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Independent normal principal components (thesis 4.4.2).
    Gaussian,
    /// Normal scores of KDE marginals, then a Gaussian (thesis 1.3).
    Nataf,
    /// Gaussian KDE with bandwidth `h σ_i` (eq. 4.46).
    Kde,
    /// Manifold KDE (eqs. 4.50–4.53).
    Mkde,
    /// Form–texture KDE in the log-radius representation ([`super::texture`]; the default).
    Ftkde,
}

impl ModelKind {
    /// Every model kind, the default first (`model fit --model`'s choices).
    pub const ALL: [ModelKind; 5] = [ModelKind::Ftkde, ModelKind::Gaussian, ModelKind::Nataf, ModelKind::Kde, ModelKind::Mkde];

    /// Parses `gaussian|nataf|kde|mkde`.
    ///
    /// # Errors
    /// [`Error::Param`] for any other word.
    pub fn parse(s: &str) -> Result<ModelKind> {
        match s {
            "gaussian" => Ok(ModelKind::Gaussian),
            "nataf" => Ok(ModelKind::Nataf),
            "kde" => Ok(ModelKind::Kde),
            "mkde" => Ok(ModelKind::Mkde),
            "ftkde" => Ok(ModelKind::Ftkde),
            _ => Err(Error::Param(format!("model {s:?}: expected ftkde, gaussian, nataf, kde or mkde"))),
        }
    }

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Gaussian => "gaussian",
            ModelKind::Nataf => "nataf",
            ModelKind::Kde => "kde",
            ModelKind::Mkde => "mkde",
            ModelKind::Ftkde => "ftkde",
        }
    }
}

/// Whether the size `ĉ0` is independent of the shape (H0, eq. 4.41) or modelled jointly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SizeMode {
    /// `φ(ĉ0, x) = φ0(ĉ0) φ(x)`: a 1-D KDE of `ln ĉ0` per cluster.
    Independent,
    /// `ln ĉ0` (affinely scaled, see [`SizeCoord`]) is coordinate 0 of the density.
    Joint,
}

/// How many principal components to keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Components {
    /// The smallest `m` with `CV(m) ≥ fraction` (eq. 4.26).
    Variance(f64),
    /// Exactly `m`.
    Count(usize),
}

/// Options of [`Model::fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Density kind.
    pub kind: ModelKind,
    /// Components kept.
    pub components: Components,
    /// Size mode.
    pub size: SizeMode,
    /// Folds of the cross-validation (KDE, M-KDE); the thesis uses 4 on manufactured grains.
    pub folds: usize,
    /// Seed of every random step of the fit (fold shuffles).
    pub seed: u64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions { kind: ModelKind::Ftkde, components: Components::Variance(0.99), size: SizeMode::Independent, folds: 4, seed: 0 }
    }
}

/// The PCA basis kept in a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Basis {
    /// Mean `μ` of the relative perturbations `ĉ1..ĉ{d−1}` (length `d − 1`).
    pub mean: Vec<f64>,
    /// The `m` principal axes `q_k` as rows (each of length `d − 1`), by descending variance.
    pub axes: Vec<Vec<f64>>,
    /// Their variances `σ²_k` (divisor N).
    pub variances: Vec<f64>,
    /// `CV(m)` of eq. 4.26.
    pub cumulative_variance: f64,
}

/// In joint mode, coordinate 0 of the density is `z0 = (ln ĉ0 − offset)·scale`;
/// `scale = σ_1 / sd(ln ĉ0)` gives the size the spread of the first shape mode, so that it
/// weighs as much as that mode in Euclidean neighbourhoods (M-KDE) and isotropic noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeCoord {
    /// Mean of `ln ĉ0` over all grains.
    pub offset: f64,
    /// Scale factor.
    pub scale: f64,
}

/// A density of the scores (and the size coordinate in joint mode).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
#[allow(clippy::large_enum_variant)] // one density per cluster, built once: boxing would buy nothing
pub enum ShapeModel {
    /// See [`Gaussian`].
    Gaussian(Gaussian),
    /// See [`Nataf`].
    Nataf(Nataf),
    /// See [`Kde`].
    Kde(Kde),
    /// See [`Mkde`].
    Mkde(Mkde),
    /// See [`FormTexture`] (log-radius coefficients; size is its coordinate 0).
    #[serde(rename = "ftkde")]
    FormTexture(FormTexture),
}

impl ShapeModel {
    fn dim(&self) -> usize {
        match self {
            ShapeModel::Gaussian(g) => g.dim(),
            ShapeModel::Nataf(n) => n.dim(),
            ShapeModel::Kde(k) => k.dim(),
            ShapeModel::Mkde(m) => m.dim(),
            ShapeModel::FormTexture(f) => f.dim(),
        }
    }

    fn scratch_len(&self) -> usize {
        match self {
            ShapeModel::Mkde(m) => m.k.max(1),
            _ => self.dim(),
        }
    }

    fn sample_into(&self, rng: &mut rand_chacha::ChaCha8Rng, out: &mut [f64], scratch: &mut [f64]) {
        match self {
            ShapeModel::Gaussian(g) => g.sample_into(rng, out, scratch),
            ShapeModel::Nataf(n) => n.sample_into(rng, out, scratch),
            ShapeModel::Kde(k) => k.sample_into(rng, out),
            ShapeModel::Mkde(m) => m.sample_into(rng, out, scratch),
            ShapeModel::FormTexture(_) => unreachable!("the form-texture model draws whole series (Model::draw)"),
        }
    }
}

/// How a cluster's density was calibrated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Calibration {
    /// Nothing to choose (Gaussian, Nataf).
    None,
    /// KDE bandwidth selection.
    Kde(BandwidthReport),
    /// M-KDE `(k, h)` selection.
    Mkde(MkdeReport),
}

/// The model of one cluster.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClusterModel {
    /// Label given at fit time.
    pub label: usize,
    /// Probability of the cluster, `N_c / N`.
    pub weight: f64,
    /// Number of grains `N_c`.
    pub count: usize,
    /// 1-D KDE of `ln ĉ0` (independent size mode only).
    pub size: Option<Kde>,
    /// Density of the scores (with the size coordinate first in joint mode).
    pub shape: ShapeModel,
    /// Calibration report.
    pub calibration: Calibration,
}

/// A fitted generative model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    /// File format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// `shgrain <version>` that wrote the model.
    pub generator: String,
    /// Density kind.
    pub kind: ModelKind,
    /// Conventions of the coefficients (input and output).
    pub conventions: Conventions,
    /// Seed of the fit.
    pub fit_seed: u64,
    /// Size mode.
    pub size_mode: SizeMode,
    /// Number of grains fitted.
    pub n_grains: usize,
    /// PCA basis.
    pub basis: Basis,
    /// Size coordinate (joint mode; recorded in both modes).
    pub size_coord: SizeCoord,
    /// Per-cluster models.
    pub clusters: Vec<ClusterModel>,
    /// The sizes of the grains fitted.
    pub sizes: SizeRange,
    /// Training grains left out because their series has `r ≤ 0` somewhere (form–texture
    /// model only: they have no log-radius).
    pub n_excluded: usize,
}

/// Equivalent-sphere diameters `d = (6V/π)^(1/3)` of the grains a model was fitted on (the
/// size of [`crate::psd`]), in the coefficients' length unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeRange {
    /// Smallest `d`.
    pub min: f64,
    /// Largest `d`.
    pub max: f64,
    /// Median of `g_0 − √(4π) ln(d/2)` (log-radius size coordinate against the diameter;
    /// form–texture model), 0 for the other kinds.
    pub log_offset: f64,
}

/// Virtual grains and how many draws were refused on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampled {
    /// Coefficient rows, grain `start + k` at index `k`.
    pub rows: Vec<Vec<f64>>,
    /// Draws refused because the series had `r ≤ 1e-3 c_0/√(4π)` somewhere (and redrawn).
    pub rejected: usize,
}

/// Relative perturbations, scores and sizes of a coefficient matrix (rows = grains).
pub struct Prepared {
    /// The PCA of the relative perturbations (all axes).
    pub pca: Pca,
    /// `ĉ0` per grain.
    pub size: Vec<f64>,
    /// Relative perturbations (rows = grains).
    pub rel: DMatrix<f64>,
}

/// Normalises `c` and fits the PCA of the relative perturbations.
///
/// # Errors
/// [`Error::Empty`] for fewer than 2 grains or `lmax = 0`, and the checks of
/// [`crate::stats::normalize::normalize`] (NaN, `c0 ≤ 0`).
pub fn prepare(c: &DMatrix<f64>) -> Result<Prepared> {
    if c.nrows() < 2 {
        return Err(Error::Empty(format!("a population model needs at least 2 grains, got {}", c.nrows())));
    }
    if c.ncols() < 2 {
        return Err(Error::Empty("coefficients of degree 0 only: no shape to model".into()));
    }
    let n = normalize(c)?;
    let (size, rel) = split_size(&n);
    let pca = Pca::fit(&rel)?;
    Ok(Prepared { pca, size: size.iter().copied().collect(), rel })
}

/// Labels and member indices of each distinct cluster label, ascending.
fn cluster_members(labels: &[usize]) -> Vec<(usize, Vec<usize>)> {
    let mut distinct: Vec<usize> = labels.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    distinct.into_iter().map(|lab| (lab, (0..labels.len()).filter(|&j| labels[j] == lab).collect())).collect()
}

fn check_cluster_size(lab: usize, count: usize, need: usize, kind: ModelKind) -> Result<()> {
    if count < need {
        return Err(Error::Empty(format!(
            "cluster {lab} has {count} grain(s); the {} model needs at least {need} per cluster (use fewer clusters)",
            kind.name()
        )));
    }
    Ok(())
}

/// Equivalent-sphere diameters `(6V/π)^(1/3)` of radius series (exact volumes on the check
/// grid), parallel in input order.
///
/// # Errors
/// [`Error::Numeric`] for a series of non-positive volume.
pub fn diameters(rows: &[Vec<f64>], plan: &LogRadius) -> Result<Vec<f64>> {
    rows.par_iter()
        .map(|c| {
            let (_, v) = plan.check(c)?;
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::Numeric(format!("a grain's series has volume {v}")));
            }
            Ok((6.0 * v / std::f64::consts::PI).cbrt())
        })
        .collect()
}

/// The checks of [`Model::fit`]'s input (column count, grains, finite values, labels); the
/// labels, one per grain (all 0 when none are given).
fn check_fit_input(c: &DMatrix<f64>, conventions: &Conventions, labels: Option<&[usize]>) -> Result<Vec<usize>> {
    let d = crate::sh::n_coeffs(conventions.lmax);
    if c.ncols() != d {
        return Err(Error::Mismatch(format!("{} coefficients per grain, lmax {} needs {d}", c.ncols(), conventions.lmax)));
    }
    let n = c.nrows();
    if n < 2 {
        return Err(Error::Empty(format!("a population model needs at least 2 grains, got {n}")));
    }
    if let Some(k) = c.iter().position(|v| !v.is_finite()) {
        let (j, i) = (k % n, k / n);
        return Err(Error::Numeric(format!("grain {j}: coefficient c{i} is {}", c[(j, i)])));
    }
    match labels {
        Some(l) if l.len() != n => Err(Error::Mismatch(format!("{} cluster labels for {n} grains", l.len()))),
        Some(l) => Ok(l.to_vec()),
        None => Ok(vec![0; n]),
    }
}

/// The population in the PCA models' coordinates: the scores (rows = grains), `ln ĉ0` per grain
/// and the size coordinate.
struct Coordinates<'a> {
    scores: &'a DMatrix<f64>,
    logs: &'a [f64],
    size_coord: SizeCoord,
}

impl Coordinates<'_> {
    /// The points of grains `idx`: the size coordinate first under [`SizeMode::Joint`], then
    /// the scores.
    fn points(&self, idx: &[usize], size: SizeMode) -> Vec<Vec<f64>> {
        let m = self.scores.ncols();
        let SizeCoord { offset, scale } = self.size_coord;
        idx.iter()
            .map(|&j| {
                let mut v = Vec::with_capacity(m + 1);
                if size == SizeMode::Joint {
                    v.push((self.logs[j] - offset) * scale);
                }
                v.extend(self.scores.row(j).iter().copied());
                v
            })
            .collect()
    }
}

/// The model of cluster `lab` (the `ci`-th, members `idx` of `n` grains) in the PCA models:
/// its shape density and, under [`SizeMode::Independent`], its 1-D KDE of the log sizes.
fn fit_cluster(lab: usize, idx: &[usize], ci: usize, n: usize, x: &Coordinates, opts: &FitOptions) -> Result<ClusterModel> {
    let pts = x.points(idx, opts.size);
    let need = if opts.kind == ModelKind::Mkde { 8 } else { 2 };
    check_cluster_size(lab, pts.len(), need, opts.kind)?;
    let seed = opts.seed.wrapping_add(ci as u64);
    let (shape, calibration) = match opts.kind {
        ModelKind::Gaussian => (ShapeModel::Gaussian(Gaussian::fit(&pts)?), Calibration::None),
        ModelKind::Nataf => (ShapeModel::Nataf(Nataf::fit(&pts)?), Calibration::None),
        ModelKind::Kde => {
            let (k, r) = Kde::fit(pts, opts.folds, seed)?;
            (ShapeModel::Kde(k), Calibration::Kde(r))
        }
        ModelKind::Mkde => {
            let (k, r) = Mkde::fit(pts, opts.folds, seed)?;
            (ShapeModel::Mkde(k), Calibration::Mkde(r))
        }
        ModelKind::Ftkde => unreachable!("fitted by fit_form_texture"),
    };
    let size = match opts.size {
        SizeMode::Independent => {
            let v: Vec<f64> = idx.iter().map(|&j| x.logs[j]).collect();
            let nn = v.len();
            Some(Kde::sorted_1d(v, Kde::scott(nn, 1))?)
        }
        SizeMode::Joint => None,
    };
    Ok(ClusterModel { label: lab, weight: idx.len() as f64 / n as f64, count: idx.len(), size, shape, calibration })
}

impl Model {
    /// Fits a model to coefficients `c` (rows = grains, `(lmax+1)²` columns following
    /// `conventions`), with optional cluster `labels` (one per grain; `None` = one cluster).
    ///
    /// # Errors
    /// [`Error::Mismatch`] when the column count does not match `conventions.lmax` or the
    /// labels do not match the grains; [`Error::Empty`] for fewer than 2 grains (or a cluster
    /// too small for its model); [`Error::Param`] for a bad component count; the errors of
    /// [`prepare`] and of the densities.
    pub fn fit(c: &DMatrix<f64>, conventions: &Conventions, opts: &FitOptions, labels: Option<&[usize]>) -> Result<Model> {
        conventions.check_supported()?;
        let d = crate::sh::n_coeffs(conventions.lmax);
        let labels = check_fit_input(c, conventions, labels)?;
        let n = c.nrows();
        // grains given in another frame are rotated exactly into their principal frames first;
        // those that are not star-shaped about their centroid are left out and counted
        let (c, conventions, kept) = crate::sh::principal::population_in_principal_frame(c, conventions)?;
        let (c, conventions) = (&*c, &*conventions);
        let excluded = n - kept.len();
        if kept.len() < 2 {
            return Err(Error::Empty(format!(
                "{excluded} of {n} grains are not star-shaped about their centroid (r ≤ 0 somewhere); a population model needs at least 2 valid grains"
            )));
        }
        let labels: Vec<usize> = kept.iter().map(|&j| labels[j]).collect();
        let n = c.nrows();
        if opts.kind == ModelKind::Ftkde {
            let mut m = Model::fit_form_texture(c, conventions, opts, &labels)?;
            m.n_excluded += excluded;
            return Ok(m);
        }
        let p = prepare(c)?;
        let m = match opts.components {
            Components::Variance(f) => p.pca.components_for_variance(f)?,
            Components::Count(m) => {
                if m == 0 || m > d - 1 {
                    return Err(Error::Param(format!("--components {m} must be in 1..={}", d - 1)));
                }
                m
            }
        };
        let scores = p.pca.project(&p.rel, m)?;
        let logs: Vec<f64> = p.size.iter().map(|s| s.ln()).collect();
        let (offset, sd) = super::mean_std(logs.iter().copied());
        let s1 = p.pca.variances[0].sqrt();
        let scale = if sd > 0.0 && s1 > 0.0 { s1 / sd } else { 1.0 };
        let size_coord = SizeCoord { offset, scale };
        let x = Coordinates { scores: &scores, logs: &logs, size_coord };
        let mut clusters = Vec::new();
        for (ci, (lab, idx)) in cluster_members(&labels).into_iter().enumerate() {
            clusters.push(fit_cluster(lab, &idx, ci, n, &x, opts)?);
        }
        let cv = p.pca.cumulative_variance()[m - 1];
        let basis = Basis {
            mean: p.pca.mean.iter().copied().collect(),
            axes: (0..m).map(|k| p.pca.components.column(k).iter().copied().collect()).collect(),
            variances: p.pca.variances.rows(0, m).iter().copied().collect(),
            cumulative_variance: cv,
        };
        let plan = LogRadius::new(conventions.lmax)?;
        let rows: Vec<Vec<f64>> = (0..n).map(|j| c.row(j).iter().copied().collect()).collect();
        let diam = diameters(&rows, &plan)?;
        let sizes = SizeRange {
            min: diam.iter().copied().fold(f64::INFINITY, f64::min),
            max: diam.iter().copied().fold(0.0, f64::max),
            log_offset: 0.0,
        };
        Ok(Model {
            format_version: FORMAT_VERSION,
            generator: format!("shgrain {}", env!("CARGO_PKG_VERSION")),
            kind: opts.kind,
            conventions: conventions.clone(),
            fit_seed: opts.seed,
            size_mode: opts.size,
            n_grains: n,
            basis,
            size_coord,
            clusters,
            sizes,
            n_excluded: excluded,
        })
    }

    /// [`Model::fit`] for [`ModelKind::Ftkde`]: log-radius coefficients, grains with `r ≤ 0`
    /// somewhere left out (counted), one [`FormTexture`] per cluster; size is always joint.
    fn fit_form_texture(c: &DMatrix<f64>, conventions: &Conventions, opts: &FitOptions, labels: &[usize]) -> Result<Model> {
        if opts.components != FitOptions::default().components {
            // the PCA of the relative coefficients does not apply: say so rather than ignore it
            return Err(Error::Param(
                "the ftkde model chooses its own components (form and texture blocks); drop --components/--variance".into(),
            ));
        }
        let d = c.ncols();
        let plan = LogRadius::new(conventions.lmax)?;
        let rows: Vec<Vec<f64>> = (0..c.nrows()).map(|j| c.row(j).iter().copied().collect()).collect();
        let logs = texture::log_coefficients(&rows, &plan);
        let keep: Vec<usize> = (0..rows.len()).filter(|&j| logs[j].is_ok()).collect();
        let n_excluded = rows.len() - keep.len();
        if keep.len() < 2 {
            return Err(Error::Empty(format!(
                "{} of {} grains have r ≤ 0 somewhere (no log-radius); the ftkde model needs at least 2 valid grains",
                n_excluded,
                rows.len()
            )));
        }
        let g: Vec<Vec<f64>> = logs.into_iter().filter_map(|r| r.ok()).collect();
        let kept_rows: Vec<Vec<f64>> = keep.iter().map(|&j| rows[j].clone()).collect();
        let kept_labels: Vec<usize> = keep.iter().map(|&j| labels[j]).collect();
        let diam = diameters(&kept_rows, &plan)?;
        let s4 = (4.0 * std::f64::consts::PI).sqrt();
        let mut offs: Vec<f64> = g.iter().zip(&diam).map(|(gj, dj)| gj[0] - s4 * (dj / 2.0).ln()).collect();
        offs.sort_by(f64::total_cmp);
        let sizes = SizeRange {
            min: diam.iter().copied().fold(f64::INFINITY, f64::min),
            max: diam.iter().copied().fold(0.0, f64::max),
            log_offset: offs[offs.len() / 2],
        };
        let n = g.len();
        let mut clusters = Vec::new();
        for (ci, (lab, idx)) in cluster_members(&kept_labels).into_iter().enumerate() {
            check_cluster_size(lab, idx.len(), 8, opts.kind)?;
            let pts: Vec<Vec<f64>> = idx.iter().map(|&j| g[j].clone()).collect();
            let o = texture::FitOptions { folds: opts.folds, seed: opts.seed.wrapping_add(ci as u64), ..Default::default() };
            let (f, r) = FormTexture::fit(&pts, &o)?;
            clusters.push(ClusterModel {
                label: lab,
                weight: idx.len() as f64 / n as f64,
                count: idx.len(),
                size: None,
                shape: ShapeModel::FormTexture(f),
                calibration: Calibration::Kde(r),
            });
        }
        let (offset, _) = super::mean_std(g.iter().map(|x| x[0]));
        Ok(Model {
            format_version: FORMAT_VERSION,
            generator: format!("shgrain {}", env!("CARGO_PKG_VERSION")),
            kind: ModelKind::Ftkde,
            conventions: conventions.clone(),
            fit_seed: opts.seed,
            size_mode: SizeMode::Joint,
            n_grains: n,
            basis: Basis { mean: vec![0.0; d - 1], axes: vec![], variances: vec![], cumulative_variance: 1.0 },
            size_coord: SizeCoord { offset, scale: 1.0 },
            clusters,
            sizes,
            n_excluded,
        })
    }

    /// The raking of the form–texture models' parents, per cluster that was raked
    /// ([`super::texture::FormTexture::raking`]); empty for the other kinds.
    pub fn raking(&self) -> Vec<super::texture::RakeReport> {
        self.clusters.iter().filter_map(|c| if let ShapeModel::FormTexture(f) = &c.shape { f.raking } else { None }).collect()
    }

    /// Training grains kept out of the parents by the support screening
    /// ([`super::texture::FormTexture::screened`]), over every cluster; 0 for the other kinds.
    pub fn screened_parents(&self) -> usize {
        self.clusters.iter().map(|c| if let ShapeModel::FormTexture(f) = &c.shape { f.screened } else { 0 }).sum()
    }

    /// Number of principal components `m`.
    pub fn components(&self) -> usize {
        self.basis.axes.len()
    }

    /// Number of coefficients per grain `(lmax+1)²`.
    pub fn n_coeffs(&self) -> usize {
        self.basis.mean.len() + 1
    }

    /// Checks the internal consistency of a model read from a file: every inner size (basis
    /// mean, axes and variances against lmax; every density against the component count
    /// through its own `validate`; the size model against the size mode), finite numbers
    /// everywhere and positive weights, so that [`Model::sample`] cannot index out of range or
    /// draw from a degenerate density.
    ///
    /// # Errors
    /// [`Error::Parse`] naming the inconsistent field.
    pub fn validate(&self) -> Result<()> {
        let d = crate::sh::n_coeffs(self.conventions.lmax);
        let m = self.components();
        let bad = |what: String| Err(Error::Parse(format!("model file: {what}")));
        if self.conventions.lmax == 0 || self.conventions.lmax > 2000 {
            return bad(format!("lmax {} is outside 1..=2000", self.conventions.lmax));
        }
        if self.basis.mean.len() + 1 != d {
            return bad(format!("basis mean has {} entries, lmax {} needs {}", self.basis.mean.len(), self.conventions.lmax, d - 1));
        }
        let ftkde = self.kind == ModelKind::Ftkde;
        if (m == 0) != ftkde || m >= d || self.basis.axes.iter().any(|a| a.len() != d - 1) {
            return bad(format!("basis axes must be 1 to {} rows of length {} (none for ftkde)", d - 1, d - 1));
        }
        if self.basis.variances.len() != m {
            return bad(format!("{} basis variances for {m} axes", self.basis.variances.len()));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.basis.mean) || !self.basis.axes.iter().all(|a| finite(a)) || !finite(&self.basis.variances) {
            return bad("the basis holds a NaN or an infinity".into());
        }
        let joint = self.size_mode == SizeMode::Joint;
        let sc = self.size_coord;
        if !(sc.offset.is_finite() && sc.scale.is_finite() && (!joint || sc.scale > 0.0)) {
            return bad(format!("size_coord offset {} scale {} (the scale must be positive and finite)", sc.offset, sc.scale));
        }
        if !(self.sizes.min > 0.0 && self.sizes.max >= self.sizes.min && self.sizes.max.is_finite() && self.sizes.log_offset.is_finite()) {
            return bad(format!("size range {} … {}", self.sizes.min, self.sizes.max));
        }
        if self.clusters.is_empty() {
            return bad("no clusters".into());
        }
        let want = m + usize::from(joint);
        for (i, c) in self.clusters.iter().enumerate() {
            if !(c.weight.is_finite() && c.weight >= 0.0) {
                return bad(format!("cluster {i}: weight {}", c.weight));
            }
            if ftkde {
                let ShapeModel::FormTexture(f) = &c.shape else {
                    return bad(format!("cluster {i}: an ftkde model needs a form-texture density"));
                };
                f.validate()?;
                if f.lmax != self.conventions.lmax || c.size.is_some() || !joint {
                    return bad(format!("cluster {i}: form-texture density of lmax {} (size model {})", f.lmax, c.size.is_some()));
                }
                continue;
            }
            let what = format!("model file: cluster {i} {} density", self.kind.name());
            match &c.shape {
                ShapeModel::Gaussian(g) => g.validate(want, &what)?,
                ShapeModel::Nataf(n) => n.validate(want, &what)?,
                ShapeModel::Kde(k) => k.validate(want, &what)?,
                ShapeModel::Mkde(k) => k.validate(want, &what)?,
                ShapeModel::FormTexture(_) => return bad(format!("cluster {i}: a form-texture density in a {} model", self.kind.name())),
            }
            match (&c.size, joint) {
                (Some(s), false) => s.validate_1d(&format!("model file: cluster {i} size model"))?,
                (None, true) => {}
                _ => return bad(format!("cluster {i}: size model does not match size_mode")),
            }
        }
        let total = self.clusters.iter().map(|c| c.weight).sum::<f64>();
        if !(total > 0.0 && total.is_finite()) {
            return bad(format!("cluster weights sum to {total}"));
        }
        Ok(())
    }

    /// The model as pretty JSON.
    ///
    /// # Errors
    /// [`Error::Numeric`] if a value cannot be written (a NaN or infinity).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| Error::Numeric(format!("model cannot be written as JSON: {e}")))
    }

    /// Reads a model from JSON; `what` names the source in messages.
    ///
    /// # Errors
    /// [`Error::Mismatch`] for a `format_version` newer than [`FORMAT_VERSION`] (or missing),
    /// [`Error::Parse`] for malformed or inconsistent content.
    pub fn from_json(s: &str, what: &str) -> Result<Model> {
        let v: serde_json::Value = serde_json::from_str(s).map_err(|e| Error::Parse(format!("{what}: not a JSON model file: {e}")))?;
        let ver = v
            .get("format_version")
            .and_then(|x| x.as_u64())
            .ok_or_else(|| Error::Parse(format!("{what}: no \"format_version\": not an shgrain model file")))?;
        if ver > FORMAT_VERSION as u64 {
            return Err(Error::Mismatch(format!(
                "{what}: model format_version {ver} is newer than this shgrain ({}) reads (up to {FORMAT_VERSION}); \
                 upgrade shgrain or refit the model",
                env!("CARGO_PKG_VERSION")
            )));
        }
        if ver < FORMAT_VERSION as u64 {
            return Err(Error::Mismatch(format!(
                "{what}: model format_version {ver} was written by an older shgrain (this one reads {FORMAT_VERSION}): \
                 version-1 models were fitted in the input frame and may emit grains with r ≤ 0; refit it with `shgrain model fit`"
            )));
        }
        let model: Model = serde_json::from_value(v).map_err(|e| Error::Parse(format!("{what}: {e}")))?;
        model.validate().map_err(|e| match e {
            Error::Parse(s) => Error::Parse(format!("{what}: {s}")),
            e => e,
        })?;
        Ok(model)
    }

    /// Draws the radius series of one virtual grain from cluster `cl` (no validity check);
    /// with `size = Some(d)` the grain is drawn at equivalent-sphere diameter `d` (the
    /// form–texture density conditioned on its size coordinate; the other kinds draw a shape
    /// and are scaled afterwards).
    fn draw(
        &self,
        cl: &ClusterModel,
        rng: &mut rand_chacha::ChaCha8Rng,
        plan: &LogRadius,
        size: Option<f64>,
        parent: Option<usize>,
    ) -> Result<Vec<f64>> {
        if let ShapeModel::FormTexture(f) = &cl.shape {
            let g = match (size, parent) {
                (None, Some(j)) => f.sample_from(rng, j),
                (None, None) => f.sample(rng),
                (Some(d), _) => {
                    return plan
                        .from_log(&f.sample_given_size(rng, (4.0 * std::f64::consts::PI).sqrt() * (d / 2.0).ln() + self.sizes.log_offset)?)
                }
            };
            return f.radius_series(plan, &g);
        }
        let joint = self.size_mode == SizeMode::Joint;
        let dim = cl.shape.dim();
        let mut z = vec![0.0; dim];
        let mut scratch = vec![0.0; cl.shape.scratch_len()];
        cl.shape.sample_into(rng, &mut z, &mut scratch);
        let ln_c0 = if joint {
            z[0] / self.size_coord.scale + self.size_coord.offset
        } else {
            let mut s = [0.0];
            cl.size.as_ref().expect("validated: independent mode has a size model").sample_into(rng, &mut s);
            s[0]
        };
        let x = &z[usize::from(joint)..];
        let c0 = ln_c0.exp();
        let mut c = Vec::with_capacity(self.n_coeffs());
        c.push(c0);
        c.extend(self.basis.mean.iter().map(|mu| mu * c0));
        for (xk, axis) in x.iter().zip(&self.basis.axes) {
            let w = xk * c0;
            for (ci, q) in c[1..].iter_mut().zip(axis) {
                *ci += w * q;
            }
        }
        Ok(c)
    }

    /// Samples grains `start .. start + n` of the run seeded with `seed`: coefficient rows of
    /// length `(lmax+1)²` in the model's conventions, every one valid (module doc: a draw with
    /// `r ≤ 1e-3 c_0/√(4π)` somewhere on the check grid is redrawn from the grain's own stream
    /// and counted). With a `gradation`, grain `i`'s equivalent-sphere diameter is the
    /// gradation's number quantile of a uniform draw, exactly (the series is scaled to it).
    /// Grain `i` depends only on `(seed, i)`.
    ///
    /// # Errors
    /// [`Error::Empty`] for `n = 0`; [`Error::Param`] for a gradation outside the model's
    /// sizes; [`Error::Numeric`] when a grain needs more than [`MAX_ATTEMPTS`] draws.
    ///
    /// # Performance
    /// Per grain the log-radius map of ftkde (`O(nlat·nlon log nlon + nlat·lmax²)` on its fast
    /// grid) and the validity test [`LogRadius::is_valid`] (`O(d)` when its whole-sphere bound
    /// decides, at most half a synthesis of describe's grid); with a gradation also
    /// [`LogRadius::check`] for the volume. Parallel over grains, one work buffer per thread.
    pub fn sample_checked(&self, start: usize, n: usize, seed: u64, gradation: Option<&Gradation>) -> Result<Sampled> {
        self.sampler()?.sample_checked(start, n, seed, gradation)
    }

    /// The plans [`Model::sample_checked`] builds (the log-radius map and validity tables of
    /// the model's degree, the cluster weights), made once for many calls.
    ///
    /// # Errors
    /// As [`LogRadius::new`].
    pub fn sampler(&self) -> Result<Sampler<'_>> {
        let plan = LogRadius::new(self.conventions.lmax)?;
        let total: f64 = self.clusters.iter().map(|c| c.weight).sum();
        let mut cum = Vec::with_capacity(self.clusters.len());
        let mut acc = 0.0;
        for c in &self.clusters {
            acc += c.weight / total;
            cum.push(acc);
        }
        Ok(Sampler { model: self, plan, cum })
    }

    /// [`Model::sample_checked`] without a gradation, returning the rows only.
    ///
    /// # Errors
    /// As [`Model::sample_checked`].
    pub fn sample_range(&self, start: usize, n: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
        Ok(self.sample_checked(start, n, seed, None)?.rows)
    }

    /// Samples `n` grains (indices `0..n`) with `seed`; see [`Model::sample_range`].
    ///
    /// # Errors
    /// As [`Model::sample_range`].
    pub fn sample(&self, n: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
        self.sample_range(0, n, seed)
    }
}

/// [`Model::sample_checked`] with its plans made once ([`Model::sampler`]).
#[derive(Debug)]
pub struct Sampler<'a> {
    model: &'a Model,
    plan: LogRadius,
    /// Cumulative cluster weights.
    cum: Vec<f64>,
}

impl Sampler<'_> {
    /// [`Model::sample_checked`] (the same rows).
    ///
    /// # Errors
    /// As [`Model::sample_checked`].
    pub fn sample_checked(&self, start: usize, n: usize, seed: u64, gradation: Option<&Gradation>) -> Result<Sampled> {
        let m = self.model;
        if n == 0 {
            return Err(Error::Empty("number of virtual grains N = 0: nothing to sample".into()));
        }
        if let Some(g) = gradation {
            g.check_within(m.sizes.min, m.sizes.max, "the sizes the model was fitted on")?;
        }
        let plan = &self.plan;
        // a weighted form-texture model deals its parents in proportion to the weights
        // (generate::parents); one cluster, no gradation (whose size picks the parent)
        let dealt = match (&m.clusters[..], gradation) {
            ([cl], None) => match &cl.shape {
                ShapeModel::FormTexture(f) => f.weighted_cumulative().map(|cum| super::parents::DealtParents::new(cum, start, n, seed)),
                _ => None,
            },
            _ => None,
        };
        let out: Vec<Result<(Vec<f64>, usize)>> = (start..start + n)
            .into_par_iter()
            .map_init(ValidityScratch::default, |scratch, i| {
                let mut rng = sample_rng(seed, i as u64);
                let size = gradation.map(|g| g.number_quantile(rng.gen::<f64>()));
                for attempt in 0..MAX_ATTEMPTS {
                    let u: f64 = rng.gen();
                    let ci = self.cum.iter().position(|&c| u < c).unwrap_or(m.clusters.len() - 1);
                    let mut c = m.draw(&m.clusters[ci], &mut rng, plan, size, dealt.as_ref().map(|d| d.parent(i)))?;
                    if let Some(k) = c.iter().position(|v| !v.is_finite()) {
                        // a model of absurd values, not an unlucky draw: no redrawing helps
                        return Err(Error::Numeric(format!("virtual grain {i}: the model gives coefficient c{k} = {}: not written", c[k])));
                    }
                    // the cheap exact test first; the volume (check grid) only for a gradation
                    if !plan.is_valid(&c, scratch)? {
                        continue;
                    }
                    let Some(d) = size else { return Ok((c, attempt)) };
                    let (ok, vol) = plan.check(&c)?;
                    if ok && vol > 0.0 {
                        let k = d / (6.0 * vol / std::f64::consts::PI).cbrt();
                        c.iter_mut().for_each(|v| *v *= k);
                        return Ok((c, attempt));
                    }
                }
                Err(Error::Numeric(format!(
                    "virtual grain {i}: {MAX_ATTEMPTS} draws in a row had r ≤ 0 somewhere; the model does not describe star-shaped grains"
                )))
            })
            .collect();
        let mut rows = Vec::with_capacity(n);
        let mut rejected = 0;
        for r in out {
            let (c, k) = r?;
            rows.push(c);
            rejected += k;
        }
        Ok(Sampled { rows, rejected })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::FrameKind;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    /// Ellipsoid-like coefficient sets at lmax 2: c0 ~ U(2, 4), two shape modes.
    fn population(n: usize, seed: u64) -> DMatrix<f64> {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        let mut c = DMatrix::zeros(n, 9);
        for j in 0..n {
            let c0: f64 = r.gen_range(2.0..4.0);
            let a: f64 = r.sample(StandardNormal);
            let b: f64 = r.sample(StandardNormal);
            c[(j, 0)] = c0;
            c[(j, 6)] = c0 * (0.1 + 0.03 * a);
            c[(j, 8)] = c0 * (0.05 + 0.01 * b);
            c[(j, 4)] = c0 * 0.001 * a * b;
        }
        c
    }

    #[test]
    fn gaussian_model_recovers_component_variances_and_size_range() {
        let c = population(2000, 1);
        let conv = Conventions::new(2, FrameKind::Principal); // abstract sets: no rotation
        let opts = FitOptions { kind: ModelKind::Gaussian, components: Components::Count(2), ..Default::default() };
        let model = Model::fit(&c, &conv, &opts, None).unwrap();
        let v = model.sample(20_000, 5).unwrap();
        // relative perturbation c6/c0 has mean 0.1, sd 0.03
        let rel: Vec<f64> = v.iter().map(|g| g[6] / g[0]).collect();
        let (mu, sd) = crate::generate::mean_std(rel.iter().copied());
        assert!((mu - 0.1).abs() < 2e-3 && (sd / 0.03 - 1.0).abs() < 0.05, "{mu} {sd}");
        // size from the 1-D KDE of ln c0: within the kernel's reach of [2, 4]
        assert!(v.iter().all(|g| g[0] > 1.6 && g[0] < 4.6));
    }

    #[test]
    fn json_round_trip_and_sampling_are_exact() {
        let c = population(200, 2);
        let conv = Conventions::new(2, FrameKind::Principal); // abstract sets: no rotation
        for kind in [ModelKind::Gaussian, ModelKind::Nataf, ModelKind::Kde, ModelKind::Mkde] {
            for size in [SizeMode::Independent, SizeMode::Joint] {
                let opts = FitOptions { kind, components: Components::Count(3), size, folds: 4, seed: 3 };
                let model = Model::fit(&c, &conv, &opts, None).unwrap();
                let back = Model::from_json(&model.to_json().unwrap(), "test").unwrap();
                assert_eq!(back, model, "{kind:?} {size:?}");
                let a = model.sample(300, 9).unwrap();
                let b = back.sample_range(100, 200, 9).unwrap();
                assert_eq!(&a[100..], &b[..], "chunked sampling differs for {kind:?}");
            }
        }
    }

    #[test]
    fn ftkde_round_trips_and_draws_only_valid_grains() {
        let c = population(120, 6);
        let conv = Conventions::new(2, FrameKind::Principal);
        let model = Model::fit(&c, &conv, &FitOptions::default(), None).unwrap();
        assert_eq!(model.kind, ModelKind::Ftkde);
        assert_eq!(model.size_mode, SizeMode::Joint);
        let back = Model::from_json(&model.to_json().unwrap(), "test").unwrap();
        assert_eq!(back, model);
        let a = model.sample(200, 4).unwrap();
        assert_eq!(&a[50..], &back.sample_range(50, 150, 4).unwrap()[..]);
        let plan = LogRadius::new(2).unwrap();
        assert!(a.iter().all(|g| plan.check(g).unwrap().0));
        // explicit components do not apply to ftkde
        let o = FitOptions { components: Components::Count(3), ..Default::default() };
        assert!(matches!(Model::fit(&c, &conv, &o, None), Err(Error::Param(_))));
    }

    #[test]
    fn invalid_draws_are_redrawn_and_counted() {
        // a Gaussian far wider than its star-shaped data: many draws have r < 0 somewhere
        let mut c = population(300, 8);
        for j in 0..300 {
            let c0 = c[(j, 0)];
            c[(j, 6)] = c0 * if j % 2 == 0 { 0.55 } else { -0.55 };
        }
        let conv = Conventions::new(2, FrameKind::Principal);
        let opts = FitOptions { kind: ModelKind::Gaussian, components: Components::Count(3), ..Default::default() };
        let model = Model::fit(&c, &conv, &opts, None).unwrap();
        let s = model.sample_checked(0, 2000, 1, None).unwrap();
        let plan = LogRadius::new(2).unwrap();
        assert!(s.rows.iter().all(|g| plan.check(g).unwrap().0), "an invalid grain left the sampler");
        assert!(s.rejected > 100, "expected many refused draws, got {}", s.rejected);
        // the same rows on any chunking
        assert_eq!(model.sample_range(1500, 500, 1).unwrap(), s.rows[1500..].to_vec());
    }

    #[test]
    fn gradations_set_each_grain_size_exactly() {
        let c = population(200, 9);
        let conv = Conventions::new(2, FrameKind::Principal);
        for kind in [ModelKind::Ftkde, ModelKind::Kde] {
            let opts = FitOptions { kind, ..Default::default() };
            let model = Model::fit(&c, &conv, &opts, None).unwrap();
            let (lo, hi) = (model.sizes.min, model.sizes.max);
            let g =
                Gradation::from_passing(&[lo * 1.01, (lo * hi).sqrt(), hi * 0.99], &[0.0, 0.5, 1.0], crate::psd::Basis::Number).unwrap();
            let s = model.sample_checked(0, 3000, 2, Some(&g)).unwrap();
            let plan = LogRadius::new(2).unwrap();
            let d = diameters(&s.rows, &plan).unwrap();
            for (i, di) in d.iter().enumerate().take(50) {
                let u = {
                    let mut r = sample_rng(2, i as u64);
                    r.gen::<f64>()
                };
                assert!((di / g.number_quantile(u) - 1.0).abs() < 1e-12, "{kind:?} grain {i}: {di}");
            }
            let below = d.iter().filter(|&&x| x < (lo * hi).sqrt()).count() as f64 / 3000.0;
            assert!((below - 0.5).abs() < 0.03, "{kind:?}: {below}");
            let wide = Gradation::from_passing(&[lo * 0.5, hi], &[0.0, 1.0], crate::psd::Basis::Mass).unwrap();
            let e = model.sample_checked(0, 10, 2, Some(&wide)).unwrap_err();
            assert!(e.to_string().contains("outside the sizes the model was fitted on"), "{e}");
        }
    }

    #[test]
    fn older_model_files_are_refused_with_a_refit_message() {
        let c = population(50, 3);
        let conv = Conventions::new(2, FrameKind::Principal);
        let model = Model::fit(&c, &conv, &FitOptions { kind: ModelKind::Gaussian, ..Default::default() }, None).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&model.to_json().unwrap()).unwrap();
        v["format_version"] = serde_json::json!(1);
        let e = Model::from_json(&v.to_string(), "old.json").unwrap_err();
        assert!(matches!(&e, Error::Mismatch(s) if s.contains("old.json") && s.contains("older") && s.contains("refit")), "{e}");
    }

    #[test]
    fn newer_format_and_bad_input_are_refused() {
        let c = population(50, 3);
        let conv = Conventions::new(2, FrameKind::Principal); // abstract sets: no rotation
        let model = Model::fit(&c, &conv, &FitOptions { kind: ModelKind::Gaussian, ..Default::default() }, None).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&model.to_json().unwrap()).unwrap();
        v["format_version"] = serde_json::json!(FORMAT_VERSION + 1);
        let e = Model::from_json(&v.to_string(), "m.json").unwrap_err();
        assert!(matches!(&e, Error::Mismatch(s) if s.contains("newer")), "{e}");
        assert!(matches!(model.sample(0, 1), Err(Error::Empty(_))));
        let one = c.rows(0, 1).into_owned();
        assert!(matches!(Model::fit(&one, &conv, &FitOptions::default(), None), Err(Error::Empty(_))));
        let mut nan = c.clone();
        nan[(7, 4)] = f64::NAN;
        assert!(matches!(Model::fit(&nan, &conv, &FitOptions::default(), None), Err(Error::Numeric(_))));
        let wrong = Conventions::new(3, FrameKind::Input);
        assert!(matches!(Model::fit(&c, &wrong, &FitOptions::default(), None), Err(Error::Mismatch(_))));
    }

    #[test]
    fn clusters_are_weighted_by_size() {
        // two clusters 3:1 with distinct c6/c0 means; the sample keeps the 3:1 split
        let mut c = population(400, 4);
        let labels: Vec<usize> = (0..400).map(|j| usize::from(j % 4 == 0)).collect();
        for j in 0..400 {
            if labels[j] == 1 {
                let c0 = c[(j, 0)];
                c[(j, 6)] = -0.2 * c0 + 0.1 * c[(j, 6)];
            }
        }
        let conv = Conventions::new(2, FrameKind::Principal); // abstract sets: no rotation
        let opts = FitOptions { kind: ModelKind::Kde, components: Components::Count(2), ..Default::default() };
        let model = Model::fit(&c, &conv, &opts, Some(&labels)).unwrap();
        assert_eq!(model.clusters.len(), 2);
        assert!((model.clusters[1].weight - 0.25).abs() < 1e-12);
        let v = model.sample(8000, 1).unwrap();
        let neg = v.iter().filter(|g| g[6] / g[0] < -0.05).count() as f64 / 8000.0;
        assert!((neg - 0.25).abs() < 0.02, "{neg}");
    }
}
