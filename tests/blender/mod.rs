//! The Blender add-on (`blender-addon/`) run headless in both hosts it supports:
//! Debian's `blender` 3.4 (legacy add-on) and the `bpy` 5.0 module from PyPI (extension).
//!
//! Each test stages the add-on with the freshly built `libshgrain.so` inside it, packages it
//! the way users get it (a zip for 3.4; `blender_ext.py build` + `validate` for 5.0), then runs
//! `blender-addon/tests/driver.py` in the host, which installs, enables and drives the
//! operators and writes a JSON report that the test checks. A host that is not installed makes
//! the test print `SKIPPED: <why>` (`.ci/install-blender.sh` installs both).

use std::path::{Path, PathBuf};
use std::process::Command;

/// One Blender host.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Host {
    /// Debian's `blender` 3.4.1 executable (legacy add-on with `bl_info`).
    Legacy,
    /// The `bpy` 5.0.1 wheel in `${SHGRAIN_VENVS:-/opt/shgrain-venvs}/bpy` (extension).
    Extension,
}

const HOSTS: [Host; 2] = [Host::Legacy, Host::Extension];

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn venv_python() -> PathBuf {
    let venvs = std::env::var("SHGRAIN_VENVS").unwrap_or_else(|_| "/opt/shgrain-venvs".into());
    PathBuf::from(venvs).join("bpy/bin/python")
}

fn blender_ext_tool() -> PathBuf {
    let out = Command::new(venv_python())
        .args(["-c", "import bpy, os; print(os.path.join(bpy.utils.system_resource('SCRIPTS'), 'addons_core/bl_pkg/cli/blender_ext.py'))"])
        .env("HOME", std::env::temp_dir())
        .output()
        .expect("run the bpy venv's python");
    let dir = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let tool = PathBuf::from(dir);
    assert!(tool.exists(), "blender_ext.py not found at {}", tool.display());
    tool
}

/// Whether `host` is installed; prints the SKIPPED line when it is not.
fn available(host: Host) -> bool {
    let ok = match host {
        Host::Legacy => Command::new("blender").arg("--version").output().map(|o| o.status.success()).unwrap_or(false),
        Host::Extension => venv_python().exists(),
    };
    if !ok {
        crate::common::skip(format_args!(
            "{} is not installed (run .ci/install-blender.sh)",
            match host {
                Host::Legacy => "Debian's `blender` executable",
                Host::Extension => "the bpy venv (python with bpy 5.0.1)",
            }
        ));
    }
    ok
}

/// The `libshgrain.so` that `cargo test` built for this test binary: `target/<profile>/deps/`
/// (cargo test refreshes that one; the copy in `target/<profile>/` only `cargo build` does).
fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("target/<profile>/deps");
    let lib = [deps.join("libshgrain.so"), deps.parent().unwrap_or(deps).join("libshgrain.so")].into_iter().find(|p| p.exists());
    lib.unwrap_or_else(|| panic!("libshgrain.so is missing beside {}: the cdylib is built by `cargo test`", exe.display()))
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        let n = name.to_string_lossy();
        if n == "__pycache__" || n.ends_with(".pyc") {
            continue;
        }
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(&name));
        } else {
            std::fs::copy(&p, to.join(&name)).unwrap();
        }
    }
}

/// Stage `blender-addon/shgrain_blender` + `lib/libshgrain.so` under `work` and package it for
/// `host`; returns the package path.
fn package(host: Host, work: &Path) -> PathBuf {
    let stage = work.join("stage/shgrain_blender");
    copy_dir(&repo().join("blender-addon/shgrain_blender"), &stage);
    std::fs::create_dir_all(stage.join("lib")).unwrap();
    std::fs::copy(library(), stage.join("lib/libshgrain.so")).unwrap();
    let zip = work.join("shgrain_blender.zip");
    match host {
        Host::Legacy => {
            // A plain zip with the package folder at its root, made with Blender's own Python's
            // stdlib through the system python3 (no zip crate needed).
            let st = Command::new("python3").args(["-m", "zipfile", "-c"]).arg(&zip).arg(&stage).status().expect("python3 -m zipfile");
            assert!(st.success(), "zipping the add-on failed");
        }
        Host::Extension => {
            let tool = blender_ext_tool();
            for args in [
                vec![
                    "build".to_string(),
                    "--source-dir".into(),
                    stage.display().to_string(),
                    "--output-filepath".into(),
                    zip.display().to_string(),
                ],
                vec!["validate".to_string(), zip.display().to_string()],
            ] {
                let out = Command::new(venv_python()).arg(&tool).args(&args).env("HOME", work).output().unwrap();
                assert!(
                    out.status.success(),
                    "blender_ext.py {} failed:\n{}{}",
                    args[0],
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                );
            }
        }
    }
    zip
}

