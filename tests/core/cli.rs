//! The core commands end to end: fit → reconstruct on the stones, batches with bad files.

use crate::common::{shared_data, shgrain_bin};
use shgrain::io::coeffs::read_coeff_table;
use shgrain::io::mesh::read_mesh;
use shgrain::mesh::mass::mass_properties;
use shgrain::mesh::triage::{outer_shell, TriageRules};
use std::process::Command;

#[test]
fn stones_fit_and_reconstruct_within_two_percent() {
    let Some(dir) = shared_data("stones") else { return };
    let out = tempfile::tempdir().unwrap();
    let stones: Vec<_> = (1..=5).map(|i| dir.join(format!("stone-{i}.stl"))).collect();
    let csv = out.path().join("c.csv");
    let frames = out.path().join("frames.csv");
    let st = Command::new(shgrain_bin()).arg("fit").args(&stones).arg("-o").arg(&csv).arg("--frames").arg(&frames).output().unwrap();
    let log = String::from_utf8_lossy(&st.stderr);
    assert!(st.status.success(), "{log}");
    // what was set aside is said
    assert!(log.contains("stone-1.stl: fitted") && log.contains("set aside"), "{log}");
    let t = read_coeff_table(&csv).unwrap();
    assert_eq!(t.len(), 5);
    assert!(t.sidecar_found && t.conventions.lmax == 20);
    let fr = std::fs::read_to_string(&frames).unwrap();
    assert!(fr.lines().next().unwrap().contains("multi_crossing_fraction"));
    assert_eq!(fr.lines().count(), 6);
    let rec = out.path().join("rec");
    let st = Command::new(shgrain_bin()).arg("reconstruct").arg(&csv).arg("-o").arg(&rec).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    for (i, s) in stones.iter().enumerate() {
        let (shell, rep) = outer_shell(&read_mesh(s).unwrap(), &TriageRules::default()).unwrap();
        let v = mass_properties(&shell).volume;
        assert!(v > 0.0, "shell must be outward");
        let r = read_mesh(&rec.join(format!("stone-{}.stl", i + 1))).unwrap();
        let vr = mass_properties(&r).volume;
        eprintln!(
            "stone-{}: shell V {v:.6e}, SH lmax 20 V {vr:.6e} ({:+.3}%), set aside: {}",
            i + 1,
            100.0 * (vr / v - 1.0),
            rep.set_aside_summary()
        );
        assert!((vr / v - 1.0).abs() < 0.02, "stone-{}: {vr} vs {v}", i + 1);
    }
}

