//! The `analyze` pipeline on one population (thesis 4.1–4.4, 5.1–5.2), in memory:
//! normalisation (eq. 4.9) → PCA of the relative perturbations (CV eq. 4.26, m at 95 % and
//! 99 %, reconstruction loss eq. 4.20) → clustering of the first m components for
//! Nc = 1..8 ([`super::selection`]) → hypothesis tests: normality of every normalised
//! coefficient (K², Shapiro–Wilk, Bonferroni counts), and Spearman and the MI test between
//! the size ĉ0 and each ĉi on the whole data and on each mixture cluster (Table 5.3).

use super::hypothesis::{bonferroni_rejections, dagostino_k2, mi_independence_test, shapiro_wilk, spearman, TestResult};
use super::normalize::{normalize, split_size};
use super::pca::Pca;
use super::selection::{select_clusters, Selection, SelectionOptions};
use crate::error::{Error, Result};
use nalgebra::DMatrix;
use std::time::Instant;

/// How many components to cluster on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Components {
    /// The smallest m with CV(m) ≥ this fraction.
    Variance(f64),
    /// Exactly m.
    Count(usize),
}

/// Options of [`analyze`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// Components used for clustering (the thesis: 95 % for clustering).
    pub components: Components,
    /// Cluster selection.
    pub selection: SelectionOptions,
    /// k of the KSG estimator (scikit-learn's default 3).
    pub mi_k: usize,
    /// Resamples B of the MI test (the thesis: 100); 0 skips the MI test.
    pub mi_resamples: usize,
    /// Relative perturbations ĉ1..ĉK tested against the size (the thesis: 100); capped at d − 1.
    pub independence_coeffs: usize,
    /// Significance α (the thesis: 0.05).
    pub alpha: f64,
    /// Seed (clustering and MI permutations).
    pub seed: u64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            components: Components::Variance(0.95),
            selection: SelectionOptions::default(),
            mi_k: 3,
            mi_resamples: 100,
            independence_coeffs: 100,
            alpha: 0.05,
            seed: 0,
        }
    }
}

/// One hypothesis-test row.
#[derive(Debug, Clone, PartialEq)]
pub struct TestRow {
    /// `dagostino`, `shapiro`, `spearman` or `mi`.
    pub test: &'static str,
    /// `all` or `gmm<k>` (a mixture cluster).
    pub subset: String,
    /// Index i of the normalised coefficient ĉi.
    pub coefficient: usize,
    /// Statistic and p-value; None where the test is undefined (constant coefficient, too
    /// few grains).
    pub result: Option<TestResult>,
}

/// Everything `analyze` computes.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Grains.
    pub n_grains: usize,
    /// PCA of the relative perturbations.
    pub pca: Pca,
    /// m at 95 % and 99 % cumulative variance.
    pub m95: usize,
    /// See `m95`.
    pub m99: usize,
    /// Components used for clustering.
    pub m: usize,
    /// Reconstruction loss (eq. 4.20) at m.
    pub reconstruction_loss: f64,
    /// Cluster selection on the first m components.
    pub selection: Selection,
    /// Hypothesis tests.
    pub tests: Vec<TestRow>,
    /// Seconds per stage (`pca`, `clustering`, `normality`, `independence`).
    pub seconds: Vec<(&'static str, f64)>,
}

impl Analysis {
    /// Rows of `test` on `subset` whose p-value is below `alpha` (Table 5.3's count).
    pub fn rejections(&self, test: &str, subset: &str, alpha: f64) -> usize {
        self.tests.iter().filter(|r| r.test == test && r.subset == subset).filter(|r| r.result.is_some_and(|t| t.p_value < alpha)).count()
    }

    /// Bonferroni count of `test` on the whole data (thesis 5.2.3).
    pub fn bonferroni(&self, test: &str, alpha: f64) -> usize {
        let p: Vec<f64> =
            self.tests.iter().filter(|r| r.test == test && r.subset == "all").filter_map(|r| r.result.map(|t| t.p_value)).collect();
        bonferroni_rejections(&p, alpha)
    }
}

fn column(x: &DMatrix<f64>, i: usize, rows: &[usize]) -> Vec<f64> {
    rows.iter().map(|&j| x[(j, i)]).collect()
}

fn is_constant(v: &[f64]) -> bool {
    // a column whose spread is at rounding level carries no information (e.g. odd
    // coefficients of symmetric shapes)
    let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let scale = v.iter().map(|x| x.abs()).fold(0.0, f64::max).max(1e-300);
    hi - lo <= 1e-12 * scale.max(1e-3)
}

