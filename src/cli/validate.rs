//! `shgrain validate`: held-out validation of a generative model on a real population
//! ([`crate::generate::validate`]): reads the grains, runs the protocol, writes
//! `validation.csv`, `descriptors.csv`, `summary.json`, histogram and QQ PNGs per descriptor and `report.md`.

use super::batch::run_batch;
use super::common::{Finished, Outcome};
use super::model::{cluster_spec, fit_options};
use crate::fit::{FitOptions as ShFitOptions, Fitter};
use crate::generate::compare::SH_DESCRIPTOR_NAMES;
use crate::generate::model::FitOptions;
use crate::generate::validate::{run as validate, ValidateOptions, ValidationReport};
use crate::io::atomic::write_text;
use crate::io::coeffs::{read_coeff_inputs, CoeffTable};
use crate::{Error, Result};
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `shgrain validate`.
#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// Real grains: one coefficient CSV (with sidecar), `.anm` files, or meshes (fitted first
    /// as `shgrain fit` does, at `--lmax`).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Model: gaussian, nataf, kde, mkde (default: the library's default, as `model fit`).
    #[arg(long, value_parser = super::model::model_parser())]
    pub model: Option<crate::generate::model::ModelKind>,
    /// Training fraction of the seeded split.
    #[arg(long, default_value_t = 0.5)]
    pub split: f64,
    /// Seed of the split, the fit, the sampling and the classifier folds.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Virtual grains sampled per held-out grain.
    #[arg(long, default_value_t = 2.0)]
    pub ratio: f64,
    /// As `model fit --variance`.
    #[arg(long, conflicts_with = "components")]
    pub variance: Option<f64>,
    /// As `model fit --components`.
    #[arg(long)]
    pub components: Option<usize>,
    /// As `model fit --size` (independent or joint; ftkde is always joint).
    #[arg(long, value_enum)]
    pub size: Option<super::model::SizeArg>,
    /// As `model fit --folds`.
    #[arg(long, default_value_t = 4)]
    pub folds: usize,
    /// As `model fit --clusters` (none, auto, N, FILE:COLUMN); fitted on the training part.
    #[arg(long, default_value = "none")]
    pub clusters: String,
    /// Degree of the fit of mesh inputs (as `shgrain fit --lmax`).
    #[arg(long, default_value_t = 20)]
    pub lmax: usize,
    /// Grid oversampling of the descriptors (as `describe --oversampling`).
    #[arg(long, default_value_t = 3.0)]
    pub oversampling: f64,
}

fn is_mesh(p: &Path) -> bool {
    crate::io::mesh::MeshFormat::is_mesh_path(p)
}

/// Reads the inputs: coefficients, or meshes fitted by [`super::fit::fit_file`] (the code of
/// `shgrain fit`); a mesh that fails to fit is an error naming it.
fn read_inputs(a: &ValidateArgs) -> Result<CoeffTable> {
    if !a.inputs.iter().any(|p| is_mesh(p)) {
        return read_coeff_inputs(&a.inputs);
    }
    if let Some(p) = a.inputs.iter().find(|p| !is_mesh(p)) {
        return Err(Error::Mismatch(format!("{}: give meshes or coefficients, not both", p.display())));
    }
    let fitter = Fitter::new(ShFitOptions { lmax: a.lmax, ..Default::default() })?;
    let out = run_batch(&a.inputs, |p| p.display().to_string(), |p| super::fit::fit_file(&fitter, p));
    if !out.failed.is_empty() {
        let _ = out.report("validate");
        let (n, e) = &out.failed[0];
        return Err(Error::Mesh(format!("{n}: {e} ({} of {} meshes could not be fitted)", out.failed.len(), a.inputs.len())));
    }
    let mut t = CoeffTable::new(out.ok[0].1 .0.coeffs.conventions.clone());
    for (p, (fit, _)) in &out.ok {
        t.push(super::common::grain_name(Path::new(p)), &fit.coeffs)?;
    }
    Ok(t)
}