/// Run scenario `scenario` of `blender-addon/tests/scenarios.py` in `host` and return its JSON report.
fn run(host: Host, scenario: &str, opts: &[(&str, String)]) -> (serde_json::Value, tempfile::TempDir) {
    let work = tempfile::tempdir().unwrap();
    let pkg = package(host, work.path());
    let home = work.path().join("home");
    std::fs::create_dir_all(&home).unwrap();
    let out = work.path().join("report.json");
    let driver = repo().join("blender-addon/tests/driver.py");
    let mut args: Vec<String> = vec![
        "--package".into(),
        pkg.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--scenario".into(),
        scenario.into(),
        "--work".into(),
        work.path().display().to_string(),
    ];
    for (k, v) in opts {
        args.push(format!("--{k}"));
        args.push(v.clone());
    }
    let mut cmd = match host {
        Host::Legacy => {
            let mut c = Command::new("blender");
            c.args(["-b", "--factory-startup", "--python-exit-code", "1", "--python"]).arg(&driver).arg("--");
            c
        }
        Host::Extension => {
            let mut c = Command::new(venv_python());
            c.arg(&driver);
            c
        }
    };
    let o = cmd.args(&args).env("HOME", &home).env_remove("SHGRAIN_LIB").current_dir(work.path()).output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{host:?} scenario {scenario} failed:\n{log}");
    let text = std::fs::read_to_string(&out).unwrap_or_else(|e| panic!("{host:?}: no report ({e}):\n{log}"));
    (serde_json::from_str(&text).unwrap(), work)
}

#[test]
fn addon_installs_and_enables_in_both_hosts() {
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, _w) = run(host, "install", &[]);
        let want_version = env!("CARGO_PKG_VERSION");
        assert_eq!(r["library_version"], want_version, "{host:?}: {r}");
        assert_eq!(
            r["operators"],
            serde_json::json!(["shgrain_export_dem", "shgrain_fit", "shgrain_fit_population", "shgrain_generate_assembly"]),
            "{host:?}: {r}"
        );
        let module = r["module"].as_str().unwrap();
        match host {
            Host::Legacy => assert_eq!(module, "shgrain_blender"),
            Host::Extension => assert!(module.starts_with("bl_ext.") && module.ends_with(".shgrain_blender"), "{module}"),
        }
        // The library is the one shipped inside the installed package, not the build tree's.
        let lib = r["library_path"].as_str().unwrap();
        assert!(lib.ends_with("shgrain_blender/lib/libshgrain.so") && lib.contains("/home/"), "{host:?}: {lib}");
        assert_eq!(r["unregistered"], true, "{host:?}: {r}");
    }
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn generate_assembly_places_200_grains_without_overlap_in_the_box_in_both_hosts() {
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, _w) = run(host, "assembly", &[("n", "200".into()), ("box", "11.0".into())]);
        assert_eq!(r["n_objects"], 200, "{host:?}: {r}");
        // Checked by the library (shg_mesh_count_overlaps) on the placed world meshes.
        assert_eq!(r["overlaps"], 0, "{host:?}: {r}");
        assert!(f(&r["overlaps_after_moving_one"]) >= 1.0, "{host:?}: the overlap check must see a moved grain: {r}");
        assert!(f(&r["min_coord"]) >= 0.0 && f(&r["max_coord"]) <= 11.0, "{host:?}: outside the box: {r}");
        assert_eq!(r["same_seed_identical"], true, "{host:?}: {r}");
        assert_eq!(r["other_seed_differs"], true, "{host:?}: {r}");
        assert_eq!(
            (r["linked_objects"].clone(), r["linked_meshes"].clone(), r["linked_overlaps"].clone()),
            (50.into(), 5.into(), 0.into()),
            "{host:?}: {r}"
        );
        // Settling (30 grains, 48 frames) leaves plain meshes, no walls, and passes its check.
        assert_eq!(r["settle_rigid_bodies_left"], 0, "{host:?}: {r}");
        assert_eq!(r["settle_walls_left"], 0, "{host:?}: {r}");
        assert_eq!(r["settle_check"]["overlaps"], 0, "{host:?}: {r}");
        assert!(f(&r["settle_check"]["lowest"]) >= -f(&r["settle_check"]["tolerance"]), "{host:?}: {r}");
        // 500 grains in a fixed 3³ box: an error report naming the problem, not a crash.
        assert_eq!(r["too_small_box"]["result"], serde_json::json!(["CANCELLED"]), "{host:?}: {r}");
        let err = r["too_small_box"]["error"].as_str().unwrap_or_default();
        assert!(err.contains("larger box"), "{host:?}: {err}");
    }
}

