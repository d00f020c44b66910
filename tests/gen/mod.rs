//! Generative models: thesis 5.1.3 (KDE on boxes and diamonds), the M-KDE comparison table,
//! the fdot57 pipeline, bad input and reproducibility.

mod validate;
mod validity;

use crate::common::{shared_data, shgrain_bin};
use nalgebra::DMatrix;
use shgrain::generate::compare::{coverage, descriptor_plan, descriptors, ks_statistic, relative, DESCRIPTOR_NAMES, SH_DESCRIPTOR_NAMES};
use shgrain::generate::manifold::fit_member;
use shgrain::generate::model::{Components, FitOptions, Model, ModelKind, SizeMode};
use shgrain::io::coeffs::{write_coeff_table, CoeffTable};
use shgrain::sh::transform::Transform;
use shgrain::sh::{Conventions, FrameKind};
use shgrain::stats::manufacture::{manufacture, Family};
use std::path::Path;
use std::process::Command;

fn population(f: Family, n: usize, seed: u64, lmax: usize, os: f64) -> (DMatrix<f64>, Conventions) {
    let p = manufacture(&[f], n, seed, lmax, os).unwrap();
    (p.coeffs, Conventions::new(lmax, FrameKind::Principal))
}

fn rows(c: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..c.nrows()).map(|j| c.row(j).iter().copied().collect()).collect()
}

fn write_csv(path: &Path, c: &DMatrix<f64>, conv: &Conventions) {
    let t = CoeffTable {
        names: (0..c.nrows()).map(|j| format!("g{j}")).collect(),
        conventions: conv.clone(),
        values: rows(c),
        sidecar_found: true,
    };
    write_coeff_table(path, &t).unwrap();
}

