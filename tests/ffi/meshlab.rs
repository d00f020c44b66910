//! MeshLab (pymeshlab 2025.7.post1 in the oracle venv) as an oracle: `meshlab_oracle.py`
//! loads each mesh with pymeshlab, hands the same vertices and faces to shgrain through the C
//! ABI (ctypes) and prints both sides' measures; per-vertex curvature from MeshLab's two
//! curvature filters is compared with the analytic curvature here.

use super::fixtures::{cases, rel, write_obj};
use super::{lib_dir, root};
use shgrain::sh::analytic::Shape;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The oracle venv's python when pymeshlab imports there.
fn oracle_python() -> Option<PathBuf> {
    let venvs = std::env::var("SHGRAIN_VENVS").unwrap_or_else(|_| "/opt/shgrain-venvs".into());
    let py = PathBuf::from(venvs).join("oracle/bin/python");
    let ok = Command::new(&py).args(["-c", "import pymeshlab, numpy"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !ok {
        crate::common::skip(format_args!("{} with pymeshlab is absent (.ci/install-oracle.sh makes it)", py.display()));
        return None;
    }
    Some(py)
}

/// Runs the oracle script on `(mesh, curvature tsv or "-")` pairs; one JSON value per mesh.
fn run(py: &Path, jobs: &[(PathBuf, String)]) -> Vec<serde_json::Value> {
    let mut c = Command::new(py);
    c.arg(root().join("tests/ffi/meshlab_oracle.py")).arg(lib_dir().join("libshgrain.so"));
    for (m, t) in jobs {
        c.arg(m).arg(t);
    }
    let out = super::run_ok(&mut c, "meshlab_oracle.py");
    out.lines().map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}"))).collect()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn mat(v: &serde_json::Value) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::from_fn(|i, j| f(&v[i][j]))
}

/// Volume 1e-9, area 1e-7 (pymeshlab sums it in float), centroid 1e-9 of the grain size,
/// inertia tensor and principal moments `inertia_tol` of the tensor's norm; hull ≥ mesh
/// volume. shgrain also agrees with the extended-precision reference to 1e-12.
fn assert_agree(v: &serde_json::Value, what: &str, inertia_tol: f64) {
    let (ml, shg) = (&v["ml"], &v["shg"]);
    let (vm, vs) = (f(&ml["volume"]), f(&shg["volume"]));
    assert!(rel(vs, vm) <= 1e-9, "{what}: volume shgrain {vs:e} MeshLab {vm:e} (rel {:e})", rel(vs, vm));
    let (am, as_) = (f(&ml["area"]), f(&shg["area"]));
    assert!(rel(as_, am) <= 1e-7, "{what}: area shgrain {as_:e} MeshLab {am:e} (rel {:e})", rel(as_, am));
    let size = vs.abs().cbrt();
    for i in 0..3 {
        let (cm, cs) = (f(&ml["center_of_mass"][i]), f(&shg["centroid"][i]));
        assert!((cm - cs).abs() <= 1e-9 * size, "{what}: centroid[{i}] shgrain {cs:e} MeshLab {cm:e}");
    }
    let (im, is) = (mat(&ml["inertia_tensor"]), mat(&shg["inertia"]));
    let ir = mat(&v["ref"]["inertia"]);
    let dref = (is - ir).norm() / ir.norm();
    assert!(dref <= 1e-12, "{what}: shgrain inertia off the extended-precision reference by {dref:e}");
    let vr = f(&v["ref"]["volume"]);
    assert!(rel(vs, vr) <= 1e-12, "{what}: shgrain volume {vs:e} reference {vr:e}");
    let d = (im - is).norm() / is.norm();
    eprintln!(
        "{what}: inertia MeshLab vs shgrain {d:.1e}, MeshLab vs reference {:.1e}, shgrain vs reference {dref:.1e}",
        (im - ir).norm() / ir.norm()
    );
    assert!(d <= inertia_tol, "{what}: inertia tensors differ by {d:e} (Frobenius, relative)\nMeshLab {im}\nshgrain {is}");
    let mut ev: Vec<f64> = is.symmetric_eigen().eigenvalues.iter().cloned().collect();
    ev.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for i in 0..3 {
        let m = f(&ml["axis_momenta"][i]);
        assert!((m - ev[i]).abs() <= inertia_tol * is.norm(), "{what}: principal moment {i} shgrain {:e} MeshLab {m:e}", ev[i]);
    }
    let hull = f(&ml["hull_volume"]);
    assert!(hull >= vs.abs() * (1.0 - 1e-9), "{what}: hull volume {hull:e} below the volume {vs:e}");
}

#[test]
fn meshlab_agrees_on_measures_of_generated_meshes_and_stones() {
    let Some(py) = oracle_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut jobs: Vec<(PathBuf, String)> = Vec::new();
    let cs = cases();
    for c in &cs {
        jobs.push((write_obj(dir.path(), &c.name, &c.mesh), "-".into()));
    }
    let stones = crate::common::shared_data("stones");
    if let Some(s) = &stones {
        for i in 1..=5 {
            jobs.push((s.join(format!("stone-{i}.stl")), "-".into()));
        }
    }
    let res = run(&py, &jobs);
    assert_eq!(res.len(), jobs.len());
    for (k, v) in res.iter().enumerate() {
        let name = jobs[k].0.file_name().unwrap().to_string_lossy().to_string();
        // MeshLab accumulates the moments about the origin, which lies about 35 grain sizes
        // from the scanned stones: its inertia loses digits there (shgrain matches the
        // extended-precision reference to 1e-12 on them), hence 1e-8 for the stones.
        assert_agree(v, &name, if k < cs.len() { 1e-9 } else { 1e-8 });
        if let Some(c) = cs.get(k) {
            // MeshLab read exactly the mesh we wrote.
            assert_eq!(v["nv"].as_u64().unwrap() as usize, c.mesh.n_vertices(), "{name}");
            assert_eq!(v["nf"].as_u64().unwrap() as usize, c.mesh.n_triangles(), "{name}");
        }
        let (vol, hull) = (f(&v["shg"]["volume"]), f(&v["ml"]["hull_volume"]));
        eprintln!("{name}: volume {vol:.6e}, MeshLab hull volume {hull:.6e}, convexity {:.4}", vol.abs() / hull);
    }
}

/// MeshLab's curvature filters against the analytic curvature of spheres and an ellipsoid:
/// figures printed (quoted in docs/ffi.md) and bounded on the fine meshes.
#[test]
fn meshlab_curvature_against_analytic_curvature() {
    let Some(py) = oracle_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let cs: Vec<_> = cases()
        .into_iter()
        .filter_map(|c| match c.shape {
            Shape::Sphere { r } => Some((c, (r, r, r))),
            Shape::Superquadric { a, re, rf, e1, e2 } if e1 == 1.0 && e2 == 1.0 => Some((c, (a, a / rf, a / (rf * re)))),
            _ => None,
        })
        .collect();
    let jobs: Vec<(PathBuf, String)> = cs
        .iter()
        .map(|(c, _)| (write_obj(dir.path(), &c.name, &c.mesh), dir.path().join(format!("{}.tsv", c.name)).display().to_string()))
        .collect();
    run(&py, &jobs);
    for ((c, (a, b, cc)), (_, tsv)) in cs.iter().zip(&jobs) {
        let text = std::fs::read_to_string(tsv).unwrap();
        let rows: Vec<Vec<f64>> = text.lines().map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect()).collect();
        assert_eq!(rows.len(), c.mesh.n_vertices());
        let mut errs = vec![Vec::new(); 4];
        for r in &rows {
            let (k, h) = super::openmesh::ellipsoid_curvature(*a, *b, *cc, [r[0], r[1], r[2]]);
            errs[0].push(rel(r[3].abs(), h));
            errs[1].push(rel(r[4], k));
            errs[2].push(rel(r[5].abs(), h));
            errs[3].push(rel(r[6], k));
        }
        let med: Vec<f64> = errs.iter().map(|e| super::openmesh::median(e.clone())).collect();
        let max: Vec<f64> = errs.iter().map(|e| e.iter().cloned().fold(0.0, f64::max)).collect();
        eprintln!(
            "{}: MeshLab curvature vs analytic (median/max rel): discrete |H| {:.2e}/{:.2e}, discrete K {:.2e}/{:.2e}, quadric |H| {:.2e}/{:.2e}, quadric K {:.2e}/{:.2e}",
            c.name, med[0], max[0], med[1], max[1], med[2], max[2], med[3], max[3]
        );
        if c.mesh.n_triangles() >= 5000 {
            assert!(med[0] < 2e-3 && med[1] < 3e-3, "{}: discrete curvature medians {med:?}", c.name);
        }
    }
}
