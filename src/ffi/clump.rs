//! `shg_clump`: sphere clumps of a grain (`shgrain clump`): `shg_clump_options` (every option
//! of the command), the clump's spheres (4 doubles `x y z r` each) and its quality numbers.
//!
//! Spheres are given in the grain's principal frame with the clump's centre of mass at the
//! origin (the clump file's convention), or in the input mesh's coordinates.

use super::mesh::{mesh_ref, shg_mesh};
use super::{arg, fill, guard, guard_value, mul, out, path_arg, put, shg_status, FfiResult};
use crate::clump::{clump_mesh, Clump, ClumpOptions, Method, Quality, Sphere, Target};
use crate::Error;
use std::ffi::c_char;

/// Clump method code: the deepest point of the uncovered region (CLUMP's Euclidean idea).
pub const SHG_CLUMP_EDT: u32 = 0;
/// Clump method code: the inscribed sphere that covers most uncovered volume (the default).
pub const SHG_CLUMP_COVERAGE: u32 = 1;

/// Options of a clump. Defaults as `shgrain clump`: coverage method, 20 spheres, no minimum
/// radius, free radii, 48 voxels along the longest side, at most 1000 spheres for an error
/// target. Checked when used (`shg_mesh_clump`).
pub struct shg_clump_options {
    pub(crate) opts: ClumpOptions,
}

/// A clump and its quality, owned by the library.
pub struct shg_clump {
    pub(crate) clump: Clump,
}

/// Quality of a clump against its grain (the columns of `quality.csv`); lengths relative to
/// the grain's equivalent-sphere radius, volume and inertia errors relative to the grain's.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct shg_clump_quality {
    /// Number of spheres.
    pub n_spheres: usize,
    /// Smallest radius (length).
    pub r_min: f64,
    /// Largest radius (length).
    pub r_max: f64,
    /// Union volume of the spheres (length³).
    pub volume: f64,
    /// `(V_clump − V_grain) / V_grain`.
    pub volume_error: f64,
    /// Centre-of-mass offset `/ R_eq`.
    pub com_offset: f64,
    /// Largest relative error of the principal inertias.
    pub inertia_error: f64,
    /// Area-weighted mean surface deviation `/ R_eq`.
    pub surface_mean: f64,
    /// Largest surface deviation `/ R_eq`.
    pub surface_max: f64,
    /// Relative error bound of `volume`.
    pub volume_error_bound: f64,
}

impl From<&Quality> for shg_clump_quality {
    fn from(q: &Quality) -> Self {
        shg_clump_quality {
            n_spheres: q.n_spheres,
            r_min: q.r_min,
            r_max: q.r_max,
            volume: q.volume,
            volume_error: q.volume_error,
            com_offset: q.com_offset,
            inertia_error: q.inertia_error,
            surface_mean: q.surface_mean,
            surface_max: q.surface_max,
            volume_error_bound: q.volume_error_bound,
        }
    }
}

pub(crate) fn clump_ref<'a>(c: *const shg_clump, name: &'static str) -> FfiResult<&'a Clump> {
    Ok(&arg(c, name)?.clump)
}

fn opts_mut<'a>(o: *mut shg_clump_options) -> FfiResult<&'a mut ClumpOptions> {
    Ok(&mut out(o, "options")?.opts)
}

/// Default options (see `shg_clump_options`).
#[no_mangle]
pub extern "C" fn shg_clump_options_new(out_options: *mut *mut shg_clump_options) -> shg_status {
    guard(|| {
        put(out(out_options, "out_options")?, shg_clump_options { opts: ClumpOptions::default() });
        Ok(())
    })
}

/// Releases options; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_clump_options_free(options: *mut shg_clump_options) {
    guard_value((), || super::drop_handle(options))
}

