//! OpenMesh 9.0 as an oracle: `tests/cpp/openmesh_oracle.cpp` reads each mesh file with
//! OpenMesh and prints OpenMesh's counts, area (sum of sector areas), volume (signed
//! tetrahedra) and boundary edges beside shgrain's numbers computed through the C++ layer
//! (`cpp/include/shgrain.hpp`) on the same vertices and faces. It also writes OpenMesh-piece
//! curvature estimates per vertex, which are compared with the analytic curvature here.

use super::fixtures::{cases, rel, write_obj};
use super::{compile, have, root, run_ok};
use shgrain::sh::analytic::Shape;
use std::path::{Path, PathBuf};

/// The oracle program, compiled once per test run (into a folder kept for the run).
fn oracle_exe(_dir: &Path) -> Option<PathBuf> {
    static EXE: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    EXE.get_or_init(build_oracle).clone()
}

fn build_oracle() -> Option<PathBuf> {
    if !have("g++") {
        crate::common::skip(format_args!("g++ is absent (.ci/install-ffi.sh installs it)"));
        return None;
    }
    if !Path::new("/usr/include/OpenMesh/Core/IO/MeshIO.hh").exists() {
        crate::common::skip(format_args!("OpenMesh headers are absent (apt libopenmesh-dev; .ci/install-ffi.sh)"));
        return None;
    }
    let dir = tempfile::Builder::new().prefix("shgrain-openmesh-").tempdir().unwrap().keep();
    let exe = dir.join("openmesh_oracle");
    // OpenMesh's own headers trip -Wmaybe-uninitialized inside std::vector; ours must not warn.
    compile(
        "g++",
        &[root().join("tests/cpp/openmesh_oracle.cpp")],
        &exe,
        &["-std=c++17", "-O2", "-Wno-maybe-uninitialized", "-lOpenMeshCore"],
    );
    Some(exe)
}

/// One parsed JSON line of the oracle.
fn run_oracle(exe: &Path, mesh: &Path, curv: Option<&Path>) -> serde_json::Value {
    let c = curv.map_or("-".to_string(), |p| p.display().to_string());
    let out = run_ok(std::process::Command::new(exe).arg(mesh).arg(&c), "openmesh_oracle");
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("oracle output {out:?}: {e}"))
}

fn num(v: &serde_json::Value, side: &str, key: &str) -> f64 {
    v[side][key].as_f64().unwrap_or_else(|| panic!("{side}.{key} missing in {v}"))
}

/// Area and volume agree to 1e-12 relative, counts exactly, between OpenMesh and shgrain:
/// on the vertices and faces OpenMesh read ("shg") and on shgrain's own reading of the file
/// ("shg_file": exact welding, triage counts). OpenMesh's reader refuses degenerate faces
/// (a repeated vertex, as the `[a, b, a]` slivers of stones 1, 4 and 5); shgrain keeps them
/// and its triage counts them, so its face count is OpenMesh's plus the degenerate faces.
fn assert_agree(v: &serde_json::Value, what: &str) {
    for k in ["n_vertices", "n_faces"] {
        assert_eq!(v["om"][k], v["shg"][k], "{what}: {k}");
    }
    let u = |side: &str, k: &str| v[side][k].as_u64().unwrap_or_else(|| panic!("{side}.{k} in {v}"));
    assert_eq!(u("shg_file", "n_vertices"), u("om", "n_vertices"), "{what}: vertices after welding");
    assert_eq!(
        u("shg_file", "n_faces") - u("shg_file", "degenerate_faces"),
        u("om", "n_faces"),
        "{what}: faces (shgrain keeps the degenerate ones OpenMesh refuses)"
    );
    assert_eq!(u("shg_file", "boundary_edges"), u("om", "boundary_edges"), "{what}: boundary edges (file)");
    assert_eq!(u("shg", "boundary_edges"), u("om", "boundary_edges"), "{what}: boundary edges");
    for k in ["area", "volume"] {
        let (a, b) = (num(v, "shg_file", k), num(v, "om", k));
        assert!(rel(a, b) <= 1e-12, "{what}: {k} of shgrain's reading {a:e} vs OpenMesh {b:e}");
    }
    let (ao, as_) = (num(v, "om", "area"), num(v, "shg", "area"));
    let (vo, vs) = (num(v, "om", "volume"), num(v, "shg", "volume"));
    assert!(rel(as_, ao) <= 1e-12, "{what}: area shgrain {as_:e} OpenMesh {ao:e} (rel {:e})", rel(as_, ao));
    assert!(rel(vs, vo) <= 1e-12, "{what}: volume shgrain {vs:e} OpenMesh {vo:e} (rel {:e})", rel(vs, vo));
}

/// Analytic Gaussian and mean curvature of the ellipsoid x²/a² + y²/b² + z²/c² = 1 at p.
pub(super) fn ellipsoid_curvature(a: f64, b: f64, c: f64, p: [f64; 3]) -> (f64, f64) {
    let g = (p[0] / (a * a)).powi(2) + (p[1] / (b * b)).powi(2) + (p[2] / (c * c)).powi(2);
    let k = 1.0 / ((a * b * c).powi(2) * g * g);
    let h = (a * a + b * b + c * c - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2])) / (2.0 * (a * b * c).powi(2) * g.powf(1.5));
    (k, h)
}

