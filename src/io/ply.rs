//! PLY (Stanford polygon format): ASCII, binary little-endian and binary big-endian input;
//! binary little-endian output.
//!
//! Input needs an element `vertex` with scalar properties `x`, `y`, `z` (any numeric type)
//! and an element `face` with a list property `vertex_indices` (or `vertex_index`); every
//! other element and property is read past and ignored. Faces with more than three corners
//! are refused unless [`PlyOptions::triangulate_polygons`] asks for a fan triangulation
//! `(v0, v_i, v_{i+1})`, which the result then reports in [`PlyMesh::fan_triangulated`].
//! Output is `binary_little_endian 1.0` with `double` coordinates (so an `f64` mesh comes back
//! bit for bit) and `uchar`/`uint` face lists.

use crate::error::{Error, Result};
use crate::Mesh;
use std::io::Write;

/// Options for [`read_ply`].
#[derive(Debug, Clone, Copy, Default)]
pub struct PlyOptions {
    /// Fan-triangulate faces of more than three corners instead of refusing them.
    pub triangulate_polygons: bool,
}

/// The result of [`read_ply`]: the (unwelded) mesh and what was done to it.
#[derive(Debug, Clone)]
pub struct PlyMesh {
    /// Positions and triangles exactly as the file gives them.
    pub mesh: Mesh,
    /// How many polygons (faces of more than three corners) were fan-triangulated.
    pub fan_triangulated: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug, Clone)]
enum Prop {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Le,
    Be,
}

/// A source of values: ASCII tokens or binary bytes of one endianness.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    format: Format,
    line: usize,
}

impl<'a> Reader<'a> {
    fn where_(&self) -> String {
        match self.format {
            Format::Ascii => format!("line {}", self.line),
            _ => format!("byte {}", self.pos),
        }
    }

    fn token(&mut self) -> Result<&'a str> {
        let b = self.bytes;
        while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
            if b[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < b.len() && !b[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(Error::Parse(format!("PLY: line {}: file ends early (more values expected)", self.line)));
        }
        std::str::from_utf8(&b[start..self.pos]).map_err(|_| Error::Parse(format!("PLY: line {}: bytes that are not text", self.line)))
    }

    fn value(&mut self, s: Scalar) -> Result<f64> {
        if self.format == Format::Ascii {
            let t = self.token()?;
            let bad = || Error::Parse(format!("PLY: line {}: `{t}` is not a number", self.line));
            // a `float` value is the f32 nearest to the decimal, as a binary file would hold it
            let v: f64 = if s == Scalar::F32 { t.parse::<f32>().map_err(|_| bad())? as f64 } else { t.parse().map_err(|_| bad())? };
            if v.is_infinite() && t.parse::<f64>().is_ok_and(f64::is_finite) {
                return Err(Error::Parse(format!(
                    "PLY: line {}: `{t}` is beyond the range of a `float` property (±3.4e38): declare it `double` or rescale",
                    self.line
                )));
            }
            return Ok(v);
        }
        let n = s.size();
        if self.pos + n > self.bytes.len() {
            return Err(Error::Parse(format!(
                "PLY: truncated binary data: file ends at byte {} inside a {n}-byte value",
                self.bytes.len()
            )));
        }
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(&self.bytes[self.pos..self.pos + n]);
        if self.format == Format::Be {
            a[..n].reverse();
        }
        self.pos += n;
        Ok(match s {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}

/// Reads a PLY file from its bytes (the caller adds the file name to errors).
///
/// # Errors
/// [`Error::Parse`]: not a PLY header, unknown format or type, no `vertex`/`face` element,
/// no `x y z` or face list, truncated data, a face index out of range, a face of fewer than
/// three corners, a polygon (unless triangulation is asked for), a NaN/infinite coordinate
/// (naming the vertex), an empty file. ASCII errors name the line, binary ones the byte.
pub fn read_ply(bytes: &[u8], opts: &PlyOptions) -> Result<PlyMesh> {
    if bytes.is_empty() {
        return Err(Error::Parse("empty file (0 bytes)".into()));
    }
    let header = read_header(bytes)?;
    let (vertex, face) = mesh_elements(&header.elements)?;
    check_counts(&header.elements, header.format, bytes.len() - header.body)?;
    let layout = MeshLayout::find(&header.elements, vertex, face)?;
    let mut r = Reader { bytes, pos: header.body, format: header.format, line: header.lines + 1 };
    let mesh = read_body(&mut r, &header.elements, &layout, opts)?;
    if mesh.mesh.triangles.is_empty() {
        return Err(Error::Parse("PLY: the file has no faces".into()));
    }
    Ok(mesh)
}

/// The header of a PLY file: its format, its elements and where the data begins.
struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the first byte after `end_header`'s line.
    body: usize,
    /// Number of header lines (`end_header` included).
    lines: usize,
}

/// Reads the header: lines up to and including `end_header`.
fn read_header(bytes: &[u8]) -> Result<Header> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut ended = false;
    while pos < bytes.len() {
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map(|e| pos + e).unwrap_or(bytes.len());
        let line =
            std::str::from_utf8(&bytes[pos..end]).map_err(|_| Error::Parse(format!("PLY: header line {}: not text", line_no + 1)))?.trim();
        line_no += 1;
        pos = (end + 1).min(bytes.len());
        let w: Vec<&str> = line.split_ascii_whitespace().collect();
        let bad = |what: &str| Error::Parse(format!("PLY: header line {line_no}: {what}: `{line}`"));
        if line_no == 1 {
            if line != "ply" {
                return Err(bad("the file does not start with `ply`"));
            }
            continue;
        }
        match w.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                format = Some(match w.get(1).copied() {
                    Some("ascii") => Format::Ascii,
                    Some("binary_little_endian") => Format::Le,
                    Some("binary_big_endian") => Format::Be,
                    _ => return Err(bad("unknown format")),
                })
            }
            Some("element") => {
                if w.len() != 3 {
                    return Err(bad("expected `element <name> <count>`"));
                }
                let count = w[2].parse().map_err(|_| bad("bad element count"))?;
                elements.push(Element { name: w[1].to_string(), count, props: Vec::new() });
            }
            Some("property") => {
                let el = elements.last_mut().ok_or_else(|| bad("property before any element"))?;
                el.props.push(parse_property(&w).map_err(bad)?);
            }
            Some("end_header") => {
                ended = true;
                break;
            }
            Some(_) => return Err(bad("unknown header keyword")),
        }
    }
    if !ended {
        return Err(Error::Parse("PLY: the header has no `end_header`".into()));
    }
    let format = format.ok_or_else(|| Error::Parse("PLY: the header has no `format` line".into()))?;
    Ok(Header { format, elements, body: pos, lines: line_no })
}