/// Centre selection rule (`SHG_CLUMP_EDT` or `SHG_CLUMP_COVERAGE`; `--method`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_method(options: *mut shg_clump_options, method: u32) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        o.method = match method {
            SHG_CLUMP_EDT => Method::Edt,
            SHG_CLUMP_COVERAGE => Method::Coverage,
            _ => return Err(Error::Param(format!("clump method code {method} is not one of SHG_CLUMP_* (0, 1)")).into()),
        };
        Ok(())
    })
}

/// Sets the stop rule after checking it on a copy of the options.
fn set_target(options: *mut shg_clump_options, target: Target) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        crate::clump::generate::check_options(&ClumpOptions { target, ..*o })?;
        o.target = target;
        Ok(())
    })
}

/// At most `n ≥ 1` spheres (`--spheres N`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_spheres(options: *mut shg_clump_options, n: usize) -> shg_status {
    set_target(options, Target::Spheres(n))
}

/// Add spheres until the relative volume error is ≤ `e` (`--max-volume-error E`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_max_volume_error(options: *mut shg_clump_options, e: f64) -> shg_status {
    set_target(options, Target::MaxVolumeError(e))
}

/// Add spheres until the mean surface deviation `/ R_eq` is ≤ `e` (`--max-surface-error E`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_max_surface_error(options: *mut shg_clump_options, e: f64) -> shg_status {
    set_target(options, Target::MaxSurfaceError(e))
}

/// Smallest sphere radius, ≥ 0 (length; `--min-radius`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_min_radius(options: *mut shg_clump_options, r: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        crate::clump::generate::check_options(&ClumpOptions { min_radius: r, ..*o })?;
        o.min_radius = r;
        Ok(())
    })
}

/// All spheres of one radius (`equal` ≠ 0; `--equal-radius`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_equal_radius(options: *mut shg_clump_options, equal: i32) -> shg_status {
    guard(|| {
        opts_mut(options)?.equal_radius = equal != 0;
        Ok(())
    })
}

/// Voxels along the grain's longest side, 8..=1024 (`--voxels`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_voxels(options: *mut shg_clump_options, voxels: usize) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        crate::clump::generate::check_options(&ClumpOptions { voxels, ..*o })?;
        o.voxels = voxels;
        Ok(())
    })
}

/// Most spheres an error target may use, ≥ 1 (`--max-spheres`).
#[no_mangle]
pub extern "C" fn shg_clump_options_set_max_spheres(options: *mut shg_clump_options, n: usize) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if n == 0 {
            return Err(Error::Param("max spheres 0: a clump needs at least one sphere".into()).into());
        }
        o.max_spheres = n;
        Ok(())
    })
}

/// Builds the clump of a closed grain mesh: the same computation as `shgrain clump` on the
/// mesh's outer shell (pass `shg_mesh_outer_shell`'s result for a raw scan).
///
/// # Errors
/// `SHG_ERR_MESH` (open or without volume), `SHG_ERR_PARAM` (bad options, a grain thinner
/// than the minimum radius, a target that cannot be met: the message gives the best value
/// reached), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_mesh_clump(mesh: *const shg_mesh, options: *const shg_clump_options, out_clump: *mut *mut shg_clump) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let o = &arg(options, "options")?.opts;
        let oc = out(out_clump, "out_clump")?;
        put(oc, shg_clump { clump: clump_mesh(m, o)? });
        Ok(())
    })
}

/// Releases a clump; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_clump_free(clump: *mut shg_clump) {
    guard_value((), || super::drop_handle(clump))
}

/// Number of spheres (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_clump_sphere_count(clump: *const shg_clump) -> usize {
    guard_value(0, || {
        // SAFETY: NULL or a live handle (caller's promise).
        unsafe { clump.as_ref() }.map_or(0, |c| c.clump.spheres.len())
    })
}

fn flat(spheres: &[Sphere]) -> Vec<f64> {
    spheres.iter().flat_map(|s| [s.c[0], s.c[1], s.c[2], s.r]).collect()
}

