//! Integration tests of `shgrain::stats` and the `manufacture` / `analyze` commands:
//! golden values from scipy and scikit-learn (tests/stats/make_goldens.py), thesis Table 5.1,
//! the five-family clustering of thesis 5.1.2, appendix C's independence tests, bad input.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::Value;
use shgrain::stats::gmm::{gmm, GmmOptions};
use shgrain::stats::hypothesis::{dagostino_k2, mi_independence_test, mutual_information, shapiro_wilk, spearman};
use shgrain::stats::kmeans::{kmeans, KMeansOptions};
use shgrain::stats::manufacture::{manufacture, Family};
use shgrain::stats::normalize::{normalize, split_size};
use shgrain::stats::pca::Pca;
use shgrain::stats::selection::{select_clusters, SelectionOptions};
use shgrain::stats::silhouette::{adjusted_rand_index, silhouette_euclidean};
use std::path::PathBuf;
use std::process::Command;

fn goldens() -> Value {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/stats/goldens.json");
    serde_json::from_str(&std::fs::read_to_string(p).expect("goldens.json is committed")).expect("valid JSON")
}

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn vecu(v: &Value) -> Vec<usize> {
    v.as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect()
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vecf).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn normality_tests_match_scipy() {
    // tolerances: K² and its p to 1e-11 relative (closed forms; observed ≤ 1e-12); W to 1e-8
    // and its p to 1e-6 relative (observed ≤ 1.4e-9 and 2.8e-7: Royston's polynomials are
    // evaluated as scipy does, but the normal quantiles come from different routines)
    for case in goldens()["normality"].as_array().unwrap() {
        let x = vecf(&case["x"]);
        let n = case["n"].as_u64().unwrap();
        let k = dagostino_k2(&x).unwrap();
        let w = shapiro_wilk(&x).unwrap();
        let (gk, gkp, gw, gwp) =
            (case["k2"].as_f64().unwrap(), case["k2_p"].as_f64().unwrap(), case["w"].as_f64().unwrap(), case["w_p"].as_f64().unwrap());
        println!(
            "n={n:5} {:12}: K² {:.6e} (scipy {gk:.6e}) p {:.4e} ({gkp:.4e}); W {:.8} ({gw:.8}) p {:.4e} ({gwp:.4e})",
            case["kind"], k.statistic, k.p_value, w.statistic, w.p_value
        );
        println!(
            "   relative errors: K² {:.1e}, p {:.1e}, W {:.1e}, p {:.1e}",
            rel(k.statistic, gk),
            rel(k.p_value, gkp),
            rel(w.statistic, gw),
            rel(w.p_value, gwp)
        );
        assert!(rel(k.statistic, gk) < 1e-11 && rel(k.p_value, gkp) < 1e-11, "K², n = {n}");
        assert!(rel(w.statistic, gw) < 1e-8, "W, n = {n}");
        assert!(rel(w.p_value, gwp) < 1e-6, "Shapiro p, n = {n}");
    }
}

#[test]
fn spearman_matches_scipy() {
    // tolerance 1e-12 on ρ (ranks are exact), 1e-9 relative on p (Student t tail)
    for case in goldens()["spearman"].as_array().unwrap() {
        let r = spearman(&vecf(&case["x"]), &vecf(&case["y"])).unwrap();
        let (gr, gp) = (case["rho"].as_f64().unwrap(), case["p"].as_f64().unwrap());
        assert!((r.statistic - gr).abs() < 1e-12, "{} vs {gr}", r.statistic);
        assert!(rel(r.p_value, gp) < 1e-9, "{} vs {gp}", r.p_value);
    }
}

#[test]
fn mutual_information_matches_scikit_learn() {
    // scikit-learn adds a 1e-10 relative jitter before the k-NN search; on continuous data it
    // changes no neighbour, so the estimates agree to 1e-9 absolute
    for case in goldens()["mutual_information"].as_array().unwrap() {
        let k = case["k"].as_u64().unwrap() as usize;
        let mi = mutual_information(&vecf(&case["x"]), &vecf(&case["y"]), k).unwrap();
        let g = case["mi"].as_f64().unwrap();
        println!("{}: MI {mi:.12} (scikit-learn {g:.12})", case["case"]);
        assert!((mi - g).abs() < 1e-9, "{}: {mi} vs {g}", case["case"]);
    }
}

#[test]
fn kmeans_matches_scikit_learn() {
    // same optimum: inertia to 1e-9 relative, identical partition (ARI 1), silhouette of the
    // same labels to 1e-12
    let g = &goldens()["kmeans"];
    let x = matrix(&g["x"]);
    let r = kmeans(&x, 3, &KMeansOptions::default()).unwrap();
    let labels = vecu(&g["labels"]);
    assert!(rel(r.inertia, g["inertia"].as_f64().unwrap()) < 1e-9, "{} vs {}", r.inertia, g["inertia"]);
    assert_eq!(adjusted_rand_index(&r.labels, &labels).unwrap(), 1.0);
    let s = silhouette_euclidean(&x, &labels).unwrap();
    assert!((s - g["silhouette"].as_f64().unwrap()).abs() < 1e-12);
}

