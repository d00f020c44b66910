//! Mesh input/output and triage: round trips of every format, bad input, the shared stones,
//! and the `triage` command on a batch with bad files.

mod hardening;
mod regressions;

use crate::common::corpus::{all_meshes, f32_grain, open_sphere, two_spheres, Property};
use crate::common::{shared_data, shgrain_bin};
use shgrain::io::mesh::{decode_mesh, MeshFormat};
use shgrain::io::mesh::{read_mesh, read_mesh_with, write_mesh, ReadOptions};
use shgrain::mesh::mass::mass_properties;
use shgrain::mesh::sphere::geodesic_sphere;
use shgrain::mesh::topology::EdgeTable;
use shgrain::mesh::triage::{outer_shell, triage, PartKind, TriageRules, Verdict};
use shgrain::mesh::weld::weld_exact;
use shgrain::Mesh;
use std::path::Path;

fn bin_stl(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut h = [b' '; 80];
    h[..header.len()].copy_from_slice(header);
    let mut b = h.to_vec();
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for p in t {
            for x in p {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

fn soup(m: &Mesh) -> Vec<[[f32; 3]; 3]> {
    (0..m.triangles.len()).map(|f| m.corners(f).map(|p| p.map(|x| x as f32))).collect()
}

#[test]
fn every_format_round_trips_exactly() {
    let d = tempfile::tempdir().unwrap();
    let m = f32_grain();
    for ext in ["stl", "obj", "ply", "glb"] {
        let p = d.path().join(format!("grain.{ext}"));
        write_mesh(&p, &m).unwrap();
        let back = read_mesh(&p).unwrap();
        assert!(back == m, "{ext}: write then read must give the same mesh");
    }
    // PLY and OBJ text keep full f64 precision on output; PLY also on input
    let mut g = geodesic_sphere(3);
    g.positions[0][0] += 1e-13;
    let p = d.path().join("f64.ply");
    write_mesh(&p, &g).unwrap();
    assert!(read_mesh(&p).unwrap() == g, "PLY (double) is exact for f64 meshes");
    // unknown extension, on write and on read
    let e = write_mesh(&d.path().join("x.xyz"), &m).unwrap_err().to_string();
    assert!(e.contains("x.xyz") && e.contains("unknown mesh file extension `.xyz`"), "{e}");
    std::fs::write(d.path().join("y.dat"), b"whatever").unwrap();
    let e = read_mesh(&d.path().join("y.dat")).unwrap_err().to_string();
    assert!(e.contains("y.dat") && e.contains("unknown mesh file extension"), "{e}");
    let e = write_mesh(&d.path().join("z.gltf"), &m).unwrap_err().to_string();
    assert!(e.contains("write .glb instead"), "{e}");
}

/// The whole corpus (`common::corpus`) through every writable format and back, bit for bit,
/// and through triage, whose verdict and reason must name each fixture's property.
#[test]
fn every_corpus_mesh_round_trips_every_format_and_triages() {
    let d = tempfile::tempdir().unwrap();
    let formats: Vec<MeshFormat> = MeshFormat::ALL.into_iter().filter(|&f| f != MeshFormat::Gltf).collect();
    assert_eq!(formats.len(), 4, "every format but .gltf (refused on output) is written");
    for fx in all_meshes() {
        for f in &formats {
            let p = d.path().join(format!("{}.{}", fx.name, f.extension()));
            write_mesh(&p, &fx.mesh).unwrap();
            assert!(read_mesh(&p).unwrap() == fx.mesh, "{}: write then read {p:?} must give the same mesh", fx.name);
        }
        let r = triage(&fx.mesh, &TriageRules::default());
        let (verdict, reason) = match fx.property {
            Property::ClosedGenus0 => (Verdict::Usable, "clean closed outward shell"),
            Property::InsideOut => (Verdict::Usable, "inside-out shell turned outward"),
            Property::Open => (Verdict::Defective, "outer shell is open: 3 boundary edges"),
            Property::MultiBody => (Verdict::Defective, "several large bodies: 1 set-aside body"),
        };
        assert_eq!(r.verdict, verdict, "{}: {}", fx.name, r.reason);
        assert!(r.reason.contains(reason), "{}: {:?} should say {reason:?}", fx.name, r.reason);
    }
}

#[test]
fn binary_stl_with_ascii_looking_headers_and_ascii_stl() {
    let d = tempfile::tempdir().unwrap();
    let m = f32_grain();
    let s = soup(&m);
    for (i, h) in
        [&b"solid shgrain (binary, despite the header)"[..], b"COLOR=\x7f\x7f\x7f MATERIAL=\x7f\x7f\x7f", b"solid"].iter().enumerate()
    {
        let p = d.path().join(format!("h{i}.stl"));
        std::fs::write(&p, bin_stl(h, &s)).unwrap();
        let r = read_mesh_with(&p, &ReadOptions::default()).unwrap();
        assert!(r.binary_stl);
        assert!(r.mesh == m, "header {i}: not the same mesh");
    }
    // the same mesh as ASCII STL
    let mut text = String::from("solid test\n");
    for t in &s {
        text.push_str("  facet normal 0 0 0\n    outer loop\n");
        for p in t {
            text.push_str(&format!("      vertex {:e} {:e} {:e}\n", p[0], p[1], p[2]));
        }
        text.push_str("    endloop\n  endfacet\n");
    }
    text.push_str("endsolid test\n");
    let p = d.path().join("ascii.stl");
    std::fs::write(&p, &text).unwrap();
    let r = read_mesh_with(&p, &ReadOptions::default()).unwrap();
    assert!(!r.binary_stl);
    assert!(r.mesh == m, "ASCII STL: not the same mesh");
}

#[test]
fn ply_both_endiannesses_and_ascii_read_the_same_mesh() {
    let m = f32_grain();
    let mut variants = Vec::new();
    for (name, fmt) in [("ascii", 0), ("binary_little_endian", 1), ("binary_big_endian", 2)] {
        let mut b = format!(
            "ply\nformat {name} 1.0\ncomment made by the test\nelement vertex {}\nproperty float x\nproperty float y\n\
             property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            m.positions.len(),
            m.triangles.len()
        )
        .into_bytes();
        for p in &m.positions {
            for &x in p {
                let x = x as f32;
                match fmt {
                    0 => b.extend_from_slice(format!("{x:e} ").as_bytes()),
                    1 => b.extend_from_slice(&x.to_le_bytes()),
                    _ => b.extend_from_slice(&x.to_be_bytes()),
                }
            }
            if fmt == 0 {
                b.push(b'\n');
            }
        }
        for t in &m.triangles {
            match fmt {
                0 => b.extend_from_slice(format!("3 {} {} {}\n", t[0], t[1], t[2]).as_bytes()),
                1 => {
                    b.push(3);
                    t.iter().for_each(|&i| b.extend_from_slice(&(i as i32).to_le_bytes()));
                }
                _ => {
                    b.push(3);
                    t.iter().for_each(|&i| b.extend_from_slice(&(i as i32).to_be_bytes()));
                }
            }
        }
        let r = decode_mesh(&b, MeshFormat::Ply, None, &ReadOptions::default()).unwrap();
        assert!(r.mesh == m, "{name}: not the same mesh");
        variants.push(b);
    }
    // never a panic on a truncated file of any flavour: an error naming the problem
    // (an ASCII file cut inside its last number can still be a valid file, so its cuts
    // remove more than the last line)
    for (i, b) in variants.iter().enumerate() {
        let last = if i == 0 { 20 } else { 1 };
        for cut in [0, 10, 100, b.len() / 3, b.len() / 2, b.len() - last] {
            let e = decode_mesh(&b[..cut], MeshFormat::Ply, None, &ReadOptions::default());
            assert!(e.is_err(), "cut at {cut}");
        }
    }
}

#[test]
fn welding_is_exact_on_a_soup() {
    let m = f32_grain();
    let s = soup(&m);
    let w = weld_exact(&s);
    assert!(w == m, "every corner finds its vertex, nothing merged that differs");
    let t = EdgeTable::new(&w, |_| true);
    assert_eq!((t.n_boundary(), t.n_non_manifold()), (0, 0));
    // nudge one corner by one ulp: it becomes its own vertex and opens the mesh
    let mut s2 = s.clone();
    s2[0][0][0] = f32::from_bits(s2[0][0][0].to_bits() + 1);
    let w2 = weld_exact(&s2);
    assert_eq!(w2.positions.len(), m.positions.len() + 1);
    // the moved corner's two sides and the two sides its neighbours still have at the old vertex
    assert_eq!(EdgeTable::new(&w2, |_| true).n_boundary(), 4);
}

/// Every bad input gets its own clear error naming the file and the place; nothing panics.
#[test]
fn bad_inputs_give_clear_errors() {
    let d = tempfile::tempdir().unwrap();
    let m = f32_grain();
    let good = bin_stl(b"shgrain", &soup(&m));
    let mut nan = soup(&m);
    nan[4][1][2] = f32::NAN;
    let ascii_ok = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    let quad_ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
                    element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    let mut wrong_count = good.clone();
    wrong_count[80..84].copy_from_slice(&((m.triangles.len() as u32) - 3).to_le_bytes());
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        ("truncated.stl", good[..good.len() - 20].to_vec(), vec!["truncated binary STL", "ends inside triangle"]),
        ("short.stl", good[..50].to_vec(), vec!["truncated binary STL: 50 bytes"]),
        ("count.stl", wrong_count, vec!["face count disagrees with the file size"]),
        ("garbage.stl", ascii_ok.replace("outer loop", "outer lop").into_bytes(), vec!["line 3", "expected `loop`, found `lop`"]),
        ("garbage2.stl", b"solid x\nthis is not an STL file\n".to_vec(), vec!["line 2", "expected `facet` or `endsolid`"]),
        ("nan.stl", bin_stl(b"", &nan), vec!["vertex 13 (triangle 4, corner 1)", "non-finite"]),
        ("inf.stl", ascii_ok.replace("vertex 1 0 0", "vertex 1 inf 0").into_bytes(), vec!["line 5", "vertex 1", "non-finite"]),
        ("empty.stl", vec![], vec!["empty file"]),
        ("empty.ply", vec![], vec!["empty file"]),
        ("empty.obj", vec![], vec!["empty file"]),
        ("empty.glb", vec![], vec!["empty file"]),
        ("quad.ply", quad_ply.as_bytes().to_vec(), vec!["face 0", "polygon with 4 corners", "triangulate"]),
        ("nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n".to_vec(), vec!["vertex 2", "non-finite"]),
        ("nan.ply", quad_ply.replace("1 1 0", "1 1 nan").into_bytes(), vec!["vertex 2", "non-finite"]),
        ("junk.glb", b"glTF\x02\0\0\0junk".to_vec(), vec!["glTF"]),
        ("noply.ply", b"plx\n".to_vec(), vec!["does not start with `ply`"]),
    ];
    for (name, bytes, wants) in &cases {
        let p = d.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = read_mesh(&p).expect_err(name).to_string();
        assert!(e.contains(name), "{name}: error does not name the file: {e}");
        for w in wants {
            assert!(e.contains(w), "{name}: expected `{w}` in: {e}");
        }
    }
    // polygons are read when fan triangulation is asked for, and counted
    let r = read_mesh_with(&d.path().join("quad.ply"), &ReadOptions { triangulate_polygons: true }).unwrap();
    assert_eq!((r.fan_triangulated, r.mesh.triangles.len()), (1, 2));
    // a missing file
    let e = read_mesh(&d.path().join("absent.stl")).unwrap_err().to_string();
    assert!(e.contains("absent.stl"), "{e}");
    // no panic on any truncation of any format
    for ext in ["stl", "obj", "ply", "glb"] {
        let p = d.path().join(format!("full.{ext}"));
        write_mesh(&p, &m).unwrap();
        let b = std::fs::read(&p).unwrap();
        let fmt = MeshFormat::from_path(&p).unwrap();
        for cut in (0..b.len()).step_by(b.len() / 37 + 1) {
            let _ = decode_mesh(&b[..cut], fmt, None, &ReadOptions::default());
        }
    }
}

#[test]
fn open_meshes_and_two_bodies_are_defective_with_reasons() {
    let rules = TriageRules::default();
    let open = open_sphere(4, 2);
    let r = triage(&open, &rules);
    assert_eq!(r.verdict, Verdict::Defective);
    assert!(r.reason.contains("open") && r.reason.contains("boundary edges"), "{}", r.reason);
    let e = outer_shell(&open, &rules).unwrap_err().to_string();
    assert!(e.contains("hole"), "{e}");
    let two = two_spheres(4, 1.0);
    let r = triage(&two, &rules);
    assert_eq!(r.verdict, Verdict::Defective);
    assert_eq!(r.components, 2);
    assert_eq!(r.count(PartKind::LooseFragment), 1);
    assert!(r.reason.contains("several large bodies"), "{}", r.reason);
}

#[test]
fn triage_command_keeps_going_past_bad_files() {
    let d = tempfile::tempdir().unwrap();
    let m = f32_grain();
    let mut inside_out = m.clone();
    inside_out.flip();
    let mut open = m.clone();
    open.triangles.pop();
    let files = [("good.stl", Some(m.clone())), ("inverted.ply", Some(inside_out)), ("open.obj", Some(open)), ("good.glb", Some(m))];
    let mut args: Vec<String> = vec!["triage".into()];
    for (n, mesh) in &files {
        let p = d.path().join(n);
        write_mesh(&p, mesh.as_ref().unwrap()).unwrap();
        args.push(p.display().to_string());
    }
    let bad = d.path().join("bad.stl");
    std::fs::write(&bad, b"solid x\nnonsense\n").unwrap();
    let empty = d.path().join("empty.ply");
    std::fs::write(&empty, b"").unwrap();
    args.insert(2, bad.display().to_string());
    args.push(empty.display().to_string());
    let csv = d.path().join("triage.csv");
    args.push("-o".into());
    args.push(csv.display().to_string());
    let out = std::process::Command::new(shgrain_bin()).args(&args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "exit 1 when files failed; stdout {stdout} stderr {stderr}");
    assert!(stderr.contains("2 of 6 inputs failed"), "{stderr}");
    assert!(stderr.contains("bad.stl") && stderr.contains("line 2"), "{stderr}");
    assert!(stderr.contains("empty.ply") && stderr.contains("empty file"), "{stderr}");
    assert!(stdout.contains("| usable    |      3 |") && stdout.contains("| defective |      1 |"), "{stdout}");
    assert!(stdout.contains("| total     |      6 |"), "{stdout}");
    let mut rd = csv::Reader::from_path(&csv).unwrap();
    let h = rd.headers().unwrap().clone();
    assert_eq!(h.iter().collect::<Vec<_>>(), shgrain::cli::triage::HEADER.to_vec());
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 4, "one row per readable mesh, in input order");
    let col = |r: &csv::StringRecord, c: &str| r[h.iter().position(|x| x == c).unwrap()].to_string();
    assert!(col(&rows[0], "name").ends_with("good.stl"));
    assert_eq!(col(&rows[0], "verdict"), "usable");
    assert_eq!(col(&rows[1], "outward"), "false");
    assert_eq!(col(&rows[1], "verdict"), "usable");
    assert!(col(&rows[1], "reason").contains("turned outward"));
    assert_eq!(col(&rows[2], "verdict"), "defective");
    assert_eq!(col(&rows[2], "boundary_edges"), "3");
    assert!(col(&rows[2], "reason").contains("hole"));
}

#[test]
fn triage_command_on_the_stones() {
    let Some(dir) = shared_data("stones") else { return };
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("stones.csv");
    let files: Vec<String> = (1..=5).map(|k| dir.join(format!("stone-{k}.stl")).display().to_string()).collect();
    let out = std::process::Command::new(shgrain_bin()).arg("triage").args(&files).arg("-o").arg(&csv).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout} {}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("| usable    |      5 |"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 6);
    // stone 1 row: inside-out, 14 extra bodies (cavities + fragments), 1 degenerate piece
    let mut rd = csv::Reader::from_path(&csv).unwrap();
    let h = rd.headers().unwrap().clone();
    let r1 = rd.records().next().unwrap().unwrap();
    let col = |c: &str| r1[h.iter().position(|x| x == c).unwrap()].to_string();
    assert_eq!(col("outward"), "false");
    let bodies: usize = col("cavities").parse::<usize>().unwrap() + col("loose_fragments").parse::<usize>().unwrap();
    assert_eq!(bodies, 14);
    assert_eq!(col("degenerate_pieces"), "1");
    assert_eq!(col("non_manifold_edges"), "2");
}