/// Reads a binary STL with `stl_io` into a [`shgrain::Mesh`] (vertices welded exactly).
fn read_stl(path: &Path) -> shgrain::Mesh {
    let mut file = std::fs::File::open(path).unwrap();
    let m = stl_io::read_stl(&mut file).unwrap();
    let positions = m.vertices.iter().map(|v| [v[0] as f64, v[1] as f64, v[2] as f64]).collect();
    let triangles = m.faces.iter().map(|t| [t.vertices[0] as u32, t.vertices[1] as u32, t.vertices[2] as u32]).collect();
    shgrain::Mesh::new(positions, triangles).unwrap()
}

/// Runs `shgrain fit <stl> --lmax 20 -o <csv> --frames <frames.csv>`; returns the first
/// coefficient row and the frames table's header and first row.
fn cli_fit(stl: &Path, dir: &Path) -> (Vec<f64>, Vec<String>, Vec<String>) {
    let csv_path = dir.join("cli.csv");
    let frames = dir.join("frames.csv");
    let o = Command::new(crate::common::shgrain_bin())
        .arg("fit")
        .arg(stl)
        .args(["--lmax", "20", "-o"])
        .arg(&csv_path)
        .arg("--frames")
        .arg(&frames)
        .output()
        .unwrap();
    assert!(o.status.success(), "shgrain fit failed: {}", String::from_utf8_lossy(&o.stderr));
    let mut rd = csv::Reader::from_path(&csv_path).unwrap();
    let row = rd.records().next().unwrap().unwrap();
    let coeffs = row.iter().skip(1).map(|v| v.parse::<f64>().unwrap()).collect();
    let mut fr = csv::Reader::from_path(&frames).unwrap();
    let header = fr.headers().unwrap().iter().map(String::from).collect();
    let first = fr.records().next().unwrap().unwrap().iter().map(String::from).collect();
    (coeffs, header, first)
}

/// Runs `shgrain describe <stl> --repr both --lmax 20`; returns the header and the rows as
/// (repr, fields).
fn cli_describe(stl: &Path, dir: &Path) -> (Vec<String>, Vec<(String, Vec<String>)>) {
    let out = dir.join("describe.csv");
    shgrain_ok(&["describe", &stl.display().to_string(), "--repr", "both", "--lmax", "20", "-o", &out.display().to_string()]);
    let mut rd = csv::Reader::from_path(&out).unwrap();
    let header = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd
        .records()
        .map(|r| {
            let r: Vec<String> = r.unwrap().iter().map(String::from).collect();
            (r[1].clone(), r)
        })
        .collect();
    (header, rows)
}

/// Runs the `shgrain` binary and fails with its stderr unless it succeeds.
fn shgrain_ok(args: &[&str]) -> String {
    let o = Command::new(crate::common::shgrain_bin()).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "shgrain {args:?} failed: {err}");
    err
}

