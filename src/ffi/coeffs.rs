//! `shg_coeffs`: a set of real SH coefficients with its conventions.
//!
//! Values are `c_i`, `i = l² + l + m`, `(lmax+1)²` of them; real orthonormal basis without the
//! Condon–Shortley phase; θ azimuth from +x, φ polar angle from +z; a sphere of radius R has
//! `c_0 = √(4π)·R`. The conventions (filter, frame) travel with the handle and can be read as
//! JSON with `shg_coeffs_conventions_json`.

use super::string::shg_string;
use super::{arg, fill, guard, guard_value, out, put, shg_status, slice, FfiResult};
use crate::sh::{filter, lmax_of_len, transform::PointEval, Coeffs, Conventions, FrameKind};
use crate::Error;

/// Frame code: the grain's principal frame (centroid at the origin, a ≤ b ≤ c along x, y, z).
pub const SHG_FRAME_PRINCIPAL: u32 = 0;
/// Frame code: the input's own coordinates.
pub const SHG_FRAME_INPUT: u32 = 1;

/// A coefficient set owned by the library.
pub struct shg_coeffs {
    pub(crate) coeffs: Coeffs,
}

pub(crate) fn coeffs_ref<'a>(c: *const shg_coeffs, name: &'static str) -> FfiResult<&'a Coeffs> {
    Ok(&arg(c, name)?.coeffs)
}

pub(crate) fn frame_of(code: u32) -> FfiResult<FrameKind> {
    match code {
        SHG_FRAME_PRINCIPAL => Ok(FrameKind::Principal),
        SHG_FRAME_INPUT => Ok(FrameKind::Input),
        _ => Err(Error::Param(format!("frame code {code} is neither SHG_FRAME_PRINCIPAL (0) nor SHG_FRAME_INPUT (1)")).into()),
    }
}

/// Makes an unfiltered coefficient set from `len = (lmax+1)²` values (copied) in the frame
/// `frame` (`SHG_FRAME_PRINCIPAL` or `SHG_FRAME_INPUT`).
///
/// # Errors
/// `SHG_ERR_BAD_SIZE` when `len` is not a square `(lmax+1)²`, `SHG_ERR_NUMERIC` for a
/// non-finite value, `SHG_ERR_PARAM` for an unknown frame code, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_coeffs_new(values: *const f64, len: usize, frame: u32, out_coeffs: *mut *mut shg_coeffs) -> shg_status {
    guard(|| {
        let o = out(out_coeffs, "out_coeffs")?;
        let frame = frame_of(frame)?;
        let lmax =
            lmax_of_len(len).ok_or_else(|| super::FfiError::BadSize(format!("{len} coefficient values is not (lmax+1)^2 for any lmax")))?;
        let v = slice(values, len, "values")?;
        let c = Coeffs::new(v.to_vec(), Conventions::new(lmax, frame))?;
        put(o, shg_coeffs { coeffs: c });
        Ok(())
    })
}

/// A copy of a coefficient set.
#[no_mangle]
pub extern "C" fn shg_coeffs_clone(coeffs: *const shg_coeffs, out_coeffs: *mut *mut shg_coeffs) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let o = out(out_coeffs, "out_coeffs")?;
        put(o, shg_coeffs { coeffs: c.clone() });
        Ok(())
    })
}

/// Releases a coefficient set; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_coeffs_free(coeffs: *mut shg_coeffs) {
    guard_value((), || super::drop_handle(coeffs))
}

/// Number of values, `(lmax+1)²` (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_coeffs_len(coeffs: *const shg_coeffs) -> usize {
    guard_value(0, || coeffs_ref(coeffs, "coeffs").map_or(0, |c| c.values.len()))
}

/// Highest degree (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_coeffs_lmax(coeffs: *const shg_coeffs) -> usize {
    guard_value(0, || coeffs_ref(coeffs, "coeffs").map_or(0, |c| c.lmax()))
}

/// Frame code of the set (`SHG_FRAME_PRINCIPAL` or `SHG_FRAME_INPUT`; `UINT32_MAX` for NULL).
#[no_mangle]
pub extern "C" fn shg_coeffs_frame(coeffs: *const shg_coeffs) -> u32 {
    guard_value(u32::MAX, || {
        coeffs_ref(coeffs, "coeffs").map_or(u32::MAX, |c| match c.conventions.frame {
            FrameKind::Principal => SHG_FRAME_PRINCIPAL,
            FrameKind::Input => SHG_FRAME_INPUT,
        })
    })
}

/// Copies the values into `values`, which holds `len ≥ shg_coeffs_len(coeffs)` doubles
/// (else `SHG_ERR_BAD_SIZE`, nothing written).
#[no_mangle]
pub extern "C" fn shg_coeffs_copy_into(coeffs: *const shg_coeffs, values: *mut f64, len: usize) -> shg_status {
    guard(|| fill(&coeffs_ref(coeffs, "coeffs")?.values, values, len, "values"))
}

/// The conventions of the set as JSON (basis, phase, index rule, lmax, filter, frame, angle
/// names), the same text as the sidecar of a coefficient file.
#[no_mangle]
pub extern "C" fn shg_coeffs_conventions_json(coeffs: *const shg_coeffs, out_json: *mut *mut shg_string) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let o = out(out_json, "out_json")?;
        let text =
            serde_json::to_string(&c.conventions).map_err(|e| Error::Numeric(format!("conventions could not be written as JSON: {e}")))?;
        put(o, shg_string::new(text));
        Ok(())
    })
}