#[test]
fn batch_keeps_going_past_bad_files_and_writes_nothing_half() {
    let out = tempfile::tempdir().unwrap();
    let d = out.path();
    // good: an ellipsoid; bad: empty, truncated, garbage, open mesh
    let good = d.join("good.stl");
    shgrain::io::mesh::write_mesh(&good, &shgrain::sh::analytic::Shape::Ellipsoid { a: 1.0, b: 1.2, c: 1.5 }.mesh(12).unwrap()).unwrap();
    std::fs::write(d.join("empty.stl"), b"").unwrap();
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(d.join("truncated.stl"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(d.join("garbage.stl"), b"solid x\n facet normal 0 0 1\n  outer loop\n vertex 1 2\n").unwrap();
    let mut open = shgrain::mesh::sphere::geodesic_sphere(6);
    open.triangles.truncate(open.triangles.len() - 3);
    shgrain::io::mesh::write_mesh(&d.join("open.stl"), &open).unwrap();
    let csv = d.join("c.csv");
    let names = ["empty.stl", "good.stl", "truncated.stl", "garbage.stl", "open.stl"];
    let st = Command::new(shgrain_bin()).arg("fit").args(names.iter().map(|n| d.join(n))).arg("-o").arg(&csv).output().unwrap();
    let log = String::from_utf8_lossy(&st.stderr);
    assert_eq!(st.status.code(), Some(1), "{log}");
    assert!(log.contains("4 of 5 inputs failed"), "{log}");
    for n in ["empty.stl", "truncated.stl", "garbage.stl", "open.stl"] {
        assert!(log.lines().any(|l| l.contains(n) && l.contains("error")), "no reason for {n}: {log}");
    }
    let t = read_coeff_table(&csv).unwrap();
    assert_eq!(t.names, vec!["good.stl".to_string()]);
    // all bad: no output at all
    let csv2 = d.join("none.csv");
    let st = Command::new(shgrain_bin()).arg("fit").arg(d.join("empty.stl")).arg("-o").arg(&csv2).output().unwrap();
    assert!(!st.status.success());
    assert!(!csv2.exists());
    let leftovers: Vec<_> =
        std::fs::read_dir(d).unwrap().filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().contains(".tmp-")).collect();
    assert!(leftovers.is_empty(), "temporary files left behind");
}

#[test]
fn demo_runs_from_nothing() {
    let out = tempfile::tempdir().unwrap();
    let st = Command::new(shgrain_bin()).args(["demo", "--resolution", "16", "--population", "60", "-o"]).arg(out.path()).output().unwrap();
    assert!(st.status.success(), "{}\n{}", String::from_utf8_lossy(&st.stdout), String::from_utf8_lossy(&st.stderr));
    let t = read_coeff_table(&out.path().join("coeffs.csv")).unwrap();
    assert_eq!(t.len(), 5);
    // the whole way from grains to DEM inputs
    let report = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    assert!(!report.contains("failed"), "{report}");
    // every step is timed: 5 grains + 19 commands, each with a wall and a CPU time, and the total
    assert!(report.contains("| step | command | status | wall s | CPU s |"), "{report}");
    let rows: Vec<Vec<&str>> = report.lines().filter(|l| l.contains(" | ok | ")).map(|l| l.split(" | ").collect()).collect();
    assert_eq!(rows.len(), 5 + 19, "{report}");
    for r in &rows {
        let wall: f64 = r[3].parse().unwrap();
        let cpu: f64 = r[4].trim_end_matches(" |").parse().unwrap_or(0.0); // "n/a" off Linux
        assert!(wall >= 0.0 && cpu >= 0.0 && wall < 600.0, "{r:?}");
    }
    assert!(report.contains("| **total** |"), "{report}");
    for f in ["analysis/pca.csv", "models/mkde.json", "virtual/mkde.csv", "compare/mkde/distances.csv", "clumps/quality.csv"] {
        assert!(out.path().join(f).exists(), "demo did not write {f}");
    }
    for d in ["dem/liggghts", "dem/yade", "dem/lammps"] {
        assert!(std::fs::read_dir(out.path().join(d)).unwrap().count() > 0, "demo wrote nothing in {d}");
    }
}

/// The exit-code rule of every command (README "Commands"): 1 when an input failed (here: a
/// missing input file, or an output under a regular file for the commands without inputs), 2
/// for a usage error (clap's own, or an option the command refuses).
/// One row per command; a command added to `shgrain --help` without a row here fails.
#[test]
fn every_command_exits_1_for_a_failed_input_and_2_for_a_usage_error() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("blocker"), b"a file, not a folder").unwrap();
    let run = |args: &[&str]| -> (i32, String) {
        let o = Command::new(shgrain_bin()).args(args).current_dir(d.path()).output().unwrap();
        (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr))
    };
    // (command, args whose input is missing → 1, args with a usage error → 2)
    type Row<'a> = (&'a str, Option<&'a [&'a str]>, &'a [&'a str]);
    let table: [Row; 19] = [
        ("demo", Some(&["demo", "--core-only", "-o", "blocker/d"]), &["demo", "--bogus"]),
        ("triage", Some(&["triage", "nope.stl", "-o", "t.csv"]), &["triage", "nope.stl"]),
        ("fit", Some(&["fit", "nope.stl", "-o", "c.csv"]), &["fit", "nope.stl", "-o", "c.csv", "--lmax", "999"]),
        ("reconstruct", Some(&["reconstruct", "nope.csv", "-o", "r"]), &["reconstruct", "nope.csv", "-o", "r", "--format", "xyz"]),
        ("spectrum", Some(&["spectrum", "nope.csv"]), &["spectrum"]),
        ("convert", Some(&["convert", "nope.anm", "-o", "c.csv"]), &["convert", "a.csv", "b.anm", "-o", "x"]),
        ("quadrature", Some(&["quadrature", "--elements", "50", "-o", "blocker/q.csv"]), &["quadrature", "--bogus"]),
        ("describe", Some(&["describe", "nope.stl", "-o", "d.csv"]), &["describe", "nope.stl", "-o", "d.csv", "--oversampling", "0.5"]),
        ("convergence", Some(&["convergence", "nope.stl"]), &["convergence", "nope.stl", "--bogus"]),
        (
            "manufacture",
            Some(&["manufacture", "box", "-n", "3", "--lmax", "4", "-o", "blocker/m.csv"]),
            &["manufacture", "bogus", "-n", "3", "-o", "m.csv"],
        ),
        ("analyze", Some(&["analyze", "nope.csv", "-o", "a"]), &["analyze", "nope.csv"]),
        ("model", Some(&["model", "fit", "nope.csv", "-o", "m.json"]), &["model", "fit", "nope.csv", "-o", "m.json", "--model", "bogus"]),
        (
            "sample",
            Some(&["sample", "nope.json", "-n", "3", "-o", "v.csv"]),
            &["sample", "nope.json", "-n", "3", "-o", "v.csv", "--psd-basis", "bogus"],
        ),
        ("compare", Some(&["compare", "nope.csv", "nope2.csv", "-o", "c"]), &["compare", "nope.csv", "-o", "c"]),
        ("validate", Some(&["validate", "nope.csv", "-o", "v"]), &["validate", "nope.csv", "-o", "v", "--bogus"]),
        ("clump", Some(&["clump", "nope.stl", "-o", "k", "--spheres", "5"]), &["clump", "nope.stl", "-o", "k"]),
        ("merge", Some(&["merge", "nope.csv", "-o", "m.csv"]), &["merge", "-o", "m.csv"]),
        (
            "export-dem",
            Some(&["export-dem", "--format", "yade", "nope", "-o", "e"]),
            &["export-dem", "--format", "bogus", "nope", "-o", "e"],
        ),
        ("bench-read", Some(&["bench-read", "nope.stl"]), &["bench-read", "--bogus"]),
    ];
    // every visible command has a row
    let (_, help) = run(&["--help"]);
    let listed: Vec<&str> = help
        .split("Commands:")
        .nth(1)
        .unwrap_or("")
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    for c in &listed {
        assert!(table.iter().any(|(name, _, _)| name == c), "`shgrain {c}` has no row in the exit-code table");
    }
    let mut wrong = Vec::new();
    for (name, failed_input, usage) in table {
        if let Some(args) = failed_input {
            let (code, err) = run(args);
            if code != 1 {
                wrong.push(format!("{name}: `shgrain {}` exited {code}, expected 1 (an input failed): {err}", args.join(" ")));
            }
        }
        let (code, err) = run(usage);
        if code != 2 {
            wrong.push(format!("{name}: `shgrain {}` exited {code}, expected 2 (usage): {err}", usage.join(" ")));
        }
        assert!(!d.path().join("m.csv").exists() && !d.path().join("c.csv").exists(), "{name}: an output appeared");
    }
    assert!(wrong.is_empty(), "exit codes off the rule:\n{}", wrong.join("\n"));
}

