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
        Host::Legacy => Command::new("blender")
            .arg("--version")
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false),
        Host::Extension => venv_python().exists(),
    };
    if !ok {
        eprintln!(
            "SKIPPED: {} is not installed (run .ci/install-blender.sh)",
            match host {
                Host::Legacy => "Debian's `blender` executable",
                Host::Extension => "the bpy venv (python with bpy 5.0.1)",
            }
        );
    }
    ok
}

/// The `libshgrain.so` that `cargo test` built for this test binary: `target/<profile>/deps/`
/// (cargo test refreshes that one; the copy in `target/<profile>/` only `cargo build` does).
fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("target/<profile>/deps");
    let lib = [
        deps.join("libshgrain.so"),
        deps.parent().unwrap_or(deps).join("libshgrain.so"),
    ]
    .into_iter()
    .find(|p| p.exists());
    lib.unwrap_or_else(|| {
        panic!(
            "libshgrain.so is missing beside {}: the cdylib is built by `cargo test`",
            exe.display()
        )
    })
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
            let st = Command::new("python3")
                .args(["-m", "zipfile", "-c"])
                .arg(&zip)
                .arg(&stage)
                .status()
                .expect("python3 -m zipfile");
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
                let out = Command::new(venv_python())
                    .arg(&tool)
                    .args(&args)
                    .env("HOME", work)
                    .output()
                    .unwrap();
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
            c.args(["-b", "--factory-startup", "--python-exit-code", "1", "--python"])
                .arg(&driver)
                .arg("--");
            c
        }
        Host::Extension => {
            let mut c = Command::new(venv_python());
            c.arg(&driver);
            c
        }
    };
    let o = cmd
        .args(&args)
        .env("HOME", &home)
        .env_remove("SHGRAIN_LIB")
        .current_dir(work.path())
        .output()
        .unwrap();
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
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
            serde_json::json!([
                "shgrain_export_dem",
                "shgrain_fit",
                "shgrain_fit_population",
                "shgrain_generate_assembly"
            ]),
            "{host:?}: {r}"
        );
        let module = r["module"].as_str().unwrap();
        match host {
            Host::Legacy => assert_eq!(module, "shgrain_blender"),
            Host::Extension => assert!(
                module.starts_with("bl_ext.") && module.ends_with(".shgrain_blender"),
                "{module}"
            ),
        }
        // The library is the one shipped inside the installed package, not the build tree's.
        let lib = r["library_path"].as_str().unwrap();
        assert!(
            lib.ends_with("shgrain_blender/lib/libshgrain.so") && lib.contains("/home/"),
            "{host:?}: {lib}"
        );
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
        assert!(
            f(&r["overlaps_after_moving_one"]) >= 1.0,
            "{host:?}: the overlap check must see a moved grain: {r}"
        );
        assert!(
            f(&r["min_coord"]) >= 0.0 && f(&r["max_coord"]) <= 11.0,
            "{host:?}: outside the box: {r}"
        );
        assert_eq!(r["same_seed_identical"], true, "{host:?}: {r}");
        assert_eq!(r["other_seed_differs"], true, "{host:?}: {r}");
        assert_eq!(
            (
                r["linked_objects"].clone(),
                r["linked_meshes"].clone(),
                r["linked_overlaps"].clone()
            ),
            (50.into(), 5.into(), 0.into()),
            "{host:?}: {r}"
        );
        // 500 grains in a 3³ box: an error report naming the problem, not a crash.
        assert_eq!(
            r["too_small_box"]["result"],
            serde_json::json!(["CANCELLED"]),
            "{host:?}: {r}"
        );
        let err = r["too_small_box"]["error"].as_str().unwrap_or_default();
        assert!(err.contains("larger box"), "{host:?}: {err}");
    }
}

