//! The MeshLab filter plugin (`meshlab-filter/`), run inside both real hosts.
//!
//! * pymeshlab 2025.7.post1 (MeshLab 2025.07, double): `tests/meshlab/drive_pymeshlab.py`
//!   loads the plugin and applies our filters; its output values come back as a dict.
//! * Debian's desktop MeshLab 2020.09 (float): `meshlabserver` in a private prefix, under
//!   `xvfb-run -a`, runs an `.mlx` script; results come back in the JSON file named by the
//!   `json_out` parameter, errors in the log with exit status 255.
//!
//! Every test builds the plugin (once per run, shared) and skips with `SKIPPED: <why>` when a
//! host, the MeshLab headers or `libshgrain.so` are absent (`.ci/install-meshlab.sh` installs
//! them).

mod host;

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

use host::Host;

macro_rules! need {
    ($e:expr) => {
        match $e {
            Ok(x) => x,
            Err(why) => {
                eprintln!("SKIPPED: {why}");
                return;
            }
        }
    };
}

/// The filters this build offers, by their pymeshlab names (sorted).
const FILTERS: [&str; 2] = ["shgrain_sh_fit_and_descriptors", "shgrain_sh_reconstruction"];

fn stone(name: &str) -> Result<PathBuf, String> {
    crate::common::shared_data("stones")
        .map(|d| d.join(name))
        .ok_or_else(|| "../shared/data/stones is absent".to_string())
}

/// Runs the pymeshlab driver on a job; returns its JSON answer.
fn pymeshlab_job(plugin: &Path, job: &Value) -> Value {
    let py = host::pymeshlab_python().expect("pymeshlab was found when the plugin was built");
    let dir = tempfile::tempdir().unwrap();
    let job_path = dir.path().join("job.json");
    std::fs::write(&job_path, serde_json::to_vec(job).unwrap()).unwrap();
    let o = Command::new(py)
        .arg(host::repo().join("tests/meshlab/drive_pymeshlab.py"))
        .arg(plugin)
        .arg(&job_path)
        // cargo's LD_LIBRARY_PATH names target/<profile>/, which may hold a stale
        // libshgrain.so that would win over the plugin's $ORIGIN run path.
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .expect("start python");
    assert!(
        o.status.success(),
        "pymeshlab driver failed ({}):\n{}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "driver output is not JSON ({e}): {}",
            String::from_utf8_lossy(&o.stdout)
        )
    })
}

#[test]
fn pymeshlab_loads_the_plugin_and_lists_its_filters() {
    let plugin = need!(host::plugin(Host::Py2025));
    let out = pymeshlab_job(&plugin, &json!({"mesh": null, "steps": []}));
    let names: Vec<&str> = out["filters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, FILTERS, "filters pymeshlab sees from our plugin");
}

/// Runs one `.mlx` script with the private prefix's meshlabserver under xvfb-run; returns
/// (exit code, whole output).
fn meshlabserver(plugin: &Path, input: &Path, mlx: &str) -> (i32, String) {
    let server = host::meshlabserver(plugin).expect("checked by the caller");
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("script.mlx");
    std::fs::write(&script, mlx).unwrap();
    let o = Command::new("xvfb-run")
        .arg("-a")
        .arg(&server)
        .arg("-i")
        .arg(input)
        .arg("-s")
        .arg(&script)
        .env("XDG_RUNTIME_DIR", dir.path())
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .expect("start xvfb-run");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code().unwrap_or(-1), text)
}

/// One `<filter>` element of an .mlx script; `params` are `<Param>` elements from [`param`]
/// and [`param_enum`].
fn mlx_filter(name: &str, params: &[String]) -> String {
    format!(" <filter name=\"{name}\">\n{} </filter>\n", params.concat())
}

/// `<Param type=.. name=.. value=../>` (RichInt, RichFloat, RichString, RichBool).
fn param(ty: &str, name: &str, value: impl std::fmt::Display) -> String {
    format!("  <Param type=\"{ty}\" name=\"{name}\" value=\"{value}\"/>\n")
}

