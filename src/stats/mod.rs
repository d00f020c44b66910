//! Population statistics of SH coefficient sets (thesis chapter 4 and 5).
//!
//! Data are `nalgebra::DMatrix<f64>` with **one row per grain** and one column per
//! coefficient `c_i`, `i = l² + l + m` (the crate's index convention).
//! * [`normalize`]: size / relative perturbations, `ĉ0 = c0`, `ĉi = ci / c0` (eq. 4.9), and back.
//! * [`pca`]: principal component analysis of the relative perturbations: mean, axes,
//!   variances, cumulative variance CV(q) (eq. 4.26), m at a variance fraction, projection,
//!   back-projection and the reconstruction loss (eq. 4.20).
//! * [`kmeans`], [`gmm`], [`silhouette`]: K-Means (eq. 4.32, average inertia eq. 4.37),
//!   Gaussian mixtures (EM, BIC eq. 4.38), silhouettes (eqs. 4.34–4.36) and the adjusted Rand index.
//! * [`selection`]: Nc = 1..8 for both methods, chosen by the silhouette.
//! * [`hypothesis`]: normality (K², Shapiro–Wilk), Spearman, mutual-information tests.
//! * [`analysis`]: the whole `analyze` pipeline on one coefficient matrix.
//! * [`manufacture`]: the thesis's manufactured families (Tables 4.1, 4.2).
//!
//! Nothing here reads or writes files.

pub mod analysis;
pub mod gmm;
pub mod hypothesis;
pub mod kmeans;
pub mod manufacture;
pub mod normalize;
pub mod pca;
pub mod selection;
pub mod silhouette;
