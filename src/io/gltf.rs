//! glTF 2.0 (`.gltf` with its buffers, and binary `.glb`): input through the `gltf` crate,
//! GLB output written here.
//!
//! Input: every triangle primitive of every mesh reachable from the default scene (or from
//! every scene, or every mesh when there is no scene) is placed by its node's world transform
//! and concatenated. Primitives in other modes (points, lines, strips, fans) are refused with
//! their mesh and primitive number. Images are never decoded. Positions are `f32` (the glTF
//! rule for `POSITION`), transformed in `f64`. Buffers come only from the GLB's BIN chunk,
//! `data:` URIs and regular files in the `.gltf` file's own folder ([`load_buffers`]).
//! Output: one mesh, one node, one primitive: `POSITION` (`f32` VEC3 with min/max) and `u32`
//! indices, in a GLB container (JSON chunk + BIN chunk, both 4-byte aligned).

use crate::error::{Error, Result};
use crate::Mesh;
use std::io::Write;
use std::path::Path;

/// Reads glTF/GLB from its bytes; `base` is the folder of the `.gltf` file, against which
/// relative buffer URIs are resolved (see [`load_buffers`] for what is accepted).
///
/// Every node is visited at most once and at most [`MAX_DEPTH`] deep (a node graph that
/// shares or cycles children is refused, so a small file cannot grow exponentially); every
/// accessor that is read is checked against its buffer view and buffer before it is read.
/// The `gltf` crate runs inside a panic boundary, so an inconsistency it does not catch
/// itself is reported as a parse error, never as a crash.
///
/// # Errors
/// [`Error::Parse`]: the `gltf` crate's error (bad JSON, bad GLB container), a refused or
/// missing buffer, a node graph that is not a tree, a primitive that is not a triangle list,
/// a primitive without positions, an accessor of the wrong type or outside its buffer, a
/// NaN/infinite coordinate (naming mesh, primitive and vertex), no triangles, an empty file.
/// [`Error::Param`] when the placed meshes would need more memory than the resource limit.
pub fn read_gltf(bytes: &[u8], base: Option<&Path>) -> Result<Mesh> {
    if bytes.is_empty() {
        return Err(Error::Parse("empty file (0 bytes)".into()));
    }
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read_gltf_inner(bytes, base))) {
        Ok(r) => r,
        Err(p) => Err(Error::Parse(format!(
            "glTF: the file is inconsistent in a way the gltf crate does not check ({})",
            crate::error::panic_message(p.as_ref())
        ))),
    }
}

/// Deepest node hierarchy read.
pub const MAX_DEPTH: usize = 256;

fn read_gltf_inner(bytes: &[u8], base: Option<&Path>) -> Result<Mesh> {
    let raw = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| Error::Parse(format!("glTF: {e}")))?;
    check_accessor_indices(raw.document.as_json())?;
    let g = gltf::Gltf::from_slice(bytes).map_err(|e| Error::Parse(format!("glTF: {e}")))?;
    let buffers = load_buffers(&g.document, base, g.blob.as_deref())?;
    let mut out = Mesh::default();
    const I: [[f64; 4]; 4] = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let scenes: Vec<gltf::Scene> = match g.document.default_scene() {
        Some(s) => vec![s],
        None => g.document.scenes().collect(),
    };
    if scenes.is_empty() {
        for m in g.document.meshes() {
            add_mesh(&g.document, &m, &I, &buffers, &mut out)?;
        }
    } else {
        for s in scenes {
            let mut seen = vec![false; g.document.nodes().len()];
            for n in s.nodes() {
                visit(&g.document, &n, &I, &buffers, &mut out, 0, &mut seen)?;
            }
        }
    }
    if out.triangles.is_empty() {
        return Err(Error::Parse("glTF: no triangles".into()));
    }
    Ok(out)
}

/// The accessor numbers of every primitive's attributes and indices must exist (the `gltf`
/// crate's own validation indexes the accessor list with them).
fn check_accessor_indices(root: &gltf::json::Root) -> Result<()> {
    let n = root.accessors.len();
    for (mi, m) in root.meshes.iter().enumerate() {
        for (pi, p) in m.primitives.iter().enumerate() {
            let named = p
                .attributes
                .iter()
                .map(|(k, v)| (format!("{k:?}"), v.value()))
                .chain(p.indices.iter().map(|v| ("indices".to_string(), v.value())));
            for (what, a) in named {
                if a >= n {
                    let what = what.replace("Valid(Positions)", "POSITION");
                    return Err(Error::Parse(format!("glTF: mesh {mi} primitive {pi} {what} names accessor {a}, but there are {n}")));
                }
            }
        }
    }
    Ok(())
}