/// Expected triage of each shared stone (from `../shared/data/README.md`): inside-out,
/// extra bodies (cavities + fragments), suspended degenerate 2-triangle pieces, whether it
/// has degenerate faces and non-manifold edges.
const STONES: [(usize, bool, usize, usize, bool); 5] =
    [(1, true, 14, 1, true), (2, false, 3, 0, false), (3, true, 3, 0, false), (4, false, 0, 2, true), (5, false, 0, 2, true)];

#[test]
fn stones_triage_matches_their_known_defects() {
    let Some(dir) = shared_data("stones") else { return };
    let rules = TriageRules::default();
    for (k, inside_out, extra, pieces, degenerate) in STONES {
        let path = dir.join(format!("stone-{k}.stl"));
        let r = read_mesh_with(&path, &ReadOptions::default()).unwrap();
        assert!(r.binary_stl, "stone {k}: the COLOR= header must not make it ASCII");
        let m = r.mesh;
        let rep = triage(&m, &rules);
        let ctx = format!("stone {k}: {rep:?}").chars().take(600).collect::<String>();
        assert_eq!(rep.verdict, Verdict::Usable, "{ctx}");
        assert_eq!(!rep.outward, inside_out, "{ctx}");
        let bodies = rep.count(PartKind::Cavity) + rep.count(PartKind::LooseFragment);
        assert_eq!(bodies, extra, "stone {k} extra bodies: {}", rep.set_aside_summary());
        assert_eq!(rep.count(PartKind::SuspendedTriangles), 0, "stone {k}: {}", rep.set_aside_summary());
        let deg_pieces: Vec<_> = rep.set_aside.iter().filter(|p| p.kind == PartKind::DegenerateFaces).collect();
        assert_eq!(deg_pieces.len(), pieces, "stone {k}: {}", rep.set_aside_summary());
        assert!(deg_pieces.iter().all(|p| p.faces.len() == 2), "stone {k}: 2-triangle pieces");
        assert_eq!(rep.degenerate_faces > 0, degenerate, "{ctx}");
        assert_eq!(rep.degenerate_faces, 2 * pieces, "{ctx}");
        assert_eq!(rep.non_manifold_edges > 0, degenerate, "{ctx}");
        assert_eq!(rep.boundary_edges, 0, "{ctx}");
        assert_eq!(rep.components, 1 + extra, "{ctx}");
        // extras are small (README: 0.03-4% of the volume)
        for p in &rep.set_aside {
            assert!(p.volume.abs() < 0.05 * rep.shell_volume.abs(), "stone {k}: {p:?}");
        }
        // the outer shell: closed, manifold, consistent, outward, the largest body
        let (shell, _) = outer_shell(&m, &rules).unwrap();
        let t = EdgeTable::new(&shell, |_| true);
        assert_eq!((t.n_boundary(), t.n_non_manifold(), t.n_inconsistent()), (0, 0, 0), "stone {k} shell");
        let v = mass_properties(&shell).volume;
        assert!(v > 0.0, "stone {k}: shell volume {v}");
        assert!((v - rep.shell_volume.abs()).abs() <= 1e-12 * v, "stone {k}: {v} vs {}", rep.shell_volume);
        let set_aside_faces: usize = rep.set_aside.iter().map(|p| p.faces.len()).sum();
        assert_eq!(shell.triangles.len() + set_aside_faces, m.triangles.len(), "stone {k}: every face accounted for");
        eprintln!(
            "stone {k}: {} faces, shell {} faces, volume {:.6e} m³, set aside: {}",
            m.triangles.len(),
            shell.triangles.len(),
            v,
            rep.set_aside_summary()
        );
    }
}

