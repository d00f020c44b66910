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
                crate::common::skip(why);
                return;
            }
        }
    };
}

/// `need!` for `../shared/data`: its absence stays a skip under `SHGRAIN_REQUIRE_EXTERNAL=1`
/// (`shared_data` has printed why).
macro_rules! need_data {
    ($e:expr) => {
        match $e {
            Some(x) => x,
            None => return,
        }
    };
}

/// The filters this build offers, by their pymeshlab names (sorted).
const FILTERS: [&str; 4] =
    ["shgrain_sh_fit_and_descriptors", "shgrain_sh_reconstruction", "shgrain_sphere_clump", "shgrain_virtual_grains"];

fn stone(name: &str) -> Option<PathBuf> {
    crate::common::shared_data("stones").map(|d| d.join(name))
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
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("driver output is not JSON ({e}): {}", String::from_utf8_lossy(&o.stdout)))
}

#[test]
fn pymeshlab_loads_the_plugin_and_lists_its_filters() {
    let plugin = need!(host::plugin(Host::Py2025));
    let out = pymeshlab_job(&plugin, &json!({"mesh": null, "steps": []}));
    let names: Vec<&str> = out["filters"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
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
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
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
    let vals: String = values.iter().enumerate().map(|(i, v)| format!(" enum_val{i}=\"{v}\"")).collect();
    format!("  <Param type=\"RichEnum\" name=\"{name}\" value=\"{index}\" enum_cardinality=\"{}\"{vals}/>\n", values.len())
}

/// A file parameter as MeshLab 2020.09 writes it into a script: `RichOpenFile` (with its
/// extensions) or `RichSaveFile` (with its extension); the plugin declares them so.
fn param_open(name: &str, value: &str, ext: &str) -> String {
    format!("  <Param type=\"RichOpenFile\" name=\"{name}\" value=\"{value}\" exts_cardinality=\"1\" exts_val0=\"{ext}\"/>\n")
}

fn param_save(name: &str, value: &str, ext: &str) -> String {
    format!("  <Param type=\"RichSaveFile\" name=\"{name}\" value=\"{value}\" ext=\"{ext}\"/>\n")
}

fn mlx(filters: &[String]) -> String {
    format!("<!DOCTYPE FilterScript>\n<FilterScript>\n{}</FilterScript>\n", filters.concat())
}

#[test]
fn meshlabserver_2020_loads_the_plugin_from_the_private_prefix() {
    let plugin = need!(host::plugin(Host::Desktop2020));
    need!(host::meshlabserver(&plugin));
    let input = need_data!(stone("stone-2.stl"));
    // A filter that does not exist fails with MeshLab's own message and status 255 ...
    let (rc, log) = meshlabserver(&plugin, &input, &mlx(&[mlx_filter("shgrain: No Such Filter", &[])]));
    assert_eq!(rc, 255, "unknown filter: exit status; log:\n{log}");
    assert!(log.contains("not found"), "unknown filter message; log:\n{log}");
    // ... and the plugins folder is ours: MeshLab reports it and lists our filter count.
    assert!(
        log.contains(&format!("Current Plugins Dir is: {}", plugin.parent().unwrap().display())),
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

/// Runs the `shgrain` command line; panics with its stderr when it fails.
fn cli(args: &[&dyn AsRef<std::ffi::OsStr>]) {
    let o = Command::new(crate::common::shgrain_bin()).args(args.iter().map(|a| a.as_ref())).output().expect("start shgrain");
    assert!(
        o.status.success(),
        "shgrain {:?}: {}",
        args.iter().map(|a| a.as_ref().to_string_lossy().into_owned()).collect::<Vec<_>>(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A manufactured population made by the command line: `shgrain manufacture prolate -n 12
/// --lmax 10 --meshes` (coefficients and each grain's analytic surface as an STL mesh) and a
/// Gaussian model of it (`shgrain model fit --model gaussian`).
struct Manufactured {
    /// `prolate_0.stl`, a manufactured grain mesh.
    mesh: PathBuf,
    /// `model.json`.
    model: PathBuf,
}

fn manufactured(dir: &Path) -> Manufactured {
    let (pop, meshes, model) = (dir.join("pop.csv"), dir.join("meshes"), dir.join("model.json"));
    cli(&[&"manufacture", &"prolate", &"-n", &"12", &"--seed", &"1", &"--lmax", &"10", &"-o", &pop, &"--meshes", &meshes]);
    cli(&[&"model", &"fit", &pop, &"--model", &"gaussian", &"-o", &model]);
    Manufactured { mesh: meshes.join("prolate_0.stl"), model }
}

/// `shgrain describe --repr both` on a file: (repr, column) -> value.
fn describe(input: &Path, dir: &Path) -> Vec<(String, String, f64)> {
    let out = dir.join(format!("{}-describe.csv", input.file_stem().unwrap().to_string_lossy()));
    cli(&[&"describe", &input, &"--repr", &"both", &"-o", &out]);
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut v = Vec::new();
    for line in lines {
        let row: Vec<&str> = line.split(',').collect();
        for (k, h) in head.iter().enumerate().skip(2) {
            v.push((row[1].to_string(), h.clone(), row[k].parse().unwrap()));
        }
    }
    assert_eq!(v.len(), 2 * 25, "two rows of 25 descriptors: {text}");
    v
}

/// The volume of each mesh `shgrain reconstruct --format ply` makes from a coefficient CSV, in
/// the table's order (file names virtual_<i>.ply).
fn cli_reconstruction_volumes(csv: &Path, res: usize, dir: &Path) -> Vec<f64> {
    cli(&[&"reconstruct", &csv, &"-o", &dir, &"--format", &"ply", &"--resolution", &res.to_string()]);
    (0..)
        .map(|i| dir.join(format!("virtual_{i}.ply")))
        .take_while(|p| p.is_file())
        .map(|p| shgrain::mesh::mass::mass_properties(&shgrain::io::mesh::read_mesh(&p).unwrap()).volume)
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

fn value(step: &Value, key: &str) -> f64 {
    step["values"][key].as_f64().unwrap_or_else(|| panic!("output value {key} missing; step: {step}"))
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
    let inputs = [need_data!(stone("stone-4.stl")), manufactured_grain(dir.path())];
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
        assert!(rel(vol, ml_f("mesh_volume")) < 1e-9, "{}: volume {vol} vs MeshLab {}", input.display(), ml_f("mesh_volume"));
        let area = value(ours, "mesh_area");
        assert!(rel(area, ml_f("surface_area")) < 1e-7, "{}: area {area} vs MeshLab {}", input.display(), ml_f("surface_area"));
        let com = floats(&ml["center_of_mass"]);
        assert_eq!(com.len(), 3, "MeshLab center_of_mass: {ml}");
        for (k, name) in ["mesh_cx", "mesh_cy", "mesh_cz"].iter().enumerate() {
            let c = value(ours, name);
            assert!((c - com[k]).abs() < 1e-9 * com[k].abs().max(vol.cbrt()), "{}: {name} {c} vs {}", input.display(), com[k]);
        }
        let mom = floats(&ml["axis_momenta"]);
        assert_eq!(mom.len(), 3, "MeshLab axis_momenta: {ml}");
        for (k, name) in ["mesh_I3", "mesh_I2", "mesh_I1"].iter().enumerate() {
            let i = value(ours, name);
            assert!(rel(i, mom[k]) < 1e-6, "{}: {name} {i} vs MeshLab {}", input.display(), mom[k]);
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
    v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default()
}

/// The reconstruction filter from an `.anm` file of a spheroid with known semi-axes (Thames
/// set, lmax 10): the layer has the geodesic sphere's 10·res²+2 vertices and 20·res² faces, the
/// layer's own volume (numpy, on MeshLab's arrays) equals the volume the filter reports to
/// 1e-12, and it is the analytic 4/3·π·a·b·c to the polyhedral error (< 1e-3 at res 40).
/// From the current mesh's fit (a stone), counts are right and the volume is the stone's to 2 %.
#[test]
fn pymeshlab_reconstruction_layer_counts_and_volume() {
    let plugin = need!(host::plugin(Host::Py2025));
    let thames = need_data!(crate::common::shared_data("thames-ellipsoid"));
    let anm = thames.join("ellipsoid-anm-00003.dat"); // semi-axes 10, 10, 9
    let exact = 4.0 / 3.0 * std::f64::consts::PI * 10.0 * 10.0 * 9.0;
    let res = 40usize;
    let s4 = need_data!(stone("stone-4.stl"));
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
    assert!(rel(v, value(s, "volume")) < 1e-12, "layer volume {v} vs reported {}", value(s, "volume"));
    assert!(rel(v, exact) < 1e-3, "reconstructed spheroid volume {v} vs 4/3 pi abc = {exact}");
    let s = &out["steps"][1];
    assert!(s.get("error").is_none(), "{}", s["error"]);
    assert_eq!(s["layers"][0]["vn"].as_u64(), Some(10 * 24 * 24 + 2));
    assert_eq!(s["layers"][0]["fn"].as_u64(), Some(20 * 24 * 24));
    let stone_volume = out["steps"][2]["values"]["mesh_volume"].as_f64().unwrap();
    let v = s["layers"][0]["volume"].as_f64().unwrap();
    assert!(rel(v, stone_volume) < 2e-2, "stone reconstruction volume {v} vs the scan's {stone_volume}");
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
            {"filter": "shgrain_virtual_grains", "params": {"model_file": bad}},
            {"filter": "shgrain_virtual_grains", "params": {"model_file": missing}},
            {"filter": "shgrain_sphere_clump", "params": {"voxels": 2}},
            {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 8, "representation": "sh", "sh_oversampling": 0.5}},
        ]}),
    );
    let err = |i: usize| out["steps"][i]["error"].as_str().unwrap_or_else(|| panic!("step {i} must fail: {}", out["steps"][i])).to_string();
    let e = err(0);
    assert!(e.contains("shgrain: SHG_ERR_IO") && e.contains("no-such-file.anm"), "missing file: {e}");
    let e = err(1);
    assert!(e.contains("shgrain: SHG_ERR_PARSE") && e.contains("bad.anm"), "bad .anm: {e}");
    let e = err(2);
    assert!(e.contains("shgrain: SHG_ERR_PARAM") && e.contains("lmax 500"), "lmax 500: {e}");
    let e = err(3);
    assert!(e.contains("lmax = -1 must be >= 0"), "lmax -1: {e}");
    assert_eq!(value(&out["steps"][4], "n_coeffs"), 81.0, "the host still works after errors");
    let e = err(5);
    assert!(e.contains("shgrain: SHG_ERR_PARSE") && e.contains("bad.anm") && e.contains("not a JSON model file"), "bad model file: {e}");
    let e = err(6);
    assert!(e.contains("shgrain: SHG_ERR_IO") && e.contains("no-such-file.anm"), "missing model file: {e}");
    let e = err(7);
    assert!(e.contains("shgrain: SHG_ERR_PARAM") && e.contains("voxels"), "voxels 2: {e}");
    let e = err(8);
    assert!(e.contains("shgrain: SHG_ERR_PARAM") && e.contains("oversampling"), "oversampling 0.5: {e}");
}

/// The fit filter with `representation = both` on a stone and on a grain made by `shgrain
/// manufacture --meshes` returns every descriptor of `shgrain describe --repr both` on the same
/// file (25 columns, mesh_ and sh_ keys) to 1e-12 relative: the same outer shell, the same fit
/// (lmax 20) and the library's descriptor functions with describe's default oversampling 3,
/// the SH centroid and inscribed centre moved to world coordinates as describe does. The
/// reconstruction filter on the same mesh (in the principal frame, so numpy's sums about the
/// origin keep their digits) has the geodesic sphere's counts, reports its layer's volume
/// (numpy on MeshLab's arrays) to 1e-12 and is the SH form's volume to 1 %.
#[test]
fn pymeshlab_descriptors_equal_shgrain_describe() {
    let plugin = need!(host::plugin(Host::Py2025));
    let dir = tempfile::tempdir().unwrap();
    let m = manufactured(dir.path());
    for input in [need_data!(stone("stone-4.stl")), m.mesh] {
        let out = pymeshlab_job(
            &plugin,
            &json!({"mesh": input, "steps": [
                {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 20, "representation": "both"}},
                {"filter": "shgrain_sh_reconstruction", "params": {"lmax": 20, "resolution": 24, "on_the_mesh": false}},
            ]}),
        );
        let ours = &out["steps"][0];
        assert!(ours.get("error").is_none(), "{}: {}", input.display(), ours["error"]);
        for (repr, col, want) in describe(&input, dir.path()) {
            let got = value(ours, &format!("{repr}_{col}"));
            assert!((got - want).abs() <= 1e-12 * want.abs(), "{}: {repr}_{col} = {got} but shgrain describe says {want}", input.display());
        }
        let r = &out["steps"][1];
        assert!(r.get("error").is_none(), "{}: {}", input.display(), r["error"]);
        let layer = &r["layers"][0];
        assert_eq!(layer["vn"].as_u64(), Some(10 * 24 * 24 + 2));
        assert_eq!(layer["fn"].as_u64(), Some(20 * 24 * 24));
        let v = layer["volume"].as_f64().unwrap();
        assert!(rel(v, value(r, "volume")) < 1e-12, "layer volume {v} vs reported {}", value(r, "volume"));
        let sh = value(ours, "sh_volume");
        assert!(rel(v, sh) < 1e-2, "{}: reconstruction volume {v} vs SH volume {sh}", input.display());
    }
}

/// The virtual grains filter on a model made by `shgrain model fit` on `shgrain manufacture`
/// output: the same seed gives the same vertices and faces (sha256 of MeshLab's arrays), another
/// seed other grains; each layer is the mesh `shgrain sample` + `shgrain reconstruct` make with
/// that seed (counts, and volume to 1e-12); the grid layout is one layer holding the same grains
/// (total volume to 1e-9, the shifts only round).
#[test]
fn pymeshlab_virtual_grains_are_shgrain_sample_and_reproducible_by_seed() {
    let plugin = need!(host::plugin(Host::Py2025));
    let dir = tempfile::tempdir().unwrap();
    let m = manufactured(dir.path());
    let (n, seed, res) = (3usize, 5u64, 8usize);
    let sample = dir.path().join("virtual.csv");
    cli(&[&"sample", &m.model, &"-n", &n.to_string(), &"--seed", &seed.to_string(), &"-o", &sample]);
    let want = cli_reconstruction_volumes(&sample, res, &dir.path().join("virtual-meshes"));
    assert_eq!(want.len(), n);
    let vg = |seed: u64, layout: &str| {
        json!({"filter": "shgrain_virtual_grains",
               "params": {"model_file": m.model, "n": n, "seed": seed, "resolution": res, "layout": layout}})
    };
    let out = pymeshlab_job(
        &plugin,
        &json!({"mesh": need_data!(stone("stone-2.stl")), "steps": [
            vg(seed, "layers"), vg(seed, "layers"), vg(seed + 1, "layers"), vg(seed, "grid")]}),
    );
    for (i, s) in out["steps"].as_array().unwrap().iter().enumerate() {
        assert!(s.get("error").is_none(), "step {i}: {}", s["error"]);
    }
    let layers = |i: usize| out["steps"][i]["layers"].as_array().unwrap().clone();
    let (a, b, c, grid) = (layers(0), layers(1), layers(2), layers(3));
    assert_eq!((a.len(), b.len(), c.len(), grid.len()), (n, n, n, 1), "layers per step");
    let nv = 10 * res * res + 2;
    for i in 0..n {
        assert_eq!(a[i]["vn"].as_u64(), Some(nv as u64));
        assert_eq!(a[i]["fn"].as_u64(), Some((20 * res * res) as u64));
        assert_eq!(a[i]["sha256"], b[i]["sha256"], "grain {i}: the same seed must give the same mesh");
        assert_ne!(a[i]["sha256"], c[i]["sha256"], "grain {i}: another seed must give another grain");
        let v = a[i]["volume"].as_f64().unwrap();
        assert!(rel(v, want[i]) < 1e-12, "grain {i}: volume {v} vs shgrain sample + reconstruct {}", want[i]);
    }
    let total: f64 = want.iter().sum();
    assert_eq!(grid[0]["vn"].as_u64(), Some((n * nv) as u64));
    let v = grid[0]["volume"].as_f64().unwrap();
    assert!(rel(v, total) < 1e-9, "grid layer volume {v} vs the grains' {total}");
    let s = &out["steps"][3];
    assert!(rel(value(s, "volume"), total) < 1e-12, "reported volume {} vs {total}", value(s, "volume"));
    assert_eq!(value(s, "grains"), n as f64);
    assert_eq!(value(s, "lmax"), 10.0);
}

/// The sphere clump filter on a stone (principal-frame file, coverage) and on a manufactured
/// grain (file in the mesh's coordinates, EDT): the clump file it writes is byte for byte the
/// one `shgrain clump` writes for the same file and options, its output values are the CLI's
/// quality.csv (printed with 10 or 7 digits), and the layer holds one geodesic sphere per line
/// of that file (counts; volume Σ r³·V(unit geodesic sphere) to 1e-9: numpy sums about the
/// origin, far from the small spheres), placed on the mesh (its bounding box is the mesh's to
/// 10 % of the extent; the stone lies about 40 extents from the origin).
#[test]
fn pymeshlab_sphere_clump_equals_shgrain_clump() {
    let plugin = need!(host::plugin(Host::Py2025));
    let dir = tempfile::tempdir().unwrap();
    let m = manufactured(dir.path());
    let sres = 3usize;
    let unit = shgrain::mesh::mass::mass_properties(&shgrain::mesh::sphere::geodesic_sphere(sres)).volume;
    // (input, spheres, voxels, method, in the mesh's coordinates)
    let cases = [(need_data!(stone("stone-4.stl")), 10, 32, "coverage", false), (m.mesh, 6, 24, "edt", true)];
    for (input, n, voxels, method, input_frame) in &cases {
        let stem = input.file_stem().unwrap().to_string_lossy().into_owned();
        let cli_dir = dir.path().join(format!("{stem}-cli"));
        let (ns, vs) = (n.to_string(), voxels.to_string());
        let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> =
            vec![&"clump", input, &"-o", &cli_dir, &"--spheres", &ns, &"--voxels", &vs, &"--method", method];
        if *input_frame {
            args.push(&"--input-frame");
        }
        cli(&args);
        let ours = dir.path().join(format!("{stem}-plugin.txt"));
        let out = pymeshlab_job(
            &plugin,
            &json!({"mesh": input, "steps": [
                {"filter": "shgrain_sphere_clump", "params": {"spheres": n, "voxels": voxels, "method": method,
                 "sphere_resolution": sres, "clump_out": ours, "clump_in_input_frame": input_frame}},
            ]}),
        );
        let s = &out["steps"][0];
        assert!(s.get("error").is_none(), "{}: {}", input.display(), s["error"]);
        let want = std::fs::read_to_string(cli_dir.join(format!("{stem}.txt"))).unwrap();
        assert_eq!(std::fs::read_to_string(&ours).unwrap(), want, "{}: clump file", input.display());
        let radii: Vec<f64> = want.lines().map(|l| l.split_whitespace().nth(3).unwrap().parse().unwrap()).collect();
        assert_eq!(radii.len(), *n, "{}: spheres in the file", input.display());
        // quality.csv: name,n_spheres,r_min,r_max,volume,volume_error,com_offset,inertia_error,surface_mean,surface_max
        let q = std::fs::read_to_string(cli_dir.join("quality.csv")).unwrap();
        let row: Vec<&str> = q.lines().nth(1).unwrap().split(',').collect();
        for (k, key, tol) in [
            (1, "n_spheres", 0.0),
            (2, "r_min", 1e-9),
            (3, "r_max", 1e-9),
            (4, "clump_volume", 1e-9),
            (5, "volume_error", 1e-6),
            (6, "com_offset", 1e-6),
            (7, "inertia_error", 1e-6),
            (8, "surface_mean", 1e-6),
            (9, "surface_max", 1e-6),
        ] {
            let (got, want): (f64, f64) = (value(s, key), row[k].parse().unwrap());
            assert!(rel(got, want) <= tol, "{}: {key} = {got} but quality.csv says {want}", input.display());
        }
        let layer = &s["layers"][0];
        assert_eq!(layer["vn"].as_u64(), Some((n * (10 * sres * sres + 2)) as u64));
        assert_eq!(layer["fn"].as_u64(), Some((n * 20 * sres * sres) as u64));
        let v = layer["volume"].as_f64().unwrap();
        let want_v: f64 = radii.iter().map(|r| r * r * r * unit).sum();
        assert!(rel(v, want_v) < 1e-9, "{}: layer volume {v} vs {want_v}", input.display());
        let mesh = shgrain::io::mesh::read_mesh(input).unwrap();
        let (lo, hi) = (floats(&layer["bbox_min"]), floats(&layer["bbox_max"]));
        let mlo: Vec<f64> = (0..3).map(|k| mesh.positions.iter().map(|p| p[k]).fold(f64::MAX, f64::min)).collect();
        let mhi: Vec<f64> = (0..3).map(|k| mesh.positions.iter().map(|p| p[k]).fold(f64::MIN, f64::max)).collect();
        for k in 0..3 {
            // Spheres may bulge a little out of the grain: 10 % of its extent.
            let slack = 0.1 * (mhi[k] - mlo[k]);
            assert!(
                (lo[k] - mlo[k]).abs() < slack && (hi[k] - mhi[k]).abs() < slack,
                "{}: spheres' box [{lo:?}, {hi:?}] must be the mesh's [{mlo:?}, {mhi:?}] to 10 %",
                input.display()
            );
        }
    }
}

// ---- desktop MeshLab 2020.09 (meshlabserver under xvfb) -----------------------------------------

const FIT_2020: &str = "shgrain: SH Fit and Shape Descriptors";
const RECON_2020: &str = "shgrain: SH Reconstruction";
const VIRTUAL_2020: &str = "shgrain: Virtual Grains";
const CLUMP_2020: &str = "shgrain: Sphere Clump";

/// Every parameter of the fit filter (Debian's meshlabserver 2020.09 aborts on an `assert`
/// when a script leaves one out, see docs/meshlab.md); `repr` 0 mesh, 1 sh, 2 both.
fn fit_params(lmax: i64, repr: usize, coeffs_out: &str, json_out: &str) -> Vec<String> {
    vec![
        param("RichInt", "lmax", lmax),
        param("RichInt", "lanczos_l0", 0),
        param_enum("representation", repr, &["mesh", "sh", "both"]),
        param("RichFloat", "sh_oversampling", 3),
        param_save("coeffs_out", coeffs_out, "*.anm"),
        param_save("json_out", json_out, "*.json"),
    ]
}

/// Every parameter of the reconstruction filter.
fn recon_params(coeffs_in: &str, resolution: usize, json_out: &str) -> Vec<String> {
    vec![
        param_open("coeffs_in", coeffs_in, "*.anm"),
        param("RichInt", "lmax", 20),
        param("RichInt", "resolution", resolution),
        param("RichInt", "lanczos_l0", 0),
        param("RichBool", "on_the_mesh", "false"),
        param_save("json_out", json_out, "*.json"),
    ]
}

/// Every parameter of the virtual grains filter (layout: one layer per grain).
fn virtual_params(model: &str, n: usize, seed: u64, resolution: usize, json_out: &str) -> Vec<String> {
    vec![
        param_open("model_file", model, "*.json"),
        param("RichInt", "n", n),
        param("RichInt", "seed", seed),
        param("RichInt", "resolution", resolution),
        param_enum("layout", 0, &["layers", "grid"]),
        param_save("json_out", json_out, "*.json"),
    ]
}

/// Every parameter of the sphere clump filter (n spheres, coverage, file in the principal frame).
fn clump_params(n: usize, voxels: usize, clump_out: &str, json_out: &str) -> Vec<String> {
    vec![
        param_enum("target", 0, &["spheres", "max_volume_error", "max_surface_error"]),
        param("RichInt", "spheres", n),
        param("RichFloat", "max_error", 0.05),
        param_enum("method", 0, &["coverage", "edt"]),
        param("RichFloat", "min_radius", 0),
        param("RichBool", "equal_radius", "false"),
        param("RichInt", "voxels", voxels),
        param("RichInt", "max_spheres", 1000),
        param("RichInt", "sphere_resolution", 3),
        param_save("clump_out", clump_out, "*.txt"),
        param("RichBool", "clump_in_input_frame", "false"),
        param_save("json_out", json_out, "*.json"),
    ]
}

fn read_json(p: &Path, log: &str) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}; log:\n{log}", p.display()));
    serde_json::from_str(&text).unwrap()
}

/// An .mlx script runs all four filters on a stone: the fit (both representations, writing the
/// coefficients), a reconstruction from that fit, the sphere clump of the stone (after MeshLab's
/// own "Change the current layer" back to the stone), a reconstruction from the written .anm
/// file and virtual grains from a model file. meshlabserver exits 0 and every filter writes its
/// JSON. The STL coordinates are float32, so MeshLab's float mesh hands the library the very
/// same numbers as the double hosts: the fit's values equal `shgrain describe --repr both` and
/// the pymeshlab host to 1e-12, far inside float precision (the library computes in double
/// before a float layer is made); the clump file is `shgrain clump`'s byte for byte; the
/// virtual grains' volume is that of `shgrain sample` + `reconstruct` to 1e-12. The
/// reconstruction from the written .anm agrees to the file's 10 decimals (1e-8).
#[test]
fn meshlabserver_2020_runs_the_filters_and_writes_json() {
    let plugin = need!(host::plugin(Host::Desktop2020));
    need!(host::meshlabserver(&plugin));
    let input = need_data!(stone("stone-4.stl"));
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let m = manufactured(dir.path());
    let (n, seed, res) = (2usize, 9u64, 6usize);
    let sample = dir.path().join("virtual.csv");
    cli(&[&"sample", &m.model, &"-n", &n.to_string(), &"--seed", &seed.to_string(), &"-o", &sample]);
    let virtual_volume: f64 = cli_reconstruction_volumes(&sample, res, &dir.path().join("virtual-meshes")).iter().sum();
    let cli_clump = dir.path().join("clump-cli");
    cli(&[&"clump", &input, &"-o", &cli_clump, &"--spheres", &"6", &"--voxels", &"24"]);
    let script = mlx(&[
        mlx_filter(FIT_2020, &fit_params(20, 2, &d("stone.anm"), &d("fit.json"))),
        mlx_filter(RECON_2020, &recon_params("", 24, &d("recon-fit.json"))),
        mlx_filter("Change the current layer", &[param("RichMesh", "layer", 0)]),
        mlx_filter(CLUMP_2020, &clump_params(6, 24, &d("clump.txt"), &d("clump.json"))),
        mlx_filter(RECON_2020, &recon_params(&d("stone.anm"), 24, &d("recon-anm.json"))),
        mlx_filter(VIRTUAL_2020, &virtual_params(&m.model.display().to_string(), n, seed, res, &d("virtual.json"))),
    ]);
    let (rc, log) = meshlabserver(&plugin, &input, &script);
    assert_eq!(rc, 0, "meshlabserver exit status; log:\n{log}");
    let fit = read_json(&dir.path().join("fit.json"), &log);
    let recon_fit = read_json(&dir.path().join("recon-fit.json"), &log);
    let recon_anm = read_json(&dir.path().join("recon-anm.json"), &log);
    let clump = read_json(&dir.path().join("clump.json"), &log);
    let virt = read_json(&dir.path().join("virtual.json"), &log);
    assert!(log.contains("mesh_volume = ") && log.contains("sh_roundness = "), "the values are logged too; log:\n{log}");

    for (repr, col, want) in describe(&input, dir.path()) {
        let key = format!("{repr}_{col}");
        let got = fit[&key].as_f64().unwrap_or_else(|| panic!("2020.09 JSON lacks {key}: {fit}"));
        assert!((got - want).abs() <= 1e-12 * want.abs(), "{key}: MeshLab 2020.09 {got} but shgrain describe says {want}");
    }
    let want = std::fs::read_to_string(cli_clump.join("stone-4.txt")).unwrap();
    assert_eq!(std::fs::read_to_string(d("clump.txt")).unwrap(), want, "clump file");
    assert_eq!(clump["n_spheres"].as_f64(), Some(6.0), "{clump}");
    assert_eq!(virt["grains"].as_f64(), Some(n as f64), "{virt}");
    assert_eq!(virt["vertices"].as_f64(), Some((n * (10 * res * res + 2)) as f64), "{virt}");
    let v = virt["volume"].as_f64().unwrap();
    assert!(rel(v, virtual_volume) < 1e-12, "virtual grains' volume {v} vs shgrain sample + reconstruct {virtual_volume}");

    // The same filters in pymeshlab (double) on the same file.
    let py_plugin = need!(host::plugin(Host::Py2025));
    let out = pymeshlab_job(
        &py_plugin,
        &json!({"mesh": input, "steps": [
            {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 20, "representation": "both"}},
            {"filter": "shgrain_sh_reconstruction", "params": {"lmax": 20, "resolution": 24, "on_the_mesh": false}},
            {"filter": "shgrain_sphere_clump", "params": {"spheres": 6, "voxels": 24, "sphere_resolution": 3}},
        ]}),
    );
    let keys: Vec<&String> = out["steps"][0]["values"].as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), 5 + 2 * 25, "fit values: {keys:?}");
    // The .anm file keeps 10 decimals (NIST's format): |dc| <= 5e-11 on coefficients of about
    // 0.1 (metres) moves r, volume and area by about 1e-10 relative; 1e-8 bounds that.
    for (json2020, step, tol) in [
        (&fit, &out["steps"][0], 1e-12),
        (&recon_fit, &out["steps"][1], 1e-12),
        (&clump, &out["steps"][2], 1e-12),
        (&recon_anm, &out["steps"][1], 1e-8),
    ] {
        for (k, v) in step["values"].as_object().unwrap() {
            let want = v.as_f64().unwrap();
            let got = json2020[k].as_f64().unwrap_or_else(|| panic!("2020.09 JSON lacks {k}: {json2020}"));
            assert!((got - want).abs() <= tol * want.abs().max(1e-300), "{k}: MeshLab 2020.09 {got} vs pymeshlab {want} (tolerance {tol})");
        }
    }
}