/// Where a buffer's bytes come from: the GLB's own BIN chunk, or a URI.
///
/// Accepted URIs: `data:` URIs (base64), and relative paths (percent-encoded, as glTF
/// writes them) naming a regular file inside the `.gltf` file's own folder or below it.
/// Refused, without touching the file system: absolute paths, `file:` and every other
/// scheme, `..` components, any external URI when there is no folder (bytes given in
/// memory); refused after a look: a path that leaves the folder through a symbolic link,
/// and anything that is not a regular file (devices such as `/dev/zero`, FIFOs, folders).
/// At most the declared `byteLength` is read from a file, and it must be there.
///
/// # Errors
/// [`Error::Parse`] naming the buffer and the URI; [`Error::Param`] for a buffer larger
/// than the memory limit.
pub fn load_buffers(doc: &gltf::Document, base: Option<&Path>, blob: Option<&[u8]>) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for b in doc.buffers() {
        let i = b.index();
        let len = b.length();
        crate::limits::check_bytes(&format!("glTF buffer {i} ({len} bytes declared)"), len as u64, 1)?;
        let data = match b.source() {
            gltf::buffer::Source::Bin => {
                blob.ok_or_else(|| Error::Parse(format!("glTF: buffer {i} refers to the GLB BIN chunk, but there is none")))?.to_vec()
            }
            gltf::buffer::Source::Uri(uri) => read_uri(i, uri, len, base)?,
        };
        if data.len() < len {
            return Err(Error::Parse(format!("glTF: buffer {i} declares {len} bytes but holds {}", data.len())));
        }
        out.push(data);
    }
    Ok(out)
}

fn read_uri(i: usize, uri: &str, len: usize, base: Option<&Path>) -> Result<Vec<u8>> {
    let shown: String = uri.chars().take(80).collect();
    let bad = |why: &str| Error::Parse(format!("glTF: buffer {i} uri `{shown}`: {why}"));
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, payload) = rest.split_once(";base64,").ok_or_else(|| bad("a data URI must be base64 (`data:…;base64,…`)"))?;
        // base64 holds 3 bytes per 4 characters: the size is known before decoding
        return base64::decode(payload).map_err(|e| bad(&format!("bad base64: {e}")));
    }
    if uri.starts_with('/') || uri.starts_with('\\') || uri.split(['/', '\\']).next().is_some_and(|first| first.contains(':')) {
        return Err(bad("absolute paths and URI schemes (file:, http:, …) are not read: buffers must be data URIs or files in the \
             glTF file's own folder"));
    }
    let rel = percent_decode(uri).ok_or_else(|| bad("bad percent-encoding"))?;
    if rel.split(['/', '\\']).any(|c| c == "..") {
        return Err(bad("`..` leaves the glTF file's folder: buffers must be files in that folder or below it"));
    }
    let base = base.ok_or_else(|| bad("external buffers need the glTF file's folder (the bytes were given without one)"))?;
    let folder = if base.as_os_str().is_empty() { Path::new(".") } else { base };
    let folder = folder.canonicalize().map_err(|e| bad(&format!("the folder {}: {e}", folder.display())))?;
    let path = folder.join(&rel);
    let real = path.canonicalize().map_err(|e| bad(&format!("{}: {e}", path.display())))?;
    if !real.starts_with(&folder) {
        return Err(bad(&format!("{} leaves the glTF file's folder (through a symbolic link)", real.display())));
    }
    let meta = std::fs::metadata(&real).map_err(|e| bad(&format!("{}: {e}", real.display())))?;
    if !meta.is_file() {
        return Err(bad(&format!("{} is not a regular file", real.display())));
    }
    let f = std::fs::File::open(&real).map_err(|e| bad(&format!("{}: {e}", real.display())))?;
    let mut data = Vec::with_capacity(len.min(meta.len() as usize));
    use std::io::Read;
    f.take(len as u64).read_to_end(&mut data).map_err(|e| bad(&format!("{}: {e}", real.display())))?;
    Ok(data)
}