fn run(args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let mut c = Command::new(shgrain_bin());
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Thesis 5.1.3: a KDE (Scott + 4-fold CV, m at 99% variance) of 1000 boxes / diamonds at
/// lmax 20 gives virtual grains whose EI, FI and sphericity have a KS distance ≤ 0.1 to the
/// real ones (4000 virtual grains; the 5% critical value of the test at these sizes is 0.048).
#[test]
fn kde_reproduces_box_and_diamond_descriptors() {
    for f in [Family::Box, Family::Diamond] {
        let (c, conv) = population(f, 1000, 7, 20, 4.0);
        let opts =
            FitOptions { kind: ModelKind::Kde, components: Components::Variance(0.99), size: SizeMode::Independent, folds: 4, seed: 1 };
        let model = Model::fit(&c, &conv, &opts, None).unwrap();
        let virt = model.sample(4000, 11).unwrap();
        let plan = descriptor_plan(20).unwrap();
        let d = |v: &[Vec<f64>]| -> Vec<[f64; 4]> { v.iter().filter_map(|c| descriptors(c, &plan).ok().map(|d| d.values())).collect() };
        let (dr, dv) = (d(&rows(&c)), d(&virt));
        assert!(dv.len() > 3900, "{f:?}: only {} virtual grains are star-shaped", dv.len());
        for k in 1..4 {
            let a: Vec<f64> = dr.iter().map(|x| x[k]).collect();
            let b: Vec<f64> = dv.iter().map(|x| x[k]).collect();
            let ks = ks_statistic(&a, &b).unwrap();
            println!("{f:?} m = {} {}: KS = {ks:.4}", model.components(), DESCRIPTOR_NAMES[k]);
            assert!(ks <= 0.1, "{f:?} {}: KS {ks}", DESCRIPTOR_NAMES[k]);
        }
    }
}

/// The M-KDE table (docs/gen.md): 500 boxes / diamonds at lmax 12, m at 99.9% variance (at
/// 99% the PCA truncation error dominates the distance; see docs/gen.md), each model samples
/// 500 grains; manifold distance = mean relative L² residual of the best family member over the
/// first 100 virtual grains; coverage over all. M-KDE must have the lowest manifold distance
/// with a coverage no lower than the KDE's.
#[test]
fn mkde_is_closest_to_the_family_manifold() {
    let plan = Transform::for_lmax(12, 2.0).unwrap();
    println!("| family | model | m | manifold distance (mean) | coverage |\n|---|---|---|---|---|");
    for f in [Family::Box, Family::Diamond] {
        let (c, conv) = population(f, 500, 1, 12, 2.0);
        let real = relative(&rows(&c)).unwrap();
        let floor: f64 = rows(&c)[..20].iter().map(|g| fit_member(g, f, &plan).unwrap().distance).sum::<f64>() / 20.0;
        assert!(floor < 1e-4, "{f:?}: real grains are {floor} from their own family");
        let mut res = Vec::new();
        for kind in [ModelKind::Gaussian, ModelKind::Nataf, ModelKind::Kde, ModelKind::Mkde] {
            let opts = FitOptions { kind, components: Components::Variance(0.999), size: SizeMode::Independent, folds: 4, seed: 1 };
            let model = Model::fit(&c, &conv, &opts, None).unwrap();
            let virt = model.sample(500, 2).unwrap();
            let dist: Vec<f64> = {
                use rayon::prelude::*;
                virt[..100].par_iter().map(|g| fit_member(g, f, &plan).unwrap().distance).collect()
            };
            let md = dist.iter().sum::<f64>() / dist.len() as f64;
            let cov = coverage(&real, &relative(&virt).unwrap()).unwrap();
            println!("| {} | {} | {} | {md:.5} | {cov:.3} |", f.name(), kind.name(), model.components());
            res.push((kind, md, cov));
        }
        let mk = res[3];
        for r in &res[..3] {
            assert!(mk.1 < r.1, "{f:?}: M-KDE distance {} not below {:?}'s {}", mk.1, r.0, r.1);
        }
        assert!(mk.2 >= res[2].2, "{f:?}: M-KDE coverage {} below KDE's {}", mk.2, res[2].2);
    }
}

/// The whole pipeline on the 95 real FDOT #57 grains, through the command line as a user types
/// it: `convert` the `.anm` files, `analyze`, then for each of the four models `model fit`,
/// `sample -n 10000` and `compare`, whose report is checked.
#[test]
fn fdot57_pipeline_produces_reports() {
    let Some(dir) = shared_data("fdot57") else { return };
    let mut anm: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains("-anm-"))
        .collect();
    anm.sort();
    assert_eq!(anm.len(), 95);
    let tmp = tempfile::tempdir().unwrap();
    let real = tmp.path().join("fdot57.csv");
    let r = real.to_str().unwrap();
    let mut convert: Vec<&str> = vec!["convert"];
    convert.extend(anm.iter().map(|p| p.to_str().unwrap()));
    convert.extend(["-o", r]);
    let (code, err) = run(&convert, &[]);
    assert_eq!(code, 0, "convert: {err}");
    assert_eq!(shgrain::io::coeffs::read_coeff_table(&real).unwrap().len(), 95);
    let an = tmp.path().join("analysis");
    let (code, err) = run(&["analyze", r, "-o", an.to_str().unwrap(), "--seed", "1"], &[]);
    assert_eq!(code, 0, "analyze: {err}");
    let clusters = std::fs::read_to_string(an.join("clusters.csv")).unwrap();
    assert_eq!(clusters.lines().count(), 96, "one row per grain");
    let cv: Vec<f64> = std::fs::read_to_string(an.join("pca.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(cv.windows(2).all(|w| w[0] <= w[1] + 1e-12) && (cv[cv.len() - 1] - 1.0).abs() < 1e-9, "CV(q) rises to 1");
    for f in ["selection.csv", "tests.csv", "summary.json"] {
        assert!(std::fs::metadata(an.join(f)).unwrap().len() > 20, "{f}");
    }
    for m in ["gaussian", "nataf", "kde", "mkde"] {
        let mj = tmp.path().join(format!("{m}.json"));
        let vc = tmp.path().join(format!("{m}.csv"));
        let out = tmp.path().join(format!("cmp_{m}"));
        let (code, err) = run(&["model", "fit", r, "--model", m, "--variance", "0.99", "--seed", "1", "-o", mj.to_str().unwrap()], &[]);
        assert_eq!(code, 0, "{m}: {err}");
        let (code, err) = run(&["sample", mj.to_str().unwrap(), "-n", "10000", "--seed", "2", "-o", vc.to_str().unwrap()], &[]);
        assert_eq!(code, 0, "{m}: {err}");
        let (code, err) = run(&["compare", r, vc.to_str().unwrap(), "-o", out.to_str().unwrap()], &[]);
        assert_eq!(code, 0, "{m}: {err}");
        let d = std::fs::read_to_string(out.join("distances.csv")).unwrap();
        let lines: Vec<&str> = d.lines().collect();
        assert_eq!(lines[0], "descriptor,ks,wasserstein");
        let names: Vec<&str> = lines[1..].iter().map(|l| l.split(',').next().unwrap()).collect();
        assert_eq!(names, SH_DESCRIPTOR_NAMES, "{d}");
        for l in &lines[1..] {
            let f: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            assert!(f.len() == 2 && (0.0..=1.0).contains(&f[0]) && f[1].is_finite() && f[1] >= 0.0, "{m}: {l}");
        }
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["n_real"], 95);
        assert_eq!(s["n_virtual"], 10000);
        assert!(s["mmd2"].as_f64().unwrap().is_finite());
        let copy = s["copy_check"]["copy_fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&copy), "{m}: copy fraction {copy}");
        let coverage = s["coverage"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&coverage), "{m}: coverage {coverage}");
        let invalid = s["n_virtual_invalid"].as_u64().unwrap();
        assert!(invalid < 10000, "{m}: every virtual grain invalid");
        for n in SH_DESCRIPTOR_NAMES {
            assert!(out.join(format!("hist_{n}.svg")).exists());
        }
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(report.contains("copy"), "{m}: the report has no copy check");
        println!("fdot57 {m}: {} | coverage {coverage} | copy fraction {copy} | invalid {invalid}", lines[1..].join(" "));
    }
}

#[test]
fn bad_input_gives_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let (c, conv) = population(Family::Box, 40, 3, 6, 2.0);
    let csv = tmp.path().join("box.csv");
    write_csv(&csv, &c, &conv);
    let mj = tmp.path().join("m.json");
    let (code, err) = run(&["model", "fit", csv.to_str().unwrap(), "--model", "gaussian", "-o", mj.to_str().unwrap()], &[]);
    assert_eq!(code, 0, "{err}");
    // a model file from a newer version
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&mj).unwrap()).unwrap();
    v["format_version"] = serde_json::json!(99);
    let newer = tmp.path().join("newer.json");
    std::fs::write(&newer, v.to_string()).unwrap();
    let out = tmp.path().join("v.csv");
    let (code, err) = run(&["sample", newer.to_str().unwrap(), "-n", "5", "-o", out.to_str().unwrap()], &[]);
    assert_eq!(code, 1);
    assert!(err.contains("format_version 99 is newer"), "{err}");
    // N = 0
    let (code, err) = run(&["sample", mj.to_str().unwrap(), "-n", "0", "-o", out.to_str().unwrap()], &[]);
    assert_eq!(code, 1);
    assert!(err.contains("N = 0"), "{err}");
    assert!(!out.exists(), "no output on error");
    // the gradation options (cli::psd_args, shared with export-dem): a bad basis, a bad law
    for (extra, want) in [
        (["--psd-lognormal", "1,0.3", "--psd-basis", "volume"], "--psd-basis"),
        (["--psd-lognormal", "1,x", "--psd-basis", "mass"], "--psd-lognormal"),
    ] {
        let mut a = vec!["sample", mj.to_str().unwrap(), "-n", "5", "-o", out.to_str().unwrap()];
        a.extend(extra);
        let (code, err) = run(&a, &[]);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(!out.exists(), "no output on error");
    }
    // NaN coefficients
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[3].split(',').map(String::from).collect();
    f[5] = "NaN".into();
    lines[3] = f.join(",");
    let nan = tmp.path().join("nan.csv");
    std::fs::write(&nan, lines.join("\n") + "\n").unwrap();
    std::fs::copy(tmp.path().join("box.csv.json"), tmp.path().join("nan.csv.json")).unwrap();
    let (code, err) = run(&["model", "fit", nan.to_str().unwrap(), "-o", mj.to_str().unwrap()], &[]);
    assert_eq!(code, 1);
    assert!(err.to_lowercase().contains("nan") || err.contains("not finite"), "{err}");
    // a single grain
    let one = tmp.path().join("one.csv");
    write_csv(&one, &c.rows(0, 1).into_owned(), &conv);
    let (code, err) = run(&["model", "fit", one.to_str().unwrap(), "-o", mj.to_str().unwrap()], &[]);
    assert_eq!(code, 1);
    assert!(err.contains("at least 2 grains"), "{err}");
    // clusters: a Gaussian mixture with 2 components, and auto
    for cl in ["2", "auto"] {
        let (code, err) =
            run(&["model", "fit", csv.to_str().unwrap(), "--model", "gaussian", "--clusters", cl, "-o", mj.to_str().unwrap()], &[]);
        assert_eq!(code, 0, "--clusters {cl}: {err}");
        let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&mj).unwrap()).unwrap();
        let w: f64 = m["clusters"].as_array().unwrap().iter().map(|c| c["weight"].as_f64().unwrap()).sum();
        assert!((w - 1.0).abs() < 1e-12, "--clusters {cl}: weights sum to {w}");
        if cl == "2" {
            assert_eq!(m["clusters"].as_array().unwrap().len(), 2);
        }
    }
    // an option out of range is a usage error (exit 2: ARCHITECTURE.md "One CLI idiom")
    let (code, err) = run(&["model", "fit", csv.to_str().unwrap(), "--clusters", "0", "-o", mj.to_str().unwrap()], &[]);
    assert_eq!(code, 2, "{err}");
    // a truncated model file
    let cut = tmp.path().join("cut.json");
    std::fs::write(&cut, &std::fs::read_to_string(&newer).unwrap()[..200]).unwrap();
    let (code, err) = run(&["sample", cut.to_str().unwrap(), "-n", "5", "-o", out.to_str().unwrap()], &[]);
    assert_eq!(code, 1, "{err}");
}