#[test]
fn fit_sh_on_a_stone_matches_shgrain_fit_and_describe_in_both_hosts() {
    let Some(stones) = crate::common::shared_data("stones") else {
        return;
    };
    let stl = stones.join("stone-2.stl");
    let mesh = read_stl(&stl);
    let mp = shgrain::mesh::mass::mass_properties(&mesh);
    let area = shgrain::mesh::mass::surface_area(&mesh);
    let dir = tempfile::tempdir().unwrap();
    let (want, fheader, frow) = cli_fit(&stl, dir.path());
    let (dheader, described) = cli_describe(&stl, dir.path());
    assert_eq!(described.iter().map(|(r, _)| r.as_str()).collect::<Vec<_>>(), ["mesh", "sh"]);
    let col = |name: &str| -> Option<f64> { fheader.iter().position(|h| h == name).map(|i| frow[i].parse().unwrap()) };
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, _w) = run(host, "stone", &[("stone", stl.display().to_string())]);
        // Whole scan as imported: Blender import -> foreach_get (float32 widened exactly) ->
        // ctypes -> library gives the core's exact measures of the STL to 1e-12 relative.
        let w = &r["whole_scan"];
        assert_eq!(w["n_triangles"], mesh.n_triangles(), "{host:?}: Blender's importer kept every triangle");
        let v = f(&w["properties"]["shgrain_input_volume"]);
        let a = f(&w["properties"]["shgrain_input_area"]);
        assert!(((v - mp.volume) / mp.volume).abs() < 1e-12, "{host:?}: volume {v} vs {}", mp.volume);
        assert!(((a - area) / area).abs() < 1e-12, "{host:?}: area {a} vs {area}");
        // Fit SH gives the coefficients of `shgrain fit` to 1e-12·c0 both on the raw scan (the
        // library's outer shell) and after the user kept the largest loose part in Blender.
        assert_eq!(w["result"], serde_json::json!(["FINISHED"]), "{host:?}: {w}");
        assert_eq!(r["fit"]["result"], serde_json::json!(["FINISHED"]), "{host:?}: {}", r["fit"]);
        assert_eq!(r["parts"], 4, "{host:?}: stone 2 is one shell and 3 extra bodies");
        let tol = 1e-12 * want[0].abs();
        for (label, c) in [("raw scan, outer shell", &w["coeffs"]), ("largest loose part", &r["coeffs"])] {
            let got: Vec<f64> = c.as_array().expect("coefficients stored").iter().map(f).collect();
            assert_eq!(got.len(), want.len(), "{host:?} {label}");
            let worst = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
            assert!(worst <= tol, "{host:?} {label}: max |Δc| = {worst:e} > {tol:e}");
        }
        // The descriptors of `shgrain describe --repr both --lmax 20` on the same stone, every
        // column of both rows, to 1e-12 relative; the panel shows them.
        let p = &w["properties"];
        let panel: Vec<&str> = w["panel"].as_array().unwrap().iter().map(|t| t.as_str().unwrap()).collect();
        for (repr, row) in &described {
            for (k, name) in dheader.iter().enumerate().skip(2) {
                let x: f64 = row[k].parse().unwrap();
                let key = format!("shgrain_{repr}_{name}");
                let y = f(&p[key.as_str()]);
                assert!((y - x).abs() <= 1e-12 * x.abs(), "{host:?}: {key} {y:e} vs shgrain describe's {x:e}");
            }
        }
        for (name, k) in [("sphericity", 15), ("EI", 13), ("roundness", 18)] {
            let (_, row) = &described[0];
            let shown = format!("{:.6}", row[k].parse::<f64>().unwrap());
            assert!(
                panel.contains(&name) && panel.iter().any(|t| t.starts_with(&shown[..shown.len() - 1])),
                "{host:?}: the panel does not show {name} = {shown}: {panel:?}"
            );
        }
        if let Some(shell) = col("shell_faces") {
            assert_eq!(f(&r["n_triangles"]), shell, "{host:?}: the kept loose part is triage's outer shell");
        }
        assert_eq!(r["reconstruction_triangles"], 20 * 8 * 8, "{host:?}: the reconstruction object");
    }
}

/// `shgrain manufacture` of 20 grains (5 each of four families, lmax 8) with their meshes;
/// returns the coefficient CSV and the mesh folder.
fn manufactured(dir: &Path) -> (PathBuf, PathBuf) {
    let csv = dir.join("grains.csv");
    let meshes = dir.join("meshes");
    shgrain_ok(&[
        "manufacture",
        "prolate,oblate,spheroid,cube",
        "--mix",
        "-n",
        "5",
        "--seed",
        "1",
        "--lmax",
        "8",
        "-o",
        &csv.display().to_string(),
        "--meshes",
        &meshes.display().to_string(),
        "--resolution",
        "12",
    ]);
    (csv, meshes)
}

/// Rows of a coefficient CSV (name dropped).
fn csv_rows(p: &Path) -> Vec<Vec<f64>> {
    let mut rd = csv::Reader::from_path(p).unwrap();
    rd.records().map(|r| r.unwrap().iter().skip(1).map(|v| v.parse().unwrap()).collect()).collect()
}