/// Rows `x y z A K H` of the curvature file.
fn read_curvature(p: &Path) -> Vec<[f64; 6]> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        })
        .collect()
}

pub(super) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

#[test]
fn openmesh_agrees_on_counts_area_volume_of_generated_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let Some(exe) = oracle_exe(dir.path()) else { return };
    for case in cases() {
        let file = write_obj(dir.path(), &case.name, &case.mesh);
        let v = run_oracle(&exe, &file, None);
        assert_agree(&v, &case.name);
        // OpenMesh read exactly the mesh we generated: same counts, closed.
        assert_eq!(v["om"]["n_vertices"].as_u64().unwrap() as usize, case.mesh.n_vertices(), "{}", case.name);
        assert_eq!(v["om"]["n_faces"].as_u64().unwrap() as usize, case.mesh.n_triangles(), "{}", case.name);
        assert_eq!(v["om"]["boundary_edges"].as_u64(), Some(0), "{}: closed mesh", case.name);
        assert_eq!(v["shg_file"]["degenerate_faces"].as_u64(), Some(0), "{}", case.name);
        let rust = shgrain::mesh::mass::mass_properties(&case.mesh).volume;
        assert!(rel(num(&v, "shg", "volume"), rust) <= 1e-14, "{}: C++ side = Rust side", case.name);
    }
}

#[test]
fn openmesh_agrees_on_area_volume_of_scanned_stones() {
    let Some(stones) = crate::common::shared_data("stones") else { return };
    let dir = tempfile::tempdir().unwrap();
    let Some(exe) = oracle_exe(dir.path()) else { return };
    for i in 1..=5 {
        let file = stones.join(format!("stone-{i}.stl"));
        let v = run_oracle(&exe, &file, None);
        assert_agree(&v, &format!("stone-{i}"));
        // Stones 1 and 3 are inside out (data README).
        let vol = num(&v, "om", "volume");
        assert_eq!(vol < 0.0, i == 1 || i == 3, "stone-{i}: sign of the volume {vol:e}");
        // Stones 1, 4, 5 carry degenerate slivers (data README): 2, 4 and 4 faces.
        let deg = v["shg_file"]["degenerate_faces"].as_u64().unwrap();
        assert_eq!(deg, [2, 0, 0, 4, 4][i - 1], "stone-{i}: degenerate faces");
    }
}

/// Curvature from OpenMesh's per-element pieces (angle defect, dihedral angles × edge
/// lengths over the barycentric area) against the analytic curvature of the surface the
/// vertices lie on. Discrete Gauss–Bonnet makes Σ K·A = 4π exact on a closed genus-0 mesh.
/// Pointwise, on the irregular geodesic-sphere triangulation, the barycentric-area estimates
/// are only first-order consistent; the figures printed here are quoted in docs/ffi.md.
#[test]
fn openmesh_curvature_pieces_against_analytic_curvature() {
    let dir = tempfile::tempdir().unwrap();
    let Some(exe) = oracle_exe(dir.path()) else { return };
    for case in cases() {
        let (a, b, c) = match case.shape {
            Shape::Sphere { r } => (r, r, r),
            Shape::Superquadric { a, re, rf, e1, e2 } if e1 == 1.0 && e2 == 1.0 => (a, a / rf, a / (rf * re)),
            _ => continue,
        };
        let file = write_obj(dir.path(), &case.name, &case.mesh);
        let tsv = dir.path().join(format!("{}.tsv", case.name));
        run_oracle(&exe, &file, Some(&tsv));
        let rows = read_curvature(&tsv);
        assert_eq!(rows.len(), case.mesh.n_vertices(), "{}: every vertex is interior", case.name);
        let total_k: f64 = rows.iter().map(|r| r[3] * r[4]).sum();
        assert!((total_k - 4.0 * std::f64::consts::PI).abs() < 1e-9, "{}: Gauss-Bonnet {total_k}", case.name);
        let (mut ek, mut eh) = (Vec::new(), Vec::new());
        for r in &rows {
            let (k, h) = ellipsoid_curvature(a, b, c, [r[0], r[1], r[2]]);
            ek.push(rel(r[4], k));
            eh.push(rel(r[5], h));
        }
        let (mk, mh) = (median(ek.clone()), median(eh.clone()));
        let (xk, xh) = (ek.iter().cloned().fold(0.0, f64::max), eh.iter().cloned().fold(0.0, f64::max));
        eprintln!("{}: OpenMesh-piece curvature vs analytic: K median {mk:.2e} max {xk:.2e}; H median {mh:.2e} max {xh:.2e}", case.name);
        let fine = case.mesh.n_triangles() >= 5000;
        if fine {
            assert!(mh < 1.5e-3 && mk < 3e-3, "{}: H median {mh:e}, K median {mk:e}", case.name);
        }
    }
}