/// Failures inside meshlabserver: a bad coefficient file, an out-of-range lmax and a bad model
/// file (not JSON) make it exit 255 with the library's message in the log; a parameter our filter does not have makes
/// MeshLab itself refuse the script (exit 255, MeshLab's message) before the filter runs.
#[test]
fn meshlabserver_2020_failures_exit_255_with_the_message() {
    let plugin = need!(host::plugin(Host::Desktop2020));
    need!(host::meshlabserver(&plugin));
    let input = need_data!(stone("stone-4.stl"));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.anm");
    std::fs::write(&bad, "0 0 1.0 0.0\n1 1 oops 0\n").unwrap();
    let mut extra = fit_params(20, 0, "", "");
    extra.push(param("RichInt", "no_such_parameter", 1));
    let cases: Vec<(String, &str)> = vec![
        (mlx(&[mlx_filter(RECON_2020, &recon_params(&bad.display().to_string(), 8, ""))]), "shgrain: SHG_ERR_PARSE"),
        (mlx(&[mlx_filter(FIT_2020, &fit_params(500, 0, "", ""))]), "shgrain: SHG_ERR_PARAM"),
        (mlx(&[mlx_filter(VIRTUAL_2020, &virtual_params(&bad.display().to_string(), 2, 0, 4, ""))]), "bad.anm: not a JSON model file"),
        (mlx(&[mlx_filter(FIT_2020, &extra)]), "The parameters in the script file are more than the filter"),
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
    let inputs = [(need_data!(stone("stone-2.stl")), 0), (need_data!(stone("stone-4.stl")), 0), (grain.clone(), 0), (grain, 10)];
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
            .args(if *l0 > 0 { vec!["--lanczos".to_string(), l0.to_string()] } else { vec![] })
            .output()
            .unwrap();
        assert!(st.status.success(), "shgrain fit: {}", String::from_utf8_lossy(&st.stderr));
        let anm_dir = dir.path().join(format!("{stem}-anm"));
        let st = Command::new(crate::common::shgrain_bin()).arg("convert").arg(&cli_csv).arg("-o").arg(&anm_dir).output().unwrap();
        assert!(st.status.success(), "shgrain convert: {}", String::from_utf8_lossy(&st.stderr));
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
            assert!((got - want).abs() <= 1e-12 * want.abs(), "{}: {key} = {got} but shgrain fit says {cli} = {want}", input.display());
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
    let thames = need_data!(crate::common::shared_data("thames-ellipsoid"));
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
    assert!(st.status.success(), "shgrain reconstruct: {}", String::from_utf8_lossy(&st.stderr));
    let ply =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().path()).find(|p| p.extension().is_some_and(|e| e == "ply")).unwrap();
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
    assert!(rel(v, cli_volume) < 1e-12, "layer volume {v} vs shgrain reconstruct {cli_volume}");
    let v0 = plain["layers"][0]["volume"].as_f64().unwrap();
    assert!(rel(v0, v) > 1e-6, "Lanczos l0 5 must change the surface: {v0} vs {v}");
}