#[test]
fn fit_population_on_20_manufactured_grains_writes_models_shgrain_sample_accepts_in_both_hosts() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, meshes) = manufactured(dir.path());
    assert_eq!(std::fs::read_dir(&meshes).unwrap().count(), 20);
    // The command line's model of the same file with the same choices.
    let cli = dir.path().join("cli.json");
    shgrain_ok(&[
        "model",
        "fit",
        &csv.display().to_string(),
        "--model",
        "gaussian",
        "--components",
        "2",
        "--clusters",
        "2",
        "--size",
        "joint",
        "--seed",
        "3",
        "-o",
        &cli.display().to_string(),
    ]);
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, w) =
            run(host, "population", &[("meshes", meshes.display().to_string()), ("csv", csv.display().to_string()), ("lmax", "8".into())]);
        assert_eq!(r["n_grains"], 20, "{host:?}: {r}");
        for which in ["selected", "file"] {
            assert_eq!(r[which]["result"], serde_json::json!(["FINISHED"]), "{host:?} {which}: {r}");
            let model = PathBuf::from(r[which]["path"].as_str().unwrap());
            let virt = w.path().join(format!("{which}-virtual.csv"));
            shgrain_ok(&["sample", &model.display().to_string(), "-n", "50", "--seed", "2", "-o", &virt.display().to_string()]);
            let rows = csv_rows(&virt);
            assert_eq!(rows.len(), 50, "{host:?} {which}");
            assert!(rows.iter().all(|v| v.len() == 81 && v[0] > 0.0), "{host:?} {which}: lmax 8, positive sizes");
        }
        // From the file, the add-on's model is the command's, byte for byte, after the unit
        // record the add-on puts first (one line).
        let ours = std::fs::read_to_string(r["file"]["path"].as_str().unwrap()).unwrap();
        let (first, rest) = ours.split_once('\n').unwrap();
        let (second, rest) = rest.split_once('\n').unwrap();
        assert!(second.starts_with("  \"blender_length_unit\": {") && second.contains("\"metres_per_unit\": 1.0"), "{host:?}: {second}");
        assert!(
            format!("{first}\n{rest}") == std::fs::read_to_string(&cli).unwrap(),
            "{host:?}: the add-on's model differs from `shgrain model fit`'s"
        );
        assert_eq!(r["inside_addon"]["result"], serde_json::json!(["CANCELLED"]), "{host:?}: {r}");
        assert_eq!(r["inside_addon"]["written"], false, "{host:?}: {r}");
        assert!(r["inside_addon"]["error"].as_str().unwrap().contains("inside the add-on folder"), "{host:?}: {r}");
        assert_eq!(r["missing_input"]["result"], serde_json::json!(["CANCELLED"]), "{host:?}: {r}");
        assert!(r["missing_input"]["error"].as_str().unwrap().contains("does not exist"), "{host:?}: {r}");
    }
}

