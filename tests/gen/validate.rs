//! `shgrain validate` (issue 14 part 1) and the two-sample statistics it shares with `compare`.
//!
//! The reference numbers of `two_sample_statistics_match_scipy_and_sklearn` come from
//! `tests/gen/validate_oracle.py` (scipy 1.x `ks_2samp`, `wasserstein_distance`; scikit-learn
//! `StandardScaler` + `KNeighborsClassifier(5)` with `PredefinedSplit`; `NearestNeighbors`
//! for the precision/recall radii) on the same formula-defined data.

use crate::common::{shared_data, shgrain_bin};
use shgrain::generate::compare::{knn_cv_accuracy, ks_statistic, precision_recall, wasserstein1, Standardizer, SH_DESCRIPTOR_NAMES};
use std::path::{Path, PathBuf};
use std::process::Command;

/// On (since the default model passes on FDOT-57, 2026-12-18): `validate_fdot57_end_to_end`
/// asserts issue 14's floor-relative KS bounds, the classifier bound, the invalid-draw bound and
/// the copy check on FDOT-57 (the test prints every number either way).
const ASSERT_TARGET: bool = true;

fn run(args: &[&str]) -> (i32, String) {
    let o = Command::new(shgrain_bin()).args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn two_sample_statistics_match_scipy_and_sklearn() {
    let a: Vec<f64> = (0..60).map(|i| 2.0 * (1.3 * i as f64 + 0.2).sin() + 0.01 * i as f64).collect();
    let b: Vec<f64> = (0..45).map(|j| 1.5 * (0.7 * j as f64).cos() + 0.4).collect();
    // scipy.stats.ks_2samp(a, b).statistic, wasserstein_distance(a, b)
    assert!((ks_statistic(&a, &b).unwrap() - 0.26666666666666666).abs() < 1e-15);
    assert!((wasserstein1(&a, &b).unwrap() - 0.3600079320998902).abs() < 1e-13);
    let c0: Vec<Vec<f64>> =
        (0..40).map(|i| i as f64).map(|i| vec![(1.1 * i).sin(), 2.0 * (0.7 * i).cos(), (0.37 * i + 1.0).sin()]).collect();
    let c1: Vec<Vec<f64>> =
        (0..40).map(|j| j as f64).map(|j| vec![(0.9 * j).sin() + 0.5, 2.0 * (1.3 * j).cos() + 0.3, (0.53 * j).sin()]).collect();
    let x: Vec<Vec<f64>> = c0.iter().chain(&c1).cloned().collect();
    let y: Vec<bool> = (0..80).map(|i| i >= 40).collect();
    let folds: Vec<usize> = (0..80).map(|i| i % 5).collect();
    let z = Standardizer::fit(&x).unwrap().apply(&x);
    // sklearn: cross_val_predict(KNeighborsClassifier(5), StandardScaler().fit_transform(x), y,
    // cv=PredefinedSplit(folds)) → accuracy 0.575 (46 of 80)
    assert_eq!(knn_cv_accuracy(&z, &y, &folds, 5).unwrap(), 0.575);
    // improved precision/recall with k = 3 (radii from sklearn NearestNeighbors): 20/30, 19/40
    let fake: Vec<Vec<f64>> = c1[..30].iter().map(|p| p.iter().map(|v| 0.8 * v + 0.6).collect()).collect();
    let (p, r) = precision_recall(&c0, &fake, 3).unwrap();
    assert!((p - 20.0 / 30.0).abs() < 1e-15 && (r - 19.0 / 40.0).abs() < 1e-15, "{p} {r}");
    // hand values: a point on a ball's boundary is inside; the ball radius is the k-th
    // neighbour distance among the set itself
    let real = vec![vec![0.0], vec![1.0], vec![3.0]];
    let fake = vec![vec![2.0], vec![5.1], vec![-1.0]];
    // radii k = 1: 1, 1, 2; 2.0 is within 1 of 1.0 → inside; 5.1 is 2.1 from 3 → outside;
    // −1.0 is 1 from 0 → inside
    let (p, _) = precision_recall(&real, &fake, 1).unwrap();
    assert!((p - 2.0 / 3.0).abs() < 1e-15, "{p}");
    assert!(precision_recall(&real[..1], &fake, 1).is_err());
}

fn fdot57_anm() -> Option<Vec<PathBuf>> {
    let dir = shared_data("fdot57")?;
    let mut anm: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains("-anm-"))
        .collect();
    anm.sort();
    Some(anm)
}

