//! `shgrain model fit`: fit a generative model to a coefficient table and write it as JSON.

use super::common::{Finished, Outcome};
use crate::generate::labels::{fit_model, Clusters};
use crate::generate::model::{Components, FitOptions, Model, ModelKind, SizeMode};
use crate::io::coeffs::read_coeff_inputs;
use crate::{Error, Result};
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// Arguments of `shgrain model`.
#[derive(Args, Debug)]
pub struct ModelArgs {
    #[command(subcommand)]
    cmd: ModelCmd,
}

#[derive(Subcommand, Debug)]
enum ModelCmd {
    /// Fit a model (ftkde — the default —, gaussian, nataf, kde, mkde) to coefficients; write model.json.
    Fit(FitArgs),
}

/// Arguments of `shgrain model fit`.
#[derive(Args, Debug)]
pub struct FitArgs {
    /// Coefficient CSV (with its `.json` sidecar) or `.anm` files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Density: ftkde (form–texture KDE of the log-radius, the default: docs/gen.md), or the
    /// thesis's densities of the principal components: gaussian, nataf, kde, mkde.
    #[arg(long, default_value = "ftkde", value_parser = model_parser())]
    pub model: ModelKind,
    /// Keep the smallest m with cumulative variance ≥ this fraction (eq. 4.26).
    #[arg(long, conflicts_with = "components")]
    pub variance: Option<f64>,
    /// Keep exactly m principal components.
    #[arg(long)]
    pub components: Option<usize>,
    /// Clusters: `none`; `auto` (Gaussian mixture, Nc = 1..8 chosen by the silhouette, on the
    /// model's m components); `N` (a Gaussian mixture with N components, n_init 10); or
    /// `FILE:COLUMN` (labels per grain name, e.g. `analyze`'s clusters.csv:gmm).
    #[arg(long, default_value = "none")]
    pub clusters: String,
    /// Size ĉ0 independent of shape (H0, eq. 4.41) or modelled jointly (gaussian, nataf, kde,
    /// mkde; default independent). ftkde always models size jointly.
    #[arg(long, value_enum)]
    pub size: Option<SizeArg>,
    /// Folds of the cross-validation (KDE, M-KDE).
    #[arg(long, default_value_t = 4)]
    pub folds: usize,
    /// Seed of the fit's random steps.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output model file.
    #[arg(short, long)]
    pub output: PathBuf,
}

fn labels_from(spec: &str, names: &[String]) -> Result<Option<Vec<usize>>> {
    if spec == "none" {
        return Ok(None);
    }
    let (file, col) = spec.rsplit_once(':').ok_or_else(|| {
        Error::Param(format!("--clusters {spec:?}: expected none, auto, N or FILE:COLUMN (a CSV with a name column and a label column)"))
    })?;
    let path = PathBuf::from(file);
    let mut rdr = csv::Reader::from_path(&path).map_err(|e| Error::Io(format!("{}: {e}", path.display())))?;
    let hdr = rdr.headers().map_err(|e| Error::Parse(format!("{}: {e}", path.display())))?.clone();
    let ni = hdr.iter().position(|h| h == "name").ok_or_else(|| Error::Parse(format!("{}: no `name` column", path.display())))?;
    let ci = hdr.iter().position(|h| h == col).ok_or_else(|| Error::Parse(format!("{}: no `{col}` column", path.display())))?;
    let mut map = std::collections::HashMap::new();
    for (ln, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| Error::Parse(format!("{}: {e}", path.display())))?;
        let lab: usize = rec[ci].trim().parse().map_err(|_| {
            Error::Parse(format!("{}: line {}: label {:?} is not a non-negative integer", path.display(), ln + 2, &rec[ci]))
        })?;
        map.insert(rec[ni].to_string(), lab);
    }
    names
        .iter()
        .map(|n| map.get(n).copied().ok_or_else(|| Error::Mismatch(format!("{}: no cluster label for grain {n:?}", path.display()))))
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// `--model`: the names of [`ModelKind`] (ftkde, gaussian, nataf, kde, mkde); clap refuses
/// any other word (exit 2) and lists these in `--help`.
pub(crate) fn model_parser() -> impl clap::builder::TypedValueParser<Value = ModelKind> {
    super::common::choice(ModelKind::ALL.map(ModelKind::name), ModelKind::parse)
}

