//! Manufactured grain populations with known distributions (thesis 4.1, Tables 4.1 and 4.2).
//!
//! Every grain has a size `L = V^{1/3} ~ U(1, 10)` and shape parameters drawn from its
//! family's table. Ellipsoid families use eq. 4.1 (semi-axes `a = A`, `b = A/r_F`,
//! `c = A/(r_F r_E)` along x, y, z, so `a ≤ b ≤ c`); superquadric families use eq. 4.3 with
//! the same semi-axes. The scale `A` follows from `V = L³`:
//! * ellipsoid: `V = (4π/3) A³ / (r_F² r_E)`, so `A = L (3 r_E r_F² / (4π))^{1/3}`
//!   (the printed eq. 4.2 has `1/L` and the fraction inverted; this is the derivation);
//! * superquadric: `V = A³ v(r_E, r_F, ε1, ε2)` with `v` = [`superquadric_volume`] at `A = 1`
//!   (Jaklič's Beta-function formula; the printed eq. 4.4 has `ε1/2 + ε2` for `ε1/2 + 1`).
//!
//! | family | r_E | r_F | ε1 | ε2 |
//! |---|---|---|---|---|
//! | spheroid | U(0.8, 1) | U(0.8, 1) | (1) | (1) |
//! | prolate | U(0.4, 0.6) | U(0.75, 1) | (1) | (1) |
//! | oblate | U(0.75, 1) | U(0.4, 0.6) | (1) | (1) |
//! | cube | U(0.8, 1) | 1 | U(0.2, 0.75) | = ε1 |
//! | cylinder | U(0.8, 1) | 1 | U(0.1, 0.5) | 1 |
//! | diamond | U(0.6, 1) | U(0.6, 1) | U(1, 2) | U(1, 2) |
//! | box | U(0.6, 1) | U(0.6, 1) | U(0.2, 1) | U(0.2, 1) |
//!
//! Reproducibility: grain k of a family draws from its own ChaCha8 stream
//! `(seed, stream = family id · 2³² + k)`, in the order L, r_E, r_F, ε1, ε2 (only the
//! distributed ones), so a family's grains are the same alone or inside a mixture and do not
//! depend on the thread count.

use crate::error::{Error, Result};
use crate::sh::analytic::{superquadric_volume, Shape};
use crate::sh::transform::Transform;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A manufactured family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// Near-spheres (Table 4.1).
    Spheroid,
    /// Elongated ellipsoids (Table 4.1).
    Prolate,
    /// Flat ellipsoids (Table 4.1).
    Oblate,
    /// Rounded cubes (Table 4.2).
    Cube,
    /// Rounded cylinders (Table 4.2).
    Cylinder,
    /// Non-convex diamonds, ε > 1 (Table 4.2).
    Diamond,
    /// Rounded boxes (Table 4.2).
    Box,
}

impl Family {
    /// The support of the family's free shape parameters (thesis Tables 4.1, 4.2): names,
    /// lower and upper bounds, in the order [`GrainParams::sample`] draws them. Parameters
    /// not listed are fixed (`r_F = 1` for cubes and cylinders, `ε2 = ε1` for cubes, `ε2 = 1`
    /// for cylinders, `ε1 = ε2 = 1` for ellipsoids; [`Family::full_params`]).
    pub fn support(self) -> (&'static [&'static str], &'static [(f64, f64)]) {
        match self {
            Family::Spheroid => (&["rE", "rF"], &[(0.8, 1.0), (0.8, 1.0)]),
            Family::Prolate => (&["rE", "rF"], &[(0.4, 0.6), (0.75, 1.0)]),
            Family::Oblate => (&["rE", "rF"], &[(0.75, 1.0), (0.4, 0.6)]),
            Family::Cube => (&["rE", "e1"], &[(0.8, 1.0), (0.2, 0.75)]),
            Family::Cylinder => (&["rE", "e1"], &[(0.8, 1.0), (0.1, 0.5)]),
            Family::Diamond => (&["rE", "rF", "e1", "e2"], &[(0.6, 1.0), (0.6, 1.0), (1.0, 2.0), (1.0, 2.0)]),
            Family::Box => (&["rE", "rF", "e1", "e2"], &[(0.6, 1.0), (0.6, 1.0), (0.2, 1.0), (0.2, 1.0)]),
        }
    }

    /// `(rE, rF, ε1, ε2)` of the member with free parameters `p` (as [`Family::support`]
    /// lists them).
    pub fn full_params(self, p: &[f64]) -> (f64, f64, f64, f64) {
        match self {
            Family::Spheroid | Family::Prolate | Family::Oblate => (p[0], p[1], 1.0, 1.0),
            Family::Cube => (p[0], 1.0, p[1], p[1]),
            Family::Cylinder => (p[0], 1.0, p[1], 1.0),
            Family::Diamond | Family::Box => (p[0], p[1], p[2], p[3]),
        }
    }

    /// All families, in the thesis's order.
    pub const ALL: [Family; 7] =
        [Family::Spheroid, Family::Prolate, Family::Oblate, Family::Cube, Family::Cylinder, Family::Diamond, Family::Box];

    /// Lower-case name (`spheroid`, ..., `box`).
    pub fn name(self) -> &'static str {
        match self {
            Family::Spheroid => "spheroid",
            Family::Prolate => "prolate",
            Family::Oblate => "oblate",
            Family::Cube => "cube",
            Family::Cylinder => "cylinder",
            Family::Diamond => "diamond",
            Family::Box => "box",
        }
    }

    /// Parses a family name (also accepts the plural).
    ///
    /// # Errors
    /// [`Error::Param`] listing the valid names.
    pub fn parse(s: &str) -> Result<Family> {
        let t = s.trim().to_ascii_lowercase();
        let t = t.strip_suffix("es").filter(|b| *b == "box").or_else(|| t.strip_suffix('s')).unwrap_or(&t).to_string();
        Family::ALL.into_iter().find(|f| f.name() == t).ok_or_else(|| {
            Error::Param(format!("unknown family {s:?}: expected one of spheroid, prolate, oblate, cube, cylinder, diamond, box"))
        })
    }

    /// Number of sampled degrees of freedom, size included (Table 5.1's first row).
    pub fn degrees_of_freedom(self) -> usize {
        match self {
            Family::Diamond | Family::Box => 5,
            _ => 3,
        }
    }

    fn id(self) -> u64 {
        Family::ALL.iter().position(|&f| f == self).unwrap_or(0) as u64
    }

    /// Whether the family is an ellipsoid (eq. 4.1) rather than a superquadric (eq. 4.3).
    pub fn is_ellipsoid(self) -> bool {
        matches!(self, Family::Spheroid | Family::Prolate | Family::Oblate)
    }
}

