//! Real orthonormal spherical harmonics: conventions, coefficient sets and transforms.
//!
//! # Conventions (they travel with every [`Coeffs`] as [`Conventions`])
//! * Angles (thesis eq. 2.13): `θ ∈ [0, 2π)` is the **azimuth** from +x, `φ ∈ [0, π]` the
//!   **polar** angle from +z; the direction is `(cos θ sin φ, sin θ sin φ, cos φ)`.
//! * Basis (thesis eq. 2.15), real and orthonormal on the unit sphere, **without** the
//!   Condon–Shortley phase:
//!   `Y_l^m = √2 C(l,m) P_l^m(cos φ) cos(mθ)` for m > 0, `Y_l^0 = C(l,0) P_l^0(cos φ)`,
//!   `Y_l^{−m} = √2 C(l,m) P_l^m(cos φ) sin(mθ)` for m > 0, with
//!   `C(l,m) = √((2l+1)/(4π) (l−m)!/(l+m)!)` and `P_l^m(x) = (1−x²)^{m/2} dᵐ/dxᵐ P_l(x)`
//!   (so `Y_1^1, Y_1^{−1}, Y_1^0` are `+√(3/4π)` times x, y, z). A sphere of radius R has
//!   `c_0 = √(4π) R` and every other coefficient 0.
//! * Flat index (thesis eq. 4.5): `i = l² + l + m`, `i = 0 … (lmax+1)² − 1`.
//! * Frame: coefficients of a fitted grain are in its principal frame (see
//!   [`crate::frame`]); analytic shapes are in their own axes.
//!
//! Modules: [`legendre`] (normalised associated Legendre functions and their φ-derivatives),
//! [`grid`] (the Gauss–Legendre × uniform node grid), [`transform`] (the analysis/synthesis
//! plan on that grid: analysis with an FFT in θ, synthesis on grids and at points, with
//! derivatives), [`elements`] (the thesis's element rules of eq. 2.23: nodes and weights), [`filter`] (Lanczos σ, energy spectrum, L² error),
//! [`analytic`] (radial functions of analytic shapes), [`rotate`] (exact rotation by Wigner-D
//! matrices), [`principal`] (a series moved into its principal frame, the rule of `fit`).

pub mod analytic;
pub mod complex;
pub mod elements;
pub mod filter;
pub mod grid;
pub mod legendre;
pub mod principal;
pub mod rotate;
pub mod transform;

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Number of coefficients up to degree `lmax`: `(lmax+1)²`.
#[inline]
pub const fn n_coeffs(lmax: usize) -> usize {
    (lmax + 1) * (lmax + 1)
}

/// Flat index `i = l² + l + m` of `(l, m)`, `|m| ≤ l`.
#[inline]
pub const fn index(l: usize, m: isize) -> usize {
    ((l * l + l) as isize + m) as usize
}

/// `(l, m)` of the flat index `i` (thesis eq. 4.6).
#[inline]
pub fn degree_order(i: usize) -> (usize, isize) {
    let mut l = (i as f64).sqrt() as usize;
    while l * l > i {
        l -= 1;
    }
    while (l + 1) * (l + 1) <= i {
        l += 1;
    }
    (l, i as isize - (l * l + l) as isize)
}

/// The degree `lmax` whose coefficient count is `n`, if `n` is a perfect square.
pub fn lmax_of_len(n: usize) -> Option<usize> {
    let l = (n as f64).sqrt().round() as usize;
    (l * l == n && l > 0).then(|| l - 1)
}

/// A filter that was applied to a coefficient set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FilterKind {
    /// No filter.
    None,
    /// Lanczos σ factor of thesis eq. 2.24 from degree `l0` up to the set's `lmax`.
    Lanczos {
        /// First degree the factor is applied to.
        l0: usize,
    },
}

/// The frame coefficients are expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameKind {
    /// The grain's principal frame (centroid at the origin, a < b < c along x, y, z).
    Principal,
    /// The input's own coordinates (analytic shapes, `.anm` files as given).
    Input,
}

/// The length unit of a grain's coordinates (`"m"`, `"mm"`, `"um"` in files). Optional in
/// [`Conventions`]: absent means unknown (files written before the field existed, `.anm`
/// files, which carry no unit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Metres.
    #[serde(rename = "m")]
    M,
    /// Millimetres.
    #[serde(rename = "mm")]
    Mm,
    /// Micrometres.
    #[serde(rename = "um")]
    Um,
}

impl LengthUnit {
    /// Every unit, in the order of their C ABI codes (1, 2, 3; 0 = unknown).
    pub const ALL: [LengthUnit; 3] = [LengthUnit::M, LengthUnit::Mm, LengthUnit::Um];

    /// Metres per unit (1, 1e-3, 1e-6).
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Mm => 1e-3,
            LengthUnit::Um => 1e-6,
        }
    }

    /// The file and command-line name (`m`, `mm`, `um`).
    pub fn name(self) -> &'static str {
        match self {
            LengthUnit::M => "m",
            LengthUnit::Mm => "mm",
            LengthUnit::Um => "um",
        }
    }

    /// The unit named `s` (`m`, `mm`, `um`; `µm` too).
    ///
    /// # Errors
    /// [`Error::Param`] naming the accepted names.
    pub fn parse(s: &str) -> Result<LengthUnit> {
        match s {
            "m" => Ok(LengthUnit::M),
            "mm" => Ok(LengthUnit::Mm),
            "um" | "µm" => Ok(LengthUnit::Um),
            _ => Err(Error::Param(format!("length unit {s:?}: use m, mm or um"))),
        }
    }
}

