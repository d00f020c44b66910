//! The tables the library owns, exported so that hosts list them instead of keeping copies
//! (rustls-ffi's `rustls_all_ciphersuites_len()` + `_get_entry(i)`): the descriptor columns
//! of `shgrain describe` (name, unit, order) and the values of a `shg_descriptors` in that
//! order, the DEM formats of `export-dem --format` by their `SHG_DEM_*` code, the defaults
//! of `describe` and `fit`, and the one frame transform (`Frame::to_world`).
//!
//! Every string returned here is static and NUL-terminated; do not free it.

use std::ffi::{c_char, CString};
use std::sync::OnceLock;

use super::descriptors::shg_descriptors;
use super::frame::shg_frame;
use super::{arg, fill, guard, guard_value, out, shg_status, slice};
use crate::dem::Format;
use crate::descriptors::{Descriptors, ShOptions, COLUMNS, COLUMN_COUNT};
use crate::fit::FitOptions;
use crate::frame::Frame;

/// NUL-terminated copies of static names, made once.
fn c_strings(cell: &'static OnceLock<Vec<CString>>, names: impl Iterator<Item = &'static str>) -> &'static [CString] {
    cell.get_or_init(|| names.map(|n| CString::new(n).expect("table names hold no NUL")).collect())
}

/// Entry `i` of a static string table, NULL past its end.
fn entry(table: &'static [CString], i: usize) -> *const c_char {
    table.get(i).map_or(std::ptr::null(), |s| s.as_ptr())
}

/// The number of descriptor columns (`shgrain describe`'s CSV columns after `name,repr`).
#[no_mangle]
pub extern "C" fn shg_descriptor_count() -> usize {
    COLUMN_COUNT
}

/// The name of descriptor column `i` (`"volume"`, `"EI"`, ...; `shgrain describe`'s CSV header),
/// NULL when `i ≥ shg_descriptor_count()`.
#[no_mangle]
pub extern "C" fn shg_descriptor_name(i: usize) -> *const c_char {
    static NAMES: OnceLock<Vec<CString>> = OnceLock::new();
    guard_value(std::ptr::null(), || entry(c_strings(&NAMES, COLUMNS.iter().map(|c| c.name)), i))
}

/// The unit of descriptor column `i` in the input's length unit (`"1"`, `"length"`,
/// `"length^2"`, `"length^3"`, `"length^5"`, `"1/length"`, `"1/length^2"`), NULL when
/// `i ≥ shg_descriptor_count()`.
#[no_mangle]
pub extern "C" fn shg_descriptor_unit(i: usize) -> *const c_char {
    static UNITS: OnceLock<Vec<CString>> = OnceLock::new();
    guard_value(std::ptr::null(), || entry(c_strings(&UNITS, COLUMNS.iter().map(|c| c.unit)), i))
}

/// The values of `descriptors` in column order (`shg_descriptor_name(i)` names `out_values[i]`),
/// as `shgrain describe` writes its row; `len` ≥ `shg_descriptor_count()`.
///
/// # Errors
/// `SHG_ERR_BAD_SIZE` for a short buffer, `SHG_ERR_PARAM` for an unknown `repr` code,
/// `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_descriptors_values(descriptors: *const shg_descriptors, out_values: *mut f64, len: usize) -> shg_status {
    guard(|| {
        let d = Descriptors::try_from(arg(descriptors, "descriptors")?)?;
        fill(&d.values(), out_values, len, "out_values")
    })
}

/// Moves the points of SH descriptors computed in `frame` (a fit's principal frame) to world
/// coordinates, as `shgrain describe` reports a mesh's SH row: the centroid and the
/// inscribed-sphere centre by `shg_frame_to_world`; every other value is frame-independent.
///
/// # Errors
/// `SHG_ERR_PARAM` for an unknown `repr` code, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_descriptors_to_world(descriptors: *mut shg_descriptors, frame: *const shg_frame) -> shg_status {
    guard(|| {
        let f = Frame::from(arg(frame, "frame")?);
        let o = out(descriptors, "descriptors")?;
        let mut d = Descriptors::try_from(&*o)?;
        d.to_world(&f);
        *o = shg_descriptors::from(&d);
        Ok(())
    })
}

/// A point of `frame` (3 doubles) in world coordinates, `Rᵀ·q + centroid` (`Frame::to_world`;
/// `out_point` may be `point`).
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_frame_to_world(frame: *const shg_frame, point: *const f64, out_point: *mut f64) -> shg_status {
    guard(|| {
        let f = Frame::from(arg(frame, "frame")?);
        let q = slice(point, 3, "point")?;
        let p = f.to_world([q[0], q[1], q[2]]);
        fill(&p, out_point, 3, "out_point")
    })
}