/// The `type` attribute of the `<Param>` named `name` inside the `<filter>` named `filter` of a
/// MeshLab filter script (`None` when absent).
fn script_param_type(script: &str, filter: &str, name: &str) -> Option<String> {
    let start = script.find(&format!("<filter name=\"{filter}\""))?;
    let body = &script[start..start + script[start..].find("</filter>")?];
    body.split("<Param").skip(1).find(|p| p.contains(&format!("name=\"{name}\""))).and_then(|p| {
        let t = p.find("type=\"")? + 6;
        Some(p[t..t + p[t..].find('"')?].to_string())
    })
}

/// The file parameters are file pickers in pymeshlab's MeshLab 2025.07: the filter script it
/// records for a run of all four filters declares `coeffs_in` and `model_file` as
/// `RichOpenFile` and `coeffs_out` and `clump_out` as `RichSaveFile` (the script names of the
/// 2025.07 classes `RichFileOpen` / `RichFileSave`, which MeshLab's dialog shows as file
/// choosers), the other parameters keep their types, and the files named work.
#[test]
fn pymeshlab_file_parameters_are_file_pickers() {
    let plugin = need!(host::plugin(Host::Py2025));
    let dir = tempfile::tempdir().unwrap();
    let m = manufactured(dir.path());
    let anm = dir.path().join("grain.anm");
    let clump = dir.path().join("clump.txt");
    let script = dir.path().join("recorded.mlx");
    let out = pymeshlab_job(
        &plugin,
        &json!({"mesh": m.mesh, "script_out": script, "steps": [
            {"filter": "shgrain_sh_fit_and_descriptors", "params": {"lmax": 8, "coeffs_out": anm}},
            {"filter": "shgrain_sphere_clump", "params": {"spheres": 4, "voxels": 16, "clump_out": clump}},
            {"filter": "shgrain_sh_reconstruction", "params": {"coeffs_in": anm, "resolution": 4}},
            {"filter": "shgrain_virtual_grains", "params": {"model_file": m.model, "n": 2, "resolution": 3}},
        ]}),
    );
    for (k, step) in out["steps"].as_array().unwrap().iter().enumerate() {
        assert!(step.get("error").is_none(), "step {k}: {step}");
    }
    assert!(anm.is_file() && clump.is_file(), "the files named by the pickers are written");
    assert_eq!(out["steps"][2]["layers"][0]["fn"], 20 * 16, "reconstruction from the picked .anm");
    assert_eq!(out["steps"][3]["layers"].as_array().unwrap().len(), 2, "virtual grains from the picked model");
    let text = std::fs::read_to_string(&script).unwrap();
    for (filter, name, ty) in [
        ("shgrain: SH Fit and Shape Descriptors", "coeffs_out", "RichSaveFile"),
        ("shgrain: Sphere Clump", "clump_out", "RichSaveFile"),
        ("shgrain: SH Reconstruction", "coeffs_in", "RichOpenFile"),
        ("shgrain: Virtual Grains", "model_file", "RichOpenFile"),
        ("shgrain: SH Fit and Shape Descriptors", "lmax", "RichInt"),
    ] {
        assert_eq!(script_param_type(&text, filter, name).as_deref(), Some(ty), "{filter} / {name} in:\n{text}");
    }
}

