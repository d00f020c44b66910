//! Size / shape split of SH coefficients (thesis eq. 4.9 and its inverse eq. 4.40).
//!
//! `ĉ0 = c0` (the size: `c0 = √(4π)⟨r⟩`, in length units) and `ĉi = ci / c0` for `i ≥ 1`
//! (the *relative perturbations*, dimensionless and scale invariant).

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Checks that a coefficient matrix (rows = grains) is non-empty, finite and has `c0 > 0`.
///
/// # Errors
/// [`Error::Empty`] for no rows or no columns, [`Error::Numeric`] naming the first
/// non-finite entry (row, column), [`Error::Param`] naming the first row with `c0 ≤ 0`.
pub fn check_coefficients(c: &DMatrix<f64>) -> Result<()> {
    if c.nrows() == 0 || c.ncols() == 0 {
        return Err(Error::Empty(format!("coefficient matrix is {}×{}: no grains or no coefficients", c.nrows(), c.ncols())));
    }
    for j in 0..c.nrows() {
        for i in 0..c.ncols() {
            if !c[(j, i)].is_finite() {
                return Err(Error::Numeric(format!("grain {j} (row {j}): coefficient c{i} = {} is not finite", c[(j, i)])));
            }
        }
        if c[(j, 0)] <= 0.0 {
            return Err(Error::Param(format!("grain {j}: c0 = {} must be positive (c0 = √(4π)·mean radius)", c[(j, 0)])));
        }
    }
    Ok(())
}

/// `ĉ0 = c0`, `ĉi = ci / c0` (eq. 4.9), row by row; the result has the shape of `c`.
///
/// # Errors
/// As [`check_coefficients`].
pub fn normalize(c: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check_coefficients(c)?;
    let mut out = c.clone();
    for j in 0..c.nrows() {
        let c0 = c[(j, 0)];
        for i in 1..c.ncols() {
            out[(j, i)] = c[(j, i)] / c0;
        }
    }
    Ok(out)
}

/// The inverse of [`normalize`] (eq. 4.40): `c0 = ĉ0`, `ci = ĉ0 ĉi`. Does no checks.
pub fn denormalize(n: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = n.clone();
    for j in 0..n.nrows() {
        let c0 = n[(j, 0)];
        for i in 1..n.ncols() {
            out[(j, i)] = n[(j, i)] * c0;
        }
    }
    out
}

/// Splits normalised coefficients into the size column `ĉ0` and the relative perturbations
/// `ĉ1..ĉ{d−1}` (an `N × (d−1)` matrix, the thesis's `Ĉᵀ`).
pub fn split_size(n: &DMatrix<f64>) -> (DVector<f64>, DMatrix<f64>) {
    (n.column(0).into_owned(), n.columns(1, n.ncols() - 1).into_owned())
}

/// Joins a size vector and relative perturbations back into normalised coefficients
/// (the inverse of [`split_size`]).
///
/// # Errors
/// [`Error::Mismatch`] when the row counts differ.
pub fn join_size(size: &DVector<f64>, rel: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    if size.len() != rel.nrows() {
        return Err(Error::Mismatch(format!("{} sizes for {} rows of relative perturbations", size.len(), rel.nrows())));
    }
    let mut out = DMatrix::zeros(rel.nrows(), rel.ncols() + 1);
    out.column_mut(0).copy_from(size);
    out.columns_mut(1, rel.ncols()).copy_from(rel);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_scale_invariance() {
        let c = DMatrix::from_row_slice(2, 4, &[3.0, 0.3, -0.6, 0.9, 6.0, 0.6, -1.2, 1.8]);
        let n = normalize(&c).unwrap();
        // the second grain is the first scaled by 2: same relative perturbations, size doubled
        assert_eq!(n[(0, 0)], 3.0);
        assert_eq!(n[(1, 0)], 6.0);
        for i in 1..4 {
            assert!((n[(0, i)] - c[(0, i)] / 3.0).abs() < 1e-15);
            assert!((n[(0, i)] - n[(1, i)]).abs() < 1e-15);
        }
        let back = denormalize(&n);
        assert!((back - &c).abs().max() < 1e-15);
        let (s, r) = split_size(&n);
        assert_eq!(join_size(&s, &r).unwrap(), n);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(normalize(&DMatrix::zeros(0, 4)), Err(Error::Empty(_))));
        let mut c = DMatrix::from_element(2, 3, 1.0);
        c[(1, 2)] = f64::NAN;
        let e = normalize(&c).unwrap_err();
        assert!(matches!(e, Error::Numeric(ref m) if m.contains("grain 1") && m.contains("c2")), "{e}");
        c[(1, 2)] = 0.0;
        c[(0, 0)] = -1.0;
        assert!(matches!(normalize(&c), Err(Error::Param(_))));
    }
}
