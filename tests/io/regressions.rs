//! The fuzz corpus as regression tests: every file under `tests/data/fuzz/<target>/` (inputs
//! that crashed, hung or over-allocated a fuzz target once, minimised, and the issue #18
//! hand-made cases) goes through the same entry as the `fuzz/` target of that name and must
//! end in a result or an error within a few seconds: never a panic, an abort or a hang.

use shgrain::io::mesh::{decode_mesh, MeshFormat, ReadOptions};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What the fuzz target `name` does with one input (kept identical to `fuzz/fuzz_targets`).
fn run_target(name: &str, data: &[u8], scratch: &Path) {
    match name {
        "mesh_stl" | "mesh_obj" | "mesh_ply" => {
            let f = match name {
                "mesh_stl" => MeshFormat::Stl,
                "mesh_obj" => MeshFormat::Obj,
                _ => MeshFormat::Ply,
            };
            let t = data.first().is_some_and(|b| b & 1 == 1);
            let _ = decode_mesh(data, f, None, &ReadOptions { triangulate_polygons: t });
        }
        "mesh_gltf" => {
            let f = if data.starts_with(b"glTF") { MeshFormat::Glb } else { MeshFormat::Gltf };
            // The reader's own panic boundary around the gltf crate turns a panic into this
            // error; under libFuzzer that panic is a crash, so here it is a failure too: the
            // reader must refuse such input before the crate sees it.
            if let Err(e) = decode_mesh(data, f, None, &ReadOptions::default()) {
                assert!(!e.to_string().contains("the gltf crate does not check"), "the gltf crate panicked: {e}");
            }
        }
        "anm" => {
            if let Ok(t) = std::str::from_utf8(data) {
                let _ = shgrain::io::anm::parse_anm(t, "fuzz.anm");
            }
        }
        "coeffs_csv" => {
            let csv = scratch.join("c.csv");
            let side = shgrain::io::coeffs::sidecar_path(&csv);
            let (a, b) = match data.iter().position(|&x| x == 0) {
                Some(i) => (&data[..i], Some(&data[i + 1..])),
                None => (data, None),
            };
            std::fs::write(&csv, a).unwrap();
            match b {
                Some(b) => std::fs::write(&side, b).unwrap(),
                None => {
                    let _ = std::fs::remove_file(&side);
                }
            }
            let _ = shgrain::io::coeffs::read_coeff_table(&csv);
        }
        "model_json" => {
            if let Ok(t) = std::str::from_utf8(data) {
                if let Ok(m) = shgrain::generate::model::Model::from_json(t, "fuzz.json") {
                    let _ = m.sample(3, 1);
                }
            }
        }
        "ffi_mesh" => ffi_mesh(data),
        other => panic!("tests/data/fuzz/{other}: no such fuzz target"),
    }
}

fn ffi_mesh(data: &[u8]) {
    use shgrain::ffi::mesh::*;
    use shgrain::ffi::{SHG_ERR_PANIC, SHG_OK};
    if data.len() < 2 {
        return;
    }
    let nv = data[0] as usize % 64;
    let nf = data[1] as usize % 64;
    let body = &data[2..];
    let pos: Vec<f64> = body.chunks_exact(8).take(3 * nv).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    let rest = &body[(pos.len() * 8).min(body.len())..];
    let tri: Vec<u32> = rest.chunks_exact(4).take(3 * nf).map(|c| u32::from_le_bytes(c.try_into().unwrap()) % 80).collect();
    let (nv, nf) = (pos.len() / 3, tri.len() / 3);
    let mut m: *mut shg_mesh = std::ptr::null_mut();
    let s = shg_mesh_new(pos.as_ptr(), nv, tri.as_ptr(), nf, &mut m);
    assert_ne!(s, SHG_ERR_PANIC);
    if s != SHG_OK {
        return;
    }
    let mut meas = std::mem::MaybeUninit::<shg_measures>::zeroed();
    let s = shg_mesh_measures(m, meas.as_mut_ptr());
    assert_ne!(s, SHG_ERR_PANIC);
    if s == SHG_OK {
        // SAFETY: written on SHG_OK.
        let meas = unsafe { meas.assume_init() };
        assert!(meas.area.is_finite() && meas.volume.is_finite(), "SHG_OK with non-finite measures");
    }
    shg_mesh_free(m);
}

fn corpus_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz")
}

/// Every committed corpus file of every target, each within 5 s, none panicking.
#[test]
fn fuzz_corpus_regressions() {
    let root = corpus_root();
    let mut targets: Vec<PathBuf> = std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_dir()).collect();
    targets.sort();
    let names: Vec<String> = targets.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    for want in ["anm", "coeffs_csv", "ffi_mesh", "mesh_gltf", "mesh_obj", "mesh_ply", "mesh_stl", "model_json"] {
        assert!(names.iter().any(|n| n == want), "tests/data/fuzz/{want} is missing");
    }
    let scratch = tempfile::tempdir().unwrap();
    let mut count = 0;
    for (dir, name) in targets.iter().zip(&names) {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            let t = Instant::now();
            let r = std::panic::catch_unwind(|| run_target(name, &data, scratch.path()));
            assert!(r.is_ok(), "{}: the {name} target panicked", f.display());
            assert!(t.elapsed() < Duration::from_secs(5), "{}: took {:?}", f.display(), t.elapsed());
            count += 1;
        }
    }
    assert!(count >= 16, "only {count} corpus files");
}
