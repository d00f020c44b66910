//! `shg_population`: a named list of coefficient sets sharing one set of conventions (the
//! coefficient table of `shgrain`, a CSV with its JSON sidecar): the input of a model fit
//! and the output of sampling.

use super::coeffs::{coeffs_ref, shg_coeffs};
use super::string::shg_string;
use super::{arg, cstr_arg, guard, guard_value, out, path_arg, put, shg_status, FfiResult};
use crate::io::coeffs::{read_coeff_inputs, write_coeff_table, CoeffTable};
use crate::Error;
use std::ffi::c_char;

/// A population of grains owned by the library.
pub struct shg_population {
    /// `None` until the first grain sets the conventions.
    pub(crate) table: Option<CoeffTable>,
}

pub(crate) fn table_ref<'a>(p: *const shg_population, name: &'static str) -> FfiResult<&'a CoeffTable> {
    arg(p, name)?.table.as_ref().ok_or_else(|| Error::Empty("the population has no grains".into()).into())
}

fn row<'a>(p: *const shg_population, index: usize) -> FfiResult<(&'a CoeffTable, usize)> {
    let t = table_ref(p, "population")?;
    if index >= t.len() {
        return Err(Error::Param(format!("grain index {index} is out of range (the population has {} grains)", t.len())).into());
    }
    Ok((t, index))
}

/// An empty population; the first grain pushed sets its conventions.
#[no_mangle]
pub extern "C" fn shg_population_new(out_population: *mut *mut shg_population) -> shg_status {
    guard(|| {
        put(out(out_population, "out_population")?, shg_population { table: None });
        Ok(())
    })
}

/// Releases a population; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_population_free(population: *mut shg_population) {
    guard_value((), || super::drop_handle(population))
}

/// Appends a copy of `coeffs` named `name` (NUL-terminated UTF-8).
///
/// # Errors
/// `SHG_ERR_MISMATCH` when its lmax, filter or frame differ from the grains already in,
/// `SHG_ERR_PARAM` for an empty name or one with a comma, quote or line break (names are a
/// CSV column), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_population_push(population: *mut shg_population, name: *const c_char, coeffs: *const shg_coeffs) -> shg_status {
    guard(|| {
        let p = out(population, "population")?;
        let name = cstr_arg(name, "name")?;
        let c = coeffs_ref(coeffs, "coeffs")?;
        if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
            return Err(Error::Param(format!("grain name {name:?} must be non-empty, without commas, quotes or line breaks")).into());
        }
        match &mut p.table {
            Some(t) => t.push(name.to_string(), c)?,
            None => {
                let mut t = CoeffTable::new(c.conventions.clone());
                t.push(name.to_string(), c)?;
                p.table = Some(t);
            }
        }
        Ok(())
    })
}

/// Reads a coefficient CSV (with its `.json` sidecar) or one `.anm` file.
///
/// # Errors
/// `SHG_ERR_IO`, `SHG_ERR_PARSE` (the message names file and line), `SHG_ERR_EMPTY` for a
/// table without grains, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_population_read(path: *const c_char, out_population: *mut *mut shg_population) -> shg_status {
    guard(|| {
        let p = path_arg(path, "path")?;
        let o = out(out_population, "out_population")?;
        // the readers refuse a table without grains (`SHG_ERR_EMPTY`)
        put(o, shg_population { table: Some(read_coeff_inputs(&[p])?) });
        Ok(())
    })
}

/// Writes the population as a coefficient CSV and its `.json` sidecar (atomically).
///
/// # Errors
/// `SHG_ERR_IO` with the path, `SHG_ERR_EMPTY` for no grains, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_population_write(population: *const shg_population, path: *const c_char) -> shg_status {
    guard(|| {
        let t = table_ref(population, "population")?;
        let p = path_arg(path, "path")?;
        write_coeff_table(&p, t)?;
        Ok(())
    })
}

/// Number of grains (0 for NULL or an empty population).
#[no_mangle]
pub extern "C" fn shg_population_len(population: *const shg_population) -> usize {
    guard_value(0, || {
        // SAFETY: NULL or a live handle (caller's promise).
        unsafe { population.as_ref() }.and_then(|p| p.table.as_ref()).map_or(0, CoeffTable::len)
    })
}

/// A new coefficient handle with grain `index`'s coefficients.
///
/// # Errors
/// `SHG_ERR_PARAM` for an index out of range, `SHG_ERR_EMPTY`, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_population_get(population: *const shg_population, index: usize, out_coeffs: *mut *mut shg_coeffs) -> shg_status {
    guard(|| {
        let (t, i) = row(population, index)?;
        put(out(out_coeffs, "out_coeffs")?, shg_coeffs { coeffs: t.coeffs(i) });
        Ok(())
    })
}

/// The name of grain `index` as a text result.
///
/// # Errors
/// As `shg_population_get`.
#[no_mangle]
pub extern "C" fn shg_population_name(population: *const shg_population, index: usize, out_name: *mut *mut shg_string) -> shg_status {
    guard(|| {
        let (t, i) = row(population, index)?;
        put(out(out_name, "out_name")?, shg_string::new(t.names[i].clone()));
        Ok(())
    })
}
