//! `shgrain compare`: virtual against real grains (descriptor histograms and distances, MMD,
//! copy check, coverage, manifold distance for manufactured families).

use super::common::{Finished, Outcome};
use crate::generate::compare::{
    bandwidth_and_mmd2, copy_check_and_coverage, describe_population, descriptor_plan, descriptors, evenly_spaced, knn_accuracy,
    ks_statistic, precision_recall, relative, wasserstein1, CopyCheck, PopulationDescriptors, Standardizer, SH_DESCRIPTOR_NAMES,
};
use crate::generate::manifold::fit_member;
use crate::io::atomic::{write_atomic, write_text};
use crate::io::coeffs::{read_coeff_inputs, CoeffTable};
use crate::sh::transform::Transform;
use crate::stats::manufacture::Family;
use crate::{Error, Result};
use clap::Args;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `shgrain compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Real coefficients (CSV with sidecar).
    pub real: PathBuf,
    /// Virtual coefficients (CSV with sidecar), e.g. from `shgrain sample`.
    pub virtual_: PathBuf,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Manufactured family of the real grains for the manifold distance (default: the
    /// family column of `<real stem>.params.csv` when present and unique).
    #[arg(long, value_parser = super::common::choice(Family::ALL.map(Family::name), Family::parse))]
    pub family: Option<Family>,
    /// Grains (first N of each set) whose manifold distance is computed.
    #[arg(long, default_value_t = 200)]
    pub manifold_max: usize,
    /// Quadrature oversampling of the family members (match `manufacture --oversampling`
    /// for a zero distance of the real grains).
    #[arg(long, default_value_t = 4.0)]
    pub oversampling: f64,
    /// At most this many grains of each set enter the MMD (evenly spaced).
    #[arg(long, default_value_t = 2000)]
    pub mmd_max: usize,
    /// Grid oversampling of convexity, roundness, mean_H and corner_fraction (`describe
    /// --oversampling`; `describe`'s default is 3; compare's reduced default is measured against
    /// it in docs/gen.md). Applied to both sets.
    #[arg(long, default_value_t = DESCRIBE_OVERSAMPLING)]
    pub describe_oversampling: f64,
    /// At most this many grains of each set (evenly spaced) get convexity, roundness, mean_H and
    /// corner_fraction, the classifier test and precision/recall (0: all). Volume, EI, FI and
    /// sphericity are computed for every grain.
    #[arg(long, default_value_t = 1000)]
    pub describe_max: usize,
    /// Seed of the classifier's folds.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// `compare`'s default descriptor grid oversampling (see `--describe-oversampling`).
pub const DESCRIBE_OVERSAMPLING: f64 = 1.0;

/// The manifold-distance part of the summary.
#[derive(Debug, Serialize)]
pub struct ManifoldSummary {
    /// Family.
    pub family: String,
    /// Grains evaluated per set.
    pub n: usize,
    /// Mean distance of the real grains (the floor: truncation and quadrature).
    pub real_mean: f64,
    /// Mean distance of the virtual grains.
    pub virtual_mean: f64,
    /// Median distance of the virtual grains.
    pub virtual_median: f64,
}

/// `DIR/summary.json`.
#[derive(Debug, Serialize)]
pub struct Summary {
    /// Real grains.
    pub n_real: usize,
    /// Virtual grains.
    pub n_virtual: usize,
    /// Virtual grains that are not valid star-shaped solids (r ≤ 0 somewhere on the descriptor
    /// grid); left out of the descriptor statistics.
    pub n_virtual_invalid: usize,
    /// Grains whose descriptors failed otherwise (real, virtual); left out.
    pub n_failed: [usize; 2],
    /// Grid oversampling of the grid descriptors.
    pub describe_oversampling: f64,
    /// Grains per set (real, virtual) that got the grid descriptors.
    pub n_described: [usize; 2],
    /// Classifier two-sample test: 5-NN, 5-fold CV accuracy on the standardised descriptors,
    /// balanced classes (0.5 = indistinguishable).
    pub classifier_accuracy: f64,
    /// Precision of the virtual grains (k = 3 manifold of the real ones, standardised
    /// descriptors; Kynkäänniemi et al. 2019).
    pub precision: f64,
    /// Recall of the real grains by the virtual ones.
    pub recall: f64,
    /// Unbiased MMD² between the relative perturbations.
    pub mmd2: f64,
    /// Gaussian kernel length of the MMD (median real pairwise distance).
    pub mmd_bandwidth: f64,
    /// Copy check.
    pub copy_check: CopyCheck,
    /// Coverage of the real grains by the virtual ones.
    pub coverage: f64,
    /// Manifold distance (manufactured families only).
    pub manifold: Option<ManifoldSummary>,
}

