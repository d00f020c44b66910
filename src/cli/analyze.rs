//! `shgrain analyze`: population statistics of a coefficient table (thesis chapters 4–5):
//! `DIR/pca.csv`, `DIR/selection.csv`, `DIR/clusters.csv`, `DIR/tests.csv`,
//! `DIR/summary.json`, SVG plots (`pca.svg`, `selection.svg`, `clusters.svg`) and the mean
//! shape and first PCA modes as STL meshes.

use super::common::{Finished, Outcome};
use crate::io::atomic::write_text;
use crate::stats::analysis::{analyze, Analysis, AnalysisOptions, Components};
use crate::stats::selection::{Method, SelectionOptions};
use crate::Error;
use clap::Args;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `shgrain analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// One coefficient CSV (`name,c0..c{d-1}`, sidecar `<csv>.json`) or several `.anm` files.
    #[arg(required = true, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
    /// Output folder (created).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Cluster on the first m components reaching this cumulative variance.
    #[arg(long, conflicts_with = "components")]
    pub variance: Option<f64>,
    /// Cluster on exactly m components.
    #[arg(long)]
    pub components: Option<usize>,
    /// Seed of clustering and resampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Largest number of clusters tried.
    #[arg(long, default_value_t = 8)]
    pub nc_max: usize,
    /// Restarts of K-Means and of the mixture.
    #[arg(long, default_value_t = 10)]
    pub n_init: usize,
    /// Resamples B of the MI independence test (0 skips it).
    #[arg(long, default_value_t = 100)]
    pub mi_resamples: usize,
    /// Neighbours k of the MI estimator.
    #[arg(long, default_value_t = 3)]
    pub mi_k: usize,
    /// Relative perturbations ĉ1..ĉK tested against the size.
    #[arg(long, default_value_t = 100)]
    pub independence_coeffs: usize,
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:e}"))
}

fn tables(a: &Analysis, names: &[String]) -> Vec<(&'static str, String)> {
    let mut pca = String::from("q,cv,variance\n");
    for (q, (cv, v)) in a.pca.cumulative_variance().iter().zip(a.pca.variances.iter()).enumerate() {
        let _ = writeln!(pca, "{},{cv:e},{v:e}", q + 1);
    }
    let mut sel = String::from("method,nc,silhouette,inertia,bic\n");
    for r in &a.selection.rows {
        let _ = writeln!(sel, "{},{},{},{},{}", r.method.name(), r.nc, opt(r.silhouette), opt(r.inertia), opt(r.bic));
    }
    let mut cl = String::from("name,kmeans,gmm\n");
    for (j, n) in names.iter().enumerate() {
        let _ = writeln!(cl, "{},{},{}", crate::io::csv_text::field(n), a.selection.kmeans_labels[j], a.selection.gmm_labels[j]);
    }
    let mut t = String::from("test,subset,coefficient,statistic,p_value\n");
    for r in &a.tests {
        let (s, p) = r.result.map_or((String::new(), String::new()), |x| (format!("{:e}", x.statistic), format!("{:e}", x.p_value)));
        let _ = writeln!(t, "{},{},c{},{s},{p}", r.test, r.subset, r.coefficient);
    }
    vec![("pca.csv", pca), ("selection.csv", sel), ("clusters.csv", cl), ("tests.csv", t)]
}

fn summary(a: &Analysis, input: &str, lmax: usize) -> String {
    let mut subsets: Vec<String> = vec!["all".into()];
    if a.selection.gmm_nc > 1 {
        subsets.extend((0..a.selection.gmm_nc).map(|c| format!("gmm{c}")));
    }
    let rej: serde_json::Map<String, serde_json::Value> = subsets
        .iter()
        .map(|s| (s.clone(), serde_json::json!({ "spearman": a.rejections("spearman", s, 0.05), "mi": a.rejections("mi", s, 0.05) })))
        .collect();
    let v = serde_json::json!({
        "input": input,
        "n_grains": a.n_grains,
        "lmax": lmax,
        "m95": a.m95,
        "m99": a.m99,
        "m_clustering": a.m,
        "reconstruction_loss": a.reconstruction_loss,
        "total_variance": a.pca.total_variance(),
        "kmeans_nc": a.selection.kmeans_nc,
        "gmm_nc": a.selection.gmm_nc,
        "gmm_weights": a.selection.gmm.weights,
        "normality_bonferroni_rejections": { "dagostino": a.bonferroni("dagostino", 0.05), "shapiro": a.bonferroni("shapiro", 0.05),
            "tests": a.tests.iter().filter(|r| r.test == "shapiro" && r.result.is_some()).count() },
        "independence_rejections_at_0.05": rej,
        "seconds": a.seconds.iter().map(|(k, v)| (k.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

type PlotResult = std::result::Result<(), Box<dyn std::error::Error>>;
/// A panel: title and its (points, colour) lines.
type Panel<'a> = (&'a str, Vec<(Vec<(f64, f64)>, RGBColor)>);
/// A plot file and the function drawing it.
type PlotJob<'a> = (&'a str, Box<dyn Fn(&Path) -> PlotResult + 'a>);

fn plot_pca(a: &Analysis, path: &Path) -> PlotResult {
    let cv = a.pca.cumulative_variance();
    let q = cv.len().min(40);
    let root = SVGBackend::new(path, (640, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let lo = cv[0].clamp(0.0, 0.9);
    let mut ch = ChartBuilder::on(&root)
        .caption("Cumulative variance CV(q)", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(52)
        .build_cartesian_2d(0.5f64..q as f64 + 0.5, lo..1.001f64)?;
    ch.configure_mesh().x_desc("q").y_desc("CV").draw()?;
    ch.draw_series(LineSeries::new((0..q).map(|i| ((i + 1) as f64, cv[i])), &BLUE))?;
    ch.draw_series((0..q).map(|i| Circle::new(((i + 1) as f64, cv[i]), 3, BLUE.filled())))?;
    for (f, c) in [(0.95, &RED), (0.99, &GREEN)] {
        ch.draw_series(LineSeries::new([(0.5, f), (q as f64 + 0.5, f)], c))?;
    }
    root.present()?;
    Ok(())
}

fn plot_selection(a: &Analysis, path: &Path) -> PlotResult {
    let root = SVGBackend::new(path, (960, 360)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    let nmax = a.selection.rows.iter().map(|r| r.nc).max().unwrap_or(1) as f64 + 0.5;
    let series = |m: Method, f: &dyn Fn(&crate::stats::selection::SelectionRow) -> Option<f64>| -> Vec<(f64, f64)> {
        a.selection.rows.iter().filter(|r| r.method == m).filter_map(|r| f(r).map(|v| (r.nc as f64, v))).collect()
    };
    let sets: [Panel; 3] = [
        ("silhouette", vec![(series(Method::KMeans, &|r| r.silhouette), BLUE), (series(Method::Gmm, &|r| r.silhouette), RED)]),
        ("average inertia (K-Means)", vec![(series(Method::KMeans, &|r| r.inertia), BLUE)]),
        ("BIC (mixture)", vec![(series(Method::Gmm, &|r| r.bic), RED)]),
    ];
    for (panel, (title, lines)) in panels.iter().zip(sets.iter()) {
        let ys: Vec<f64> = lines.iter().flat_map(|(l, _)| l.iter().map(|p| p.1)).collect();
        if ys.is_empty() {
            continue;
        }
        let (mut lo, mut hi) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        if hi <= lo {
            hi = lo + 1.0;
        }
        let pad = 0.05 * (hi - lo);
        lo -= pad;
        hi += pad;
        let mut ch = ChartBuilder::on(panel)
            .caption(*title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.5f64..nmax, lo..hi)?;
        ch.configure_mesh().x_desc("Nc").draw()?;
        for (l, c) in lines {
            ch.draw_series(LineSeries::new(l.iter().copied(), c))?;
            ch.draw_series(l.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
        }
    }
    root.present()?;
    Ok(())
}

fn plot_clusters(z: &nalgebra::DMatrix<f64>, labels: &[usize], path: &Path) -> PlotResult {
    if z.ncols() < 2 {
        return Ok(());
    }
    let root = SVGBackend::new(path, (560, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let r = |i: usize| {
        let c = z.column(i);
        let (lo, hi) = (c.min(), c.max());
        let p = 0.05 * (hi - lo).max(1e-12);
        (lo - p)..(hi + p)
    };
    let mut ch = ChartBuilder::on(&root)
        .caption("mixture clusters on x1, x2", ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(r(0), r(1))?;
    ch.configure_mesh().x_desc("x1").y_desc("x2").draw()?;
    ch.draw_series((0..z.nrows()).map(|j| Circle::new((z[(j, 0)], z[(j, 1)]), 2, Palette99::pick(labels[j]).filled())))?;
    root.present()?;
    Ok(())
}

/// The mean shape (thesis eq. 5.1 at the population's mean size) and the first three PCA
/// modes at ±2σ (Figs 5.1–5.2, 5.9) as STL meshes: `mean.stl`, `mode<i>_plus.stl`,
/// `mode<i>_minus.stl`. A mode whose radius turns negative somewhere is skipped with a note.
fn write_shapes(dir: &Path, an: &Analysis, c: &nalgebra::DMatrix<f64>, conv: &crate::sh::Conventions) -> crate::Result<()> {
    let c0 = c.column(0).mean();
    let shape = |rel: nalgebra::DVector<f64>| -> crate::Result<crate::Mesh> {
        let mut v = vec![c0];
        v.extend(rel.iter().map(|x| x * c0));
        crate::reconstruct::reconstruct(&crate::sh::Coeffs::new(v, conv.clone())?, 24)
    };
    crate::io::mesh::write_mesh(&dir.join("mean.stl"), &shape(an.pca.mean.clone())?)?;
    for i in 0..an.pca.dim().min(3) {
        let s = 2.0 * an.pca.variances[i].sqrt();
        for (tag, sign) in [("plus", 1.0), ("minus", -1.0)] {
            let rel = &an.pca.mean + an.pca.components.column(i) * (sign * s);
            match shape(rel) {
                Ok(m) => crate::io::mesh::write_mesh(&dir.join(format!("mode{}_{tag}.stl", i + 1)), &m)?,
                Err(e) => eprintln!("shgrain analyze: mode {} {tag} 2σ not written: {e}", i + 1),
            }
        }
    }
    Ok(())
}

fn go(a: &AnalyzeArgs) -> crate::Result<Analysis> {
    let t = crate::io::coeffs::read_coeff_inputs(&a.inputs)?;
    if !t.sidecar_found {
        eprintln!("shgrain analyze: warning: no conventions sidecar beside the table; assuming this library's conventions");
    }
    let (names, conv) = (t.names.clone(), t.conventions.clone());
    let c = super::common::population_matrix(&t, &a.inputs)?;
    let label = a.inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" ");
    let components = match (a.variance, a.components) {
        (_, Some(m)) => Components::Count(m),
        (Some(v), None) => Components::Variance(v),
        (None, None) => Components::Variance(0.95),
    };
    let o = AnalysisOptions {
        components,
        selection: SelectionOptions { nc_max: a.nc_max, n_init: a.n_init, seed: a.seed },
        mi_k: a.mi_k,
        mi_resamples: a.mi_resamples,
        independence_coeffs: a.independence_coeffs,
        seed: a.seed,
        ..AnalysisOptions::default()
    };
    let an = analyze(&c, &o).map_err(|e| match e {
        Error::Numeric(m) => Error::Numeric(format!("{label}: {m}")),
        Error::Param(m) => Error::Param(format!("{label}: {m}")),
        Error::Empty(m) => Error::Empty(format!("{label}: {m}")),
        e => e,
    })?;
    std::fs::create_dir_all(&a.output).map_err(|e| Error::io(&a.output, e))?;
    for (f, text) in tables(&an, &names) {
        write_text(&a.output.join(f), &text)?;
    }
    write_text(&a.output.join("summary.json"), summary(&an, &label, conv.lmax))?;
    // plots: drawn into a string-free temporary then moved into place atomically
    let rel = crate::stats::normalize::split_size(&crate::stats::normalize::normalize(&c)?).1;
    let z = an.pca.project(&rel, an.m.max(2).min(an.pca.dim()))?;
    let plots: [PlotJob; 3] = [
        ("pca.svg", Box::new(|p: &Path| plot_pca(&an, p))),
        ("selection.svg", Box::new(|p: &Path| plot_selection(&an, p))),
        ("clusters.svg", Box::new(|p: &Path| plot_clusters(&z, &an.selection.gmm_labels, p))),
    ];
    super::common::register_plot_font()?;
    for (f, draw) in plots.into_iter() {
        let tmp = a.output.join(format!(".{f}.plot-{}", std::process::id()));
        let res = draw(&tmp).map_err(|e| Error::Io(format!("{}: plotting failed: {e}", a.output.join(f).display())));
        let res = res.and_then(|_| std::fs::read(&tmp).map_err(|e| Error::io(&tmp, e)));
        let _ = std::fs::remove_file(&tmp);
        let bytes = res?;
        let out = a.output.join(f);
        crate::io::atomic::write_text(&out, &bytes)?;
    }
    write_shapes(&a.output, &an, &c, &conv)?;
    Ok(an)
}

/// Runs `shgrain analyze`; returns the exit code (0 ok, 2 on bad input).
pub fn run(a: AnalyzeArgs) -> Outcome {
    let an = go(&a)?;
    let t: Vec<String> = an.seconds.iter().map(|(k, v)| format!("{k} {v:.3} s")).collect();
    eprintln!(
        "shgrain analyze: {} grains, m95 = {}, m99 = {}, clustering on m = {}; K-Means Nc = {}, mixture Nc = {} -> {} ({})",
        an.n_grains,
        an.m95,
        an.m99,
        an.m,
        an.selection.kmeans_nc,
        an.selection.gmm_nc,
        a.output.display(),
        t.join(", ")
    );
    Ok(Finished::AllOk)
}