fn options(a: &ValidateArgs, t: &CoeffTable) -> Result<ValidateOptions> {
    let model = a.model.unwrap_or(FitOptions::default().kind);
    let fit = fit_options(model, a.variance, a.components, a.size, a.folds, a.seed)?;
    let (clusters, labels) = cluster_spec(&a.clusters, &t.names)?;
    Ok(ValidateOptions {
        fit,
        clusters,
        labels,
        split: a.split,
        seed: a.seed,
        ratio: a.ratio,
        describe: crate::descriptors::ShOptions { oversampling: a.oversampling },
        ..Default::default()
    })
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// `descriptors.csv`: one row per grain that has descriptors, `set` (train, held, virtual)
/// then the [`SH_DESCRIPTOR_NAMES`] values, for plots and statistics of one's own.
fn descriptors_csv(r: &ValidationReport) -> String {
    let mut s = format!("set,{}\n", SH_DESCRIPTOR_NAMES.join(","));
    for (set, rows) in ["train", "held", "virtual"].iter().zip(&r.values) {
        for v in rows {
            s.push_str(set);
            for x in v {
                s.push_str(&format!(",{x:e}"));
            }
            s.push('\n');
        }
    }
    s
}

fn validation_csv(r: &ValidationReport) -> String {
    let mut s = String::from("descriptor,ks,ks_floor,w1,w1_floor,target,pass\n");
    for d in &r.descriptors {
        let pass = d.pass.map(|p| if p { "true" } else { "false" }).unwrap_or("");
        s.push_str(&format!("{},{},{},{},{},{},{pass}\n", d.descriptor, d.ks, d.ks_floor, d.w1, d.w1_floor, fmt_opt(d.target)));
    }
    s
}

fn yes(b: bool) -> &'static str {
    if b {
        "**pass**"
    } else {
        "**fail**"
    }
}

fn report_md(a: &ValidateArgs, r: &ValidationReport) -> String {
    let mut s = String::new();
    let inputs = if a.inputs.len() == 1 { a.inputs[0].display().to_string() } else { format!("{} files", a.inputs.len()) };
    s.push_str(&format!(
        "# shgrain validate\n\ninput: {inputs} ({} grains, lmax {}); split {} (seed {}): {} training, {} held out; model `{}` (m = {}, {} cluster(s)) fitted on the training part; {} virtual grains (ratio {}).\n\n",
        r.n_input, r.lmax, r.split, r.seed, r.n_train, r.n_held, r.model, r.components, r.clusters, r.n_virtual, a.ratio
    ));
    s.push_str(&format!(
        "**Verdict (issue 14 target): {}** — descriptors {}, classifier {}, invalid draws {}, no copies {}.\n\n",
        if r.verdict.all { "PASS" } else { "FAIL" },
        yes(r.verdict.descriptors),
        yes(r.verdict.classifier),
        yes(r.verdict.invalid),
        yes(r.verdict.no_copies)
    ));
    s.push_str("Floor: the same statistic between the training and the held-out real grains (two real samples). ");
    s.push_str("Target: KS ≤ max(1.5·floor, floor + 0.02). KS null: the mean KS of two samples of these sizes from one distribution.\n\n");
    s.push_str("| descriptor | KS | KS floor | KS null | target | pass | W1 | W1 floor | plots |\n|---|---|---|---|---|---|---|---|---|\n");
    for d in &r.descriptors {
        s.push_str(&format!(
            "| {} | {:.4} | {:.4} | {:.4} | {} | {} | {:.4e} | {:.4e} | ![](hist_{n}.png) ![](qq_{n}.png) |\n",
            d.descriptor,
            d.ks,
            d.ks_floor,
            d.ks_null,
            d.target.map(|t| format!("{t:.4}")).unwrap_or_else(|| "–".into()),
            d.pass.map(|p| if p { "yes" } else { "no" }).unwrap_or("–"),
            d.w1,
            d.w1_floor,
            n = d.descriptor
        ));
    }
    let c = &r.classifier;
    s.push_str(&format!(
        "\nClassifier two-sample test ({}-NN on the 8 standardised descriptors, {} per class, {}-fold CV): accuracy **{:.3}** (target ≤ {:.2}; 0.5 = indistinguishable); train vs held-out: {:.3}.\n\n",
        c.k, c.n_per_class, c.folds, c.accuracy, c.target, c.floor
    ));
    let p = &r.precision_recall;
    s.push_str(&format!(
        "Precision/recall (Kynkäänniemi et al. 2019, k = {}, descriptors standardised by the held-out set, {} virtual grains): precision {:.3}, recall {:.3}; train vs held-out: {:.3}, {:.3}.\n\n",
        p.k, p.n_virtual, p.precision, p.recall, p.precision_floor, p.recall_floor
    ));
    let m = &r.memorisation;
    s.push_str(&format!(
        "Memorisation (features E(l)/c0, l = 1..lmax: rotation invariant): median NN distance to the training grains, virtual {:.4e} vs held-out {:.4e} (ratio {:.3}); fraction of virtual grains nearer than the held-out 5 % quantile {:.3} (≈ 0.05 for fresh draws; bound {:.3}); smallest virtual distance {:.3e} (held-out {:.3e}). No copies (fraction ≤ bound and ratio ≥ 0.9): {}.\n\n",
        m.virtual_median, m.held_median, m.ratio, m.copy_fraction, r.copy_fraction_bound, m.virtual_min, m.held_min, yes(r.no_copies)
    ));
    let i = &r.invalid;
    s.push_str(&format!(
        "Invalid draws (r ≤ 0 on the descriptor grid): {} of {} ({:.3} %, target ≤ {:.1} %); other descriptor failures: {}; sampler rejections: {}; training grains kept out of the parents by the support screening: {}.{}\n\n",
        i.invalid,
        i.sampled,
        100.0 * i.rate,
        100.0 * i.target,
        i.failed,
        i.sampler_rejections.map_or("not reported by this model".to_string(), |v| v.to_string()),
        i.screened_parents,
        i.first_error.as_ref().map(|e| format!(" First: {e}")).unwrap_or_default()
    ));
    if r.real_failed != [0, 0] {
        s.push_str(&format!(
            "Real grains without descriptors (left out): {} training, {} held out.\n\n",
            r.real_failed[0], r.real_failed[1]
        ));
    }
    let t = &r.timings;
    s.push_str(&format!(
        "Wall time: fit {:.2} s, sample {:.2} s, descriptors {:.2} s, statistics {:.2} s.\n",
        t.fit, t.sample, t.describe, t.statistics
    ));
    s
}