#[test]
fn gaussian_mixture_matches_scikit_learn() {
    // both fits converged to tol 1e-12 from their own initialisations: parameters agree to
    // 1e-6 relative, the mean log-likelihood and BIC to 1e-9 relative
    let g = &goldens()["gmm"];
    let x = matrix(&g["x"]);
    let fit = gmm(&x, 3, &GmmOptions { tol: 1e-12, max_iter: 5000, ..GmmOptions::default() }).unwrap();
    let mut order: Vec<usize> = (0..3).collect();
    order.sort_by(|&a, &b| (fit.means[(a, 0)] + 10.0 * fit.means[(a, 1)]).total_cmp(&(fit.means[(b, 0)] + 10.0 * fit.means[(b, 1)])));
    let gw = vecf(&g["weights"]);
    let gm = matrix(&g["means"]);
    for (k, &o) in order.iter().enumerate() {
        assert!(rel(fit.weights[o], gw[k]) < 1e-6, "weight {k}");
        for i in 0..2 {
            assert!((fit.means[(o, i)] - gm[(k, i)]).abs() < 1e-6 * gm.abs().max(), "mean {k},{i}");
        }
        let gc = matrix(&g["covariances"][k]);
        assert!((&fit.covariances[o] - &gc).abs().max() < 1e-6 * gc.abs().max(), "covariance {k}");
    }
    assert!(rel(fit.mean_log_likelihood, g["mean_log_likelihood"].as_f64().unwrap()) < 1e-9);
    assert!(rel(fit.bic(&x).unwrap(), g["bic"].as_f64().unwrap()) < 1e-9);
    let one = gmm(&x, 1, &GmmOptions::default()).unwrap();
    assert!(rel(one.bic(&x).unwrap(), g["bic_k1"].as_f64().unwrap()) < 1e-9);
    assert_eq!(adjusted_rand_index(&fit.predict(&x).unwrap(), &vecu(&g["labels"])).unwrap(), 1.0);
}

#[test]
fn adjusted_rand_index_matches_scikit_learn() {
    for case in goldens()["ari"].as_array().unwrap() {
        let v = adjusted_rand_index(&vecu(&case["a"]), &vecu(&case["b"])).unwrap();
        assert!((v - case["ari"].as_f64().unwrap()).abs() < 1e-12);
    }
}

fn relative_perturbations(c: &DMatrix<f64>) -> DMatrix<f64> {
    split_size(&normalize(c).unwrap()).1
}

#[test]
fn thesis_table_5_1_components_at_99_percent() {
    // 1000 grains per family at lmax 20 (the thesis's sizes are not stated; 1000 as in 5.1.2)
    let thesis = [
        (Family::Spheroid, 2),
        (Family::Prolate, 2),
        (Family::Oblate, 2),
        (Family::Cube, 3),
        (Family::Cylinder, 2),
        (Family::Box, 6),
        (Family::Diamond, 4),
    ];
    println!("family     thesis m99   shgrain m99   CV(1..4)");
    let mut bad = Vec::new();
    for (f, m_thesis) in thesis {
        let p = manufacture(&[f], 1000, 2024, 20, 4.0).unwrap();
        let pca = Pca::fit(&relative_perturbations(&p.coeffs)).unwrap();
        let m = pca.components_for_variance(0.99).unwrap();
        let cv = pca.cumulative_variance();
        println!("{:10} {m_thesis:>10} {m:>13}   {:.3} {:.3} {:.3} {:.3}", f.name(), cv[0], cv[1], cv[2], cv[3]);
        if m.abs_diff(m_thesis) > 1 {
            bad.push((f, m, m_thesis));
        }
    }
    assert!(bad.is_empty(), "families off by more than 1: {bad:?}");
}

#[test]
fn five_families_are_recovered_by_the_mixture() {
    // thesis 5.1.2: 1000 each of prolate, oblate, spheroid, cube, cylinder; first 4 PCs
    let fams = [Family::Prolate, Family::Oblate, Family::Spheroid, Family::Cube, Family::Cylinder];
    let p = manufacture(&fams, 1000, 7, 20, 4.0).unwrap();
    let x = relative_perturbations(&p.coeffs);
    let pca = Pca::fit(&x).unwrap();
    let z = pca.project(&x, 4).unwrap();
    let s = select_clusters(&z, &SelectionOptions { nc_max: 8, n_init: 10, seed: 3 }).unwrap();
    let truth: Vec<usize> = p.params.iter().map(|q| fams.iter().position(|&f| f == q.family).unwrap()).collect();
    for r in &s.rows {
        println!("{:6} Nc={} silhouette {:?} inertia {:?} bic {:?}", r.method.name(), r.nc, r.silhouette, r.inertia, r.bic);
    }
    let ari = adjusted_rand_index(&s.gmm_labels, &truth).unwrap();
    println!("mixture Nc = {} (thesis 5), K-Means Nc = {} (thesis 3), mixture ARI {ari}", s.gmm_nc, s.kmeans_nc);
    assert_eq!(s.gmm_nc, 5);
    assert_eq!(ari, 1.0);
}