/// A `property` header line split into words: a scalar or a list property, or what is wrong.
fn parse_property(w: &[&str]) -> std::result::Result<Prop, &'static str> {
    if w.get(1) == Some(&"list") {
        if w.len() != 5 {
            return Err("expected `property list <count type> <index type> <name>`");
        }
        let c = Scalar::parse(w[2]).ok_or("unknown type")?;
        let i = Scalar::parse(w[3]).ok_or("unknown type")?;
        Ok(Prop::List(w[4].to_string(), c, i))
    } else {
        if w.len() != 3 {
            return Err("expected `property <type> <name>`");
        }
        let s = Scalar::parse(w[1]).ok_or("unknown type")?;
        Ok(Prop::Scalar(w[2].to_string(), s))
    }
}

/// Where the mesh lies among the elements: the `vertex` and `face` elements, the positions
/// of `x y z` among the vertex properties and of the index list among the face properties.
struct MeshLayout {
    vertex: usize,
    face: usize,
    xyz: Vec<usize>,
    list: usize,
}

/// The indices of the `vertex` and `face` elements, or what is missing (a file with vertices
/// and no faces is named as a point cloud).
fn mesh_elements(elements: &[Element]) -> Result<(usize, usize)> {
    let vertex = elements.iter().position(|e| e.name == "vertex").ok_or_else(|| Error::Parse("PLY: no `vertex` element".into()))?;
    let point_cloud = |nv: usize| {
        Error::Parse(format!(
            "PLY: a point cloud ({nv} vertices and no faces), not a surface mesh: reconstruct a closed surface from the \
             points first (e.g. screened Poisson reconstruction in MeshLab or CloudCompare), then read that mesh"
        ))
    };
    let face = elements.iter().position(|e| e.name == "face").ok_or_else(|| point_cloud(elements[vertex].count))?;
    if elements[face].count == 0 {
        return Err(point_cloud(elements[vertex].count));
    }
    Ok((vertex, face))
}

impl MeshLayout {
    /// Finds `x y z` among the properties of element `vertex` and the index list among those
    /// of element `face`.
    fn find(elements: &[Element], vertex: usize, face: usize) -> Result<Self> {
        let xyz: Vec<usize> = ["x", "y", "z"]
            .iter()
            .map(|n| {
                elements[vertex]
                    .props
                    .iter()
                    .position(|p| matches!(p, Prop::Scalar(m, _) if m == n))
                    .ok_or_else(|| Error::Parse(format!("PLY: the vertex element has no scalar property `{n}`")))
            })
            .collect::<Result<_>>()?;
        let list = elements[face]
            .props
            .iter()
            .position(|p| matches!(p, Prop::List(m, _, _) if m == "vertex_indices" || m == "vertex_index"))
            .ok_or_else(|| Error::Parse("PLY: the face element has no list property `vertex_indices`".into()))?;
        Ok(MeshLayout { vertex, face, xyz, list })
    }
}

