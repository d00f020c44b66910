//! glTF 2.0 (`.gltf` with its buffers, and binary `.glb`): input through the `gltf` crate,
//! GLB output written here.
//!
//! Input: every triangle primitive of every mesh reachable from the default scene (or from
//! every scene, or every mesh when there is no scene) is placed by its node's world transform
//! and concatenated. Primitives in other modes (points, lines, strips, fans) are refused with
//! their mesh and primitive number. Images are never decoded. Positions are `f32` (the glTF
//! rule for `POSITION`), transformed in `f64`.
//! Output: one mesh, one node, one primitive: `POSITION` (`f32` VEC3 with min/max) and `u32`
//! indices, in a GLB container (JSON chunk + BIN chunk, both 4-byte aligned).

use crate::error::{Error, Result};
use crate::Mesh;
use std::io::Write;
use std::path::Path;

/// Reads glTF/GLB from its bytes; `base` is the folder that relative buffer URIs of a
/// `.gltf` file are resolved against.
///
/// # Errors
/// [`Error::Parse`]: the `gltf` crate's error (bad JSON, bad GLB container, missing buffer),
/// a primitive that is not a triangle list, a primitive without positions, no triangles,
/// a NaN/infinite coordinate (naming mesh, primitive and vertex), an empty file.
pub fn read_gltf(bytes: &[u8], base: Option<&Path>) -> Result<Mesh> {
    if bytes.is_empty() {
        return Err(Error::Parse("empty file (0 bytes)".into()));
    }
    let g = gltf::Gltf::from_slice(bytes).map_err(|e| Error::Parse(format!("glTF: {e}")))?;
    let buffers = gltf::import_buffers(&g.document, base, g.blob.clone()).map_err(|e| Error::Parse(format!("glTF buffers: {e}")))?;
    let mut out = Mesh::default();
    const I: [[f64; 4]; 4] = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let scenes: Vec<gltf::Scene> = match g.document.default_scene() {
        Some(s) => vec![s],
        None => g.document.scenes().collect(),
    };
    if scenes.is_empty() {
        for m in g.document.meshes() {
            add_mesh(&m, &I, &buffers, &mut out)?;
        }
    } else {
        for s in scenes {
            for n in s.nodes() {
                visit(&n, &I, &buffers, &mut out, 0)?;
            }
        }
    }
    if out.triangles.is_empty() {
        return Err(Error::Parse("glTF: no triangles".into()));
    }
    Ok(out)
}

fn visit(n: &gltf::Node, parent: &[[f64; 4]; 4], bufs: &[gltf::buffer::Data], out: &mut Mesh, depth: usize) -> Result<()> {
    if depth > 256 {
        return Err(Error::Parse("glTF: node hierarchy deeper than 256 (a cycle?)".into()));
    }
    let local = n.transform().matrix(); // column-major: local[col][row]
    let mut world = [[0.0f64; 4]; 4];
    for c in 0..4 {
        for r in 0..4 {
            world[c][r] = (0..4).map(|k| parent[k][r] * local[c][k] as f64).sum();
        }
    }
    if let Some(m) = n.mesh() {
        add_mesh(&m, &world, bufs, out)?;
    }
    for ch in n.children() {
        visit(&ch, &world, bufs, out, depth + 1)?;
    }
    Ok(())
}