/// The generating parameters of one manufactured grain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GrainParams {
    /// Family.
    pub family: Family,
    /// Characteristic length `L = V^{1/3}` (length units).
    pub l: f64,
    /// Scale `A`: the semi-axis along x (length units).
    pub a: f64,
    /// `r_E`.
    pub re: f64,
    /// `r_F`.
    pub rf: f64,
    /// `ε1` (1 for ellipsoids).
    pub e1: f64,
    /// `ε2` (1 for ellipsoids).
    pub e2: f64,
}

impl GrainParams {
    /// From the size L and the shape parameters, computing A so that the volume is L³.
    ///
    /// # Errors
    /// [`Error::Param`] for non-positive or non-finite parameters.
    pub fn new(family: Family, l: f64, re: f64, rf: f64, e1: f64, e2: f64) -> Result<GrainParams> {
        let a = if family.is_ellipsoid() {
            l * (3.0 * re * rf * rf / (4.0 * PI)).cbrt()
        } else {
            l / superquadric_volume(1.0, 1.0 / rf, 1.0 / (rf * re), e1, e2).cbrt()
        };
        let p = GrainParams { family, l, a, re, rf, e1, e2 };
        p.shape().validate()?;
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::Param(format!("L = {l} must be positive and finite")));
        }
        Ok(p)
    }

    /// The analytic shape (eq. 4.1 or 4.3).
    pub fn shape(&self) -> Shape {
        if self.family.is_ellipsoid() {
            Shape::Ellipsoid { a: self.a, b: self.a / self.rf, c: self.a / (self.rf * self.re) }
        } else {
            Shape::Superquadric { a: self.a, re: self.re, rf: self.rf, e1: self.e1, e2: self.e2 }
        }
    }

    /// Draws grain `k` of `family` from its own stream of `seed` (see the module doc).
    pub fn sample(family: Family, seed: u64, k: usize) -> GrainParams {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream((family.id() << 32) | (k as u64 & 0xffff_ffff));
        let l = rng.gen_range(1.0..10.0);
        // the free parameters in the table's order, each uniform on its range
        let p: Vec<f64> = family.support().1.iter().map(|&(lo, hi)| rng.gen_range(lo..hi)).collect();
        let (re, rf, e1, e2) = family.full_params(&p);
        // the table's ranges always give valid parameters
        GrainParams::new(family, l, re, rf, e1, e2).expect("table parameters are valid")
    }
}

/// A manufactured population: names, generating parameters and SH coefficients.
#[derive(Debug, Clone)]
pub struct Population {
    /// `<family>_<k>` for each grain.
    pub names: Vec<String>,
    /// Generating parameters, one per grain.
    pub params: Vec<GrainParams>,
    /// Coefficients, one row per grain, `(lmax + 1)²` columns, in the shape's own axes.
    pub coeffs: DMatrix<f64>,
    /// Degree of the coefficients.
    pub lmax: usize,
}