/// Runs the pipeline on `coeffs` (rows = grains, `(lmax+1)²` columns).
///
/// # Errors
/// [`Error::Empty`] for fewer than 2 grains or a single coefficient; the errors of
/// [`normalize`] (NaN, c0 ≤ 0); [`Error::Param`] for a bad variance fraction or m.
pub fn analyze(coeffs: &DMatrix<f64>, o: &AnalysisOptions) -> Result<Analysis> {
    let n = coeffs.nrows();
    if n < 2 {
        return Err(Error::Empty(format!("analyze needs at least 2 grains, got {n}")));
    }
    if coeffs.ncols() < 2 {
        return Err(Error::Empty("analyze needs coefficients beyond c0 (lmax ≥ 1)".into()));
    }
    let mut seconds = Vec::new();
    let t0 = Instant::now();
    let norm = normalize(coeffs)?;
    let (size, rel) = split_size(&norm);
    let pca = Pca::fit(&rel)?;
    let m95 = pca.components_for_variance(0.95)?;
    let m99 = pca.components_for_variance(0.99)?;
    let m = match o.components {
        Components::Variance(f) => pca.components_for_variance(f)?,
        Components::Count(m) => {
            if m == 0 || m > pca.dim() {
                return Err(Error::Param(format!("--components {m} must be in 1..={}", pca.dim())));
            }
            m
        }
    };
    let z = pca.project(&rel, m)?;
    let reconstruction_loss = pca.reconstruction_loss(&rel, m)?;
    seconds.push(("pca", t0.elapsed().as_secs_f64()));

    let t0 = Instant::now();
    let selection = select_clusters(&z, &SelectionOptions { seed: o.seed, ..o.selection })?;
    seconds.push(("clustering", t0.elapsed().as_secs_f64()));

    let t0 = Instant::now();
    let all: Vec<usize> = (0..n).collect();
    let mut tests = Vec::new();
    for i in 0..norm.ncols() {
        let v = column(&norm, i, &all);
        let constant = is_constant(&v);
        tests.push(TestRow {
            test: "dagostino",
            subset: "all".into(),
            coefficient: i,
            result: if constant { None } else { dagostino_k2(&v).ok() },
        });
        tests.push(TestRow {
            test: "shapiro",
            subset: "all".into(),
            coefficient: i,
            result: if constant { None } else { shapiro_wilk(&v).ok() },
        });
    }
    seconds.push(("normality", t0.elapsed().as_secs_f64()));

    let t0 = Instant::now();
    let mut subsets = vec![("all".to_string(), all)];
    for c in 0..selection.gmm_nc {
        let rows: Vec<usize> = (0..n).filter(|&j| selection.gmm_labels[j] == c).collect();
        if selection.gmm_nc > 1 {
            subsets.push((format!("gmm{c}"), rows));
        }
    }
    let kmax = o.independence_coeffs.min(norm.ncols() - 1);
    for (name, rows) in &subsets {
        let s: Vec<f64> = rows.iter().map(|&j| size[j]).collect();
        for i in 1..=kmax {
            let v = column(&norm, i, rows);
            let ok = !is_constant(&v) && !is_constant(&s);
            tests.push(TestRow {
                test: "spearman",
                subset: name.clone(),
                coefficient: i,
                result: if ok { spearman(&s, &v).ok() } else { None },
            });
            if o.mi_resamples > 0 {
                let seed = o.seed ^ ((i as u64) << 20) ^ (name.len() as u64) ^ rows.len() as u64;
                let r = if ok { mi_independence_test(&s, &v, o.mi_k, o.mi_resamples, seed).ok() } else { None };
                tests.push(TestRow { test: "mi", subset: name.clone(), coefficient: i, result: r });
            }
        }
    }
    seconds.push(("independence", t0.elapsed().as_secs_f64()));
    Ok(Analysis { n_grains: n, pca, m95, m99, m, reconstruction_loss, selection, tests, seconds })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::manufacture::{manufacture, Family};

    #[test]
    fn pipeline_on_two_families() {
        let p = manufacture(&[Family::Prolate, Family::Oblate], 30, 4, 8, 2.0).unwrap();
        let o = AnalysisOptions {
            mi_resamples: 9,
            independence_coeffs: 5,
            selection: SelectionOptions { nc_max: 3, ..SelectionOptions::default() },
            ..AnalysisOptions::default()
        };
        let a = analyze(&p.coeffs, &o).unwrap();
        let cv = a.pca.cumulative_variance();
        // m is the first q with CV(q) ≥ 0.95, and the loss is the discarded variance (thesis A.2)
        assert!(cv[a.m - 1] >= 0.95 && (a.m == 1 || cv[a.m - 2] < 0.95));
        assert!((a.reconstruction_loss - (1.0 - cv[a.m - 1]) * a.pca.total_variance()).abs() < 1e-12 * a.pca.total_variance());
        assert!(a.m95 <= a.m99);
        assert_eq!(a.selection.gmm_nc, 2);
        // one normality row pair per coefficient; Spearman and MI rows for ĉ1..ĉ5 on all + 2 clusters
        let d = crate::sh::n_coeffs(8);
        assert_eq!(a.tests.iter().filter(|r| r.test == "shapiro").count(), d);
        assert_eq!(a.tests.iter().filter(|r| r.test == "mi").count(), 5 * 3);
        assert_eq!(a.tests.iter().filter(|r| r.test == "spearman" && r.subset == "gmm1").count(), 5);
        assert!(analyze(&p.coeffs.rows(0, 1).into_owned(), &o).is_err());
    }
}