#[test]
fn generate_assembly_from_a_model_and_export_for_dem_in_both_hosts() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, _) = manufactured(dir.path());
    let model = dir.path().join("model.json");
    shgrain_ok(&["model", "fit", &csv.display().to_string(), "-o", &model.display().to_string()]);
    // The grains Generate Assembly must build: `shgrain sample -n 200 --seed 4`'s.
    let (n, seed) = (200, 4);
    let virt = dir.path().join("virtual.csv");
    shgrain_ok(&[
        "sample",
        &model.display().to_string(),
        "-n",
        &n.to_string(),
        "--seed",
        &seed.to_string(),
        "-o",
        &virt.display().to_string(),
    ]);
    let want = csv_rows(&virt);
    // A box whose bounding balls (at most 2.5 equivalent radii) fill about 15 % of it.
    let r_eq: Vec<f64> = want.iter().map(|v| v[0] / (4.0 * std::f64::consts::PI).sqrt()).collect();
    let balls: f64 = r_eq.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * (2.5 * r).powi(3)).sum();
    let side = (balls / 0.15).cbrt().max(6.0 * r_eq.iter().cloned().fold(0.0, f64::max));
    let (dem_n, dem_templates) = (20, 5);
    let yade = crate::clump::program(&["yade"]);
    let liggghts = crate::clump::program(&["liggghts"]);
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, _w) = run(
            host,
            "model_assembly",
            &[
                ("model", model.display().to_string()),
                ("n", n.to_string()),
                ("seed", seed.to_string()),
                ("box", format!("{side}")),
                ("dem_n", dem_n.to_string()),
                ("dem_templates", dem_templates.to_string()),
                ("formats", "yade,liggghts".into()),
                ("steps", "2000000".into()), // a cap: the exports run until settled
            ],
        );
        assert_eq!(r["n_objects"], n, "{host:?}");
        // Sizes and shapes from the model: the grains are `shgrain sample`'s, exactly.
        let got: Vec<Vec<f64>> = r["coeffs"].as_array().unwrap().iter().map(|c| c.as_array().unwrap().iter().map(f).collect()).collect();
        assert!(got == want, "{host:?}: the grains are not `shgrain sample -n {n} --seed {seed}`'s");
        assert_eq!(r["overlaps"], 0, "{host:?}: the library found overlapping grains");
        assert!(f(&r["min_coord"]) >= 0.0 && f(&r["max_coord"]) <= side, "{host:?}: outside the box: {r}");
        assert_eq!(r["same_seed_identical"], true, "{host:?}");
        // Export for DEM: the files exist, the clump templates parse, and (where installed) YADE
        // and LIGGGHTS run them and pass the DEM-export tests' checks.
        for fmt in ["yade", "liggghts"] {
            let e = &r["dem"][fmt];
            assert_eq!(e["result"], serde_json::json!(["FINISHED"]), "{host:?} {fmt}: {e}");
        }
        let ydir = PathBuf::from(r["dem"]["yade"]["dir"].as_str().unwrap());
        let ldir = PathBuf::from(r["dem"]["liggghts"]["dir"].as_str().unwrap());
        assert!(ydir.join("yade_run.py").is_file() && ldir.join("in.liggghts").is_file(), "{host:?}");
        let (t, _) = shgrain::io::clump::read_templates(&ydir.join("clumps")).unwrap();
        assert_eq!(t.len(), dem_templates, "{host:?}: one template per distinct grain mesh");
        for k in 0..dem_templates {
            assert!(ldir.join(format!("templates/{k:04}_grain_{k:04}.txt")).is_file(), "{host:?}: LIGGGHTS template {k}");
        }
        // The placements: every sphere of every grain of the YADE script, taken to the world by
        // its position and body→world rotation, is where Blender holds that grain's clump.
        let world = yade_world_spheres(&std::fs::read_to_string(ydir.join("yade_run.py")).unwrap());
        let blender: Vec<Vec<Vec<f64>>> = serde_json::from_value(r["dem_world_spheres"].clone()).unwrap();
        assert_eq!(world.len(), dem_n, "{host:?}");
        let mut worst = 0.0f64;
        for (g, (ours, theirs)) in world.iter().zip(&blender).enumerate() {
            assert_eq!(ours.len(), theirs.len(), "{host:?}: grain {g}");
            for (a, b) in ours.iter().zip(theirs) {
                worst = worst.max((0..4).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max));
            }
        }
        // Blender keeps object transforms in float32 (rotations orthonormal to ~1e-7), the
        // export's quaternions are exact rotations: agreement to float32 precision; a wrong body
        // frame would be off by a fraction of a grain.
        assert!(worst < 1e-7 * side, "{host:?}: YADE's spheres are up to {worst:e} from Blender's grains");
        eprintln!("{host:?}: YADE's world spheres within {worst:.2e} of Blender's (box side {side:.3})");
        // the grains settle on the floor of the host's box (sized for the assembly): a few
        // grains on a wide floor, so the bed's solid fraction is not checked as a packing
        crate::clump::HOST_BOX.with(|h| h.set(true));
        if let Some(prog) = &yade {
            crate::clump::check_yade_run(prog, &ydir, &t, dem_n);
        }
        // Known gap (2026-12-18, docs/clump.md): a placed assembly is inserted into LIGGGHTS
        // site by site with `insert/pack`, which cannot keep Blender's orientations; on this
        // bed some sites then refuse their grain (17–19 of 20 inserted) and the run stops with
        // SHGRAIN-ERROR. The script is checked above; the LIGGGHTS run of lattice draws is
        // tested in clump:: (48 stones, graded, rolling). The run here is only reported.
        if let Some(prog) = &liggghts {
            let o =
                std::process::Command::new(prog).args(["-in", "in.liggghts", "-log", "log.liggghts"]).current_dir(&ldir).output().unwrap();
            let text = String::from_utf8_lossy(&o.stdout);
            let line =
                text.lines().find(|l| l.starts_with("SHGRAIN-ERROR") || l.starts_with("SHGRAIN-RUN-COMPLETE")).unwrap_or("no SHGRAIN line");
            eprintln!("{host:?}: LIGGGHTS run of the placed assembly (known gap, not asserted): {line}");
        }
        crate::clump::HOST_BOX.with(|h| h.set(false));
        assert_eq!(r["dem_missing"]["result"], serde_json::json!(["CANCELLED"]), "{host:?}");
    }
}

