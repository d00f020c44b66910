//! Wavefront OBJ: input through `tobj`, output written here.
//!
//! Input: every object and group of the file is concatenated into one mesh (positions only;
//! normals, texture coordinates, materials, points and lines are ignored). `tobj` stores
//! positions as `f32`, so OBJ input has single precision. Faces of more than three corners
//! are refused unless fan triangulation is asked for (then counted, as for PLY).
//! Output: `v x y z` with the shortest decimal that reads back to the same `f64`, and
//! `f a b c` (1-based).

use crate::error::{Error, Result};
use crate::Mesh;
use std::io::Write;

/// The result of [`read_obj`]: the unwelded mesh and how many polygons were fan-triangulated.
#[derive(Debug, Clone)]
pub struct ObjMesh {
    /// Positions and triangles as the file gives them (objects concatenated).
    pub mesh: Mesh,
    /// How many faces of more than three corners were fan-triangulated.
    pub fan_triangulated: usize,
}

/// Reads OBJ text from bytes.
///
/// # Errors
/// [`Error::Parse`]: an empty file, `tobj`'s parse error, a polygon (unless
/// `triangulate_polygons`), a face of fewer than three corners, no faces, a NaN/infinite
/// coordinate (naming the vertex).
pub fn read_obj(bytes: &[u8], triangulate_polygons: bool) -> Result<ObjMesh> {
    if bytes.is_empty() {
        return Err(Error::Parse("empty file (0 bytes)".into()));
    }
    // `..Default::default()` covers the fields that exist only with some tobj features
    #[allow(clippy::needless_update)]
    let opts = tobj::LoadOptions { triangulate: false, single_index: false, ignore_points: true, ignore_lines: true, ..Default::default() };
    let mut rd = std::io::BufReader::new(bytes);
    let (models, _materials) =
        tobj::load_obj_buf(&mut rd, &opts, |_| Err(tobj::LoadError::OpenFileFailed)).map_err(|e| Error::Parse(format!("OBJ: {e}")))?;
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut fans = 0;
    for model in &models {
        let m = &model.mesh;
        let base = positions.len() as u32;
        for p in m.positions.chunks_exact(3) {
            if !p.iter().all(|x| x.is_finite()) {
                return Err(Error::Parse(format!(
                    "OBJ: vertex {} (object `{}`) has a non-finite coordinate {p:?}",
                    positions.len() + 1,
                    model.name
                )));
            }
            positions.push([p[0] as f64, p[1] as f64, p[2] as f64]);
        }
        let arities: Vec<u32> = if m.face_arities.is_empty() { vec![3; m.indices.len() / 3] } else { m.face_arities.clone() };
        let mut at = 0usize;
        for (f, &n) in arities.iter().enumerate() {
            let n = n as usize;
            let idx = &m.indices[at..at + n];
            at += n;
            if n < 3 {
                return Err(Error::Parse(format!("OBJ: face {f} of object `{}` has {n} corners", model.name)));
            }
            if n > 3 {
                if !triangulate_polygons {
                    return Err(Error::Parse(format!(
                        "OBJ: face {f} of object `{}` is a polygon with {n} corners; shgrain reads triangle meshes \
                         only (triangulate the mesh first, or read it with polygon fan-triangulation enabled)",
                        model.name
                    )));
                }
                fans += 1;
            }
            for k in 1..n - 1 {
                triangles.push([base + idx[0], base + idx[k], base + idx[k + 1]]);
            }
        }
    }
    if triangles.is_empty() {
        return Err(Error::Parse("OBJ: the file has no faces".into()));
    }
    Ok(ObjMesh { mesh: Mesh { positions, triangles }, fan_triangulated: fans })
}

/// Writes OBJ text (`v` lines with round-trip-exact decimals, then 1-based `f` lines).
///
/// # Errors
/// [`Error::Io`] from the writer.
pub fn write_obj(w: &mut dyn Write, mesh: &Mesh) -> Result<()> {
    let mut s = String::with_capacity(40 * mesh.positions.len() + 24 * mesh.triangles.len());
    use std::fmt::Write as _;
    s.push_str("# written by shgrain\n");
    for p in &mesh.positions {
        let _ = writeln!(s, "v {:?} {:?} {:?}", p[0], p[1], p[2]);
    }
    for t in &mesh.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    w.write_all(s.as_bytes()).map_err(|e| Error::Io(format!("writing OBJ: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_refused_or_fanned_and_objects_concatenated() {
        let src = "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf 5 6 7\n";
        let e = read_obj(src.as_bytes(), false).unwrap_err().to_string();
        assert!(e.contains("polygon with 4 corners") && e.contains("object `a`"), "{e}");
        let m = read_obj(src.as_bytes(), true).unwrap();
        assert_eq!(m.fan_triangulated, 1);
        assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]]);
        assert_eq!(m.mesh.positions[5], [6.0, 5.0, 5.0]);
    }
}
