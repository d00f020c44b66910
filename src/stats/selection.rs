//! Choice of the number of clusters Nc (thesis 4.3.1–4.3.2, 5.1.2): K-Means and the Gaussian
//! mixture for Nc = 1..=nc_max, each scored by its silhouette (Euclidean for K-Means, the
//! volume-free metric A* for the mixture), the average inertia (K-Means, eq. 4.37) and the
//! BIC (mixture, eq. 4.38). Each method's Nc is the one of highest mean silhouette (Nc ≥ 2;
//! the silhouette is undefined for one cluster); ties go to the smaller Nc.

use super::gmm::{gmm, Gmm, GmmOptions};
use super::kmeans::{average_inertia, kmeans, KMeansOptions};
use super::silhouette::{silhouette_euclidean, silhouette_volume_free};
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// A clustering method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// K-Means.
    KMeans,
    /// Gaussian mixture.
    Gmm,
}

impl Method {
    /// `kmeans` or `gmm`.
    pub fn name(self) -> &'static str {
        match self {
            Method::KMeans => "kmeans",
            Method::Gmm => "gmm",
        }
    }
}

/// Scores of one method at one Nc.
#[derive(Debug, Clone, PartialEq)]
pub struct SelectionRow {
    /// Method.
    pub method: Method,
    /// Number of clusters.
    pub nc: usize,
    /// Mean silhouette (None for Nc = 1 or when fewer than 2 clusters are non-empty).
    pub silhouette: Option<f64>,
    /// Average inertia (K-Means rows).
    pub inertia: Option<f64>,
    /// BIC (mixture rows).
    pub bic: Option<f64>,
}

/// The outcome of [`select_clusters`].
#[derive(Debug, Clone)]
pub struct Selection {
    /// One row per method and Nc.
    pub rows: Vec<SelectionRow>,
    /// K-Means' chosen Nc.
    pub kmeans_nc: usize,
    /// The mixture's chosen Nc.
    pub gmm_nc: usize,
    /// Each sample's K-Means cluster at `kmeans_nc`.
    pub kmeans_labels: Vec<usize>,
    /// Each sample's mixture cluster at `gmm_nc`.
    pub gmm_labels: Vec<usize>,
    /// The mixture at `gmm_nc`.
    pub gmm: Gmm,
}

/// Options of [`select_clusters`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectionOptions {
    /// Largest Nc tried (the thesis uses 8).
    pub nc_max: usize,
    /// Restarts of each fit (the thesis uses 10).
    pub n_init: usize,
    /// Seed.
    pub seed: u64,
}

impl Default for SelectionOptions {
    fn default() -> Self {
        SelectionOptions { nc_max: 8, n_init: 10, seed: 0 }
    }
}

fn pick(rows: &[SelectionRow], m: Method) -> usize {
    let mut best = (1, f64::NEG_INFINITY);
    for r in rows.iter().filter(|r| r.method == m) {
        if let Some(s) = r.silhouette {
            if s > best.1 {
                best = (r.nc, s);
            }
        }
    }
    best.0
}

/// Runs both methods for Nc = 1..=min(nc_max, N − 1) on `z` (rows = samples, e.g. the first
/// m principal components) and picks each method's Nc.
///
/// # Errors
/// [`Error::Empty`] for fewer than 2 samples; errors of the fits.
pub fn select_clusters(z: &DMatrix<f64>, o: &SelectionOptions) -> Result<Selection> {
    let n = z.nrows();
    if n < 2 {
        return Err(Error::Empty(format!("clustering needs at least 2 grains, got {n}")));
    }
    let top = o.nc_max.max(1).min(n - 1).max(1);
    let mut rows = Vec::new();
    let mut km_fits = Vec::new();
    let mut gm_fits = Vec::new();
    for nc in 1..=top {
        let km = kmeans(z, nc, &KMeansOptions { n_init: o.n_init, seed: o.seed.wrapping_add(nc as u64), ..KMeansOptions::default() })?;
        let sil = if nc > 1 { silhouette_euclidean(z, &km.labels).ok() } else { None };
        rows.push(SelectionRow { method: Method::KMeans, nc, silhouette: sil, inertia: Some(average_inertia(z, &km.labels)?), bic: None });
        km_fits.push(km);
        let g = gmm(z, nc, &GmmOptions { n_init: o.n_init, seed: o.seed.wrapping_add(1000 + nc as u64), ..GmmOptions::default() })?;
        let labels = g.predict(z)?;
        let sil = if nc > 1 { silhouette_volume_free(z, &labels, &g.covariances).ok() } else { None };
        rows.push(SelectionRow { method: Method::Gmm, nc, silhouette: sil, inertia: None, bic: Some(g.bic(z)?) });
        gm_fits.push((g, labels));
    }
    let (kn, gn) = (pick(&rows, Method::KMeans), pick(&rows, Method::Gmm));
    let (g, gl) = gm_fits.swap_remove(gn - 1);
    Ok(Selection { rows, kmeans_nc: kn, gmm_nc: gn, kmeans_labels: km_fits.swap_remove(kn - 1).labels, gmm_labels: gl, gmm: g })
}
