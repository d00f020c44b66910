//! `shg_frame`: the principal frame of a grain (a plain struct; no handle).
//!
//! Conventions (see `shgrain::frame`): origin at the centroid; the rows of `rotation` are the
//! local x, y, z axes in world coordinates (local = R·(p − centroid)); local x carries the
//! largest principal inertia, z the smallest, so the equivalent-ellipsoid semi-axes satisfy
//! a ≤ b ≤ c along x, y, z.

use super::mesh::{mesh_ref, shg_mesh};
use super::{arg, guard, out, put, shg_status};
use crate::frame::{principal_frame, Frame};

/// A grain's principal frame and mass summary (lengths in the mesh's unit).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct shg_frame {
    /// Centre of mass in world coordinates.
    pub centroid: [f64; 3],
    /// Row-major rotation: row i is local axis i in world coordinates (a proper rotation).
    pub rotation: [f64; 9],
    /// Principal inertias about local x, y, z, `I1 ≥ I2 ≥ I3` (density 1, length⁵).
    pub moments: [f64; 3],
    /// Volume (positive, length³).
    pub volume: f64,
    /// Equivalent-ellipsoid semi-axes `a ≤ b ≤ c`.
    pub semi_axes: [f64; 3],
    /// Third central moments along local x, y, z after the sign rule.
    pub third_moments: [f64; 3],
}

impl From<&Frame> for shg_frame {
    fn from(f: &Frame) -> Self {
        let mut rotation = [0.0; 9];
        for i in 0..3 {
            rotation[3 * i..3 * i + 3].copy_from_slice(&f.rotation[i]);
        }
        shg_frame {
            centroid: f.centroid,
            rotation,
            moments: f.moments,
            volume: f.volume,
            semi_axes: f.semi_axes,
            third_moments: f.third_moments,
        }
    }
}

impl From<&shg_frame> for Frame {
    fn from(f: &shg_frame) -> Self {
        let r = &f.rotation;
        Frame {
            centroid: f.centroid,
            rotation: [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]],
            moments: f.moments,
            volume: f.volume,
            semi_axes: f.semi_axes,
            third_moments: f.third_moments,
        }
    }
}

/// The principal frame of a closed, outward mesh (thesis 3.1.2).
///
/// # Errors
/// `SHG_ERR_MESH` for a mesh without positive volume (open, inside out, flat),
/// `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_mesh_principal_frame(mesh: *const shg_mesh, out_frame: *mut shg_frame) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let o = out(out_frame, "out_frame")?;
        *o = shg_frame::from(&principal_frame(m)?);
        Ok(())
    })
}

/// A copy of `mesh` moved into `frame` (every vertex p ↦ R·(p − centroid)).
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT`, `SHG_ERR_PARAM` for a frame with a non-finite entry.
#[no_mangle]
pub extern "C" fn shg_mesh_to_frame(mesh: *const shg_mesh, frame: *const shg_frame, out_mesh: *mut *mut shg_mesh) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let f = arg(frame, "frame")?;
        let o = out(out_mesh, "out_mesh")?;
        if f.centroid.iter().chain(&f.rotation).any(|x| !x.is_finite()) {
            return Err(crate::Error::Param("frame has a non-finite centroid or rotation entry".into()).into());
        }
        put(o, shg_mesh { mesh: Frame::from(f).apply(m) });
        Ok(())
    })
}

/// The coefficient set moved into its principal frame with the axis and sign rule of
/// `shg_fitter_fit` / `shgrain fit` (centroid at the origin, largest inertia on x, smallest on
/// z, third moments ≥ 0, right-handed): re-expanded about its centroid when that is more than
/// 1e-6·R_eq off the origin, then rotated exactly (Wigner-D). The result is labelled
/// `SHG_FRAME_PRINCIPAL`. When `out_frame` is not NULL it receives the frame in the input's
/// coordinates (its `rotation` rows are the principal axes; local = R·(p − centroid)) with the
/// output's volume, inertias, semi-axes and third moments.
///
/// # Errors
/// `SHG_ERR_NUMERIC` when r ≤ 0 somewhere or the grain is not star-shaped about its centroid,
/// `SHG_ERR_MISMATCH` for unsupported conventions, `SHG_ERR_NULL_ARGUMENT`. Nothing is
/// written on error.
#[no_mangle]
pub extern "C" fn shg_coeffs_to_principal_frame(
    coeffs: *const super::coeffs::shg_coeffs,
    out_coeffs: *mut *mut super::coeffs::shg_coeffs,
    out_frame: *mut shg_frame,
) -> shg_status {
    guard(|| {
        let c = super::coeffs::coeffs_ref(coeffs, "coeffs")?;
        let o = out(out_coeffs, "out_coeffs")?;
        let (p, pose) = crate::sh::principal::to_principal_frame(c)?;
        // SAFETY: the caller promises `out_frame` is NULL or valid.
        if let Some(f) = unsafe { out_frame.as_mut() } {
            *f = shg_frame::from(&pose.frame);
        }
        put(o, super::coeffs::shg_coeffs { coeffs: p });
        Ok(())
    })
}