/// Same seed → identical bytes with 1 and 2 threads, for every model kind.
#[test]
fn sampling_is_reproducible_across_thread_counts() {
    let tmp = tempfile::tempdir().unwrap();
    let (c, conv) = population(Family::Diamond, 120, 5, 8, 2.0);
    let csv = tmp.path().join("d.csv");
    write_csv(&csv, &c, &conv);
    for m in ["ftkde", "gaussian", "nataf", "kde", "mkde"] {
        let mut outs = Vec::new();
        for threads in ["1", "2"] {
            let mj = tmp.path().join(format!("{m}{threads}.json"));
            let v = tmp.path().join(format!("{m}{threads}.csv"));
            let env = [("RAYON_NUM_THREADS", threads)];
            let (code, err) = run(
                &["model", "fit", csv.to_str().unwrap(), "--model", m, "--size", "joint", "--seed", "4", "-o", mj.to_str().unwrap()],
                &env,
            );
            assert_eq!(code, 0, "{err}");
            let (code, err) = run(&["sample", mj.to_str().unwrap(), "-n", "3000", "--seed", "9", "-o", v.to_str().unwrap()], &env);
            assert_eq!(code, 0, "{err}");
            outs.push((std::fs::read(&mj).unwrap(), std::fs::read(&v).unwrap()));
        }
        assert!(outs[0].0 == outs[1].0, "{m}: model files differ between 1 and 2 threads");
        assert!(outs[0].1 == outs[1].1, "{m}: samples differ between 1 and 2 threads");
    }
}
