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

/// The four filters, by their pymeshlab names.
const FILTERS: [&str; 4] = [
    "shgrain_sh_fit_and_descriptors",
    "shgrain_sh_reconstruction",
    "shgrain_sphere_clump",
    "shgrain_virtual_grains",
];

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
        panic!("driver output is not JSON ({e}): {}", String::from_utf8_lossy(&o.stdout))
    })
}

#[test]
fn pymeshlab_loads_the_plugin_and_lists_the_four_filters() {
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
        .output()
        .expect("start xvfb-run");
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    (o.status.code().unwrap_or(-1), text)
}

/// One `<filter>` element of an .mlx script.
fn mlx_filter(name: &str, params: &[(&str, &str, String)]) -> String {
    let mut s = format!(" <filter name=\"{name}\">\n");
    for (ty, n, v) in params {
        s += &format!("  <Param type=\"{ty}\" name=\"{n}\" value=\"{v}\"/>\n");
    }
    s + " </filter>\n"
}

fn mlx(filters: &[String]) -> String {
    format!("<!DOCTYPE FilterScript>\n<FilterScript>\n{}</FilterScript>\n", filters.concat())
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
        log.contains(&format!("Current Plugins Dir is: {}", plugin.parent().unwrap().display())),
        "meshlabserver must load plugins from the private prefix; log:\n{log}"
    );
}