/// Manufactures `n` grains of each family in `families` (in that order) with coefficients up
/// to `lmax` by Gauss–Legendre quadrature of the analytic `r(θ, φ)` on a grid `oversampling`
/// times finer than the smallest exact one.
///
/// # Errors
/// [`Error::Empty`] for `n = 0` or no family; [`Error::Param`] for a bad lmax or oversampling.
///
/// # Performance
/// One transform plan shared by all grains; grains in parallel (rayon), results in order.
pub fn manufacture(families: &[Family], n: usize, seed: u64, lmax: usize, oversampling: f64) -> Result<Population> {
    if n == 0 || families.is_empty() {
        return Err(Error::Empty(format!("manufacture: {n} grains of {} families requested", families.len())));
    }
    let t = Transform::for_lmax(lmax, oversampling)?;
    let jobs: Vec<(Family, usize)> = families.iter().flat_map(|&f| (0..n).map(move |k| (f, k))).collect();
    let rows: Vec<Result<(GrainParams, Vec<f64>)>> = jobs
        .par_iter()
        .map(|&(f, k)| {
            let p = GrainParams::sample(f, seed, k);
            Ok((p, p.shape().coefficients_with(&t)?.values))
        })
        .collect();
    let d = crate::sh::n_coeffs(lmax);
    let mut coeffs = DMatrix::zeros(jobs.len(), d);
    let mut params = Vec::with_capacity(jobs.len());
    let mut names = Vec::with_capacity(jobs.len());
    for (j, (r, &(f, k))) in rows.into_iter().zip(&jobs).enumerate() {
        let (p, c) = r?;
        coeffs.row_mut(j).copy_from_slice(&c);
        params.push(p);
        names.push(format!("{}_{k}", f.name()));
    }
    Ok(Population { names, params, coeffs, lmax })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volume_is_l_cubed_for_every_family() {
        for f in Family::ALL {
            for k in 0..20 {
                let p = GrainParams::sample(f, 3, k);
                let v = p.shape().volume();
                assert!((v / p.l.powi(3) - 1.0).abs() < 1e-12, "{f:?} {k}: V = {v}, L³ = {}", p.l.powi(3));
            }
        }
    }

    #[test]
    fn ellipsoid_scale_matches_the_derived_eq_4_2() {
        // independent: V = 4/3 π a b c with a = A, b = A/rF, c = A/(rF rE)
        let p = GrainParams::new(Family::Prolate, 2.0, 0.5, 0.8, 1.0, 1.0).unwrap();
        let v = 4.0 / 3.0 * PI * p.a * (p.a / 0.8) * (p.a / (0.8 * 0.5));
        assert!((v - 8.0).abs() < 1e-12);
        // superquadric with ε1 = ε2 = 1 is the same ellipsoid
        let q = GrainParams::new(Family::Box, 2.0, 0.5, 0.8, 1.0, 1.0).unwrap();
        assert!((q.a - p.a).abs() < 1e-12);
    }

    #[test]
    fn draws_stay_in_the_tables_ranges() {
        let n = 2000;
        for f in Family::ALL {
            let ps: Vec<_> = (0..n).map(|k| GrainParams::sample(f, 11, k)).collect();
            let (re, rf, e1, e2) = match f {
                Family::Spheroid => ((0.8, 1.0), (0.8, 1.0), (1.0, 1.0), (1.0, 1.0)),
                Family::Prolate => ((0.4, 0.6), (0.75, 1.0), (1.0, 1.0), (1.0, 1.0)),
                Family::Oblate => ((0.75, 1.0), (0.4, 0.6), (1.0, 1.0), (1.0, 1.0)),
                Family::Cube => ((0.8, 1.0), (1.0, 1.0), (0.2, 0.75), (0.2, 0.75)),
                Family::Cylinder => ((0.8, 1.0), (1.0, 1.0), (0.1, 0.5), (1.0, 1.0)),
                Family::Diamond => ((0.6, 1.0), (0.6, 1.0), (1.0, 2.0), (1.0, 2.0)),
                Family::Box => ((0.6, 1.0), (0.6, 1.0), (0.2, 1.0), (0.2, 1.0)),
            };
            let inr = |v: f64, (lo, hi): (f64, f64)| v >= lo && v <= hi;
            for p in &ps {
                assert!(inr(p.l, (1.0, 10.0)) && inr(p.re, re) && inr(p.rf, rf) && inr(p.e1, e1) && inr(p.e2, e2), "{p:?}");
                if f == Family::Cube {
                    assert_eq!(p.e1, p.e2);
                }
            }
            // the mean of L ~ U(1, 10) is 5.5 with sd 2.6/√n ≈ 0.058
            let ml = ps.iter().map(|p| p.l).sum::<f64>() / n as f64;
            assert!((ml - 5.5).abs() < 0.25, "{f:?}: mean L = {ml}");
        }
    }

    #[test]
    fn reproducible_and_mixture_contains_the_family() {
        let a = manufacture(&[Family::Prolate], 5, 9, 6, 2.0).unwrap();
        let b = manufacture(&[Family::Cube, Family::Prolate], 5, 9, 6, 2.0).unwrap();
        assert_eq!(a.coeffs, b.coeffs.rows(5, 5).into_owned());
        assert_eq!(b.names[0], "cube_0");
        assert_eq!(b.params[7].family, Family::Prolate);
        assert!(manufacture(&[Family::Box], 0, 1, 6, 2.0).is_err());
        assert_eq!(Family::parse("Boxes").unwrap(), Family::Box);
        assert_eq!(Family::parse("cubes").unwrap(), Family::Cube);
        assert!(Family::parse("torus").is_err());
    }
}