/// Reads a binary STL with `stl_io` into a [`shgrain::Mesh`] (vertices welded exactly).
fn read_stl(path: &Path) -> shgrain::Mesh {
    let mut file = std::fs::File::open(path).unwrap();
    let m = stl_io::read_stl(&mut file).unwrap();
    let positions = m
        .vertices
        .iter()
        .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
        .collect();
    let triangles = m
        .faces
        .iter()
        .map(|t| [t.vertices[0] as u32, t.vertices[1] as u32, t.vertices[2] as u32])
        .collect();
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
    assert!(
        o.status.success(),
        "shgrain fit failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut rd = csv::Reader::from_path(&csv_path).unwrap();
    let row = rd.records().next().unwrap().unwrap();
    let coeffs = row.iter().skip(1).map(|v| v.parse::<f64>().unwrap()).collect();
    let mut fr = csv::Reader::from_path(&frames).unwrap();
    let header = fr.headers().unwrap().iter().map(String::from).collect();
    let first = fr.records().next().unwrap().unwrap().iter().map(String::from).collect();
    (coeffs, header, first)
}

#[test]
fn fit_sh_on_a_stone_matches_shgrain_fit_in_both_hosts() {
    let Some(stones) = crate::common::shared_data("stones") else {
        return;
    };
    let stl = stones.join("stone-2.stl");
    let mesh = read_stl(&stl);
    let mp = shgrain::mesh::mass::mass_properties(&mesh);
    let area = shgrain::mesh::mass::surface_area(&mesh);
    let dir = tempfile::tempdir().unwrap();
    let (want, fheader, frow) = cli_fit(&stl, dir.path());
    let col = |name: &str| -> Option<f64> { fheader.iter().position(|h| h == name).map(|i| frow[i].parse().unwrap()) };
    for host in HOSTS {
        if !available(host) {
            continue;
        }
        let (r, _w) = run(host, "stone", &[("stone", stl.display().to_string())]);
        // Whole scan as imported: Blender import -> foreach_get (float32 widened exactly) ->
        // ctypes -> library gives the core's exact measures of the STL to 1e-12 relative.
        let w = &r["whole_scan"];
        assert_eq!(
            w["n_triangles"],
            mesh.n_triangles(),
            "{host:?}: Blender's importer kept every triangle"
        );
        let v = f(&w["properties"]["shgrain_mesh_volume"]);
        let a = f(&w["properties"]["shgrain_mesh_area"]);
        assert!(
            ((v - mp.volume) / mp.volume).abs() < 1e-12,
            "{host:?}: volume {v} vs {}",
            mp.volume
        );
        assert!(((a - area) / area).abs() < 1e-12, "{host:?}: area {a} vs {area}");
        // Fit SH gives the coefficients of `shgrain fit` to 1e-12·c0 both on the raw scan (the
        // library's outer shell) and after the user kept the largest loose part in Blender.
        assert_eq!(w["result"], serde_json::json!(["FINISHED"]), "{host:?}: {w}");
        assert_eq!(
            r["fit"]["result"],
            serde_json::json!(["FINISHED"]),
            "{host:?}: {}",
            r["fit"]
        );
        assert_eq!(r["parts"], 4, "{host:?}: stone 2 is one shell and 3 extra bodies");
        let tol = 1e-12 * want[0].abs();
        for (label, c) in [
            ("raw scan, outer shell", &w["coeffs"]),
            ("largest loose part", &r["coeffs"]),
        ] {
            let got: Vec<f64> = c.as_array().expect("coefficients stored").iter().map(f).collect();
            assert_eq!(got.len(), want.len(), "{host:?} {label}");
            let worst = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
            assert!(worst <= tol, "{host:?} {label}: max |Δc| = {worst:e} > {tol:e}");
        }
        let p = &r["properties"];
        for (ours, cli) in [
            ("shgrain_volume", "volume"),
            ("shgrain_semi_axis_a", "a"),
            ("shgrain_semi_axis_b", "b"),
            ("shgrain_semi_axis_c", "c"),
            ("shgrain_inertia_1", "I1"),
            ("shgrain_inertia_2", "I2"),
            ("shgrain_inertia_3", "I3"),
        ] {
            if let Some(x) = col(cli) {
                let y = f(&p[ours]);
                assert!(
                    ((y - x) / x).abs() < 1e-12,
                    "{host:?}: {ours} {y} vs shgrain fit's {cli} {x}"
                );
            }
        }
        if let Some(shell) = col("shell_faces") {
            assert_eq!(
                f(&r["n_triangles"]),
                shell,
                "{host:?}: the kept loose part is triage's outer shell"
            );
        }
        assert_eq!(
            r["reconstruction_triangles"],
            20 * 8 * 8,
            "{host:?}: the reconstruction object"
        );
    }
}