/// The batch commands keep going past a failed input (README "Commands"): with one good input
/// and one missing file, each writes the good input's output, names the missing file in its
/// failure list (`F of N inputs failed`) and exits 1. One row per batch command.
#[test]
fn batch_commands_write_the_good_inputs_and_exit_1_when_one_failed() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n).display().to_string();
    let mesh = shgrain::sh::analytic::Shape::Ellipsoid { a: 1.0, b: 1.2, c: 1.5 }.mesh(10).unwrap();
    shgrain::io::mesh::write_mesh(&d.path().join("good.stl"), &mesh).unwrap();
    let fit = Command::new(shgrain_bin()).args(["fit", &p("good.stl"), "--lmax", "6", "-o", &p("good.csv")]).output().unwrap();
    assert!(fit.status.success(), "{}", String::from_utf8_lossy(&fit.stderr));
    let conv = Command::new(shgrain_bin()).args(["convert", &p("good.csv"), "-o", &p("anm")]).output().unwrap();
    assert!(conv.status.success(), "{}", String::from_utf8_lossy(&conv.stderr));
    let anm = p("anm/good.anm");
    let missing = p("missing.stl");
    // (command, arguments, the output that must hold the good input)
    let table: [(&str, Vec<String>, String); 6] = [
        ("triage", vec![p("good.stl"), missing.clone(), "-o".into(), p("t.csv")], p("t.csv")),
        ("fit", vec![p("good.stl"), missing.clone(), "--lmax".into(), "6".into(), "-o".into(), p("f.csv")], p("f.csv")),
        ("describe", vec![p("good.stl"), missing.clone(), "-o".into(), p("d.csv")], p("d.csv")),
        ("clump", vec![p("good.stl"), missing.clone(), "--spheres".into(), "4".into(), "-o".into(), p("k")], p("k/quality.csv")),
        ("convert", vec![anm.clone(), p("missing.anm"), "-o".into(), p("c.csv")], p("c.csv")),
        ("bench-read", vec![p("good.stl"), missing.clone()], String::new()),
    ];
    let mut wrong = Vec::new();
    for (cmd, args, out) in table {
        let o = Command::new(shgrain_bin()).arg(cmd).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        if o.status.code() != Some(1) {
            wrong.push(format!("{cmd}: exited {:?}, expected 1: {err}", o.status.code()));
        }
        if !err.contains(&format!("shgrain {cmd}: 1 of 2 inputs failed:")) || !err.contains("missing.") {
            wrong.push(format!("{cmd}: no failure list naming the missing input: {err}"));
        }
        if !out.is_empty() && !std::fs::read_to_string(&out).is_ok_and(|t| t.contains("good")) {
            wrong.push(format!("{cmd}: {out} does not hold the good input"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// A population whose coefficients no grain has (`c0 ≤ 0`: c0 = √(4π)·mean radius) is a data
/// error of the file, not a usage error: `analyze`, `model fit` and `validate` exit 1 and name
/// the file and the grain.
#[test]
fn a_population_with_c0_not_positive_is_a_failed_input() {
    let d = tempfile::tempdir().unwrap();
    let good = d.path().join("m.csv");
    let st = Command::new(shgrain_bin()).args(["manufacture", "box", "-n", "12", "--lmax", "4", "-o"]).arg(&good).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let t = read_coeff_table(&good).unwrap();
    let bad = d.path().join("bad.csv");
    shgrain::io::coeffs::write_coeff_csv(&bad, &t.conventions, None, |w| {
        for (j, (n, v)) in t.names.iter().zip(&t.values).enumerate() {
            let mut v = v.clone();
            if j == 3 {
                v[0] = -v[0];
            }
            w.write_all(shgrain::io::coeffs::coeff_row(n, &v).as_bytes()).unwrap();
        }
        Ok(t.len())
    })
    .unwrap();
    let b = bad.display().to_string();
    for args in [vec!["analyze", &b, "-o", "a"], vec!["model", "fit", &b, "-o", "m.json"], vec!["validate", &b, "-o", "v"]] {
        let o = Command::new(shgrain_bin()).args(&args).current_dir(d.path()).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("bad.csv") && err.contains("grain 3") && err.contains("must be positive"), "{args:?}: {err}");
    }
}

/// `describe` (and `clump`) read a `.dat` input as an `.anm` file, as NIST's shape sets name
/// them (`../shared/data/fdot57/A-anm-00001.dat`); a `.dat` that is not an `.anm` is that
/// input's failure (named, exit 1), the others are written.
#[test]
fn describe_reads_dat_files_as_anm_and_refuses_other_dat_by_content() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n).display().to_string();
    let mesh = shgrain::sh::analytic::Shape::Ellipsoid { a: 1.0, b: 1.2, c: 1.5 }.mesh(10).unwrap();
    shgrain::io::mesh::write_mesh(&d.path().join("e.stl"), &mesh).unwrap();
    let fit = Command::new(shgrain_bin()).args(["fit", &p("e.stl"), "--lmax", "6", "-o", &p("e.csv")]).output().unwrap();
    assert!(fit.status.success(), "{}", String::from_utf8_lossy(&fit.stderr));
    let conv = Command::new(shgrain_bin()).args(["convert", &p("e.csv"), "-o", &p("anm")]).output().unwrap();
    assert!(conv.status.success(), "{}", String::from_utf8_lossy(&conv.stderr));
    std::fs::copy(d.path().join("anm/e.anm"), d.path().join("grain-anm-00001.dat")).unwrap();
    std::fs::write(d.path().join("gauss120.dat"), "120\n0.1 0.2\n").unwrap();
    let o = Command::new(shgrain_bin())
        .args(["describe", &p("anm/e.anm"), &p("grain-anm-00001.dat"), &p("gauss120.dat"), "-o", &p("d.csv")])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("1 of 3 inputs failed") && err.contains("gauss120.dat"), "{err}");
    let rows: Vec<String> = std::fs::read_to_string(d.path().join("d.csv")).unwrap().lines().skip(1).map(String::from).collect();
    assert_eq!(rows.len(), 2, "{rows:?}");
    // the .dat copy gives the .anm's descriptors, byte for byte after the name
    let tail = |r: &str| r.split_once(',').unwrap().1.to_string();
    assert!(rows[0].starts_with("e.anm,") && rows[1].starts_with("grain-anm-00001.dat,"), "{rows:?}");
    assert_eq!(tail(&rows[0]), tail(&rows[1]));
    // the shipped data set, when present
    if let Some(data) = shared_data("fdot57") {
        let o = Command::new(shgrain_bin()).arg("describe").arg(data.join("A-anm-00001.dat")).args(["-o", &p("f.csv")]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}