fn family_of(real: &Path, t: &CoeffTable, arg: Option<Family>) -> Result<Option<Family>> {
    if let Some(f) = arg {
        return Ok(Some(f));
    }
    let stem = real.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let p = real.with_file_name(format!("{stem}.params.csv"));
    if !p.exists() {
        return Ok(None);
    }
    let mut rdr = csv::Reader::from_path(&p).map_err(|e| Error::Io(format!("{}: {e}", p.display())))?;
    let hdr = rdr.headers().map_err(|e| Error::Parse(format!("{}: {e}", p.display())))?.clone();
    let Some(fi) = hdr.iter().position(|h| h == "family") else { return Ok(None) };
    let mut fams: Vec<String> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| Error::Parse(format!("{}: {e}", p.display())))?;
        if !fams.iter().any(|f| f == &rec[fi]) {
            fams.push(rec[fi].to_string());
        }
    }
    let _ = t;
    if fams.len() == 1 {
        Family::parse(&fams[0]).map(Some)
    } else {
        Ok(None)
    }
}

/// An SVG of two overlaid density histograms (30 bins over the joint range; real blue,
/// virtual red), written by hand: plain rectangles and text, no font metrics needed.
fn histogram_svg(path: &Path, name: &str, real: &[f64], virt: &[f64]) -> Result<()> {
    use std::fmt::Write as _;
    let lo = real.iter().chain(virt).cloned().fold(f64::INFINITY, f64::min);
    let hi = real.iter().chain(virt).cloned().fold(f64::NEG_INFINITY, f64::max);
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
    let (hr, hv) = (dens(real), dens(virt));
    let top = hr.iter().chain(&hv).cloned().fold(0.0, f64::max) * 1.1 + 1e-300;
    let (x0, y0, pw, ph) = (60.0, 40.0, 560.0, 320.0);
    let mut svg = String::new();
    let _ = writeln!(svg, r#"<svg xmlns="http://www.w3.org/2000/svg" width="640" height="420" font-family="sans-serif" font-size="12">"#);
    let _ = writeln!(
        svg,
        r#"<rect width="640" height="420" fill="white"/><text x="320" y="22" text-anchor="middle" font-size="16">{name}: real (blue, {}) vs virtual (red, {})</text>"#,
        real.len(),
        virt.len()
    );
    for (h, col) in [(&hr, "#1f4fd8"), (&hv, "#d81f1f")] {
        for (b, v) in h.iter().enumerate() {
            let bh = v / top * ph;
            let _ = writeln!(
                svg,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{col}" fill-opacity="0.45"/>"#,
                x0 + b as f64 * pw / nb as f64,
                y0 + ph - bh,
                pw / nb as f64,
                bh
            );
        }
    }
    let _ = writeln!(svg, r#"<path d="M{x0} {y0} V{} H{}" stroke="black" fill="none"/>"#, y0 + ph, x0 + pw);
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{:.4}</text>"#,
            x0 + f * pw,
            y0 + ph + 18.0,
            lo + f * (hi - lo)
        );
        let _ = writeln!(svg, r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{:.3}</text>"#, x0 - 4.0, y0 + ph - f * ph + 4.0, f * top);
    }
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="412" text-anchor="middle">{name}</text><text x="14" y="{}" transform="rotate(-90 14 {})" text-anchor="middle">density</text></svg>"#,
        x0 + pw / 2.0,
        y0 + ph / 2.0,
        y0 + ph / 2.0
    );
    write_text(path, svg.as_bytes())
}