/// `--size`: whether the size ĉ0 is modelled apart from the shape or with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SizeArg {
    /// Size independent of shape (H0, eq. 4.41).
    Independent,
    /// Size modelled jointly with shape.
    Joint,
}

/// The library options of the `model fit` flags (shared with `shgrain validate`).
///
/// # Errors
/// [`Error::Param`] for `--size independent` with the ftkde model.
pub fn fit_options(
    kind: ModelKind,
    variance: Option<f64>,
    components: Option<usize>,
    size: Option<SizeArg>,
    folds: usize,
    seed: u64,
) -> Result<FitOptions> {
    let size = match (size, kind) {
        (None, _) | (Some(SizeArg::Independent), ModelKind::Gaussian | ModelKind::Nataf | ModelKind::Kde | ModelKind::Mkde) => {
            SizeMode::Independent
        }
        (Some(SizeArg::Joint), _) => SizeMode::Joint,
        (Some(SizeArg::Independent), ModelKind::Ftkde) => {
            return Err(Error::Param("--size independent: the ftkde model always models size jointly with shape".into()))
        }
    };
    let components = match (variance, components) {
        (_, Some(m)) => Components::Count(m),
        (Some(f), None) => Components::Variance(f),
        (None, None) => Components::Variance(0.99),
    };
    Ok(FitOptions { kind, components, size, folds, seed })
}

/// The `--clusters` flag: how to cluster, and labels per grain name for `FILE:COLUMN`
/// (shared with `shgrain validate`).
///
/// # Errors
/// As reading the labels file.
pub fn cluster_spec(spec: &str, names: &[String]) -> Result<(Clusters, Option<Vec<usize>>)> {
    match spec {
        "auto" => Ok((Clusters::Auto, None)),
        s if s.parse::<usize>().is_ok() => Ok((Clusters::Count(s.parse().unwrap_or(0)), None)),
        s => Ok((Clusters::None, labels_from(s, names)?)),
    }
}

fn go(a: &FitArgs) -> Result<Model> {
    let opts = fit_options(a.model, a.variance, a.components, a.size, a.folds, a.seed)?;
    let t = read_coeff_inputs(&a.inputs)?;
    let (clusters, given) = cluster_spec(&a.clusters, &t.names)?;
    let c = super::common::population_matrix(&t, &a.inputs)?;
    let model = fit_model(&c, &t.conventions, &opts, clusters, given.as_deref())?;
    crate::io::model::write_model(&a.output, &model)?;
    Ok(model)
}

/// Runs `shgrain model`; returns the exit code.
pub fn run(a: ModelArgs) -> Outcome {
    match a.cmd {
        ModelCmd::Fit(f) => {
            let m = go(&f)?;
            if m.n_excluded > 0 {
                eprintln!("shgrain model fit: {} grain(s) left out: their series has r ≤ 0 somewhere (not star-shaped)", m.n_excluded);
            }
            let screened = m.screened_parents();
            if screened > 0 {
                eprintln!(
                    "shgrain model fit: {screened} grain(s) kept out of the parents: their kernels gave invalid grains (r ≤ 0 somewhere) in more than {} % of the screening draws",
                    100.0 * crate::generate::texture::SCREEN_MAX_INVALID
                );
            }
            for r in m.raking() {
                eprintln!(
                    "shgrain model fit: parents weighted (raked) so that the draws' volume, EI, FI, sphericity, convexity and roundness match the training grains' (unweighted draws differed by KS {:.3}, critical value {:.3}); effective parents {:.0}",
                    r.ks, r.critical, r.effective_parents
                );
            }
            eprintln!(
                "shgrain model fit: {} model of {} grains, m = {} (CV {:.4}), {} cluster(s) -> {}",
                m.kind.name(),
                m.n_grains,
                m.components(),
                m.basis.cumulative_variance,
                m.clusters.len(),
                f.output.display()
            );
            Ok(Finished::AllOk)
        }
    }
}