/// Reads every element's items in file order, keeping the vertex positions and the faces
/// (fan-triangulated where `opts` allows it) and reading past everything else.
fn read_body(r: &mut Reader, elements: &[Element], layout: &MeshLayout, opts: &PlyOptions) -> Result<PlyMesh> {
    let nv = elements[layout.vertex].count;
    let mut positions: Vec<[f64; 3]> = Vec::with_capacity(nv.min(r.bytes.len()));
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut fans = 0;
    let mut corners: Vec<f64> = Vec::new();
    for (ei, el) in elements.iter().enumerate() {
        if el.props.is_empty() {
            continue; // items without properties hold no bytes: nothing to read
        }
        for item in 0..el.count {
            let mut p = [0.0; 3];
            let at = r.where_();
            for (pi, prop) in el.props.iter().enumerate() {
                match prop {
                    Prop::Scalar(_, s) => {
                        let v = r.value(*s)?;
                        if ei == layout.vertex {
                            if let Some(k) = layout.xyz.iter().position(|&q| q == pi) {
                                p[k] = v;
                            }
                        }
                    }
                    Prop::List(_, cs, is) => {
                        let n = r.value(*cs)?;
                        if !(n >= 0.0 && n.fract() == 0.0 && n < 1e9) {
                            return Err(Error::Parse(format!("PLY: {}: bad list length {n}", r.where_())));
                        }
                        corners.clear();
                        for _ in 0..n as usize {
                            corners.push(r.value(*is)?);
                        }
                        if ei == layout.face && pi == layout.list {
                            let face = Face { item, at: &at, nv };
                            fans += usize::from(face.triangulate(&corners, opts, &mut triangles)?);
                        }
                    }
                }
            }
            if ei == layout.vertex {
                if !p.iter().all(|x| x.is_finite()) {
                    return Err(Error::Parse(format!("PLY: vertex {item} ({at}) has a non-finite coordinate {p:?}")));
                }
                positions.push(p);
            }
        }
    }
    Ok(PlyMesh { mesh: Mesh { positions, triangles }, fan_triangulated: fans })
}

/// One face item, for its error messages: its number, where it starts, the vertex count.
struct Face<'a> {
    item: usize,
    at: &'a str,
    nv: usize,
}

impl Face<'_> {
    /// Checks the face's corner indices and appends its triangles (a fan for a polygon when
    /// `opts` allows one); returns whether it was fan-triangulated.
    fn triangulate(&self, corners: &[f64], opts: &PlyOptions, triangles: &mut Vec<[u32; 3]>) -> Result<bool> {
        let Face { item, at, nv } = *self;
        let idx = corners
            .iter()
            .map(|&c| {
                if c >= 0.0 && c.fract() == 0.0 && (c as usize) < nv {
                    Ok(c as u32)
                } else {
                    Err(Error::Parse(format!("PLY: face {item} ({at}): index {c} is not a vertex (there are {nv})")))
                }
            })
            .collect::<Result<Vec<u32>>>()?;
        if idx.len() < 3 {
            return Err(Error::Parse(format!("PLY: face {item} ({at}) has {} corners; a face needs at least 3", idx.len())));
        }
        let fanned = idx.len() > 3;
        if fanned && !opts.triangulate_polygons {
            return Err(Error::Parse(format!(
                "PLY: face {item} ({at}) is a polygon with {} corners; shgrain reads triangle \
                 meshes only (triangulate the mesh first, or read it with polygon \
                 fan-triangulation enabled)",
                idx.len()
            )));
        }
        for k in 1..idx.len() - 1 {
            triangles.push([idx[0], idx[k], idx[k + 1]]);
        }
        Ok(fanned)
    }
}

/// Refuses a header whose declared element counts need more bytes than follow it, before
/// anything is allocated or read: every item takes at least the sizes of its scalar
/// properties and list counts (binary), or two bytes per value (ASCII: a digit and a
/// separator). Items without properties take no bytes and are skipped by the reader.
fn check_counts(elements: &[Element], format: Format, body: usize) -> Result<()> {
    let mut need: u128 = 0;
    for el in elements {
        let per: u128 = el
            .props
            .iter()
            .map(|p| match (p, format) {
                (_, Format::Ascii) => 2,
                (Prop::Scalar(_, s), _) => s.size() as u128,
                (Prop::List(_, c, _), _) => c.size() as u128,
            })
            .sum();
        let el_need = per * el.count as u128;
        need += el_need;
        // the last value of an ASCII file needs no separator after it
        let have = body as u128 + u128::from(format == Format::Ascii);
        if need > have {
            return Err(Error::Parse(format!(
                "PLY: the header declares {} `{}` elements, which need at least {el_need} bytes, but only {body} bytes \
                 follow the header: the file is truncated or its counts are wrong",
                el.count, el.name
            )));
        }
    }
    Ok(())
}