/// The descriptors of both sets: the four exact integrals of every grain (their failure is
/// the invalid-draw check) and all eight of `describe --repr sh` on at most `describe_max`
/// grains of each set.
struct Described {
    /// Exact integrals of the real grains that have them.
    exact_real: Vec<[f64; 4]>,
    /// Exact integrals of the virtual grains that have them.
    exact_virtual: Vec<[f64; 4]>,
    /// Virtual grains without exact integrals (not valid star-shaped solids).
    n_invalid: usize,
    /// The eight descriptors of the real subset.
    real: PopulationDescriptors,
    /// The eight descriptors of the virtual subset.
    virt: PopulationDescriptors,
}

/// One row of `distances.csv`: descriptor, KS, Wasserstein-1.
type DistanceRow = (String, f64, f64);

/// Reads both sets; they must share lmax, and the real one needs 2 grains.
fn read_sets(a: &CompareArgs) -> Result<(CoeffTable, CoeffTable)> {
    let real = read_coeff_inputs(std::slice::from_ref(&a.real))?;
    let virt = read_coeff_inputs(std::slice::from_ref(&a.virtual_))?;
    if real.conventions.lmax != virt.conventions.lmax {
        return Err(Error::Mismatch(format!(
            "the real grains {} have lmax {} but the virtual grains {} have lmax {}: compare populations of one degree \
             (truncate the higher one, or sample a model fitted at the same lmax)",
            a.real.display(),
            real.conventions.lmax,
            a.virtual_.display(),
            virt.conventions.lmax
        )));
    }
    if real.len() < 2 {
        return Err(Error::Empty(format!("{}: at least 2 real grains are needed, got {}", a.real.display(), real.len())));
    }
    Ok((real, virt))
}

/// The descriptors of both sets ([`Described`]); at least 6 grains of each set must have them.
fn describe_sets(a: &CompareArgs, real: &CoeffTable, virt: &CoeffTable) -> Result<Described> {
    let plan = descriptor_plan(real.conventions.lmax)?;
    let exact =
        |v: &[Vec<f64>]| -> Vec<Option<[f64; 4]>> { v.par_iter().map(|c| descriptors(c, &plan).ok().map(|d| d.values())).collect() };
    let (er, ev) = (exact(&real.values), exact(&virt.values));
    let n_invalid = ev.iter().filter(|d| d.is_none()).count();
    let er: Vec<[f64; 4]> = er.into_iter().flatten().collect();
    let ev: Vec<[f64; 4]> = ev.into_iter().flatten().collect();
    let opt = crate::descriptors::ShOptions { oversampling: a.describe_oversampling };
    let cap = |n: usize| if a.describe_max == 0 { n } else { a.describe_max.min(n) };
    let (sr, sv) = (evenly_spaced(&real.values, cap(real.len())), evenly_spaced(&virt.values, cap(virt.len())));
    let (dr, dv) = (describe_population(&sr, &opt), describe_population(&sv, &opt));
    if er.len() < 6 || ev.len() < 6 || dr.values.len() < 6 || dv.values.len() < 6 {
        return Err(Error::Empty(format!(
            "descriptors of {} real and {} virtual grains only (at least 6 each needed){}",
            dr.values.len().min(er.len()),
            dv.values.len().min(ev.len()),
            dr.first_error.as_ref().or(dv.first_error.as_ref()).map(|e| format!("; first failure: {e}")).unwrap_or_default()
        )));
    }
    Ok(Described { exact_real: er, exact_virtual: ev, n_invalid, real: dr, virt: dv })
}

/// KS and W1 per descriptor, with `hist_<name>.svg` of each.
fn distances(a: &CompareArgs, d: &Described) -> Result<Vec<DistanceRow>> {
    let mut rows = Vec::new();
    for (k, name) in SH_DESCRIPTOR_NAMES.iter().enumerate() {
        let (r, v) = if k < 4 {
            (d.exact_real.iter().map(|x| x[k]).collect(), d.exact_virtual.iter().map(|x| x[k]).collect())
        } else {
            (d.real.column(k), d.virt.column(k))
        };
        rows.push((name.to_string(), ks_statistic(&r, &v)?, wasserstein1(&r, &v)?));
        histogram_svg(&a.output.join(format!("hist_{name}.svg")), name, &r, &v)?;
    }
    Ok(rows)
}