/// The number of DEM formats; their codes are `0..count` (`SHG_DEM_*`).
#[no_mangle]
pub extern "C" fn shg_dem_format_count() -> usize {
    Format::ALL.len()
}

/// The name of DEM format `code` (`"liggghts"`, ...: `shgrain export-dem --format`), NULL for
/// an unknown code.
#[no_mangle]
pub extern "C" fn shg_dem_format_name(code: u32) -> *const c_char {
    static NAMES: OnceLock<Vec<CString>> = OnceLock::new();
    guard_value(std::ptr::null(), || entry(c_strings(&NAMES, Format::ALL.iter().map(|f| f.name())), code as usize))
}

/// The default grid oversampling of SH descriptors (`shgrain describe --oversampling`; 3).
#[no_mangle]
pub extern "C" fn shg_describe_oversampling_default() -> f64 {
    ShOptions::default().oversampling
}

/// The default SH degree of a fit (`shgrain fit --lmax`; 20). The range is
/// `0..=shg_fit_lmax_max()`.
#[no_mangle]
pub extern "C" fn shg_fit_lmax_default() -> usize {
    FitOptions::default().lmax
}

/// The default Gauss–Legendre oversampling of a fit (`shgrain fit --oversampling`; 2).
#[no_mangle]
pub extern "C" fn shg_fit_oversampling_default() -> f64 {
    match FitOptions::default().sampling {
        crate::fit::RaySampling::GaussLegendre { oversampling } => oversampling,
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    fn s(p: *const c_char) -> &'static str {
        assert!(!p.is_null());
        // SAFETY: static NUL-terminated strings of this module.
        unsafe { CStr::from_ptr(p) }.to_str().unwrap()
    }

    #[test]
    fn tables_are_the_core_tables() {
        assert_eq!(shg_descriptor_count(), COLUMNS.len());
        for (i, c) in COLUMNS.iter().enumerate() {
            assert_eq!(s(shg_descriptor_name(i)), c.name);
            assert_eq!(s(shg_descriptor_unit(i)), c.unit);
        }
        assert!(shg_descriptor_name(COLUMN_COUNT).is_null() && shg_descriptor_unit(usize::MAX).is_null());
        for (code, f) in Format::ALL.iter().enumerate() {
            assert_eq!(s(shg_dem_format_name(code as u32)), f.name());
        }
        assert!(shg_dem_format_name(Format::ALL.len() as u32).is_null());
        assert_eq!([super::super::dem::SHG_DEM_LIGGGHTS, super::super::dem::SHG_DEM_MERCURYDPM], [0, Format::ALL.len() as u32 - 1]);
        assert_eq!((shg_describe_oversampling_default(), shg_fit_lmax_default(), shg_fit_oversampling_default()), (3.0, 20, 2.0));
    }

    #[test]
    fn values_follow_the_columns_and_to_world_moves_the_points() {
        let mut d = shg_descriptors { repr: 1, volume: 2.0, area: 3.0, centroid: [0.5, 0.0, 0.0], ..Default::default() };
        d.inscribed_center = [0.0, 0.25, 0.0];
        d.corner_fraction = 0.125;
        let mut v = [0.0; COLUMN_COUNT];
        assert_eq!(shg_descriptors_values(&d, v.as_mut_ptr(), v.len()), super::super::SHG_OK);
        assert_eq!((v[0], v[1], v[2], v[22], v[24]), (2.0, 3.0, 0.5, 0.25, 0.125));
        assert_eq!(shg_descriptors_values(&d, v.as_mut_ptr(), 3), super::super::SHG_ERR_BAD_SIZE);
        // a frame rotated 90° about z and moved: local x is world y
        let f = shg_frame { centroid: [1.0, 2.0, 3.0], rotation: [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0], ..Default::default() };
        assert_eq!(shg_descriptors_to_world(&mut d, &f), super::super::SHG_OK);
        assert_eq!(d.centroid, [1.0, 2.5, 3.0]);
        assert_eq!(d.inscribed_center, [0.75, 2.0, 3.0]);
        let mut p = [0.0; 3];
        assert_eq!(shg_frame_to_world(&f, [0.0, 0.0, 1.0].as_ptr(), p.as_mut_ptr()), super::super::SHG_OK);
        assert_eq!(p, [1.0, 2.0, 4.0]);
        d.repr = 7;
        assert_eq!(shg_descriptors_values(&d, v.as_mut_ptr(), v.len()), super::super::SHG_ERR_PARAM);
    }
}
