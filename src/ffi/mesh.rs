//! `shg_mesh`: a triangle mesh crossing the ABI as flat arrays.
//!
//! Positions are `double[3·n_vertices]` (`x0,y0,z0,x1,…`, any length unit, kept as given);
//! triangles are `uint32_t[3·n_triangles]` (`a0,b0,c0,…`, indices into the positions,
//! counter-clockwise seen from outside).

use super::{arg, fill, guard, guard_value, mul, out, put, shg_status, slice, FfiError, FfiResult};
use crate::mesh::mass::{mass_properties, surface_area};
use crate::mesh::sphere::geodesic_sphere;
use crate::mesh::Mesh;

/// A triangle mesh owned by the library.
pub struct shg_mesh {
    pub(crate) mesh: Mesh,
}

/// Exact measures of a closed mesh (density 1): area (length²), signed volume (length³,
/// negative when inside out), centroid of the solid, inertia tensor about the centroid
/// (`∫(|x|²𝟙 − x xᵀ)dV`, row-major, length⁵) and second moments about the centroid
/// (`∫(x−x̄)(x−x̄)ᵀdV`, row-major).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct shg_measures {
    /// Sum of the triangle areas.
    pub area: f64,
    /// Signed enclosed volume (divergence theorem).
    pub volume: f64,
    /// Centre of mass of the solid.
    pub centroid: [f64; 3],
    /// Inertia tensor about the centroid, row-major.
    pub inertia: [f64; 9],
    /// Second-moment tensor about the centroid, row-major.
    pub second_moment: [f64; 9],
}

pub(crate) fn mesh_ref<'a>(m: *const shg_mesh, name: &'static str) -> FfiResult<&'a Mesh> {
    Ok(&arg(m, name)?.mesh)
}

/// Makes a mesh from flat arrays (copied), checking that every coordinate is finite and
/// every index is below `n_vertices`.
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT` (a NULL array with a non-zero count, or NULL `out`),
/// `SHG_ERR_BAD_SIZE` (counts that overflow), `SHG_ERR_MESH` (no triangle, a non-finite
/// coordinate, an index out of range; the message names the first one).
#[no_mangle]
pub extern "C" fn shg_mesh_new(
    positions: *const f64,
    n_vertices: usize,
    triangles: *const u32,
    n_triangles: usize,
    out_mesh: *mut *mut shg_mesh,
) -> shg_status {
    guard(|| {
        let o = out(out_mesh, "out_mesh")?;
        let p = slice(positions, mul(n_vertices, 3, "n_vertices")?, "positions")?;
        let t = slice(triangles, mul(n_triangles, 3, "n_triangles")?, "triangles")?;
        let mesh = Mesh::from_flat(p, t)?;
        put(o, shg_mesh { mesh });
        Ok(())
    })
}

/// A geodesic unit sphere (icosahedron with every edge cut into `n` parts): `20·n²`
/// triangles, `10·n² + 2` vertices, outward.
///
/// # Errors
/// `SHG_ERR_PARAM` when `n` is 0 or above 4096, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_mesh_new_geodesic_sphere(n: usize, out_mesh: *mut *mut shg_mesh) -> shg_status {
    guard(|| {
        let o = out(out_mesh, "out_mesh")?;
        if n == 0 || n > 4096 {
            return Err(crate::Error::Param(format!("geodesic sphere subdivision n = {n} is outside 1..=4096")).into());
        }
        crate::limits::check(&crate::limits::Request::GeodesicSphere { n, lmax: 0 })?;
        put(o, shg_mesh { mesh: geodesic_sphere(n) });
        Ok(())
    })
}

/// A copy of a mesh.
#[no_mangle]
pub extern "C" fn shg_mesh_clone(mesh: *const shg_mesh, out_mesh: *mut *mut shg_mesh) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let o = out(out_mesh, "out_mesh")?;
        put(o, shg_mesh { mesh: m.clone() });
        Ok(())
    })
}

/// Releases a mesh; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_mesh_free(mesh: *mut shg_mesh) {
    guard_value((), || super::drop_handle(mesh))
}

/// Number of vertices (0 for NULL). The positions buffer needs `3 ×` this many doubles.
#[no_mangle]
pub extern "C" fn shg_mesh_vertex_count(mesh: *const shg_mesh) -> usize {
    guard_value(0, || mesh_ref(mesh, "mesh").map_or(0, |m| m.n_vertices()))
}

/// Number of triangles (0 for NULL). The triangles buffer needs `3 ×` this many indices.
#[no_mangle]
pub extern "C" fn shg_mesh_face_count(mesh: *const shg_mesh) -> usize {
    guard_value(0, || mesh_ref(mesh, "mesh").map_or(0, |m| m.n_triangles()))
}

/// Copies the positions into `positions`, which holds `len ≥ 3·shg_mesh_vertex_count(mesh)`
/// doubles (else `SHG_ERR_BAD_SIZE`, nothing written).
#[no_mangle]
pub extern "C" fn shg_mesh_copy_positions(mesh: *const shg_mesh, positions: *mut f64, len: usize) -> shg_status {
    guard(|| fill(mesh_ref(mesh, "mesh")?.positions_flat(), positions, len, "positions"))
}

/// Copies the triangles into `triangles`, which holds `len ≥ 3·shg_mesh_face_count(mesh)`
/// indices (else `SHG_ERR_BAD_SIZE`, nothing written).
#[no_mangle]
pub extern "C" fn shg_mesh_copy_triangles(mesh: *const shg_mesh, triangles: *mut u32, len: usize) -> shg_status {
    guard(|| fill(mesh_ref(mesh, "mesh")?.triangles_flat(), triangles, len, "triangles"))
}

/// Exact area, volume, centroid and inertia (divergence theorem; exact for triangle meshes
/// up to rounding). Meaningful for a closed mesh; this function does not check closure
/// (`shg_mesh_triage` does).
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT`; `SHG_ERR_NUMERIC` when a measure is not finite (coordinates so
/// large that the volume or inertia overflow `double`): nothing is written.
///
/// # Performance
/// One pass over the triangles, O(#F).
#[no_mangle]
pub extern "C" fn shg_mesh_measures(mesh: *const shg_mesh, out_measures: *mut shg_measures) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let o = out(out_measures, "out_measures")?;
        let mp = mass_properties(m);
        let flat = |a: [[f64; 3]; 3]| -> [f64; 9] {
            let mut f = [0.0; 9];
            for i in 0..3 {
                f[3 * i..3 * i + 3].copy_from_slice(&a[i]);
            }
            f
        };
        let r = shg_measures {
            area: surface_area(m),
            volume: mp.volume,
            centroid: mp.centroid,
            inertia: flat(mp.inertia),
            second_moment: flat(mp.second_moment),
        };
        let mut all = [r.area, r.volume].into_iter().chain(r.centroid).chain(r.inertia).chain(r.second_moment);
        if all.any(|x| !x.is_finite()) {
            let span = m.positions.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            return Err(crate::Error::Numeric(format!(
                "the measures are not finite numbers (area {:e}, volume {:e}): coordinates up to {span:e} overflow \
                 double-precision arithmetic; rescale the mesh",
                r.area, r.volume
            ))
            .into());
        }
        *o = r;
        Ok(())
    })
}