type PlotResult = std::result::Result<(), String>;

fn draw_hist<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    name: &str,
    held: &[f64],
    virt: &[f64],
) -> PlotResult {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let lo = held.iter().chain(virt).cloned().fold(f64::INFINITY, f64::min);
    let hi = held.iter().chain(virt).cloned().fold(f64::NEG_INFINITY, f64::max);
    let hi = if hi > lo { hi } else { lo + 1.0 };
    let nb = 30;
    let w = (hi - lo) / nb as f64;
    let dens = |v: &[f64]| -> Vec<f64> {
        let mut h = vec![0.0; nb];
        for x in v {
            h[(((x - lo) / w) as usize).min(nb - 1)] += 1.0;
        }
        h.iter().map(|c| c / (v.len().max(1) as f64 * w)).collect()
    };
    let (hh, hv) = (dens(held), dens(virt));
    let top = hh.iter().chain(&hv).cloned().fold(0.0, f64::max) * 1.1 + 1e-300;
    let mut ch = ChartBuilder::on(&root)
        .caption(format!("{name}: held-out (blue, {}) vs virtual (red, {})", held.len(), virt.len()), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(|x| e(&x))?;
    ch.configure_mesh().x_desc(name).y_desc("density").draw().map_err(|x| e(&x))?;
    for (h, col) in [(&hh, BLUE.mix(0.45)), (&hv, RED.mix(0.45))] {
        ch.draw_series(h.iter().enumerate().map(|(b, v)| {
            let x0 = lo + b as f64 * w;
            Rectangle::new([(x0, 0.0), (x0 + w, *v)], col.filled())
        }))
        .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}

fn draw_qq<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    name: &str,
    held: &[f64],
    virt: &[f64],
) -> PlotResult {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = held.len().min(virt.len()).clamp(1, 200);
    let q = |v: &[f64], p: f64| crate::generate::compare::quantile(v, p);
    let pts: Vec<(f64, f64)> = (0..n).map(|i| (i as f64 + 0.5) / n as f64).map(|p| (q(held, p), q(virt, p))).collect();
    let lo = pts.iter().flat_map(|p| [p.0, p.1]).fold(f64::INFINITY, f64::min);
    let hi = pts.iter().flat_map(|p| [p.0, p.1]).fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - 0.5, lo + 0.5) };
    let mut ch = ChartBuilder::on(&root)
        .caption(format!("{name}: QQ, virtual against held-out"), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, lo..hi)
        .map_err(|x| e(&x))?;
    ch.configure_mesh().x_desc("held-out quantile").y_desc("virtual quantile").draw().map_err(|x| e(&x))?;
    ch.draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.mix(0.5))).map_err(|x| e(&x))?;
    ch.draw_series(pts.iter().map(|&p| Circle::new(p, 3, RED.filled()))).map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