/// `distances.csv`.
fn write_distances(a: &CompareArgs, rows: &[DistanceRow]) -> Result<()> {
    let dpath = a.output.join("distances.csv");
    write_atomic(&dpath, |w| {
        writeln!(w, "descriptor,ks,wasserstein").map_err(|e| Error::io(&dpath, e))?;
        for (n, k, ws) in rows {
            writeln!(w, "{n},{k},{ws}").map_err(|e| Error::io(&dpath, e))?;
        }
        Ok(())
    })
}

/// The classifier two-sample test's accuracy, and precision and recall, on the eight
/// descriptors (standardised by the real set for precision/recall).
fn classifier_precision_recall(a: &CompareArgs, d: &Described) -> Result<(f64, f64, f64)> {
    let xr: Vec<Vec<f64>> = d.real.values.iter().map(|x| x.to_vec()).collect();
    let xv: Vec<Vec<f64>> = d.virt.values.iter().map(|x| x.to_vec()).collect();
    let accuracy = knn_accuracy(&xr, &xv, 5, 5, a.seed)?;
    let st = Standardizer::fit(&xr)?;
    let n_pr = xr.len().min(xv.len());
    let (precision, recall) = precision_recall(&st.apply(&evenly_spaced(&xr, n_pr)), &st.apply(&evenly_spaced(&xv, n_pr)), 3)?;
    Ok((accuracy, precision, recall))
}

/// The manifold distance of the first `manifold_max` grains of each set to `family`, with
/// `manifold.csv`.
fn manifold_distance(a: &CompareArgs, real: &CoeffTable, virt: &CoeffTable, f: Family) -> Result<ManifoldSummary> {
    let t = Transform::for_lmax(real.conventions.lmax, a.oversampling)?;
    let n = a.manifold_max.min(real.len()).min(virt.len());
    let dist = |v: &[Vec<f64>]| -> Vec<f64> { v[..n].par_iter().map(|c| fit_member(c, f, &t).map_or(f64::NAN, |m| m.distance)).collect() };
    let (fr, fv) = (dist(&real.values), dist(&virt.values));
    let mpath = a.output.join("manifold.csv");
    write_atomic(&mpath, |w| {
        writeln!(w, "set,name,distance").map_err(|e| Error::io(&mpath, e))?;
        for (i, d) in fr.iter().enumerate() {
            writeln!(w, "real,{},{d}", crate::io::csv_text::field(&real.names[i])).map_err(|e| Error::io(&mpath, e))?;
        }
        for (i, d) in fv.iter().enumerate() {
            writeln!(w, "virtual,{},{d}", crate::io::csv_text::field(&virt.names[i])).map_err(|e| Error::io(&mpath, e))?;
        }
        Ok(())
    })?;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Ok(ManifoldSummary {
        family: f.name().to_string(),
        n,
        real_mean: mean(&fr),
        virtual_mean: mean(&fv),
        virtual_median: crate::generate::compare::quantile(&fv, 0.5),
    })
}