/// The stones' counts and shell volumes against an independent numpy + scipy computation
/// (`tests/io/stones_reference.py`, run in the oracle venv): integers exactly, the shell
/// volume to 1e-12 relative (different summation origin and order).
#[test]
fn stones_agree_with_numpy_scipy_reference() {
    let Some(dir) = shared_data("stones") else { return };
    let venvs = std::env::var("SHGRAIN_VENVS").unwrap_or_else(|_| "/opt/shgrain-venvs".into());
    let py = Path::new(&venvs).join("oracle/bin/python");
    if !py.exists() {
        crate::common::skip(format_args!("{} is absent (.ci/install-oracle.sh makes it)", py.display()));
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/io/stones_reference.py");
    let out = std::process::Command::new(&py).arg(&script).arg(&dir).output().unwrap();
    assert!(out.status.success(), "reference script failed: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut n = 0;
    for line in text.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        let name = r["name"].as_str().unwrap();
        let m = read_mesh(&dir.join(name)).unwrap();
        let rep = triage(&m, &TriageRules::default());
        let int = |k: &str| r[k].as_u64().unwrap() as usize;
        assert_eq!(rep.vertices, int("vertices"), "{name}");
        assert_eq!(rep.faces, int("faces"), "{name}");
        assert_eq!(EdgeTable::new(&m, |_| true).edges.len(), int("edges"), "{name}");
        assert_eq!(rep.non_manifold_edges, int("non_manifold_edges"), "{name}");
        assert_eq!(rep.boundary_edges, int("boundary_edges"), "{name}");
        assert_eq!(rep.degenerate_faces, int("degenerate_faces"), "{name}");
        assert_eq!(rep.components, int("components"), "{name}");
        assert_eq!(rep.shell.len(), int("shell_faces"), "{name}");
        let v = r["shell_volume"].as_f64().unwrap();
        assert!((rep.shell_volume - v).abs() <= 1e-12 * v.abs(), "{name}: {} vs {v}", rep.shell_volume);
        n += 1;
    }
    assert_eq!(n, 5, "the reference covers the five stones");
}

/// A `.gltf` with an external buffer, `u16` indices and a reflecting node transform: the
/// positions are placed by the node and the triangles re-wound so the body stays outward.
#[test]
fn gltf_with_external_buffer_and_node_transform() {
    let d = tempfile::tempdir().unwrap();
    let pts: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let idx: [u16; 12] = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
    let mut bin = Vec::new();
    pts.iter().flatten().for_each(|x| bin.extend_from_slice(&x.to_le_bytes()));
    idx.iter().for_each(|i| bin.extend_from_slice(&i.to_le_bytes()));
    std::fs::write(d.path().join("tet.bin"), &bin).unwrap();
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"translation": [10.0, 0.0, 0.0], "children": [1]}, {"mesh": 0, "scale": [-2.0, 1.0, 1.0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": bin.len(), "uri": "tet.bin"}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 24}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}
        ]
    });
    let p = d.path().join("tet.gltf");
    std::fs::write(&p, serde_json::to_vec(&json).unwrap()).unwrap();
    let m = read_mesh(&p).unwrap();
    // x ↦ 10 − 2x; vertices numbered by first use of the re-wound triangles
    assert_eq!(m.positions, vec![[10.0, 0.0, 0.0], [8.0, 0.0, 0.0], [10.0, 1.0, 0.0], [10.0, 0.0, 1.0]]);
    let v = mass_properties(&m).volume;
    assert!((v - 2.0 / 6.0).abs() < 1e-15, "outward after the reflection, volume {v}");
    // a missing buffer file is an error naming the file
    std::fs::remove_file(d.path().join("tet.bin")).unwrap();
    let e = read_mesh(&p).unwrap_err().to_string();
    assert!(e.contains("tet.gltf") && e.contains("buffer 0 uri `tet.bin`") && e.contains("No such file"), "{e}");
}