/// Writes binary little-endian PLY with `double` coordinates and `uchar uint` face lists.
///
/// # Errors
/// [`Error::Io`] from the writer.
pub fn write_ply(w: &mut dyn Write, mesh: &Mesh) -> Result<()> {
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by shgrain\nelement vertex {}\nproperty double x\n\
         property double y\nproperty double z\nelement face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    );
    let mut buf = Vec::with_capacity(header.len() + 24 * mesh.positions.len() + 13 * mesh.triangles.len());
    buf.extend_from_slice(header.as_bytes());
    for p in &mesh.positions {
        for x in p {
            buf.extend_from_slice(&x.to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        buf.push(3);
        for i in t {
            buf.extend_from_slice(&i.to_le_bytes());
        }
    }
    w.write_all(&buf).map_err(|e| Error::Io(format!("writing PLY: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII_QUAD: &str = "ply\nformat ascii 1.0\ncomment a unit square\nelement vertex 4\nproperty float x\nproperty float y\n\
property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
0 0 0 255\n1 0 0 255\n1 1 0 255\n0 1 0 255\n4 0 1 2 3\n";

    #[test]
    fn polygons_refused_or_fanned() {
        let e = read_ply(ASCII_QUAD.as_bytes(), &PlyOptions::default()).unwrap_err().to_string();
        assert!(e.contains("face 0") && e.contains("polygon with 4 corners"), "{e}");
        let m = read_ply(ASCII_QUAD.as_bytes(), &PlyOptions { triangulate_polygons: true }).unwrap();
        assert_eq!(m.fan_triangulated, 1);
        assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.mesh.positions[2], [1.0, 1.0, 0.0]);
    }

    #[test]
    fn ascii_errors_name_line_and_vertex() {
        let bad = ASCII_QUAD.replace("1 1 0 255", "1 x 0 255");
        let e = read_ply(bad.as_bytes(), &PlyOptions::default()).unwrap_err().to_string();
        assert!(e.contains("line 14") && e.contains("`x` is not a number"), "{e}");
        let bad = ASCII_QUAD.replace("1 1 0 255", "1 nan 0 255");
        let e = read_ply(bad.as_bytes(), &PlyOptions::default()).unwrap_err().to_string();
        assert!(e.contains("vertex 2") && e.contains("non-finite"), "{e}");
        let bad = ASCII_QUAD.replace("4 0 1 2 3", "3 0 1 7");
        let e = read_ply(bad.as_bytes(), &PlyOptions::default()).unwrap_err().to_string();
        assert!(e.contains("index 7 is not a vertex"), "{e}");
    }

    #[test]
    fn big_endian_with_extra_properties() {
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty short id\nproperty double z\n\
property float x\nproperty float y\nelement face 1\nproperty uchar flags\nproperty list uchar ushort vertex_indices\n\
element edge 1\nproperty int a\nend_header\n"
            .to_vec();
        let pts = [[0.5f32, 0.25, 1.0f32], [2.0, 0.0, 1.0], [0.0, 3.0, 1.0]];
        for (i, p) in pts.iter().enumerate() {
            b.extend_from_slice(&(i as i16).to_be_bytes());
            b.extend_from_slice(&(p[2] as f64).to_be_bytes());
            b.extend_from_slice(&p[0].to_be_bytes());
            b.extend_from_slice(&p[1].to_be_bytes());
        }
        b.push(7);
        b.push(3);
        for i in [0u16, 1, 2] {
            b.extend_from_slice(&i.to_be_bytes());
        }
        b.extend_from_slice(&5i32.to_be_bytes());
        let m = read_ply(&b, &PlyOptions::default()).unwrap();
        assert_eq!(m.mesh.positions, vec![[0.5, 0.25, 1.0], [2.0, 0.0, 1.0], [0.0, 3.0, 1.0]]);
        assert_eq!(m.mesh.triangles, vec![[0, 1, 2]]);
        let e = read_ply(&b[..b.len() - 3], &PlyOptions::default()).unwrap_err().to_string();
        assert!(e.contains("truncated binary data"), "{e}");
    }
}