/// Reads and checks the outputs of one `validate` run; returns the summary.
fn check_outputs(out: &Path) -> serde_json::Value {
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "descriptor,ks,ks_floor,w1,w1_floor,target,pass");
    assert_eq!(lines.len(), 1 + SH_DESCRIPTOR_NAMES.len(), "{csv}");
    for (l, name) in lines[1..].iter().zip(SH_DESCRIPTOR_NAMES) {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 7, "{l}");
        assert_eq!(f[0], name);
        let v: Vec<f64> = f[1..5].iter().map(|x| x.parse().unwrap()).collect();
        assert!((0.0..=1.0).contains(&v[0]) && (0.0..=1.0).contains(&v[1]) && v[2] >= 0.0 && v[3] >= 0.0, "{l}");
        let targeted = !["mean_H", "corner_fraction"].contains(&name);
        if targeted {
            let t: f64 = f[5].parse().unwrap();
            assert!((t - (1.5 * v[1]).max(v[1] + 0.02)).abs() < 1e-12, "{l}");
            assert_eq!(f[6] == "true", v[0] <= t, "{l}");
        } else {
            assert!(f[5].is_empty() && f[6].is_empty(), "{l}");
        }
    }
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in ["accuracy", "floor"] {
        let a = s["classifier"][k].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&a), "classifier {k} {a}");
    }
    for k in ["precision", "recall", "precision_floor", "recall_floor"] {
        let a = s["precision_recall"][k].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&a), "{k} {a}");
    }
    let m = &s["memorisation"];
    assert!(m["held_median"].as_f64().unwrap() > 0.0 && m["virtual_median"].as_f64().unwrap() > 0.0);
    assert!((0.0..=1.0).contains(&m["copy_fraction"].as_f64().unwrap()));
    let inv = &s["invalid"];
    assert_eq!(inv["sampled"], s["n_virtual"]);
    let rate = inv["rate"].as_f64().unwrap();
    assert!((rate - inv["invalid"].as_f64().unwrap() / inv["sampled"].as_f64().unwrap()).abs() < 1e-15);
    let v = &s["verdict"];
    let all = v["descriptors"].as_bool().unwrap()
        && v["classifier"].as_bool().unwrap()
        && v["invalid"].as_bool().unwrap()
        && v["no_copies"].as_bool().unwrap();
    assert_eq!(v["all"].as_bool().unwrap(), all);
    assert_eq!(s["train_names"].as_array().unwrap().len() as u64, s["n_train"].as_u64().unwrap());
    for n in SH_DESCRIPTOR_NAMES {
        for kind in ["hist", "qq"] {
            let p = out.join(format!("{kind}_{n}.png"));
            let bytes = std::fs::read(&p).unwrap();
            assert!(bytes.len() > 1000 && bytes.starts_with(b"\x89PNG"), "{}", p.display());
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for w in ["Verdict", "Classifier", "Memorisation", "Invalid draws", "| sphericity |"] {
        assert!(report.contains(w), "report.md lacks {w}:\n{report}");
    }
    s
}

/// The protocol end to end on the 95 FDOT-57 `.anm` grains (default model and Gaussian): the
/// outputs are well formed; the bounds are asserted when [`ASSERT_TARGET`] is on.
#[test]
fn validate_fdot57_end_to_end() {
    let Some(anm) = fdot57_anm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    for model in [None, Some("gaussian")] {
        let out = tmp.path().join(model.unwrap_or("default"));
        let mut args: Vec<&str> = vec!["validate"];
        args.extend(anm.iter().map(|p| p.to_str().unwrap()));
        args.extend(["-o", out.to_str().unwrap(), "--seed", "1"]);
        if let Some(m) = model {
            args.extend(["--model", m]);
        }
        let (code, err) = run(&args);
        assert_eq!(code, 0, "{err}");
        println!("fdot57 {}: {}", model.unwrap_or("default"), err.trim());
        let s = check_outputs(&out);
        assert_eq!((s["n_train"].as_u64(), s["n_held"].as_u64(), s["n_virtual"].as_u64()), (Some(48), Some(47), Some(94)));
        if ASSERT_TARGET && model.is_none() {
            assert!(
                s["verdict"]["descriptors"].as_bool().unwrap(),
                "KS bounds: {}",
                std::fs::read_to_string(out.join("validation.csv")).unwrap()
            );
            assert!(s["verdict"]["classifier"].as_bool().unwrap(), "classifier {}", s["classifier"]);
            for part in ["invalid", "no_copies", "all"] {
                assert!(s["verdict"][part].as_bool().unwrap(), "{part}: {}", s["verdict"]);
            }
        }
    }
}

/// The library call gives the same numbers as the command (one code path), and the same split
/// and draws for a seed.
#[test]
fn validate_library_is_seeded() {
    let Some(anm) = fdot57_anm() else { return };
    let t = shgrain::io::coeffs::read_coeff_inputs(&anm[..40]).unwrap();
    let d = shgrain::sh::n_coeffs(t.conventions.lmax);
    let c = nalgebra::DMatrix::from_fn(t.len(), d, |j, i| t.values[j][i]);
    let opts = shgrain::generate::validate::ValidateOptions {
        fit: shgrain::generate::model::FitOptions { kind: shgrain::generate::model::ModelKind::Gaussian, ..Default::default() },
        seed: 5,
        ..Default::default()
    };
    let a = shgrain::generate::validate::run(&c, &t.conventions, &opts).unwrap();
    let b = shgrain::generate::validate::run(&c, &t.conventions, &opts).unwrap();
    assert_eq!(a.train_index, b.train_index);
    assert_eq!(a.descriptors, b.descriptors);
    assert_eq!(a.classifier, b.classifier);
    assert_eq!(a.memorisation, b.memorisation);
    assert_eq!((a.n_train, a.n_held, a.n_virtual), (20, 20, 40));
}

#[test]
fn validate_rejects_bad_input_clearly() {
    let Some(anm) = fdot57_anm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("v");
    // three grains: a one-grain training part
    let three: Vec<&str> = anm[..3].iter().map(|p| p.to_str().unwrap()).collect();
    let mut args = vec!["validate"];
    args.extend(&three);
    args.extend(["-o", out.to_str().unwrap()]);
    let (code, err) = run(&args);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("at least 2 grains"), "{err}");
    assert!(!out.join("summary.json").exists());
    let mut args = vec!["validate"];
    args.extend(&three);
    args.extend(["-o", out.to_str().unwrap(), "--split", "1.5"]);
    // options out of range are usage errors (exit 2: ARCHITECTURE.md "One CLI idiom")
    let (code, err) = run(&args);
    assert!(code == 2 && err.contains("--split"), "{err}");
    let (code, err) = run(&["validate", "/nonexistent/x.csv", "-o", out.to_str().unwrap()]);
    assert!(code == 1 && err.contains("/nonexistent/x.csv"), "{err}");
    let mut args = vec!["validate"];
    args.extend(&three);
    args.extend(["-o", out.to_str().unwrap(), "--model", "flow9"]);
    let (code, err) = run(&args);
    assert!(code == 2 && err.contains("flow9"), "{err}");
}