/// The file parameters are file pickers in desktop MeshLab 2020.09 too: `meshlabserver -d`
/// (the filter documentation MeshLab generates from the plugin's declarations) lists every file
/// parameter, `json_out` included, with MeshLab's file value type (`FileName`), and the
/// reconstruction's help says where the layer goes (on the mesh by default).
#[test]
fn meshlabserver_2020_file_parameters_are_file_pickers_and_the_help_is_right() {
    let plugin = need!(host::plugin(Host::Desktop2020));
    let server = need!(host::meshlabserver(&plugin));
    let dir = tempfile::tempdir().unwrap();
    let dump = dir.path().join("filters.txt");
    let o = Command::new("xvfb-run")
        .arg("-a")
        .arg(&server)
        .arg("-d")
        .arg(&dump)
        .env("XDG_RUNTIME_DIR", dir.path())
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .expect("start xvfb-run");
    let log = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&dump).unwrap_or_else(|e| panic!("meshlabserver -d wrote no file ({e}):\n{log}"));
    let section = |title: &str| -> String {
        let start = text.find(&format!(" {title} \n")).unwrap_or_else(|| panic!("no section {title} in the dump"));
        let rest = &text[start + 1..];
        rest[..rest.find("\\section").unwrap_or(rest.len())].to_string()
    };
    // One row per parameter: `<TD> \c <type>  </TD> <TD> <label> </TD> ...`.
    let row_type = |sec: &str, label: &str| -> Option<String> {
        sec.lines().find(|l| l.contains(&format!("<TD> {label} </TD>"))).and_then(|l| {
            let t = l.find("\\c ")? + 3;
            Some(l[t..].split_whitespace().next()?.to_string())
        })
    };
    for (title, label) in [
        (FIT_2020, "Coefficient file (optional)"),
        (FIT_2020, "JSON output file"),
        (RECON_2020, "Coefficient file (empty: fit the current mesh)"),
        (VIRTUAL_2020, "Model file"),
        (CLUMP_2020, "Clump file (optional)"),
    ] {
        assert_eq!(row_type(&section(title), label).as_deref(), Some("FileName"), "{title} / {label}:\n{}", section(title));
    }
    assert_eq!(row_type(&section(FIT_2020), "Max SH degree (lmax)").as_deref(), Some("Int"), "{}", section(FIT_2020));
    let recon = section(RECON_2020);
    assert!(recon.contains("placed back on the mesh") && !recon.contains("The layer is in the coefficients' frame."), "{recon}");
}