/// The spheres `x y z r` of each grain of a `yade_run.py` in world coordinates: the script's
/// `TEMPLATES` (body frame) moved by each of its `GRAINS` (position, body→world rows).
fn yade_world_spheres(script: &str) -> Vec<Vec<[f64; 4]>> {
    let nums =
        |l: &str| -> Vec<f64> { l.split(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c))).filter_map(|x| x.parse().ok()).collect() };
    let block =
        |start: &str| -> Vec<&str> { script.lines().skip_while(|l| !l.starts_with(start)).skip(1).take_while(|l| *l != "]").collect() };
    let templates: Vec<Vec<[f64; 4]>> = block("TEMPLATES = [")
        .iter()
        .map(|l| {
            // the sphere list only (the line goes on with the template's volume)
            let sph = &l[l.find('[').unwrap()..l.rfind(']').unwrap()];
            nums(sph).chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()
        })
        .collect();
    block("GRAINS = [")
        .iter()
        .map(|l| {
            let v = nums(l);
            let (k, p, q) = (v[0] as usize, &v[1..4], &v[4..13]);
            templates[k]
                .iter()
                .map(|s| {
                    let w: Vec<f64> = (0..3).map(|a| p[a] + q[3 * a] * s[0] + q[3 * a + 1] * s[1] + q[3 * a + 2] * s[2]).collect();
                    [w[0], w[1], w[2], s[3]]
                })
                .collect()
        })
        .collect()
}

/// A KDE model of the five shared stones (in metres) fitted by the command line at lmax 12.
fn stone_model(stones: &Path, dir: &Path) -> PathBuf {
    let csv = dir.join("stones.csv");
    let model = dir.join("stones-model.json");
    let mut args: Vec<String> = vec!["fit".into()];
    for k in 1..=5 {
        args.push(stones.join(format!("stone-{k}.stl")).display().to_string());
    }
    args.extend(["--lmax".into(), "12".into(), "-o".into(), csv.display().to_string()]);
    shgrain_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    shgrain_ok(&["model", "fit", &csv.display().to_string(), "--model", "kde", "--seed", "1", "-o", &model.display().to_string()]);
    model
}

#[test]
fn settle_200_real_scale_stones_without_interpenetration_in_both_hosts() {
    let Some(stones) = crate::common::shared_data("stones") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let model = stone_model(&stones, dir.path());
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        // The case: 200 stones in metres, a 1.6 m box, the default 120 frames.
        let (r, _w) = run(host, "real_scale", &[("model", model.display().to_string()), ("n", "200".into()), ("box", "1.6".into())]);
        eprintln!(
            "{host:?}: settled 200 stones in {:.1} s: {} overlapping pairs, lowest vertex {:.2e} m, mean size {:.4} m, {} invalid draws, {:?}",
            f(&r["seconds"]),
            r["overlaps"],
            f(&r["lowest"]),
            f(&r["mean_size"]),
            r["invalid_draws"],
            r["collection"]
        );
        assert_eq!(r["n_objects"], 200, "{host:?}: {r}");
        // Real scale: stones of about 0.1 m (mean bounding radius 0.04..0.12 m).
        let rb = f(&r["mean_bounding_radius"]);
        assert!((0.04..0.12).contains(&rb), "{host:?}: mean bounding radius {rb} m");
        // The library's overlap test on the settled world meshes: no interpenetrating pair.
        assert_eq!(r["overlaps"], 0, "{host:?}: first pair {}", r["first_pair"]);
        // No vertex more than 1 % of the mean grain size (equivalent diameter) below the floor.
        let (lowest, size) = (f(&r["lowest"]), f(&r["mean_size"]));
        assert!(lowest >= -0.01 * size, "{host:?}: lowest vertex {lowest} m < -1 % of {size} m");
        assert_eq!(r["outside"], 0, "{host:?}: grains left the box footprint");
        // The grains came down: the heap's top is below the (raised) box and its mean centre
        // height below half of it.
        let bz = f(&r["box"][2]);
        assert!(f(&r["highest"]) < bz && f(&r["mean_centre_height"]) < 0.5 * bz, "{host:?}: {r}");
        // The operator's own check says the same and is stored on the collection.
        assert_eq!(r["collection"]["shgrain_settle_overlaps"], 0, "{host:?}: {r}");
        assert!(f(&r["collection"]["shgrain_settle_lowest"]) >= -f(&r["collection"]["shgrain_settle_tolerance"]));
        // Plain meshes afterwards: no rigid bodies, no world, no walls.
        assert_eq!(r["rigid_bodies_left"], 0, "{host:?}");
        assert_eq!(r["rigid_world"], false, "{host:?}");
        assert_eq!(r["walls_left"], 0, "{host:?}");
    }
}