/// Appendix C's six bivariate cases (500 samples each), with the thesis's decisions at α = 5 %:
/// (name, x, y, Spearman rejects H0, MI rejects H0).
/// (name, x, y, Spearman rejects, MI rejects).
type Case = (&'static str, Vec<f64>, Vec<f64>, bool, bool);

fn appendix_c() -> Vec<Case> {
    let n = 500;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let u = |a: f64, b: f64, r: &mut ChaCha8Rng| r.gen_range(a..b);
    let g = |r: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(r) };
    let mut out = Vec::new();
    // C.1 independent uniforms
    let (x, y): (Vec<f64>, Vec<f64>) = (0..n).map(|_| (u(0.0, 1.0, &mut rng), u(0.0, 1.0, &mut rng))).unzip();
    out.push(("C.1 uniform", x, y, false, false));
    // C.2 linear: X ~ U(0, 10), Y = X + ε
    let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|_| {
            let x = u(0.0, 10.0, &mut rng);
            (x, x + g(&mut rng))
        })
        .unzip();
    out.push(("C.2 linear", x, y, true, true));
    // C.3 quadratic: the thesis prints X ~ U(0, 10) but reports ρ ≈ 0, which only a symmetric
    // X gives; X ~ U(−10, 10), Y = X² + ε
    let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|_| {
            let x = u(-10.0, 10.0, &mut rng);
            (x, x * x + g(&mut rng))
        })
        .unzip();
    out.push(("C.3 quadratic", x, y, false, true));
    // C.4 independent Gaussians
    let (x, y): (Vec<f64>, Vec<f64>) = (0..n).map(|_| (g(&mut rng), g(&mut rng))).unzip();
    out.push(("C.4 independent Gaussians", x, y, false, false));
    // C.5 correlated Gaussians, correlation −0.77 (the thesis's Σ is not printed)
    let rho = -0.77f64;
    let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|_| {
            let (a, b) = (g(&mut rng), g(&mut rng));
            (a, rho * a + (1.0 - rho * rho).sqrt() * b)
        })
        .unzip();
    out.push(("C.5 correlated Gaussians", x, y, true, true));
    // C.6 uniform on the square |x| + |y| ≤ 1 (a rotated square: dependent, uncorrelated)
    let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|_| {
            let (a, b) = (u(-1.0, 1.0, &mut rng), u(-1.0, 1.0, &mut rng));
            ((a + b) / 2.0, (a - b) / 2.0)
        })
        .unzip();
    out.push(("C.6 square", x, y, false, true));
    out
}

#[test]
fn appendix_c_decisions_at_five_percent() {
    // B = 100 permutations as the thesis; under H0 each decision is wrong with probability
    // 5 %, so the seeds are fixed (the data seed 42, the permutation seed 1)
    for (name, x, y, sp_rej, mi_rej) in appendix_c() {
        let s = spearman(&x, &y).unwrap();
        let m = mi_independence_test(&x, &y, 3, 100, 1).unwrap();
        println!("{name:28} Spearman ρ {:+.3} p {:.3e} | MI {:.3} p {:.3}", s.statistic, s.p_value, m.statistic, m.p_value);
        assert_eq!(s.p_value < 0.05, sp_rej, "{name}: Spearman");
        assert_eq!(m.p_value < 0.05, mi_rej, "{name}: MI");
    }
}

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_shgrain"))
}