/// A RichEnum parameter: MeshLab 2020.09 wants the list of values in the script too.
fn param_enum(name: &str, index: usize, values: &[&str]) -> String {
    let vals: String = values
        .iter()
        .enumerate()
        .map(|(i, v)| format!(" enum_val{i}=\"{v}\""))
        .collect();
    format!(
        "  <Param type=\"RichEnum\" name=\"{name}\" value=\"{index}\" enum_cardinality=\"{}\"{vals}/>\n",
        values.len()
    )
}

fn mlx(filters: &[String]) -> String {
    format!(
        "<!DOCTYPE FilterScript>\n<FilterScript>\n{}</FilterScript>\n",
        filters.concat()
    )
}

#[test]
fn meshlabserver_2020_loads_the_plugin_from_the_private_prefix() {
    let plugin = need!(host::plugin(Host::Desktop2020));
    need!(host::meshlabserver(&plugin));
    let input = need!(stone("stone-2.stl"));
    // A filter that does not exist fails with MeshLab's own message and status 255 ...
    let (rc, log) = meshlabserver(&plugin, &input, &mlx(&[mlx_filter("shgrain: No Such Filter", &[])]));
    assert_eq!(rc, 255, "unknown filter: exit status; log:\n{log}");
    assert!(log.contains("not found"), "unknown filter message; log:\n{log}");
    // ... and the plugins folder is ours: MeshLab reports it and lists our filter count.
    assert!(
        log.contains(&format!(
            "Current Plugins Dir is: {}",
            plugin.parent().unwrap().display()
        )),
        "meshlabserver must load plugins from the private prefix; log:\n{log}"
    );
}

// ---- fixtures ---------------------------------------------------------------------------------