#[test]
fn an_invalid_draw_does_not_abort_an_assembly_in_both_hosts() {
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, _w) = run(host, "invalid_draw", &[]);
        // The two bad rows are invalid for the library (not a vacuous test) ...
        assert_eq!(r["library_refuses_bad_rows"], serde_json::json!([true, true]), "{host:?}: {r}");
        // ... and the assembly of all 20 rows still has 20 valid grains: both bad draws were
        // skipped, counted and replaced by the next draws.
        assert_eq!(r["result"], serde_json::json!(["FINISHED"]), "{host:?}: {r}");
        assert_eq!(r["n_objects"], 20, "{host:?}: {r}");
        assert_eq!(r["invalid_draws"], 2, "{host:?}: {r}");
        assert_eq!(r["bad_rows_used"], 0, "{host:?}: {r}");
        assert_eq!(r["overlaps"], 0, "{host:?}: {r}");
    }
}

#[test]
fn operators_run_with_explicit_properties_in_both_hosts() {
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, _w) = run(host, "operator_properties", &[]);
        let ok = serde_json::json!(["FINISHED"]);
        // Explicit properties win over the scene's settings, which stay as they were.
        assert_eq!(r["generate"]["result"], ok, "{host:?}: {r}");
        assert_eq!(r["generated"], 30, "{host:?}: {r}");
        assert_eq!(r["scene_grain_count_after"], 7, "{host:?}: {r}");
        // Progress through the window manager for every long step, the settling frame by frame.
        for label in ["Build objects", "Reconstruct grains", "Settle"] {
            assert!(r["progress_labels"].as_array().unwrap().iter().any(|l| l == label), "{host:?}: {label}: {r}");
        }
        assert_eq!(r["settle_progress"], serde_json::json!([["Settle", 12, 12]]), "{host:?}: {r}");
        assert_eq!((r["fit"]["result"].clone(), r["fit"]["lmax"].clone(), r["fit"]["n_coeffs"].clone()), (ok.clone(), 6.into(), 49.into()));
        // The lmax range is the library's (200), in the scene's and the operator's property.
        assert_eq!(r["library_lmax_max"], shgrain::fit::LMAX_MAX, "{host:?}");
        assert_eq!(r["scene_lmax_hard_max"], shgrain::fit::LMAX_MAX, "{host:?}");
        assert_eq!(r["operator_lmax_hard_max"], shgrain::fit::LMAX_MAX, "{host:?}");
        // Units: the model and the DEM folder record the scene's (millimetres); the DEM files are
        // in metres.
        assert_eq!(r["population"]["result"], ok, "{host:?}: {r}");
        assert_eq!(r["model_unit"]["metres_per_unit"], 0.001, "{host:?}: {r}");
        assert_eq!(r["model_unit"]["length_unit"], "MILLIMETERS", "{host:?}: {r}");
        assert_eq!(r["object_unit"], serde_json::json!([0.001, "MILLIMETERS"]), "{host:?}: {r}");
        assert_eq!(r["export"]["result"], ok, "{host:?}: {r}");
        assert_eq!(r["dem_unit"]["metres_per_unit"], 0.001, "{host:?}: {r}");
        let script = std::fs::read_to_string(PathBuf::from(r["export"]["dir"].as_str().unwrap()).join("yade_run.py")).unwrap();
        let bx = f(&r["box_blender_units"][0]) * 0.001;
        let line = script.lines().find(|l| l.starts_with("BOX = (")).expect("the YADE script's BOX line");
        let got: f64 = line["BOX = (".len()..].split(',').next().unwrap().trim().parse().unwrap();
        assert!((got - bx).abs() <= 1e-12 * bx, "{host:?}: the YADE box {got} is not the assembly's in metres ({bx})");
        // `//` paths of an unsaved .blend are refused and nothing lands in the working directory.
        assert_eq!(r["unsaved_relative"]["result"], serde_json::json!(["CANCELLED"]), "{host:?}: {r}");
        assert!(r["unsaved_relative"]["error"].as_str().unwrap().contains("not saved"), "{host:?}: {r}");
        assert_eq!(r["unsaved_relative"]["written"], false, "{host:?}");
        // A bundled preset.
        assert_eq!(r["preset"]["result"], ok, "{host:?}: {r}");
        assert_eq!((r["preset"]["grain_count"].clone(), r["preset"]["settle"].clone()), (200.into(), true.into()), "{host:?}: {r}");
        // Edit Mode: the panel still shows, greyed; the operator does not run there.
        assert_eq!(r["edit_mode"]["poll"], true, "{host:?}: {r}");
        assert_eq!(r["edit_mode"]["enabled"], false, "{host:?}: {r}");
        assert_eq!(r["edit_mode"]["body_drawn"], true, "{host:?}: {r}");
        assert_eq!(r["edit_mode"]["operator_poll"], false, "{host:?}: {r}");
    }
}