#[test]
fn manufacture_and_analyze_write_their_tables() {
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("mix.csv");
    let o = Command::new(bin())
        .args(["manufacture", "prolate,cube", "--mix", "-n", "40", "--seed", "5", "--lmax", "8", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let params = std::fs::read_to_string(d.path().join("mix.params.csv")).unwrap();
    assert!(params.starts_with("name,family,L,A,rE,rF,e1,e2\nprolate_0,prolate,"));
    assert_eq!(params.lines().count(), 81);
    // the same seed gives the same bytes
    let csv2 = d.path().join("again.csv");
    Command::new(bin())
        .args(["manufacture", "prolate,cube", "--mix", "-n", "40", "--seed", "5", "--lmax", "8", "-o"])
        .arg(&csv2)
        .output()
        .unwrap();
    assert_eq!(std::fs::read(&csv).unwrap(), std::fs::read(&csv2).unwrap());
    let out = d.path().join("an");
    let o = Command::new(bin())
        .args(["analyze"])
        .arg(&csv)
        .arg("-o")
        .arg(&out)
        .args(["--components", "3", "--mi-resamples", "9", "--nc-max", "4"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let head = |f: &str| std::fs::read_to_string(out.join(f)).unwrap().lines().next().unwrap().to_string();
    assert_eq!(head("pca.csv"), "q,cv,variance");
    assert_eq!(head("selection.csv"), "method,nc,silhouette,inertia,bic");
    assert_eq!(head("clusters.csv"), "name,kmeans,gmm");
    assert_eq!(head("tests.csv"), "test,subset,coefficient,statistic,p_value");
    let clusters = std::fs::read_to_string(out.join("clusters.csv")).unwrap();
    assert_eq!(clusters.lines().count(), 81);
    // two well-separated families: the mixture finds them
    let gl: Vec<usize> = clusters.lines().skip(1).map(|l| l.split(',').nth(2).unwrap().parse().unwrap()).collect();
    let truth: Vec<usize> = (0..80).map(|j| j / 40).collect();
    assert_eq!(adjusted_rand_index(&gl, &truth).unwrap(), 1.0);
    let tests = std::fs::read_to_string(out.join("tests.csv")).unwrap();
    assert!(tests.lines().any(|l| l.starts_with("shapiro,all,c0,")));
    assert!(tests.lines().any(|l| l.starts_with("mi,gmm1,c")));
    for f in ["pca.svg", "selection.svg", "clusters.svg", "summary.json", "mean.stl", "mode1_plus.stl"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 100, "{f}");
    }
}

#[test]
fn analyze_rejects_bad_input_with_a_message() {
    let d = tempfile::tempdir().unwrap();
    let header = "name,c0,c1,c2,c3\n";
    let cases = [
        ("empty.csv", String::new(), "no `name` column", 1),
        ("header.csv", header.to_string(), "no grains", 1),
        ("single.csv", format!("{header}g0,3.5,0.1,0.2,0.3\n"), "at least 2 grains", 1),
        ("nan.csv", format!("{header}g0,3.5,0.1,0.2,0.3\ng1,3.0,NaN,0.2,0.1\ng2,3.1,0.1,0.0,0.1\n"), "nan.csv:3: c1", 1),
        ("ragged.csv", format!("{header}g0,3.5,0.1,0.2\n"), "ragged.csv:2", 1),
        ("negative.csv", format!("{header}g0,-3.5,0.1,0.2,0.3\ng1,3.0,0.1,0.2,0.1\ng2,3.1,0.1,0.0,0.1\n"), "c0", 1),
    ];
    // exit 1 for an input that failed (`cli::common::exit`): a non-positive c0 is a data error
    // of the file (`cli::common::population_matrix`), not a usage error
    for (f, text, msg, want) in cases {
        let p = d.path().join(f);
        std::fs::write(&p, text).unwrap();
        let out = d.path().join(format!("{f}.out"));
        let o = Command::new(bin()).arg("analyze").arg(&p).arg("-o").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(want), "{f}: {err}");
        assert!(err.contains(msg) && err.contains(f), "{f}: {err}");
        assert!(!out.join("pca.csv").exists(), "{f}: no output on failure");
    }
}

#[test]
fn manufacture_rejects_bad_arguments() {
    let d = tempfile::tempdir().unwrap();
    for args in [vec!["manufacture", "torus", "-n", "3"], vec!["manufacture", "box", "-n", "0"], vec!["manufacture", "box,cube", "-n", "3"]]
    {
        let o = Command::new(bin()).args(&args).arg("-o").arg(d.path().join("x.csv")).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(!d.path().join("x.csv").exists());
    }
}

#[test]
fn analyze_is_byte_identical_on_any_thread_count() {
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("db.csv");
    let o = Command::new(bin())
        .args(["manufacture", "diamond,box", "--mix", "-n", "60", "--seed", "9", "--lmax", "10", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success());
    let run = |threads: &str| {
        let out = d.path().join(format!("an{threads}"));
        let o = Command::new(bin())
            .env("RAYON_NUM_THREADS", threads)
            .arg("analyze")
            .arg(&csv)
            .arg("-o")
            .arg(&out)
            .args(["--components", "4", "--mi-resamples", "19", "--nc-max", "4", "--independence-coeffs", "12"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (a, b) = (run("1"), run("3"));
    for f in ["pca.csv", "selection.csv", "clusters.csv", "tests.csv", "mean.stl"] {
        assert_eq!(std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap(), "{f} differs between 1 and 3 threads");
    }
}