fn write_png(
    path: &Path,
    draw: impl FnOnce(plotters::prelude::DrawingArea<plotters::prelude::BitMapBackend, plotters::coord::Shift>) -> PlotResult,
) -> Result<()> {
    use plotters::prelude::*;
    let (w, h) = (720u32, 480u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    draw(BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area())
        .map_err(|e| Error::Io(format!("{}: plot failed: {e}", path.display())))?;
    let bytes =
        super::convergence::image_png(&buf, w, h).map_err(|e| Error::Io(format!("{}: PNG encoding failed: {e}", path.display())))?;
    write_text(path, &bytes)
}

fn go(a: &ValidateArgs) -> Result<ValidationReport> {
    if !(a.oversampling >= 1.0 && a.oversampling.is_finite()) {
        return Err(Error::Param(format!("--oversampling {}: must be a finite number ≥ 1", a.oversampling)));
    }
    let t = read_inputs(a)?;
    let opts = options(a, &t)?;
    let c = super::common::population_matrix(&t, &a.inputs)?;
    let r = validate(&c, &t.conventions, &opts)?;
    std::fs::create_dir_all(&a.output).map_err(|e| Error::io(&a.output, e))?;
    super::common::register_plot_font()?;
    for (k, name) in SH_DESCRIPTOR_NAMES.iter().enumerate() {
        let col = |s: &[[f64; 8]]| -> Vec<f64> { s.iter().map(|v| v[k]).collect() };
        let (h, v) = (col(&r.values[1]), col(&r.values[2]));
        write_png(&a.output.join(format!("hist_{name}.png")), |root| draw_hist(root, name, &h, &v))?;
        write_png(&a.output.join(format!("qq_{name}.png")), |root| draw_qq(root, name, &h, &v))?;
    }
    write_text(&a.output.join("validation.csv"), validation_csv(&r))?;
    write_text(&a.output.join("descriptors.csv"), descriptors_csv(&r))?;
    let mut json = serde_json::to_value(&r).map_err(|e| Error::Numeric(e.to_string()))?;
    if let Some(o) = json.as_object_mut() {
        o.insert("inputs".into(), serde_json::json!(a.inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>()));
        o.insert("train_names".into(), serde_json::json!(r.train_index.iter().map(|&i| &t.names[i]).collect::<Vec<_>>()));
        o.insert("held_names".into(), serde_json::json!(r.held_index.iter().map(|&i| &t.names[i]).collect::<Vec<_>>()));
    }
    let text = serde_json::to_string_pretty(&json).map_err(|e| Error::Numeric(e.to_string()))? + "\n";
    write_text(&a.output.join("summary.json"), &text)?;
    write_text(&a.output.join("report.md"), report_md(a, &r))?;
    Ok(r)
}

/// Runs `shgrain validate`; exit code 0 when it ran (whether the model passes is in the
/// report), 1 on error.
pub fn run(a: ValidateArgs) -> Outcome {
    let clock = std::time::Instant::now();
    let r = go(&a)?;
    let ks: Vec<String> = r
        .descriptors
        .iter()
        .map(|d| format!("{} {:.3} ({:.3}{})", d.descriptor, d.ks, d.ks_floor, if d.pass == Some(false) { "!" } else { "" }))
        .collect();
    eprintln!(
        "shgrain validate: {} model, {} train / {} held / {} virtual; KS (floor): {}; classifier {:.3} (floor {:.3}); precision {:.3} recall {:.3}; copy fraction {:.3} ratio {:.3}; invalid {} ({:.2} %); verdict {}; {:.1} s -> {}",
        r.model,
        r.n_train,
        r.n_held,
        r.n_virtual,
        ks.join(", "),
        r.classifier.accuracy,
        r.classifier.floor,
        r.precision_recall.precision,
        r.precision_recall.recall,
        r.memorisation.copy_fraction,
        r.memorisation.ratio,
        r.invalid.invalid,
        100.0 * r.invalid.rate,
        if r.verdict.all { "PASS" } else { "FAIL" },
        clock.elapsed().as_secs_f64(),
        a.output.display()
    );
    Ok(Finished::AllOk)
}