/// `report.md`: the summary and the distance table, in words.
fn write_report(a: &CompareArgs, s: &Summary, rows: &[DistanceRow]) -> Result<()> {
    let rpath = a.output.join("report.md");
    write_atomic(&rpath, |w| {
        let e = |x: std::io::Error| Error::io(&rpath, x);
        writeln!(
            w,
            "# shgrain compare\n\nreal: {} ({} grains), virtual: {} ({} grains, {} invalid)\n",
            a.real.display(),
            s.n_real,
            a.virtual_.display(),
            s.n_virtual,
            s.n_virtual_invalid
        )
        .map_err(e)?;
        writeln!(w, "| descriptor | KS | Wasserstein-1 | histogram |\n|---|---|---|---|").map_err(e)?;
        for (n, k, ws) in rows {
            writeln!(w, "| {n} | {k:.4} | {ws:.4e} | ![]({}) |", format_args!("hist_{n}.svg")).map_err(e)?;
        }
        writeln!(
            w,
            "\nvolume, EI, FI, sphericity: every grain (exact integrals); convexity, roundness, mean_H, corner_fraction, classifier and precision/recall: {} real and {} virtual grains (evenly spaced), `describe --repr sh` with grid oversampling {}; descriptor failures left out: {} real, {} virtual\n",
            s.n_described[0], s.n_described[1], s.describe_oversampling, s.n_failed[0], s.n_failed[1]
        )
        .map_err(e)?;
        writeln!(
            w,
            "classifier two-sample test (5-NN, 5-fold CV, balanced, standardised descriptors): accuracy {:.3} (0.5 = indistinguishable)\n",
            s.classifier_accuracy
        )
        .map_err(e)?;
        writeln!(w, "precision {:.3}, recall {:.3} (k = 3 manifolds, Kynkäänniemi et al. 2019)\n", s.precision, s.recall).map_err(e)?;
        writeln!(w, "\nMMD² = {:.4e} (kernel length {:.4e})\n", s.mmd2, s.mmd_bandwidth).map_err(e)?;
        writeln!(w, "copy check: median virtual→real NN distance {:.4e}, real leave-one-out median {:.4e}; fraction of virtual grains nearer than the real 5% quantile: {:.3} (≈ 0.05 for fresh draws)\n", s.copy_check.virtual_median, s.copy_check.real_median, s.copy_check.copy_fraction).map_err(e)?;
        writeln!(w, "coverage: {:.3}\n", s.coverage).map_err(e)?;
        if let Some(m) = &s.manifold {
            writeln!(
                w,
                "manifold distance ({}, first {} grains): real mean {:.4e}, virtual mean {:.4e}, median {:.4e}",
                m.family, m.n, m.real_mean, m.virtual_mean, m.virtual_median
            )
            .map_err(e)?;
        }
        Ok(())
    })
}

fn go(a: &CompareArgs) -> Result<Summary> {
    let (real, virt) = read_sets(a)?;
    std::fs::create_dir_all(&a.output).map_err(|e| Error::io(&a.output, e))?;
    let d = describe_sets(a, &real, &virt)?;
    let rows = distances(a, &d)?;
    let (accuracy, precision, recall) = classifier_precision_recall(a, &d)?;
    write_distances(a, &rows)?;
    let rr = relative(&real.values)?;
    let rv = relative(&virt.values)?;
    let (mr, mv) = (evenly_spaced(&rr, a.mmd_max), evenly_spaced(&rv, a.mmd_max));
    let (ell, mmd) = bandwidth_and_mmd2(&mr, &mv)?;
    let (cc, cov) = copy_check_and_coverage(&rr, &rv)?;
    let manifold = match family_of(&a.real, &real, a.family)? {
        None => None,
        Some(f) => Some(manifold_distance(a, &real, &virt, f)?),
    };
    let s = Summary {
        n_real: real.len(),
        n_virtual: virt.len(),
        n_virtual_invalid: d.n_invalid,
        n_failed: [d.real.failed + d.real.invalid, d.virt.failed],
        describe_oversampling: a.describe_oversampling,
        n_described: [d.real.values.len(), d.virt.values.len()],
        classifier_accuracy: accuracy,
        precision,
        recall,
        mmd2: mmd,
        mmd_bandwidth: ell,
        copy_check: cc,
        coverage: cov,
        manifold,
    };
    let spath = a.output.join("summary.json");
    let json = serde_json::to_string_pretty(&s).map_err(|e| Error::Numeric(e.to_string()))?;
    write_text(&spath, json.as_bytes())?;
    write_report(a, &s, &rows)?;
    Ok(s)
}

/// Runs `shgrain compare`; returns the exit code.
pub fn run(a: CompareArgs) -> Outcome {
    let s = go(&a)?;
    eprintln!(
        "shgrain compare: {} real vs {} virtual grains -> {} (coverage {:.3}, MMD² {:.3e})",
        s.n_real,
        s.n_virtual,
        a.output.display(),
        s.coverage,
        s.mmd2
    );
    Ok(Finished::AllOk)
}
