//! Mesh files: read and write STL, OBJ, PLY and glTF/GLB, chosen by the file extension.
//!
//! | extension | read | write |
//! | --- | --- | --- |
//! | `.stl` | binary and ASCII (told apart by size and content, not by the header) | binary |
//! | `.obj` | via `tobj` (`f32`), all objects concatenated | text, exact `f64` decimals |
//! | `.ply` | ASCII, binary little- and big-endian | binary little-endian, `double` |
//! | `.gltf`, `.glb` | via `gltf`, triangle primitives placed by their nodes | GLB (`f32`) |
//!
//! Every reader welds bit-identical positions into one vertex ([`crate::mesh::weld`]), so
//! the result is an indexed mesh whatever the format; it keeps every triangle, degenerate or
//! not ([`crate::mesh::triage`] decides what to do with them). Every writer goes through
//! [`write_atomic`]. Errors name the file, and inside it the line, byte, face or vertex.

use super::{gltf, obj, ply, stl};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::mesh::weld::{weld_exact, weld_indexed};
use crate::Mesh;
use std::path::Path;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// STL (binary or ASCII on input, binary on output).
    Stl,
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
    /// glTF 2.0 JSON with external or embedded buffers (input only).
    Gltf,
    /// glTF 2.0 binary container.
    Glb,
}

impl MeshFormat {
    /// Every format, readable ones first in the order of [`MeshFormat::from_path`]'s message.
    pub const ALL: [MeshFormat; 5] = [MeshFormat::Stl, MeshFormat::Obj, MeshFormat::Ply, MeshFormat::Gltf, MeshFormat::Glb];

    /// The file extension (lower case, without the dot).
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Stl => "stl",
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
            MeshFormat::Gltf => "gltf",
            MeshFormat::Glb => "glb",
        }
    }

    /// Whether `path` names a mesh file by its extension (see [`MeshFormat::from_path`]).
    pub fn is_mesh_path(path: &Path) -> bool {
        MeshFormat::from_path(path).is_ok()
    }

    /// The format of `path` from its extension (case-insensitive).
    ///
    /// # Errors
    /// [`Error::Param`] naming the file for a missing or unknown extension.
    pub fn from_path(path: &Path) -> Result<MeshFormat> {
        let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
        match MeshFormat::ALL.into_iter().find(|f| ext.as_deref() == Some(f.extension())) {
            Some(f) => Ok(f),
            None => Err(Error::Param(format!(
                "{}: unknown mesh file extension {}; expected .stl, .obj, .ply, .gltf or .glb",
                path.display(),
                ext.map(|e| format!("`.{e}`")).unwrap_or_else(|| "(none)".into())
            ))),
        }
    }
}

/// Options for [`read_mesh_with`].
#[derive(Debug, Clone, Copy, Default)]
pub struct ReadOptions {
    /// Fan-triangulate OBJ/PLY faces of more than three corners instead of refusing the file.
    pub triangulate_polygons: bool,
}

/// A mesh read from a file, with notes on anything done to it besides welding.
#[derive(Debug, Clone)]
pub struct ReadMesh {
    /// The welded mesh.
    pub mesh: Mesh,
    /// The format it was read as (for STL: see `binary`).
    pub format: MeshFormat,
    /// For STL: whether the file was binary (`false`: ASCII). `false` for other formats.
    pub binary_stl: bool,
    /// How many polygons were fan-triangulated (only with [`ReadOptions::triangulate_polygons`]).
    pub fan_triangulated: usize,
}

fn at(path: &Path, e: Error) -> Error {
    let p = path.display();
    match e {
        Error::Parse(s) => Error::Parse(format!("{p}: {s}")),
        Error::Mesh(s) => Error::Mesh(format!("{p}: {s}")),
        Error::Io(s) => Error::Io(format!("{p}: {s}")),
        other => other,
    }
}