/// `%XX` escapes decoded; `None` for a bad escape or bytes that are not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut k = 0;
    while k < b.len() {
        if b[k] == b'%' {
            let h = std::str::from_utf8(b.get(k + 1..k + 3)?).ok()?;
            out.push(u8::from_str_radix(h, 16).ok()?);
            k += 3;
        } else {
            out.push(b[k]);
            k += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn visit(
    doc: &gltf::Document,
    n: &gltf::Node,
    parent: &[[f64; 4]; 4],
    bufs: &[Vec<u8>],
    out: &mut Mesh,
    depth: usize,
    seen: &mut [bool],
) -> Result<()> {
    if depth >= MAX_DEPTH {
        return Err(Error::Parse(format!("glTF: node hierarchy deeper than {MAX_DEPTH} (at node {})", n.index())));
    }
    let i = n.index();
    if std::mem::replace(&mut seen[i], true) {
        return Err(Error::Parse(format!(
            "glTF: node {i} is reached twice (a child of two parents, or a cycle): glTF nodes must form trees"
        )));
    }
    let local = n.transform().matrix(); // column-major: local[col][row]
    let mut world = [[0.0f64; 4]; 4];
    for c in 0..4 {
        for r in 0..4 {
            world[c][r] = (0..4).map(|k| parent[k][r] * local[c][k] as f64).sum();
        }
    }
    if let Some(m) = n.mesh() {
        add_mesh(doc, &m, &world, bufs, out)?;
    }
    for ch in n.children() {
        visit(doc, &ch, &world, bufs, out, depth + 1, seen)?;
    }
    Ok(())
}

/// Checks accessor `ai` before it is read: it exists, has the expected kind, is dense
/// (a buffer view, no sparse part) and lies inside its view and buffer.
fn checked_accessor<'a>(
    doc: &'a gltf::Document,
    ai: usize,
    bufs: &[Vec<u8>],
    what: &str,
    ok_type: &dyn Fn(gltf::accessor::DataType, gltf::accessor::Dimensions) -> bool,
) -> Result<gltf::Accessor<'a>> {
    let n = doc.accessors().len();
    let a = doc.accessors().nth(ai).ok_or_else(|| Error::Parse(format!("glTF: {what} names accessor {ai}, but there are {n}")))?;
    let bad = |why: String| Error::Parse(format!("glTF: {what} (accessor {ai}): {why}"));
    if !ok_type(a.data_type(), a.dimensions()) {
        return Err(bad(format!("type {:?} {:?} is not allowed here", a.data_type(), a.dimensions())));
    }
    if a.sparse().is_some() {
        return Err(bad("sparse accessors are not read".into()));
    }
    let v = a.view().ok_or_else(|| bad("no bufferView (zero-filled accessors are not read)".into()))?;
    let size = a.size();
    let stride = v.stride().unwrap_or(size).max(size);
    let need = if a.count() == 0 { 0 } else { (a.count() as u128 - 1) * stride as u128 + size as u128 + a.offset() as u128 };
    if need > v.length() as u128 {
        return Err(bad(format!("{} elements need {need} bytes but its buffer view holds {}", a.count(), v.length())));
    }
    let blen = bufs.get(v.buffer().index()).map_or(0, |b| b.len());
    if v.offset() as u128 + v.length() as u128 > blen as u128 {
        return Err(bad(format!("buffer view {} ends past its buffer ({blen} bytes)", v.index())));
    }
    Ok(a)
}

fn add_mesh(doc: &gltf::Document, m: &gltf::Mesh, x: &[[f64; 4]; 4], bufs: &[Vec<u8>], out: &mut Mesh) -> Result<()> {
    use gltf::accessor::{DataType, Dimensions};
    let json = &doc.as_json().meshes[m.index()];
    for p in m.primitives() {
        let (mi, pi) = (m.index(), p.index());
        let pj = &json.primitives[pi];
        if p.mode() != gltf::mesh::Mode::Triangles {
            return Err(Error::Parse(format!("glTF: mesh {mi} primitive {pi} has mode {:?}; only triangle lists are read", p.mode())));
        }
        let pos_index = pj
            .attributes
            .get(&gltf::json::validation::Checked::Valid(gltf::Semantic::Positions))
            .ok_or_else(|| Error::Parse(format!("glTF: mesh {mi} primitive {pi} has no POSITION")))?
            .value();
        let what = format!("mesh {mi} primitive {pi} POSITION");
        let pa = checked_accessor(doc, pos_index, bufs, &what, &|t, d| t == DataType::F32 && d == Dimensions::Vec3)?;
        if let Some(ix) = &pj.indices {
            let what = format!("mesh {mi} primitive {pi} indices");
            checked_accessor(doc, ix.value(), bufs, &what, &|t, d| {
                matches!(t, DataType::U8 | DataType::U16 | DataType::U32) && d == Dimensions::Scalar
            })?;
        }
        let n_idx = pj.indices.as_ref().map_or(pa.count(), |ix| doc.accessors().nth(ix.value()).map_or(0, |a| a.count()));
        let total_v = out.positions.len() as u64 + pa.count() as u64;
        let total_t = out.triangles.len() as u64 + n_idx as u64 / 3;
        crate::limits::check_bytes(&format!("the placed glTF meshes ({total_v} vertices)"), total_v, 24)?;
        crate::limits::check_bytes(&format!("the placed glTF meshes ({total_t} triangles)"), total_t, 12)?;
        if total_v > u32::MAX as u64 {
            return Err(Error::Parse(format!("glTF: more than {} vertices in all", u32::MAX)));
        }
        let rd = p.reader(|b| bufs.get(b.index()).map(|d| &d[..]));
        let pos: Vec<[f32; 3]> = rd.read_positions().ok_or_else(|| Error::Parse(format!("glTF: {what}: not readable")))?.collect();
        let base = out.positions.len();
        for (i, q) in pos.iter().enumerate() {
            if !q.iter().all(|v| v.is_finite()) {
                return Err(Error::Parse(format!("glTF: mesh {mi} primitive {pi} vertex {i} has a non-finite coordinate {q:?}")));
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
        if !idx.len().is_multiple_of(3) {
            return Err(Error::Parse(format!("glTF: mesh {mi} primitive {pi} has {} indices, not a multiple of 3", idx.len())));
        }
        if let Some(&bad) = idx.iter().find(|&&i| i as usize >= pos.len()) {
            return Err(Error::Parse(format!("glTF: mesh {mi} primitive {pi} index {bad} is past its {} vertices", pos.len())));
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