/// Applies `p ↦ R·p + t` to every vertex (`rotation` row-major `double[9]`, `translation`
/// `double[3]`); a reflection also flips the triangles so the mesh stays outward.
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT`, `SHG_ERR_PARAM` for a non-finite entry.
#[no_mangle]
pub extern "C" fn shg_mesh_transform(mesh: *mut shg_mesh, rotation: *const f64, translation: *const f64) -> shg_status {
    guard(|| {
        let r = slice(rotation, 9, "rotation")?;
        let t = slice(translation, 3, "translation")?;
        if r.iter().chain(t).any(|x| !x.is_finite()) {
            return Err(FfiError::Core(crate::Error::Param("rotation or translation has a non-finite entry".into())));
        }
        let m = &mut super::out(mesh, "mesh")?.mesh;
        let rr = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
        m.transform(&rr, [t[0], t[1], t[2]]);
        Ok(())
    })
}

/// Reads a mesh file (STL binary/ASCII, OBJ, PLY, glTF/GLB by extension) and welds equal
/// positions exactly.
///
/// # Errors
/// `SHG_ERR_IO` (unreadable; the message has the path), `SHG_ERR_PARSE` (bytes not in the
/// format, with the place), `SHG_ERR_PARAM` (unknown extension), `SHG_ERR_MESH` (no
/// triangle), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_mesh_read(path: *const std::ffi::c_char, out_mesh: *mut *mut shg_mesh) -> shg_status {
    guard(|| {
        let p = super::path_arg(path, "path")?;
        let o = out(out_mesh, "out_mesh")?;
        put(o, shg_mesh { mesh: crate::io::mesh::read_mesh(&p)? });
        Ok(())
    })
}

/// Writes a mesh file, the format chosen by extension (STL is written binary), atomically.
///
/// # Errors
/// `SHG_ERR_IO` with the path, `SHG_ERR_PARAM` (unknown or read-only extension),
/// `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_mesh_write(mesh: *const shg_mesh, path: *const std::ffi::c_char) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let p = super::path_arg(path, "path")?;
        crate::io::mesh::write_mesh(&p, m)?;
        Ok(())
    })
}