/// Reads a triangle mesh, choosing the format by extension, and welds it exactly. Polygons
/// are refused (see [`read_mesh_with`] to triangulate them).
///
/// # Errors
/// [`Error::Param`] for an unknown extension; [`Error::Io`] when the file cannot be read;
/// [`Error::Parse`] for an empty file or bytes that do not follow the format (the message
/// names the file and the place); [`Error::Mesh`] when the mesh has no triangles.
///
/// # Example
/// ```no_run
/// let mesh = shgrain::io::mesh::read_mesh(std::path::Path::new("grain.stl"))?;
/// println!("{} vertices, {} triangles", mesh.n_vertices(), mesh.n_triangles());
/// # Ok::<(), shgrain::Error>(())
/// ```
pub fn read_mesh(path: &Path) -> Result<Mesh> {
    read_mesh_with(path, &ReadOptions::default()).map(|r| r.mesh)
}

/// [`read_mesh`] with options, also telling what was done.
///
/// # Errors
/// As [`read_mesh`].
pub fn read_mesh_with(path: &Path, opts: &ReadOptions) -> Result<ReadMesh> {
    let format = MeshFormat::from_path(path)?;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode_mesh(&bytes, format, path.parent(), opts).map_err(|e| at(path, e))
}

/// Decodes and welds mesh bytes of a known format (no file access besides glTF's external
/// buffers, resolved against `base`). Errors do not carry a file name.
///
/// # Errors
/// As [`read_mesh`].
pub fn decode_mesh(bytes: &[u8], format: MeshFormat, base: Option<&Path>, opts: &ReadOptions) -> Result<ReadMesh> {
    if bytes.is_empty() {
        return Err(Error::Parse("empty file (0 bytes)".into()));
    }
    let mut binary_stl = false;
    let mut fan_triangulated = 0;
    let mesh = match format {
        MeshFormat::Stl => {
            let kind = stl::sniff_stl(bytes)?;
            binary_stl = kind == stl::StlKind::Binary;
            let soup = match kind {
                stl::StlKind::Binary => stl::read_stl_binary_soup(bytes)?,
                stl::StlKind::Ascii => stl::read_stl_ascii_soup(bytes)?,
            };
            weld_exact(&soup)
        }
        MeshFormat::Obj => {
            let r = obj::read_obj(bytes, opts.triangulate_polygons)?;
            fan_triangulated = r.fan_triangulated;
            weld_indexed(&r.mesh)
        }
        MeshFormat::Ply => {
            let r = ply::read_ply(bytes, &ply::PlyOptions { triangulate_polygons: opts.triangulate_polygons })?;
            fan_triangulated = r.fan_triangulated;
            weld_indexed(&r.mesh)
        }
        MeshFormat::Gltf | MeshFormat::Glb => weld_indexed(&gltf::read_gltf(bytes, base)?),
    };
    if mesh.triangles.is_empty() {
        return Err(Error::Mesh("the file holds no triangles".into()));
    }
    mesh.validate()?;
    Ok(ReadMesh { mesh, format, binary_stl, fan_triangulated })
}

/// Writes a mesh in the format of the extension of `path` (`.stl` binary STL, `.obj`,
/// `.ply` binary little-endian, `.glb`), atomically. `.gltf` output is refused (write `.glb`,
/// one self-contained file). STL and GLB round positions to `f32`; OBJ and PLY keep `f64`.
///
/// # Errors
/// [`Error::Param`] for an unknown extension or `.gltf`; [`Error::Mesh`] for an invalid mesh
/// (bad index, NaN); [`Error::Io`] naming the file when writing fails (no partial file is
/// left behind).
pub fn write_mesh(path: &Path, mesh: &Mesh) -> Result<()> {
    let format = MeshFormat::from_path(path)?;
    if format == MeshFormat::Gltf {
        return Err(Error::Param(format!(
            "{}: writing .gltf (JSON + separate buffer) is not supported; write .glb instead",
            path.display()
        )));
    }
    if !mesh.triangles.is_empty() {
        mesh.validate().map_err(|e| at(path, e))?;
    }
    write_atomic(path, |w| match format {
        MeshFormat::Stl => stl::write_stl_binary(w, mesh),
        MeshFormat::Obj => obj::write_obj(w, mesh),
        MeshFormat::Ply => ply::write_ply(w, mesh),
        MeshFormat::Glb | MeshFormat::Gltf => gltf::write_glb(w, mesh),
    })
    .map_err(|e| at(path, e))
}