/// A new set with the Lanczos σ filter applied from degree `l0` (thesis eq. 2.24); the
/// filter is recorded in the conventions.
///
/// # Errors
/// `SHG_ERR_PARAM` when `l0 > lmax`, `SHG_ERR_MISMATCH` when the set is already filtered.
#[no_mangle]
pub extern "C" fn shg_coeffs_lanczos(coeffs: *const shg_coeffs, l0: usize, out_coeffs: *mut *mut shg_coeffs) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let o = out(out_coeffs, "out_coeffs")?;
        let f = filter::lanczos(c, l0)?;
        put(o, shg_coeffs { coeffs: f });
        Ok(())
    })
}

/// Energy per degree `E(l) = √(Σ_m (c_l^m)²)`, `l = 0..=lmax` (thesis eq. 2.18), into
/// `energy`, which holds `len ≥ lmax + 1` doubles (else `SHG_ERR_BAD_SIZE`).
#[no_mangle]
pub extern "C" fn shg_coeffs_energy_spectrum(coeffs: *const shg_coeffs, energy: *mut f64, len: usize) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        fill(&filter::energy_spectrum(&c.values), energy, len, "energy")
    })
}

/// The radius `r(θ, φ) = Σ c_i Y_i(θ, φ)` at `n` directions (`theta[k]` azimuth from +x,
/// `phi[k]` polar angle from +z, radians) into `r[0..n]`.
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT` (an array NULL with `n > 0`), `SHG_ERR_PARAM` for a non-finite
/// angle.
#[no_mangle]
pub extern "C" fn shg_coeffs_eval(coeffs: *const shg_coeffs, theta: *const f64, phi: *const f64, n: usize, r: *mut f64) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let t = slice(theta, n, "theta")?;
        let p = slice(phi, n, "phi")?;
        if let Some(k) = (0..n).find(|&k| !(t[k].is_finite() && p[k].is_finite())) {
            return Err(Error::Param(format!("direction {k} has a non-finite angle ({}, {})", t[k], p[k])).into());
        }
        let mut pe = PointEval::new(c.lmax());
        let vals: Vec<f64> = (0..n).map(|k| pe.eval(&c.values, t[k], p[k])).collect();
        fill(&vals, r, n, "r")
    })
}

/// Parses `.anm` text (NIST's complex-coefficient format; `len` bytes, no NUL needed) into a
/// real coefficient set in the input frame.
///
/// # Errors
/// `SHG_ERR_PARSE` naming the line (malformed line, wrong `(n, m)` label, incomplete last
/// degree, not UTF-8), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_coeffs_parse_anm(text: *const std::ffi::c_char, len: usize, out_coeffs: *mut *mut shg_coeffs) -> shg_status {
    guard(|| {
        let o = out(out_coeffs, "out_coeffs")?;
        let s = super::text_arg(text, len, "text", ".anm text")?;
        put(o, shg_coeffs { coeffs: crate::io::anm::parse_anm(s, "<memory>")? });
        Ok(())
    })
}

/// Reads an `.anm` file.
///
/// # Errors
/// `SHG_ERR_IO` (unreadable; the message has the path), as `shg_coeffs_parse_anm`.
#[no_mangle]
pub extern "C" fn shg_coeffs_read_anm(path: *const std::ffi::c_char, out_coeffs: *mut *mut shg_coeffs) -> shg_status {
    guard(|| {
        let p = super::path_arg(path, "path")?;
        let o = out(out_coeffs, "out_coeffs")?;
        put(o, shg_coeffs { coeffs: crate::io::anm::read_anm(&p)? });
        Ok(())
    })
}

/// The set as `.anm` text (10 decimals, as NIST writes them).
#[no_mangle]
pub extern "C" fn shg_coeffs_format_anm(coeffs: *const shg_coeffs, out_text: *mut *mut shg_string) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let o = out(out_text, "out_text")?;
        put(o, shg_string::new(crate::io::anm::format_anm(c)));
        Ok(())
    })
}

/// Writes the set as an `.anm` file (atomically: the file is complete or absent).
///
/// # Errors
/// `SHG_ERR_IO` with the path, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_coeffs_write_anm(coeffs: *const shg_coeffs, path: *const std::ffi::c_char) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let p = super::path_arg(path, "path")?;
        crate::io::anm::write_anm(&p, c)?;
        Ok(())
    })
}

/// The surface `r(θ, φ)` as a closed mesh on a geodesic sphere of `20·resolution²` triangles
/// (`resolution` in 1..=1000), in the coefficients' frame.
///
/// # Errors
/// `SHG_ERR_PARAM` for a resolution out of range, `SHG_ERR_NUMERIC` where r ≤ 0 (the series
/// is not a radial function there), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_coeffs_reconstruct(
    coeffs: *const shg_coeffs,
    resolution: usize,
    out_mesh: *mut *mut super::mesh::shg_mesh,
) -> shg_status {
    guard(|| {
        let c = coeffs_ref(coeffs, "coeffs")?;
        let o = out(out_mesh, "out_mesh")?;
        put(o, super::mesh::shg_mesh { mesh: crate::reconstruct::reconstruct(c, resolution)? });
        Ok(())
    })
}