/// Writes a binary STL (float32 coordinates, so every reader sees the same numbers).
fn write_stl(path: &Path, mesh: &shgrain::Mesh) {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for t in &mesh.triangles {
        b.extend_from_slice(&[0u8; 12]);
        for &v in t {
            for k in 0..3 {
                b.extend_from_slice(&(mesh.positions[v as usize][k] as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    std::fs::write(path, b).unwrap();
}

/// The manufactured grain: an icosphere (20·24² faces) stretched to semi-axes 6, 9, 13 mm,
/// tilted and moved away from the origin; closed, outward, star-shaped.
fn manufactured_grain(dir: &Path) -> PathBuf {
    let mut m = shgrain::mesh::sphere::geodesic_sphere(24);
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    for p in &mut m.positions {
        let q = [0.006 * p[0], 0.009 * p[1], 0.013 * p[2]];
        *p = [c * q[0] - s * q[1] + 0.05, s * q[0] + c * q[1] - 0.02, q[2] + 0.01];
    }
    let path = dir.join("manufactured-ellipsoid.stl");
    write_stl(&path, &m);
    path
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

fn value(step: &Value, key: &str) -> f64 {
    step["values"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("output value {key} missing; step: {step}"))
}

// ---- pymeshlab 2025.07 --------------------------------------------------------------------------

/// The SH fit filter on a stone and on the manufactured grain: the mesh descriptors agree with
/// MeshLab's own `get_geometric_measures` on the same MeshLab mesh (an independent oracle):
/// volume and centre of mass to 1e-9 relative, area to 1e-7 (MeshLab casts it to float), and
/// the principal inertias (MeshLab's `axis_momenta`, ascending) to 1e-6 (MeshLab accumulates
/// inertia about the origin and loses digits for meshes far from it, see docs/ffi.md).
#[test]
fn pymeshlab_fit_descriptors_agree_with_meshlab_measures() {
    let plugin = need!(host::plugin(Host::Py2025));
    let dir = tempfile::tempdir().unwrap();
    let inputs = [need!(stone("stone-4.stl")), manufactured_grain(dir.path())];
    for input in &inputs {
        let out = pymeshlab_job(
            &plugin,
            &json!({"mesh": input, "steps": [
                {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 20, "representation": "mesh"}},
                {"filter": "get_geometric_measures", "params": {}},
            ]}),
        );
        let (ours, ml) = (&out["steps"][0], &out["steps"][1]["values"]);
        assert!(ours.get("error").is_none(), "{}: {}", input.display(), ours["error"]);
        assert_eq!(value(ours, "lmax"), 20.0);
        assert_eq!(value(ours, "n_coeffs"), 441.0, "(lmax+1)^2 coefficients");
        assert_eq!(value(ours, "miss_fraction"), 0.0, "every ray hits a closed shell");
        let ml_f = |k: &str| ml[k].as_f64().unwrap_or_else(|| panic!("MeshLab value {k}: {ml}"));
        let vol = value(ours, "mesh_volume");
        assert!(
            rel(vol, ml_f("mesh_volume")) < 1e-9,
            "{}: volume {vol} vs MeshLab {}",
            input.display(),
            ml_f("mesh_volume")
        );
        let area = value(ours, "mesh_area");
        assert!(
            rel(area, ml_f("surface_area")) < 1e-7,
            "{}: area {area} vs MeshLab {}",
            input.display(),
            ml_f("surface_area")
        );
        let com = floats(&ml["center_of_mass"]);
        assert_eq!(com.len(), 3, "MeshLab center_of_mass: {ml}");
        for (k, name) in ["mesh_cx", "mesh_cy", "mesh_cz"].iter().enumerate() {
            let c = value(ours, name);
            assert!(
                (c - com[k]).abs() < 1e-9 * com[k].abs().max(vol.cbrt()),
                "{}: {name} {c} vs {}",
                input.display(),
                com[k]
            );
        }
        let mom = floats(&ml["axis_momenta"]);
        assert_eq!(mom.len(), 3, "MeshLab axis_momenta: {ml}");
        for (k, name) in ["mesh_I3", "mesh_I2", "mesh_I1"].iter().enumerate() {
            let i = value(ours, name);
            assert!(
                rel(i, mom[k]) < 1e-6,
                "{}: {name} {i} vs MeshLab {}",
                input.display(),
                mom[k]
            );
        }
        let (a, b, c) = (value(ours, "mesh_a"), value(ours, "mesh_b"), value(ours, "mesh_c"));
        assert!(a <= b && b <= c, "semi-axes ascending: {a} {b} {c}");
        if input.ends_with("manufactured-ellipsoid.stl") {
            // The equivalent ellipsoid of a fine ellipsoid mesh is that ellipsoid (to the
            // polyhedral error of 20·24² faces, ~1e-3).
            for (got, want) in [(a, 0.006), (b, 0.009), (c, 0.013)] {
                assert!(rel(got, want) < 2e-3, "manufactured grain semi-axis {got} vs {want}");
            }
        }
    }
}

/// A JSON list of numbers (MeshLab's vectors come through the driver as lists).
fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

/// The reconstruction filter from an `.anm` file of a spheroid with known semi-axes (Thames
/// set, lmax 10): the layer has the geodesic sphere's 10·res²+2 vertices and 20·res² faces, the
/// layer's own volume (numpy, on MeshLab's arrays) equals the volume the filter reports to
/// 1e-12, and it is the analytic 4/3·π·a·b·c to the polyhedral error (< 1e-3 at res 40).
/// From the current mesh's fit (a stone), counts are right and the volume is the stone's to 2 %.
#[test]
fn pymeshlab_reconstruction_layer_counts_and_volume() {
    let plugin = need!(host::plugin(Host::Py2025));
    let thames = need!(crate::common::shared_data("thames-ellipsoid").ok_or("thames-ellipsoid is absent"));
    let anm = thames.join("ellipsoid-anm-00003.dat"); // semi-axes 10, 10, 9
    let exact = 4.0 / 3.0 * std::f64::consts::PI * 10.0 * 10.0 * 9.0;
    let res = 40usize;
    let s4 = need!(stone("stone-4.stl"));
    let out = pymeshlab_job(
        &plugin,
        &json!({"mesh": s4, "steps": [
            {"filter": "shgrain_sh_reconstruction", "params": {"coeffs_in": anm, "resolution": res}},
            {"filter": "shgrain_sh_reconstruction", "params": {"lmax": 20, "resolution": 24}},
            {"filter": "get_geometric_measures", "params": {}},
        ]}),
    );
    let s = &out["steps"][0];
    assert!(s.get("error").is_none(), "{}", s["error"]);
    let layer = &s["layers"][0];
    assert_eq!(layer["vn"].as_u64(), Some((10 * res * res + 2) as u64));
    assert_eq!(layer["fn"].as_u64(), Some((20 * res * res) as u64));
    let v = layer["volume"].as_f64().unwrap();
    assert!(
        rel(v, value(s, "volume")) < 1e-12,
        "layer volume {v} vs reported {}",
        value(s, "volume")
    );
    assert!(
        rel(v, exact) < 1e-3,
        "reconstructed spheroid volume {v} vs 4/3 pi abc = {exact}"
    );
    let s = &out["steps"][1];
    assert!(s.get("error").is_none(), "{}", s["error"]);
    assert_eq!(s["layers"][0]["vn"].as_u64(), Some(10 * 24 * 24 + 2));
    assert_eq!(s["layers"][0]["fn"].as_u64(), Some(20 * 24 * 24));
    let stone_volume = out["steps"][2]["values"]["mesh_volume"].as_f64().unwrap();
    let v = s["layers"][0]["volume"].as_f64().unwrap();
    assert!(
        rel(v, stone_volume) < 2e-2,
        "stone reconstruction volume {v} vs the scan's {stone_volume}"
    );
}

/// Library errors come back as pymeshlab exceptions carrying the library's message; the
/// host survives and runs the next filter.
#[test]
fn pymeshlab_library_errors_become_exceptions_with_the_message() {
    let plugin = need!(host::plugin(Host::Py2025));
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-file.anm");
    let bad = dir.path().join("bad.anm");
    std::fs::write(&bad, "0 0 1.0 0.0\n1 1 oops 0\n").unwrap();
    let grain = manufactured_grain(dir.path());
    let out = pymeshlab_job(
        &plugin,
        &json!({"mesh": grain, "steps": [
            {"filter": "shgrain_sh_reconstruction", "params": {"coeffs_in": missing}},
            {"filter": "shgrain_sh_reconstruction", "params": {"coeffs_in": bad}},
            {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 500, "representation": "mesh"}},
            {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": -1, "representation": "mesh"}},
            {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 8, "representation": "mesh"}},
        ]}),
    );
    let err = |i: usize| {
        out["steps"][i]["error"]
            .as_str()
            .unwrap_or_else(|| panic!("step {i} must fail: {}", out["steps"][i]))
            .to_string()
    };
    let e = err(0);
    assert!(
        e.contains("shgrain: SHG_ERR_IO") && e.contains("no-such-file.anm"),
        "missing file: {e}"
    );
    let e = err(1);
    assert!(
        e.contains("shgrain: SHG_ERR_PARSE") && e.contains("bad.anm"),
        "bad .anm: {e}"
    );
    let e = err(2);
    assert!(
        e.contains("shgrain: SHG_ERR_PARAM") && e.contains("lmax 500"),
        "lmax 500: {e}"
    );
    let e = err(3);
    assert!(e.contains("lmax = -1 must be >= 0"), "lmax -1: {e}");
    assert_eq!(
        value(&out["steps"][4], "n_coeffs"),
        81.0,
        "the host still works after errors"
    );
}

// ---- desktop MeshLab 2020.09 (meshlabserver under xvfb) -----------------------------------------

const FIT_2020: &str = "shgrain: SH Fit and Shape Descriptors";
const RECON_2020: &str = "shgrain: SH Reconstruction";

/// Every parameter of the fit filter (Debian's meshlabserver 2020.09 aborts on an `assert`
/// when a script leaves one out, see docs/meshlab.md).
fn fit_params(lmax: i64, coeffs_out: &str, json_out: &str) -> Vec<String> {
    vec![
        param("RichInt", "lmax", lmax),
        param("RichInt", "lanczos_l0", 0),
        param_enum("representation", 0, &["mesh"]),
        param("RichString", "coeffs_out", coeffs_out),
        param("RichString", "json_out", json_out),
    ]
}

/// Every parameter of the reconstruction filter.
fn recon_params(coeffs_in: &str, resolution: usize, json_out: &str) -> Vec<String> {
    vec![
        param("RichString", "coeffs_in", coeffs_in),
        param("RichInt", "lmax", 20),
        param("RichInt", "resolution", resolution),
        param("RichInt", "lanczos_l0", 0),
        param("RichBool", "on_the_mesh", "false"),
        param("RichString", "json_out", json_out),
    ]
}

fn read_json(p: &Path, log: &str) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}; log:\n{log}", p.display()));
    serde_json::from_str(&text).unwrap()
}

/// An .mlx script runs the fit (writing the coefficients), a reconstruction from that fit and
/// one from the written .anm file on a stone: meshlabserver exits 0, every filter writes its
/// JSON, and the values equal those of the double-precision pymeshlab host on the same stone.
/// The STL coordinates are float32, so MeshLab's float mesh hands the library the very same
/// numbers and the results agree to 1e-12, far inside float precision; the reconstruction's
/// own numbers are computed by the library in double before the float layer is made. The
/// reconstruction from the written .anm agrees to the file's 10 decimals (1e-8).
#[test]
fn meshlabserver_2020_runs_the_filters_and_writes_json() {
    let plugin = need!(host::plugin(Host::Desktop2020));
    need!(host::meshlabserver(&plugin));
    let input = need!(stone("stone-4.stl"));
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let script = mlx(&[
        mlx_filter(FIT_2020, &fit_params(20, &d("stone.anm"), &d("fit.json"))),
        mlx_filter(RECON_2020, &recon_params("", 24, &d("recon-fit.json"))),
        mlx_filter(RECON_2020, &recon_params(&d("stone.anm"), 24, &d("recon-anm.json"))),
    ]);
    let (rc, log) = meshlabserver(&plugin, &input, &script);
    assert_eq!(rc, 0, "meshlabserver exit status; log:\n{log}");
    let fit = read_json(&dir.path().join("fit.json"), &log);
    let recon_fit = read_json(&dir.path().join("recon-fit.json"), &log);
    let recon_anm = read_json(&dir.path().join("recon-anm.json"), &log);
    assert!(log.contains("mesh_volume = "), "the values are logged too; log:\n{log}");

    // The same filters in pymeshlab (double) on the same file.
    let py_plugin = need!(host::plugin(Host::Py2025));
    let out = pymeshlab_job(
        &py_plugin,
        &json!({"mesh": input, "steps": [
            {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 20, "representation": "mesh"}},
            {"filter": "shgrain_sh_reconstruction", "params": {"lmax": 20, "resolution": 24, "on_the_mesh": false}},
        ]}),
    );
    let keys: Vec<&String> = out["steps"][0]["values"].as_object().unwrap().keys().collect();
    assert!(keys.len() >= 15, "fit values: {keys:?}");
    // The .anm file keeps 10 decimals (NIST's format): |dc| <= 5e-11 on coefficients of about
    // 0.1 (metres) moves r, volume and area by about 1e-10 relative; 1e-8 bounds that.
    for (json2020, step, tol) in [
        (&fit, &out["steps"][0], 1e-12),
        (&recon_fit, &out["steps"][1], 1e-12),
        (&recon_anm, &out["steps"][1], 1e-8),
    ] {
        for (k, v) in step["values"].as_object().unwrap() {
            let want = v.as_f64().unwrap();
            let got = json2020[k]
                .as_f64()
                .unwrap_or_else(|| panic!("2020.09 JSON lacks {k}: {json2020}"));
            assert!(
                (got - want).abs() <= tol * want.abs().max(1e-300),
                "{k}: MeshLab 2020.09 {got} vs pymeshlab {want} (tolerance {tol})"
            );
        }
    }
}

/// Failures inside meshlabserver: a bad coefficient file and an out-of-range lmax make it exit
/// 255 with the library's message in the log; a parameter our filter does not have makes
/// MeshLab itself refuse the script (exit 255, MeshLab's message) before the filter runs.
#[test]
fn meshlabserver_2020_failures_exit_255_with_the_message() {
    let plugin = need!(host::plugin(Host::Desktop2020));
    need!(host::meshlabserver(&plugin));
    let input = need!(stone("stone-4.stl"));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.anm");
    std::fs::write(&bad, "0 0 1.0 0.0\n1 1 oops 0\n").unwrap();
    let mut extra = fit_params(20, "", "");
    extra.push(param("RichInt", "no_such_parameter", 1));
    let cases: Vec<(String, &str)> = vec![
        (
            mlx(&[mlx_filter(RECON_2020, &recon_params(&bad.display().to_string(), 8, ""))]),
            "shgrain: SHG_ERR_PARSE",
        ),
        (
            mlx(&[mlx_filter(FIT_2020, &fit_params(500, "", ""))]),
            "shgrain: SHG_ERR_PARAM",
        ),
        (
            mlx(&[mlx_filter(FIT_2020, &extra)]),
            "The parameters in the script file are more than the filter",
        ),
    ];
    for (script, message) in cases {
        let (rc, log) = meshlabserver(&plugin, &input, &script);
        assert_eq!(rc, 255, "exit status for {message:?}; log:\n{log}");
        assert!(log.contains(message), "log must contain {message:?}:\n{log}");
    }
}

/// The plugin's fit inside pymeshlab equals `shgrain fit` on the same file: the `.anm` the
/// filter writes is byte for byte the one `shgrain convert` makes from the CLI's coefficients,
/// and the frame numbers (centroid, principal inertias, volume, semi-axes, star-shape
/// fractions) equal the CLI's frames table to 1e-12 relative. Both take the file's outer shell
/// (stone-2 has cavities the triage sets aside) and MeshLab keeps the face order, so the
/// library sees the same triangles. The manufactured grain is also fitted with the Lanczos
/// filter from l0 = 10 (`--lanczos 10`).
#[test]
fn pymeshlab_fit_equals_shgrain_fit_on_the_same_file() {
    let plugin = need!(host::plugin(Host::Py2025));
    let dir = tempfile::tempdir().unwrap();
    let grain = manufactured_grain(dir.path());
    // (file, Lanczos l0; 0 = none)
    let inputs = [
        (need!(stone("stone-2.stl")), 0),
        (need!(stone("stone-4.stl")), 0),
        (grain.clone(), 0),
        (grain, 10),
    ];
    for (input, l0) in &inputs {
        let stem = format!("{}-l{l0}", input.file_stem().unwrap().to_str().unwrap());
        let cli_csv = dir.path().join(format!("{stem}.csv"));
        let frames = dir.path().join(format!("{stem}-frames.csv"));
        let st = Command::new(crate::common::shgrain_bin())
            .arg("fit")
            .arg(input)
            .arg("-o")
            .arg(&cli_csv)
            .arg("--frames")
            .arg(&frames)
            .arg("--lmax")
            .arg("20")
            .args(if *l0 > 0 {
                vec!["--lanczos".to_string(), l0.to_string()]
            } else {
                vec![]
            })
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "shgrain fit: {}",
            String::from_utf8_lossy(&st.stderr)
        );
        let anm_dir = dir.path().join(format!("{stem}-anm"));
        let st = Command::new(crate::common::shgrain_bin())
            .arg("convert")
            .arg(&cli_csv)
            .arg("-o")
            .arg(&anm_dir)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "shgrain convert: {}",
            String::from_utf8_lossy(&st.stderr)
        );
        let cli_anm = std::fs::read_dir(&anm_dir).unwrap().next().unwrap().unwrap().path();

        let plugin_anm = dir.path().join(format!("{stem}-plugin.anm"));
        let out = pymeshlab_job(
            &plugin,
            &json!({"mesh": input, "steps": [
                {"filter": "shgrain_sh_fit_and_descriptors",
                 "params": {"lmax": 20, "lanczos_l0": l0, "representation": "mesh", "coeffs_out": plugin_anm}},
            ]}),
        );
        let ours = &out["steps"][0];
        assert!(ours.get("error").is_none(), "{}: {}", input.display(), ours["error"]);
        assert!(
            std::fs::read(&plugin_anm).unwrap() == std::fs::read(&cli_anm).unwrap(),
            "{}: the plugin's .anm differs from shgrain fit + convert",
            input.display()
        );
        let text = std::fs::read_to_string(&frames).unwrap();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |n: &str| -> f64 { row[head.iter().position(|h| *h == n).unwrap()].parse().unwrap() };
        for (cli, key) in [
            ("cx", "mesh_cx"),
            ("cy", "mesh_cy"),
            ("cz", "mesh_cz"),
            ("I1", "mesh_I1"),
            ("I2", "mesh_I2"),
            ("I3", "mesh_I3"),
            ("volume", "mesh_volume"),
            ("a", "mesh_a"),
            ("b", "mesh_b"),
            ("c", "mesh_c"),
            ("multi_crossing_fraction", "multi_fraction"),
            ("miss_fraction", "miss_fraction"),
            ("shell_faces", "shell_faces"),
        ] {
            let (want, got) = (col(cli), value(ours, key));
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "{}: {key} = {got} but shgrain fit says {cli} = {want}",
                input.display()
            );
        }
    }
}