fn add_mesh(m: &gltf::Mesh, x: &[[f64; 4]; 4], bufs: &[gltf::buffer::Data], out: &mut Mesh) -> Result<()> {
    for p in m.primitives() {
        if p.mode() != gltf::mesh::Mode::Triangles {
            return Err(Error::Parse(format!(
                "glTF: mesh {} primitive {} has mode {:?}; only triangle lists are read",
                m.index(),
                p.index(),
                p.mode()
            )));
        }
        let rd = p.reader(|b| bufs.get(b.index()).map(|d| &d.0[..]));
        let pos: Vec<[f32; 3]> = rd
            .read_positions()
            .ok_or_else(|| Error::Parse(format!("glTF: mesh {} primitive {} has no POSITION", m.index(), p.index())))?
            .collect();
        let base = out.positions.len();
        for (i, q) in pos.iter().enumerate() {
            if !q.iter().all(|v| v.is_finite()) {
                return Err(Error::Parse(format!(
                    "glTF: mesh {} primitive {} vertex {i} has a non-finite coordinate {q:?}",
                    m.index(),
                    p.index()
                )));
            }
            let v = [q[0] as f64, q[1] as f64, q[2] as f64];
            let mut w = [0.0; 3];
            for r in 0..3 {
                w[r] = x[0][r] * v[0] + x[1][r] * v[1] + x[2][r] * v[2] + x[3][r];
            }
            out.positions.push(w);
        }
        let idx: Vec<u32> = match rd.read_indices() {
            Some(ix) => ix.into_u32().collect(),
            None => (0..pos.len() as u32).collect(),
        };
        if idx.len() % 3 != 0 {
            return Err(Error::Parse(format!(
                "glTF: mesh {} primitive {} has {} indices, not a multiple of 3",
                m.index(),
                p.index(),
                idx.len()
            )));
        }
        if let Some(&bad) = idx.iter().find(|&&i| i as usize >= pos.len()) {
            return Err(Error::Parse(format!(
                "glTF: mesh {} primitive {} index {bad} is past its {} vertices",
                m.index(),
                p.index(),
                pos.len()
            )));
        }
        // a reflecting node transform turns the triangles inside out: undo it
        let det = x[0][0] * (x[1][1] * x[2][2] - x[2][1] * x[1][2]) - x[1][0] * (x[0][1] * x[2][2] - x[2][1] * x[0][2])
            + x[2][0] * (x[0][1] * x[1][2] - x[1][1] * x[0][2]);
        for t in idx.chunks_exact(3) {
            let b = base as u32;
            if det < 0.0 {
                out.triangles.push([b + t[0], b + t[2], b + t[1]]);
            } else {
                out.triangles.push([b + t[0], b + t[1], b + t[2]]);
            }
        }
    }
    Ok(())
}

/// Writes a GLB file holding `mesh` (positions rounded to `f32`, as glTF requires).
///
/// # Errors
/// [`Error::Io`] from the writer; [`Error::Param`] for a mesh too large for a GLB (4 GiB).
pub fn write_glb(w: &mut dyn Write, mesh: &Mesh) -> Result<()> {
    let nv = mesh.positions.len();
    let ni = 3 * mesh.triangles.len();
    let mut bin = Vec::with_capacity(12 * nv + 4 * ni + 4);
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in &mesh.positions {
        for k in 0..3 {
            let x = p[k] as f32;
            lo[k] = lo[k].min(x);
            hi[k] = hi[k].max(x);
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    let pos_len = bin.len();
    for t in &mesh.triangles {
        for i in t {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let idx_len = bin.len() - pos_len;
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    if nv == 0 {
        lo = [0.0; 3];
        hi = [0.0; 3];
    }
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "shgrain"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len, "target": 34962},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": idx_len, "target": 34963}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": nv, "type": "VEC3",
             "min": [lo[0] as f64, lo[1] as f64, lo[2] as f64], "max": [hi[0] as f64, hi[1] as f64, hi[2] as f64]},
            {"bufferView": 1, "componentType": 5125, "count": ni, "type": "SCALAR"}
        ]
    });
    let mut js = serde_json::to_vec(&json).map_err(|e| Error::Io(format!("writing GLB: {e}")))?;
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    let total = 12 + 8 + js.len() + 8 + bin.len();
    let total = u32::try_from(total).map_err(|_| Error::Param(format!("a GLB of {total} bytes exceeds 4 GiB")))?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total.to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    w.write_all(&out).map_err(|e| Error::Io(format!("writing GLB: {e}")))
}
