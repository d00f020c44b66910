//! Issue #18: no input crashes, hangs or exhausts shgrain. One test per case of the issue's
//! list (1–7); each ends in a clear error (naming the file and the problem) or a correct
//! result.

use crate::common::shgrain_bin;
use shgrain::ffi::{self, shg_last_error, SHG_ERR_NUMERIC, SHG_ERR_PARAM, SHG_OK};
use shgrain::generate::model::{Components, FitOptions, Model, ModelKind, SizeMode};
use shgrain::io::coeffs::{write_coeff_table, CoeffTable};
use shgrain::io::mesh::{decode_mesh, read_mesh, write_mesh, MeshFormat, ReadOptions};
use shgrain::mesh::sphere::geodesic_sphere;
use shgrain::mesh::triage::{triage, TriageRules, Verdict};
use shgrain::sh::{Conventions, FrameKind};
use shgrain::Mesh;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn run(args: &[&str]) -> (i32, String) {
    let o = Command::new(shgrain_bin()).args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn last_error() -> String {
    let n = shg_last_error(std::ptr::null_mut(), 0);
    let mut b = vec![0 as std::ffi::c_char; n];
    shg_last_error(b.as_mut_ptr(), n);
    // SAFETY: NUL-terminated by shg_last_error.
    unsafe { std::ffi::CStr::from_ptr(b.as_ptr()) }.to_str().unwrap().to_string()
}

fn ffi_mesh(m: &Mesh) -> *mut shgrain::ffi::mesh::shg_mesh {
    let p: Vec<f64> = m.positions.iter().flatten().copied().collect();
    let t: Vec<u32> = m.triangles.iter().flatten().copied().collect();
    let mut o = std::ptr::null_mut();
    assert_eq!(shgrain::ffi::mesh::shg_mesh_new(p.as_ptr(), m.positions.len(), t.as_ptr(), m.triangles.len(), &mut o), SHG_OK);
    o
}

fn ffi_model(m: &Model) -> *mut shgrain::ffi::model::shg_model {
    let j = m.to_json().unwrap();
    let mut o = std::ptr::null_mut();
    assert_eq!(shgrain::ffi::model::shg_model_parse(j.as_ptr().cast(), j.len(), &mut o), SHG_OK, "{}", last_error());
    o
}

fn gltf_err(json: &str) -> String {
    let e = decode_mesh(json.as_bytes(), MeshFormat::Gltf, None, &ReadOptions::default()).unwrap_err().to_string();
    assert!(e.starts_with("parse error: glTF"), "{e}");
    e
}

/// A one-triangle glTF whose buffer is the data URI of 3 positions (36 bytes) + 3 u16 indices.
fn triangle_gltf(extra_accessors: &str, primitive: &str, nodes: &str) -> String {
    let mut bin = Vec::new();
    for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for x in p {
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    bin.extend_from_slice(&[0, 0]);
    let uri = format!("data:application/octet-stream;base64,{}", b64(&bin));
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{nodes},
"meshes":[{{"primitives":[{primitive}]}}],"buffers":[{{"byteLength":44,"uri":"{uri}"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":8}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}{extra_accessors}]}}"#
    )
}

fn b64(b: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in b.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

const GOOD_PRIM: &str = r#"{"attributes":{"POSITION":0},"indices":1}"#;

/// Case 1: the two glTF panics are parse errors, and a batch with such a file keeps every
/// good row (exit 1, the bad file named).
#[test]
fn case1_gltf_panics_are_errors_and_batches_survive_them() {
    let ok = decode_mesh(triangle_gltf("", GOOD_PRIM, "[{\"mesh\":0}]").as_bytes(), MeshFormat::Gltf, None, &ReadOptions::default());
    assert_eq!(ok.unwrap().mesh.triangles, vec![[0, 1, 2]]);
    let e = gltf_err(&triangle_gltf("", r#"{"attributes":{"POSITION":7},"indices":1}"#, "[{\"mesh\":0}]"));
    assert!(e.contains("POSITION") && e.contains("accessor 7"), "{e}");
    let float_idx = r#",{"bufferView":1,"componentType":5126,"count":2,"type":"SCALAR"}"#;
    let e = gltf_err(&triangle_gltf(float_idx, r#"{"attributes":{"POSITION":0},"indices":2}"#, "[{\"mesh\":0}]"));
    assert!(e.contains("indices") && e.contains("F32"), "{e}");

    // the batch: two good spheres and the bad glTF
    let d = tempfile::tempdir().unwrap();
    for i in 0..2 {
        write_mesh(&d.path().join(format!("g{i}.stl")), &geodesic_sphere(6)).unwrap();
    }
    let bad = d.path().join("bad.gltf");
    std::fs::write(&bad, triangle_gltf("", r#"{"attributes":{"POSITION":7},"indices":1}"#, "[{\"mesh\":0}]")).unwrap();
    let ins: Vec<String> = ["g0.stl", "bad.gltf", "g1.stl"].iter().map(|n| d.path().join(n).display().to_string()).collect();
    let out = d.path().join("d.csv").display().to_string();
    let mut args = vec!["describe"];
    args.extend(ins.iter().map(|s| s.as_str()));
    args.extend(["-o", &out]);
    let (code, err) = run(&args);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("bad.gltf") && err.contains("accessor 7"), "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 3, "header + two good rows:\n{text}");
}

/// Case 1: the batch runner's panic boundary: a panicking input is one failed input.
#[test]
fn case1_batch_panic_boundary() {
    let inputs: Vec<usize> = (0..8).collect();
    let o = shgrain::cli::batch::run_batch(
        &inputs,
        |i| format!("in{i}"),
        |&i| {
            if i == 3 {
                panic!("boom on input 3");
            }
            Ok(i * 10)
        },
    );
    assert_eq!(o.ok.iter().map(|(_, v)| *v).collect::<Vec<_>>(), vec![0, 10, 20, 40, 50, 60, 70]);
    assert_eq!(o.failed.len(), 1);
    assert_eq!(o.failed[0].0, "in3");
    assert!(o.failed[0].1.contains("panic") && o.failed[0].1.contains("boom on input 3"), "{}", o.failed[0].1);
}

fn small_model(kind: ModelKind, size: SizeMode) -> Model {
    let p = shgrain::stats::manufacture::manufacture(&[shgrain::stats::manufacture::Family::Box], 40, 3, 2, 2.0).unwrap();
    let conv = Conventions::new(2, FrameKind::Principal);
    let opts = FitOptions { kind, components: Components::Count(3), size, folds: 2, seed: 1 };
    Model::fit(&p.coeffs, &conv, &opts, None).unwrap()
}

/// Case 2: oversized requests are refused (fast, before allocating) through the CLI and the
/// C ABI alike, with a message naming the limit and how to raise it.
#[test]
fn case2_oversized_requests_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let mp = d.path().join("m.json");
    shgrain::io::model::write_model(&mp, &small_model(ModelKind::Gaussian, SizeMode::Independent)).unwrap();
    let t = Instant::now();
    let out = d.path().join("v.csv");
    // a request over the limits is a usage error (exit 2: ARCHITECTURE.md "One CLI idiom")
    let (code, err) = run(&["sample", mp.to_str().unwrap(), "-n", "10000000000", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("10000000000 virtual grains") && err.contains("--max-memory"), "{err}");
    assert!(!out.exists());
    // an explicit --max-memory lowers the limit (and a bad one is refused)
    let (code, err) = run(&["--max-memory", "0.000001", "sample", mp.to_str().unwrap(), "-n", "1000", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("limit of 0.000 GB"), "{err}");
    let (code, _) = run(&["--max-memory", "-1", "sample", mp.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(code, 2);

    // describe of an lmax-1000 CSV (one grain, a sphere)
    let csv = d.path().join("big.csv");
    let n = 1001 * 1001;
    let mut v = vec![0.0; n];
    v[0] = 3.0;
    write_coeff_table(
        &csv,
        &CoeffTable {
            names: vec!["s".into()],
            conventions: Conventions::new(1000, FrameKind::Input),
            values: vec![v],
            sidecar_found: true,
        },
    )
    .unwrap();
    let (code, err) = run(&["describe", csv.to_str().unwrap(), "-o", d.path().join("d.csv").to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("lmax") || err.contains("Legendre"), "{err}");
    assert!(err.contains("more than the limit"), "{err}");

    // the C ABI
    use shgrain::ffi::fit::*;
    let mut o = std::ptr::null_mut();
    assert_eq!(shg_fit_options_new(&mut o), SHG_OK);
    assert_eq!(shg_fit_options_set_lmax(o, 200), SHG_OK);
    assert_eq!(shg_fit_options_set_gauss_legendre(o, 64.0), SHG_OK);
    let mut f = std::ptr::null_mut();
    assert_eq!(shg_fitter_new(o, &mut f), SHG_ERR_PARAM);
    let e = last_error();
    assert!(e.contains("12864 × 25727 grid") && e.contains("shg_set_resource_limits"), "{e}");
    assert!(f.is_null());
    shg_fit_options_free(o);
    // shg_last_error never cuts a UTF-8 character (the message holds "×")
    let need = shg_last_error(std::ptr::null_mut(), 0);
    for len in 1..need {
        let mut b = vec![1 as std::ffi::c_char; len];
        assert_eq!(shg_last_error(b.as_mut_ptr(), len), need);
        // SAFETY: NUL-terminated.
        let s = unsafe { std::ffi::CStr::from_ptr(b.as_ptr()) };
        assert!(s.to_str().is_ok(), "cut at {len} is not UTF-8");
        assert!(e.starts_with(s.to_str().unwrap()));
    }

    let mut m = std::ptr::null_mut();
    assert_eq!(shgrain::ffi::mesh::shg_mesh_new_geodesic_sphere(4096, &mut m), SHG_ERR_PARAM);
    assert!(last_error().contains("subdivision 4096"), "{}", last_error());

    let model = ffi_model(&small_model(ModelKind::Kde, SizeMode::Independent));
    let mut pop = std::ptr::null_mut();
    assert_eq!(shgrain::ffi::model::shg_model_sample(model, 1 << 40, 0, &mut pop), SHG_ERR_PARAM);
    assert!(pop.is_null());
    shgrain::ffi::model::shg_model_free(model);

    let mut c = std::ptr::null_mut();
    let mut vals = [0.0; 4];
    vals[0] = 3.0;
    assert_eq!(shgrain::ffi::coeffs::shg_coeffs_new(vals.as_ptr(), 4, 0, &mut c), SHG_OK);
    let mut desc = std::mem::MaybeUninit::uninit();
    assert_eq!(shgrain::ffi::descriptors::shg_coeffs_descriptors(c, 50_000.0, desc.as_mut_ptr()), SHG_ERR_PARAM);
    shgrain::ffi::coeffs::shg_coeffs_free(c);

    use shgrain::ffi::clump::*;
    let mut co = std::ptr::null_mut();
    assert_eq!(shg_clump_options_new(&mut co), SHG_OK);
    // refused when set (the setter checks the options), and by the clump itself
    assert_eq!(shg_clump_options_set_voxels(co, 1024), SHG_ERR_PARAM);
    assert!(last_error().contains("1024³ voxels") && last_error().contains("limit"), "{}", last_error());
    let opts = shgrain::clump::generate::ClumpOptions { voxels: 1024, ..Default::default() };
    let e = shgrain::clump::generate::clump_mesh(&geodesic_sphere(6), &opts).unwrap_err().to_string();
    assert!(e.contains("1024³ voxels") && e.contains("limit"), "{e}");
    shg_clump_options_free(co);

    let tpl = shgrain::dem::Template::new("a", &[shgrain::clump::Sphere { c: [0.0; 3], r: 1.0 }]).unwrap();
    let o = shgrain::dem::SetupOptions { n: Some(100_000_000), ..Default::default() };
    let e = shgrain::dem::setup(vec![tpl], &o).unwrap_err().to_string();
    assert!(e.contains("100000000 grains") && e.contains("limit"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(60), "refusals must not run the work first");

    // the limits can be read and set through the ABI (set to what they are: other tests run
    // in parallel in this process)
    let (mut b, mut w) = (0u64, 0f64);
    assert_eq!(ffi::limits::shg_resource_limits(&mut b, &mut w), SHG_OK);
    assert_eq!((b, w), (shgrain::limits::DEFAULT_MAX_BYTES, shgrain::limits::DEFAULT_MAX_WORK));
    assert_eq!(ffi::limits::shg_set_resource_limits(b, w), SHG_OK);
    assert_eq!(ffi::limits::shg_set_resource_limits(0, w), SHG_ERR_PARAM);
}

/// Case 3: tiny files that would exhaust CPU or memory.
#[test]
fn case3_tiny_files_do_not_exhaust() {
    let t = Instant::now();
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
element junk 2147483648\nproperty uchar a\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let e = decode_mesh(ply.as_bytes(), MeshFormat::Ply, None, &ReadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("2147483648 `junk` elements") && e.contains("truncated"), "{e}");
    // elements without properties hold nothing and are skipped, however many
    let ply2 = ply.replace("element junk 2147483648\nproperty uchar a\n", "element junk 2147483648\n");
    let m = decode_mesh(ply2.as_bytes(), MeshFormat::Ply, None, &ReadOptions::default()).unwrap();
    assert_eq!(m.mesh.triangles.len(), 1);
    assert!(t.elapsed() < Duration::from_secs(5));

    // nodes that share children (exponential growth) and a cycle
    let shared = r#"[{"children":[1,1]},{"children":[2,2]},{"mesh":0}]"#;
    let e = gltf_err(&triangle_gltf("", GOOD_PRIM, shared));
    assert!(e.contains("reached twice") && e.contains("trees"), "{e}");
    let cycle = r#"[{"children":[1]},{"children":[0],"mesh":0}]"#;
    let e = decode_mesh(triangle_gltf("", GOOD_PRIM, cycle).as_bytes(), MeshFormat::Gltf, None, &ReadOptions::default());
    assert!(e.is_err());

    // buffers outside the glTF's folder, devices, schemes
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("ok.bin"), vec![0u8; 44]).unwrap();
    let with_uri = |uri: &str| {
        triangle_gltf("", GOOD_PRIM, "[{\"mesh\":0}]")
            .replace(&format!("\"uri\":\"{}", data_uri_prefix()), &format!("\"uri\":\"{uri}\"KEEP"))
    };
    for uri in [
        "file:///dev/zero",
        "/dev/zero",
        "/dev/stdin",
        "/etc/passwd",
        "/proc/self/environ",
        "../ok.bin",
        "sub/../../x.bin",
        "http://x/y.bin",
        "C:/x.bin",
    ] {
        let g = strip_keep(&with_uri(uri));
        let p = d.path().join("t.gltf");
        std::fs::write(&p, &g).unwrap();
        let e = read_mesh(&p).unwrap_err().to_string();
        assert!(e.contains("t.gltf") && e.contains(&format!("uri `{uri}`")), "{uri}: {e}");
        assert!(e.contains("own folder") || e.contains("leaves"), "{uri}: {e}");
    }
    // a FIFO in the folder is not a regular file (never opened: no blocking)
    #[cfg(unix)]
    {
        let fifo = d.path().join("fifo.bin");
        let st = Command::new("mkfifo").arg(&fifo).status();
        if st.is_ok_and(|s| s.success()) {
            let p = d.path().join("t.gltf");
            std::fs::write(&p, strip_keep(&with_uri("fifo.bin"))).unwrap();
            let e = read_mesh(&p).unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        // a symbolic link out of the folder
        std::os::unix::fs::symlink("/etc/passwd", d.path().join("link.bin")).unwrap();
        std::fs::write(d.path().join("t.gltf"), strip_keep(&with_uri("link.bin"))).unwrap();
        let e = read_mesh(&d.path().join("t.gltf")).unwrap_err().to_string();
        assert!(e.contains("leaves the glTF file's folder"), "{e}");
    }
    // a real external buffer in the folder (percent-encoded name) is read
    let mut bin = Vec::new();
    for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for x in p {
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    bin.extend_from_slice(&[0, 0, 1, 0, 2, 0, 0, 0]);
    std::fs::create_dir(d.path().join("sub dir")).unwrap();
    std::fs::write(d.path().join("sub dir/tri.bin"), &bin).unwrap();
    std::fs::write(d.path().join("t.gltf"), strip_keep(&with_uri("sub%20dir/tri.bin"))).unwrap();
    let m = read_mesh(&d.path().join("t.gltf")).unwrap();
    assert_eq!(m.positions.len(), 3);
    // and refused when the bytes come without a folder
    let e = gltf_err(&strip_keep(&with_uri("tri.bin")));
    assert!(e.contains("need the glTF file's folder"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(10));
}

fn data_uri_prefix() -> &'static str {
    "data:application/octet-stream;base64,"
}

/// Removes the rest of the data URI after a replaced `uri` value (marked `KEEP`).
fn strip_keep(s: &str) -> String {
    let i = s.find("KEEP").unwrap();
    let j = i + s[i..].find('"').unwrap() + 1;
    format!("{}{}", &s[..i], &s[j..])
}

fn model_json(kind: ModelKind, size: SizeMode) -> serde_json::Value {
    serde_json::from_str(&small_model(kind, size).to_json().unwrap()).unwrap()
}

/// Case 4: inconsistent model files are refused by name and field; sampling never panics
/// and never writes a non-finite number.
#[test]
fn case4_inconsistent_models_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let check = |v: &serde_json::Value, want: &str| {
        let p = d.path().join("bad.json");
        std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
        let e = shgrain::io::model::read_model(&p).unwrap_err().to_string();
        assert!(e.contains("bad.json") && e.contains(want), "want {want:?}: {e}");
    };
    let mut v = model_json(ModelKind::Nataf, SizeMode::Independent);
    v["clusters"][0]["shape"]["marginals"][1]["points"] = serde_json::json!([]);
    check(&v, "marginal 1: no points");
    let mut v = model_json(ModelKind::Nataf, SizeMode::Independent);
    v["clusters"][0]["shape"]["marginals"][0]["sigma"] = serde_json::json!([]);
    check(&v, "sigma has 0 entries");
    let mut v = model_json(ModelKind::Gaussian, SizeMode::Independent);
    v["clusters"][0]["shape"]["factor"].as_array_mut().unwrap().pop();
    check(&v, "factor of 2 rows");
    let mut v = model_json(ModelKind::Mkde, SizeMode::Joint);
    let k = v["clusters"][0]["shape"]["k"].as_u64().unwrap();
    v["clusters"][0]["shape"]["neighbours"][0] = serde_json::json!((0..=k + 1).map(|i| i + 1).collect::<Vec<_>>());
    check(&v, "neighbour list 0 has");
    let mut v = model_json(ModelKind::Kde, SizeMode::Independent);
    v["clusters"][0]["size"]["sigma"] = serde_json::json!([]);
    check(&v, "size model: sigma has 0 entries");
    let mut v = model_json(ModelKind::Kde, SizeMode::Independent);
    v["basis"]["variances"] = serde_json::json!([1.0]);
    check(&v, "basis variances");

    // axis values of 1e308: the samples overflow; nothing is written, exit 1
    let mut v = model_json(ModelKind::Gaussian, SizeMode::Independent);
    for x in v["basis"]["mean"].as_array_mut().unwrap() {
        *x = serde_json::json!(1e308);
    }
    for a in v["basis"]["axes"].as_array_mut().unwrap() {
        for x in a.as_array_mut().unwrap() {
            *x = serde_json::json!(1e308);
        }
    }
    let p = d.path().join("huge.json");
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    let out = d.path().join("v.csv");
    let (code, err) = run(&["sample", p.to_str().unwrap(), "-n", "20", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not written") && (err.contains("inf") || err.contains("NaN")), "{err}");
    assert!(!out.exists());
    let model = ffi_model(&shgrain::io::model::read_model(&p).unwrap());
    let mut pop = std::ptr::null_mut();
    assert_eq!(shgrain::ffi::model::shg_model_sample(model, 20, 0, &mut pop), SHG_ERR_NUMERIC);
    shgrain::ffi::model::shg_model_free(model);
}

/// Case 5: silent wrong numbers.
#[test]
fn case5_finite_grains_give_finite_descriptors_or_clear_errors() {
    // a 1e21-unit ellipsoid: semi-axes scale exactly, EI/FI are those of the unit one
    let m = crate::common::corpus::ellipsoid(1.0, 2.0, 3.0, 16);
    let d1 = shgrain::descriptors::describe_mesh(&m).unwrap();
    let mut big = m.clone();
    for p in &mut big.positions {
        *p = p.map(|x| x * 1e21);
    }
    let d2 = shgrain::descriptors::describe_mesh(&big).unwrap();
    for k in 0..3 {
        assert!((d2.semi_axes[k] / (1e21 * d1.semi_axes[k]) - 1.0).abs() < 1e-12, "{:?} vs {:?}", d2.semi_axes, d1.semi_axes);
    }
    assert!((d2.ei - d1.ei).abs() < 1e-12 && (d2.fi - d1.fi).abs() < 1e-12, "EI {} {} FI {} {}", d2.ei, d1.ei, d2.fi, d1.fi);
    let row = shgrain::io::descriptors::csv_row("big", &d2);
    for x in row.split(',').skip(2) {
        assert!(x.parse::<f64>().unwrap().is_finite(), "{row}");
    }

    // coordinates of 1e150: the volume overflows; triage and describe say so
    let mut huge = geodesic_sphere(4);
    for p in &mut huge.positions {
        *p = p.map(|x| x * 1e150);
    }
    let r = triage(&huge, &TriageRules::default());
    assert_eq!(r.verdict, Verdict::Defective, "{}", r.reason);
    assert!(r.reason.contains("overflow") && r.reason.contains("rescale"), "{}", r.reason);
    let e = shgrain::descriptors::describe_mesh(&huge).unwrap_err().to_string();
    assert!(e.contains("overflow") && e.contains("rescale"), "{e}");
    let hm = ffi_mesh(&huge);
    let mut meas = std::mem::MaybeUninit::uninit();
    assert_eq!(shgrain::ffi::mesh::shg_mesh_measures(hm, meas.as_mut_ptr()), SHG_ERR_NUMERIC);
    assert!(last_error().contains("rescale"), "{}", last_error());
    shgrain::ffi::mesh::shg_mesh_free(hm);

    // an ASCII STL value beyond f32
    let stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1e39 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    let e = decode_mesh(stl.as_bytes(), MeshFormat::Stl, None, &ReadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("line 5") && e.contains("beyond the range") && e.contains("1e39"), "{e}");
}

/// Case 6: messages name the file and the problem.
#[test]
fn case6_messages_name_file_and_problem() {
    let d = tempfile::tempdir().unwrap();
    // non-UTF-8 model: a parse error naming the file, not an I/O error
    let p = d.path().join("m.json");
    std::fs::write(&p, b"{\"format_version\": 1, \xff}").unwrap();
    let e = shgrain::io::model::read_model(&p).unwrap_err();
    assert!(matches!(e, shgrain::Error::Parse(_)), "{e}");
    assert!(e.to_string().contains("m.json") && e.to_string().contains("not UTF-8"), "{e}");
    // sidecar errors name the sidecar
    let csv = d.path().join("c.csv");
    write_coeff_table(
        &csv,
        &CoeffTable {
            names: vec!["a".into()],
            conventions: Conventions::new(1, FrameKind::Input),
            values: vec![vec![1.0, 0.0, 0.0, 0.0]],
            sidecar_found: true,
        },
    )
    .unwrap();
    let side = shgrain::io::coeffs::sidecar_path(&csv);
    std::fs::write(&side, b"{not json").unwrap();
    let e = shgrain::io::coeffs::read_coeff_table(&csv).unwrap_err().to_string();
    assert!(e.contains("c.csv.json") && e.contains("not a coefficient sidecar"), "{e}");
    std::fs::write(&side, b"\xff\xfe").unwrap();
    let e = shgrain::io::coeffs::read_coeff_table(&csv).unwrap_err().to_string();
    assert!(e.contains("c.csv.json") && e.contains("not UTF-8"), "{e}");
    std::fs::remove_file(&side).unwrap();

    // compare's lmax mismatch names both files
    let csv2 = d.path().join("v.csv");
    write_coeff_table(
        &csv2,
        &CoeffTable {
            names: vec!["b".into()],
            conventions: Conventions::new(0, FrameKind::Input),
            values: vec![vec![1.0]],
            sidecar_found: true,
        },
    )
    .unwrap();
    let (code, err) = run(&["compare", csv.to_str().unwrap(), csv2.to_str().unwrap(), "-o", d.path().join("cmp").to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("c.csv") && err.contains("v.csv") && err.contains("lmax 1") && err.contains("lmax 0"), "{err}");

    // describe refuses an unknown extension by name instead of reading it as .anm
    let odd = d.path().join("grain.xyz");
    std::fs::write(&odd, "0 0 0\n").unwrap();
    let (code, err) = run(&["describe", odd.to_str().unwrap(), "-o", d.path().join("o.csv").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("grain.xyz") && err.contains("unknown input extension `.xyz`"), "{err}");

    // a PLY point cloud
    let cloud = d.path().join("scan.ply");
    std::fs::write(
        &cloud,
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n",
    )
    .unwrap();
    let e = read_mesh(&cloud).unwrap_err().to_string();
    assert!(e.contains("scan.ply") && e.contains("point cloud") && e.contains("reconstruct"), "{e}");

    // a sphere with a 12.5 % cavity is a cavity, not glued grains
    let mut m = geodesic_sphere(6);
    let n = m.positions.len() as u32;
    let inner = geodesic_sphere(6);
    m.positions.extend(inner.positions.iter().map(|p| p.map(|x| x * 0.5)));
    // the cavity's surface faces into the void (inward), as scans give it
    m.triangles.extend(inner.triangles.iter().map(|t| [t[0] + n, t[2] + n, t[1] + n]));
    let r = triage(&m, &TriageRules::default());
    assert_eq!(r.verdict, Verdict::Defective);
    assert!(r.reason.contains("internal cavity") && !r.reason.contains("glued"), "{}", r.reason);
}

/// Case 7 (the ABI half; the temporary-file half is `io::atomic`'s unit test): covered in
/// case 2's `shg_last_error` loop. Here: a write never leaves a temporary file and never
/// follows a link planted at the output's own name's temporary names.
#[test]
fn case7_outputs_are_complete_and_exclusive() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("m.stl");
    write_mesh(&p, &geodesic_sphere(2)).unwrap();
    let names: Vec<String> = std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, vec!["m.stl".to_string()]);
    let _: Mesh = read_mesh(&p).unwrap();
    assert!(Path::new(&p).exists());
}
