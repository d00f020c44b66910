//! Cluster labels for per-cluster models (`shgrain model fit --clusters auto|N`,
//! `shg_model_options_set_clusters`): a Gaussian mixture on the model's own first `m` PCA
//! scores, so that the clusters and the model see the same coordinates.

use super::model::{prepare, Components, FitOptions, Model};
use crate::error::{Error, Result};
use crate::sh::Conventions;
use nalgebra::DMatrix;

/// How a population is split into clusters before the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clusters {
    /// One model for all grains.
    None,
    /// A Gaussian mixture with Nc = 1..8 chosen by the silhouette (`stats::selection`).
    Auto,
    /// A Gaussian mixture with this many components (n_init 10).
    Count(usize),
}

/// The cluster of each grain (rows of `c`, raw coefficients), or `None` for
/// [`Clusters::None`]; `seed` seeds the mixture's initialisations.
///
/// # Errors
/// [`Error::Param`] for `Count(0)`; as PCA, [`crate::stats::selection::select_clusters`] and
/// [`crate::stats::gmm::gmm`].
pub fn cluster_labels(c: &DMatrix<f64>, components: Components, clusters: Clusters, seed: u64) -> Result<Option<Vec<usize>>> {
    let nc = match clusters {
        Clusters::None => return Ok(None),
        Clusters::Auto => None,
        Clusters::Count(0) => return Err(Error::Param("--clusters 0: expected none, auto, N ≥ 1 or FILE:COLUMN".into())),
        Clusters::Count(k) => Some(k),
    };
    let p = prepare(c)?;
    let m = match components {
        Components::Variance(f) => p.pca.components_for_variance(f)?,
        Components::Count(m) => m.clamp(1, p.pca.dim()),
    };
    let z = p.pca.project(&p.rel, m)?;
    let labels = match nc {
        None => {
            let o = crate::stats::selection::SelectionOptions { seed, ..Default::default() };
            crate::stats::selection::select_clusters(&z, &o)?.gmm_labels
        }
        Some(k) => {
            let o = crate::stats::gmm::GmmOptions { seed, ..Default::default() };
            crate::stats::gmm::gmm(&z, k, &o)?.predict(&z)?
        }
    };
    Ok(Some(labels))
}

/// Fits a model as `shgrain model fit` does: cluster labels from `given` (one per row of `c`,
/// e.g. read from `analyze`'s clusters.csv) or else from [`cluster_labels`] with `clusters`
/// (seeded with `opts.seed`), then [`Model::fit`]. `shgrain validate` fits its training part
/// through this same function.
///
/// # Errors
/// [`Error::Mismatch`] when `given` does not have one label per row; as [`cluster_labels`] and
/// [`Model::fit`].
pub fn fit_model(
    c: &DMatrix<f64>,
    conventions: &Conventions,
    opts: &FitOptions,
    clusters: Clusters,
    given: Option<&[usize]>,
) -> Result<Model> {
    let labels = match given {
        Some(g) if g.len() != c.nrows() => {
            return Err(Error::Mismatch(format!("{} cluster labels for {} grains", g.len(), c.nrows())));
        }
        Some(g) => Some(g.to_vec()),
        None => cluster_labels(c, opts.components, clusters, opts.seed)?,
    };
    Model::fit(c, conventions, opts, labels.as_deref())
}
