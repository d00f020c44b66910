//! Shape descriptors (thesis chapter 3) of both representations as one fixed-size struct.

use super::coeffs::{coeffs_ref, shg_coeffs};
use super::mesh::{mesh_ref, shg_mesh};
use super::{guard, out, shg_status};
use crate::descriptors::{describe_mesh, describe_sh, Descriptors, Repr, ShOptions};

/// Representation code: computed from the triangle mesh.
pub const SHG_REPR_MESH: u32 = 0;
/// Representation code: computed from the SH series.
pub const SHG_REPR_SH: u32 = 1;

/// All descriptors of one grain in one representation (see `shgrain::descriptors`); lengths
/// in the input's unit, density 1, matrices row-major.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct shg_descriptors {
    /// `SHG_REPR_MESH` or `SHG_REPR_SH`.
    pub repr: u32,
    /// Volume (length³).
    pub volume: f64,
    /// Surface area (length²).
    pub area: f64,
    /// Centre of mass (mesh world axes, or the coefficients' frame).
    pub centroid: [f64; 3],
    /// Inertia tensor about the centroid (eq. 3.7), row-major.
    pub inertia: [f64; 9],
    /// Principal inertias `I1 ≥ I2 ≥ I3`.
    pub moments: [f64; 3],
    /// Principal axes, row i = unit axis of `moments[i]` (right-handed), row-major.
    pub axes: [f64; 9],
    /// Equivalent-ellipsoid semi-axes `a ≤ b ≤ c`.
    pub semi_axes: [f64; 3],
    /// Elongation index `b/c`.
    pub ei: f64,
    /// Flatness index `a/b`.
    pub fi: f64,
    /// Sphericity `∛(36πV²)/S`.
    pub sphericity: f64,
    /// Convex-hull volume.
    pub hull_volume: f64,
    /// Convexity `V_hull / V` (≥ 1).
    pub convexity: f64,
    /// Largest inscribed sphere: centre.
    pub inscribed_center: [f64; 3],
    /// Largest inscribed sphere: radius.
    pub inscribed_radius: f64,
    /// Roundness (eq. 3.20).
    pub roundness: f64,
    /// `⟨H⟩ = ∫H dA / S` (1/length).
    pub mean_h: f64,
    /// `⟨K⟩ = ∫K dA / S` (1/length²).
    pub mean_k: f64,
    /// `∫K dA / 4π` (1 for a closed genus-0 surface).
    pub gauss_bonnet: f64,
    /// Fraction of the area in the corner set of eq. 3.19.
    pub corner_fraction: f64,
}

fn flat(a: [[f64; 3]; 3]) -> [f64; 9] {
    let mut f = [0.0; 9];
    for i in 0..3 {
        f[3 * i..3 * i + 3].copy_from_slice(&a[i]);
    }
    f
}

impl From<&Descriptors> for shg_descriptors {
    fn from(d: &Descriptors) -> Self {
        shg_descriptors {
            repr: match d.repr {
                Repr::Mesh => SHG_REPR_MESH,
                Repr::Sh => SHG_REPR_SH,
            },
            volume: d.volume,
            area: d.area,
            centroid: d.centroid,
            inertia: flat(d.inertia),
            moments: d.moments,
            axes: flat(d.axes),
            semi_axes: d.semi_axes,
            ei: d.ei,
            fi: d.fi,
            sphericity: d.sphericity,
            hull_volume: d.hull_volume,
            convexity: d.convexity,
            inscribed_center: d.inscribed_center,
            inscribed_radius: d.inscribed_radius,
            roundness: d.roundness,
            mean_h: d.mean_h,
            mean_k: d.mean_k,
            gauss_bonnet: d.gauss_bonnet,
            corner_fraction: d.corner_fraction,
        }
    }
}

fn rows(f: &[f64; 9]) -> [[f64; 3]; 3] {
    [[f[0], f[1], f[2]], [f[3], f[4], f[5]], [f[6], f[7], f[8]]]
}

impl TryFrom<&shg_descriptors> for Descriptors {
    type Error = crate::error::Error;
    /// The core descriptors of a C struct (the tables of `ffi::tables` read them).
    fn try_from(d: &shg_descriptors) -> crate::error::Result<Self> {
        let repr = match d.repr {
            SHG_REPR_MESH => Repr::Mesh,
            SHG_REPR_SH => Repr::Sh,
            r => return Err(crate::error::Error::Param(format!("descriptor repr code {r} is not SHG_REPR_MESH (0) or SHG_REPR_SH (1)"))),
        };
        Ok(Descriptors {
            repr,
            volume: d.volume,
            area: d.area,
            centroid: d.centroid,
            inertia: rows(&d.inertia),
            moments: d.moments,
            axes: rows(&d.axes),
            semi_axes: d.semi_axes,
            ei: d.ei,
            fi: d.fi,
            sphericity: d.sphericity,
            hull_volume: d.hull_volume,
            convexity: d.convexity,
            inscribed_center: d.inscribed_center,
            inscribed_radius: d.inscribed_radius,
            roundness: d.roundness,
            mean_h: d.mean_h,
            mean_k: d.mean_k,
            gauss_bonnet: d.gauss_bonnet,
            corner_fraction: d.corner_fraction,
        })
    }
}

/// Descriptors of a closed, outward triangle mesh.
///
/// # Errors
/// `SHG_ERR_MESH` for an open, non-manifold or inside-out mesh (the message names the edge
/// or the volume), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_mesh_descriptors(mesh: *const shg_mesh, out_descriptors: *mut shg_descriptors) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let o = out(out_descriptors, "out_descriptors")?;
        *o = shg_descriptors::from(&describe_mesh(m)?);
        Ok(())
    })
}

/// Descriptors of the SH surface of `coeffs` in its frame; `oversampling` (≥ 1;
/// `shg_describe_oversampling_default()` is the default of `shgrain describe`) sets the grid of the area and curvature integrals and the hull.
///
/// # Errors
/// `SHG_ERR_NUMERIC` where r ≤ 0 (not star-shaped), `SHG_ERR_PARAM` for a bad oversampling,
/// `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_coeffs_descriptors(
    coeffs: *const shg_coeffs,
    oversampling: f64,
    out_descriptors: *mut shg_descriptors,
) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let o = out(out_descriptors, "out_descriptors")?;
        *o = shg_descriptors::from(&describe_sh(c, &ShOptions { oversampling })?);
        Ok(())
    })
}