/// Everything needed to interpret a coefficient vector; written beside every coefficient file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Conventions {
    /// Always `"real-orthonormal"` (thesis eq. 2.15).
    pub basis: String,
    /// Whether the Condon–Shortley phase `(−1)^m` is in the basis: always `false` here.
    pub condon_shortley_phase: bool,
    /// Always `"i = l*l + l + m"` (thesis eq. 4.5).
    pub index: String,
    /// Highest degree.
    pub lmax: usize,
    /// Filter applied to the values.
    pub filter: FilterKind,
    /// Frame of the values.
    pub frame: FrameKind,
    /// Angle names: `"theta = azimuth from +x in [0, 2pi), phi = polar angle from +z"`.
    pub angles: String,
    /// Length unit of the radii (`"m"`, `"mm"`, `"um"`); absent (the default) = unknown, and
    /// then not written, so sidecars without it read and write as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<LengthUnit>,
}

impl Conventions {
    /// The conventions of this library for degree `lmax`, unfiltered, in `frame`.
    pub fn new(lmax: usize, frame: FrameKind) -> Self {
        Conventions {
            basis: "real-orthonormal".into(),
            condon_shortley_phase: false,
            index: "i = l*l + l + m".into(),
            lmax,
            filter: FilterKind::None,
            frame,
            angles: "theta = azimuth from +x in [0, 2pi), phi = polar angle from +z".into(),
            units: None,
        }
    }

    /// Checks that a set read from a file follows this library's basis and index rule.
    ///
    /// # Errors
    /// [`Error::Mismatch`] naming the field that differs.
    pub fn check_supported(&self) -> Result<()> {
        if self.basis != "real-orthonormal" || self.condon_shortley_phase || self.index != "i = l*l + l + m" {
            return Err(Error::Mismatch(format!(
                "unsupported coefficient convention (basis {:?}, Condon-Shortley {}, index {:?}); \
                 shgrain reads real orthonormal coefficients without the phase, i = l*l+l+m",
                self.basis, self.condon_shortley_phase, self.index
            )));
        }
        Ok(())
    }
}

/// A set of real SH coefficients with its conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct Coeffs {
    /// `c_i`, `i = l² + l + m`, length `(lmax+1)²`.
    pub values: Vec<f64>,
    /// How to read `values`.
    pub conventions: Conventions,
}

impl Coeffs {
    /// Coefficients from values, checking the length against `lmax` and that all are finite.
    ///
    /// # Errors
    /// [`Error::Mismatch`] for a wrong length, [`Error::Numeric`] for a NaN or infinite value.
    pub fn new(values: Vec<f64>, conventions: Conventions) -> Result<Self> {
        let n = n_coeffs(conventions.lmax);
        if values.len() != n {
            return Err(Error::Mismatch(format!("{} coefficients given for lmax {} (which needs {n})", values.len(), conventions.lmax)));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            let (l, m) = degree_order(i);
            return Err(Error::Numeric(format!("coefficient c{i} (l={l}, m={m}) is {}", values[i])));
        }
        Ok(Coeffs { values, conventions })
    }

    /// Zero coefficients of degree `lmax` in `frame`.
    pub fn zeros(lmax: usize, frame: FrameKind) -> Self {
        Coeffs { values: vec![0.0; n_coeffs(lmax)], conventions: Conventions::new(lmax, frame) }
    }

    /// Highest degree.
    pub fn lmax(&self) -> usize {
        self.conventions.lmax
    }

    /// `c_l^m`.
    pub fn get(&self, l: usize, m: isize) -> f64 {
        self.values[index(l, m)]
    }

    /// The same set cut (or zero-padded) to degree `lmax`.
    pub fn truncated(&self, lmax: usize) -> Coeffs {
        let mut values = vec![0.0; n_coeffs(lmax)];
        let n = values.len().min(self.values.len());
        values[..n].copy_from_slice(&self.values[..n]);
        let mut conventions = self.conventions.clone();
        conventions.lmax = lmax;
        Coeffs { values, conventions }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trip() {
        for l in 0..60usize {
            for m in -(l as isize)..=(l as isize) {
                let i = index(l, m);
                assert_eq!(degree_order(i), (l, m));
            }
        }
        assert_eq!(index(0, 0), 0);
        assert_eq!(index(1, -1), 1);
        assert_eq!(index(2, 2), 8);
        assert_eq!(lmax_of_len(441), Some(20));
        assert_eq!(lmax_of_len(440), None);
    }

    #[test]
    fn rejects_bad_values() {
        assert!(Coeffs::new(vec![0.0; 5], Conventions::new(1, FrameKind::Input)).is_err());
        let mut v = vec![0.0; 4];
        v[2] = f64::NAN;
        let e = Coeffs::new(v, Conventions::new(1, FrameKind::Input)).unwrap_err();
        assert!(e.to_string().contains("c2"), "{e}");
    }
}