/// The reconstruction filter with the Lanczos option equals `shgrain reconstruct --lanczos`:
/// from the same `.anm` (Thames spheroid), l0 = 5, resolution 16, the layer has the CLI mesh's
/// vertex and face counts and its volume (numpy on MeshLab's arrays vs the exact mass
/// properties of the CLI's double-precision PLY) to 1e-12; the filter changed the surface
/// (the unfiltered volume differs by more than 1e-6).
#[test]
fn pymeshlab_reconstruction_with_lanczos_equals_shgrain_reconstruct() {
    let plugin = need!(host::plugin(Host::Py2025));
    let thames = need!(crate::common::shared_data("thames-ellipsoid").ok_or("thames-ellipsoid is absent"));
    let anm = thames.join("ellipsoid-anm-00050.dat");
    let dir = tempfile::tempdir().unwrap();
    let st = Command::new(crate::common::shgrain_bin())
        .arg("reconstruct")
        .arg(&anm)
        .args(["-o"])
        .arg(dir.path())
        .args(["--format", "ply", "--resolution", "16", "--lanczos", "5"])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "shgrain reconstruct: {}",
        String::from_utf8_lossy(&st.stderr)
    );
    let ply = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "ply"))
        .unwrap();
    let cli = shgrain::io::mesh::read_mesh(&ply).unwrap();
    let cli_volume = shgrain::mesh::mass::mass_properties(&cli).volume;
    let out = pymeshlab_job(
        &plugin,
        &json!({"mesh": null, "steps": [
            {"filter": "shgrain_sh_reconstruction", "params": {"coeffs_in": anm, "resolution": 16, "lanczos_l0": 5}},
            {"filter": "shgrain_sh_reconstruction", "params": {"coeffs_in": anm, "resolution": 16}},
        ]}),
    );
    let (filtered, plain) = (&out["steps"][0], &out["steps"][1]);
    assert!(filtered.get("error").is_none(), "{}", filtered["error"]);
    let layer = &filtered["layers"][0];
    assert_eq!(layer["vn"].as_u64(), Some(cli.positions.len() as u64));
    assert_eq!(layer["fn"].as_u64(), Some(cli.triangles.len() as u64));
    let v = layer["volume"].as_f64().unwrap();
    assert!(
        rel(v, cli_volume) < 1e-12,
        "layer volume {v} vs shgrain reconstruct {cli_volume}"
    );
    let v0 = plain["layers"][0]["volume"].as_f64().unwrap();
    assert!(rel(v0, v) > 1e-6, "Lanczos l0 5 must change the surface: {v0} vs {v}");
}