/// Copies the spheres as `x y z r` (`4 · shg_clump_sphere_count` doubles) into `buf`: in the
/// grain's principal frame with the clump's centre of mass at the origin (`input_frame` = 0,
/// the clump file's convention) or in the input mesh's coordinates (`input_frame` ≠ 0).
///
/// # Errors
/// `SHG_ERR_BAD_SIZE` for a short buffer (nothing written), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_clump_copy_spheres(clump: *const shg_clump, input_frame: i32, buf: *mut f64, len: usize) -> shg_status {
    guard(|| {
        let c = clump_ref(clump, "clump")?;
        mul(c.spheres.len(), 4, "spheres")?;
        let v = if input_frame != 0 { flat(&c.spheres_in_input_frame()) } else { flat(&c.spheres) };
        fill(&v, buf, len, "buf")
    })
}

/// The clump's quality numbers.
#[no_mangle]
pub extern "C" fn shg_clump_get_quality(clump: *const shg_clump, out_quality: *mut shg_clump_quality) -> shg_status {
    guard(|| {
        let c = clump_ref(clump, "clump")?;
        *out(out_quality, "out_quality")? = shg_clump_quality::from(&c.quality);
        Ok(())
    })
}

/// Writes the clump file (`x y z r` per line, atomically) in the frame chosen as in
/// `shg_clump_copy_spheres`: the file `shgrain clump` writes.
///
/// # Errors
/// `SHG_ERR_IO` with the path, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_clump_write(clump: *const shg_clump, input_frame: i32, path: *const c_char) -> shg_status {
    guard(|| {
        let c = clump_ref(clump, "clump")?;
        let p = path_arg(path, "path")?;
        let s = if input_frame != 0 { c.spheres_in_input_frame() } else { c.spheres.clone() };
        crate::io::clump::write_clump_file(&p, &s)?;
        Ok(())
    })
}

/// The body frame `shg_dem_export` gives this clump's template (its union's centre of mass
/// and principal axes, as `shgrain export-dem` re-frames clump files), in the input mesh's
/// coordinates: `out_centroid[3]` and `out_rotation[9]` (row-major, row i = body axis i), so
/// that a template point `b` lies at `centroid + rotationᵀ·b`. A host that placed the input
/// mesh with the world rotation `R` and translation `t` gives `shg_dem_options_set_placements`
/// the position `R·centroid + t` and the orientation `R·rotationᵀ` (body → world).
///
/// # Errors
/// As the union volume of the spheres; `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_clump_template_pose(clump: *const shg_clump, out_centroid: *mut f64, out_rotation: *mut f64) -> shg_status {
    guard(|| {
        let c = clump_ref(clump, "clump")?;
        if out_centroid.is_null() {
            return Err(super::FfiError::Null("out_centroid"));
        }
        if out_rotation.is_null() {
            return Err(super::FfiError::Null("out_rotation"));
        }
        let (centroid, rotation) = template_pose(c)?;
        fill(&centroid, out_centroid, 3, "out_centroid")?;
        fill(&rotation, out_rotation, 9, "out_rotation")
    })
}

/// The pose of `c`'s template (built exactly as the export builds it: [`Template::with_pose`])
/// in the input frame.
fn template_pose(c: &Clump) -> crate::Result<([f64; 3], [f64; 9])> {
    let (_, u, r) = crate::dem::Template::with_pose("pose", &c.spheres)?;
    // spheres' frame → input frame: x_in = g + R_fᵀ (x + shift); body axes: rows of r·R_f
    let (rf, g) = c.frame;
    let q = [u[0] + c.shift[0], u[1] + c.shift[1], u[2] + c.shift[2]];
    let centroid = [0, 1, 2].map(|i| g[i] + rf[0][i] * q[0] + rf[1][i] * q[1] + rf[2][i] * q[2]);
    let rot: [f64; 9] = std::array::from_fn(|k| {
        let (a, b) = (k / 3, k % 3);
        r[a][0] * rf[0][b] + r[a][1] * rf[1][b] + r[a][2] * rf[2][b]
    });
    Ok((centroid, rot))
}
