//! Particle-size distributions (gradations) of DEM users: a sieve table (size → fraction passing)
//! or a log-normal law, by mass or by number, and the number distribution that sampling needs.
//!
//! # Conventions
//! * **Size** is the grain's equivalent-sphere diameter `d = (6V/π)^(1/3)`, in the length unit
//!   of the data (a gradation says nothing about units; the caller checks they agree). It is
//!   exact for any shape and scales linearly with the grain, so a drawn size fixes the scale of
//!   a drawn shape in closed form. A square-mesh sieve passes grains by their intermediate
//!   dimension, which for the grains of the shared sets is 0.9–1.2 d (users who need sieve
//!   sizes proper should convert their table first).
//! * **Fraction passing** `F(d)` is nondecreasing in `[0, 1]`. Sieve curves are by **mass**; a
//!   table may also be by **number** ([`Basis`]).
//! * A table is interpolated linearly in `ln d` between sieves (the semi-log sieve plot): each
//!   interval holds its share of the basis quantity spread uniformly in `ln d`. The share below
//!   the smallest sieve (`F(d_0) > 0`) has no stated distribution: it is left out and the rest
//!   renormalised ([`Gradation::fines_excluded`] says how much).
//! * A mass law converts to a number law by `n(d) ∝ m(d)/d³` (grains of similar shape, so mass
//!   ∝ d³): in each table interval exactly, and for the log-normal by the Hatch–Choate relation
//!   (number median `d50·exp(−3σ²)`, same `σ`).

use crate::error::{Error, Result};
use statrs::distribution::{ContinuousCDF, Normal};

/// What a fraction passing counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Basis {
    /// Fraction of the total mass (sieve analyses).
    Mass,
    /// Fraction of the number of grains.
    Number,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "law", rename_all = "lowercase")]
enum Law {
    /// Sieve sizes (strictly increasing) and the renormalised fractions passing (0 … 1).
    Table { sizes: Vec<f64>, passing: Vec<f64> },
    /// `ln d ~ N(ln d50, σ²)` in the stated basis.
    LogNormal { d50: f64, sigma: f64 },
}

/// A particle-size distribution; see the module documentation for conventions.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gradation {
    law: Law,
    /// The basis of the fractions given.
    pub basis: Basis,
    /// Fraction of the basis quantity below the smallest sieve, left out (tables only).
    pub fines_excluded: f64,
}

/// Number-basis probability of each table interval and the interval's number CDF shape.
fn number_weights(sizes: &[f64], passing: &[f64], basis: Basis) -> Vec<f64> {
    let mut w: Vec<f64> = sizes
        .windows(2)
        .zip(passing.windows(2))
        .map(|(d, f)| {
            let df = f[1] - f[0];
            match basis {
                Basis::Number => df,
                // mass uniform in ln d on [a, b]: number ∝ ∫ d^-3 d(ln d) = (a^-3 − b^-3)/3 per ln(b/a)
                Basis::Mass => {
                    if df == 0.0 {
                        0.0
                    } else {
                        df * (d[0].powi(-3) - d[1].powi(-3)) / (3.0 * (d[1] / d[0]).ln())
                    }
                }
            }
        })
        .collect();
    let s: f64 = w.iter().sum();
    w.iter_mut().for_each(|x| *x /= s);
    w
}

impl Gradation {
    /// A sieve table: `sizes` strictly increasing and positive, `passing` nondecreasing in
    /// `[0, 1]` with the last value 1 (fractions; percentages are the caller's to convert).
    ///
    /// # Errors
    /// [`Error::Param`] naming the first offending row (counted from 1): fewer than 2 rows,
    /// a non-finite or non-positive size, sizes not increasing, fractions outside `[0, 1]` or
    /// decreasing, a last fraction other than 1, or no mass/number between the sieves.
    pub fn from_passing(sizes: &[f64], passing: &[f64], basis: Basis) -> Result<Gradation> {
        if sizes.len() != passing.len() {
            return Err(Error::Param(format!("gradation: {} sizes but {} fractions passing", sizes.len(), passing.len())));
        }
        if sizes.len() < 2 {
            return Err(Error::Param("gradation: at least 2 sieve sizes are needed".into()));
        }
        for (i, (&d, &f)) in sizes.iter().zip(passing).enumerate() {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::Param(format!("gradation row {}: size {d} is not a positive number", i + 1)));
            }
            if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
                return Err(Error::Param(format!("gradation row {}: fraction passing {f} is outside [0, 1]", i + 1)));
            }
            if i > 0 && d <= sizes[i - 1] {
                return Err(Error::Param(format!("gradation row {}: sizes must increase (size {d} after {})", i + 1, sizes[i - 1])));
            }
            if i > 0 && f < passing[i - 1] {
                return Err(Error::Param(format!(
                    "gradation row {}: fractions passing must not decrease with size ({f} after {})",
                    i + 1,
                    passing[i - 1]
                )));
            }
        }
        let last = passing[passing.len() - 1];
        if (last - 1.0).abs() > 1e-9 {
            return Err(Error::Param(format!("gradation: the largest size must pass everything (fraction 1), got {last}")));
        }
        let f0 = passing[0];
        if f0 >= 1.0 {
            return Err(Error::Param("gradation: everything passes the smallest sieve: no sizes between the sieves".into()));
        }
        let p: Vec<f64> = passing.iter().map(|f| (f - f0) / (1.0 - f0)).collect();
        Ok(Gradation { law: Law::Table { sizes: sizes.to_vec(), passing: p }, basis, fines_excluded: f0 })
    }

    /// A log-normal law: `ln d ~ N(ln d50, σ²)` by `basis`.
    ///
    /// # Errors
    /// [`Error::Param`] unless `d50 > 0` and `0 < σ ≤ 3` (finite).
    pub fn lognormal(d50: f64, sigma: f64, basis: Basis) -> Result<Gradation> {
        if !(d50.is_finite() && d50 > 0.0) {
            return Err(Error::Param(format!("log-normal gradation: d50 = {d50} must be a positive size")));
        }
        if !(sigma.is_finite() && sigma > 0.0 && sigma <= 3.0) {
            return Err(Error::Param(format!("log-normal gradation: sigma = {sigma} (of ln d) must be in (0, 3]")));
        }
        Ok(Gradation { law: Law::LogNormal { d50, sigma }, basis, fines_excluded: 0.0 })
    }

    /// Number median and σ of a log-normal law (Hatch–Choate for a mass law).
    fn number_lognormal(&self) -> Option<(f64, f64)> {
        match &self.law {
            Law::LogNormal { d50, sigma } => Some(match self.basis {
                Basis::Number => (*d50, *sigma),
                Basis::Mass => (d50 * (-3.0 * sigma * sigma).exp(), *sigma),
            }),
            Law::Table { .. } => None,
        }
    }

    /// Sizes between which the distribution lives: the first and last sieve, or the number
    /// law's 1e-6 and 1 − 1e-6 quantiles for a log-normal.
    pub fn range(&self) -> (f64, f64) {
        match &self.law {
            Law::Table { sizes, .. } => (sizes[0], sizes[sizes.len() - 1]),
            Law::LogNormal { .. } => (self.number_quantile(1e-6), self.number_quantile(1.0 - 1e-6)),
        }
    }

    /// The size below which a fraction `u ∈ [0, 1]` of the **number** of grains lies.
    pub fn number_quantile(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if let Some((med, s)) = self.number_lognormal() {
            let z = Normal::new(0.0, 1.0).expect("unit normal").inverse_cdf(u.clamp(1e-300, 1.0 - 1e-16));
            return med * (s * z).exp();
        }
        let Law::Table { sizes, passing } = &self.law else { unreachable!("log-normal handled above") };
        let w = number_weights(sizes, passing, self.basis);
        let mut acc = 0.0;
        for (k, &wk) in w.iter().enumerate() {
            if wk > 0.0 && (u <= acc + wk || k == w.len() - 1) {
                let t = ((u - acc) / wk).clamp(0.0, 1.0);
                let (a, b) = (sizes[k], sizes[k + 1]);
                return match self.basis {
                    Basis::Number => a * (b / a).powf(t),
                    // number CDF in the interval ∝ a^-3 − d^-3
                    Basis::Mass => (a.powi(-3) - t * (a.powi(-3) - b.powi(-3))).powf(-1.0 / 3.0),
                };
            }
            acc += wk;
        }
        sizes[sizes.len() - 1]
    }

    /// Fraction of the **number** of grains smaller than `d`.
    pub fn number_cdf(&self, d: f64) -> f64 {
        if let Some((med, s)) = self.number_lognormal() {
            if d <= 0.0 {
                return 0.0;
            }
            return Normal::new(0.0, 1.0).expect("unit normal").cdf((d / med).ln() / s);
        }
        let Law::Table { sizes, passing } = &self.law else { unreachable!("log-normal handled above") };
        let w = number_weights(sizes, passing, self.basis);
        let mut acc = 0.0;
        for (k, &wk) in w.iter().enumerate() {
            let (a, b) = (sizes[k], sizes[k + 1]);
            if d < b {
                if d <= a {
                    return acc;
                }
                let t = match self.basis {
                    Basis::Number => (d / a).ln() / (b / a).ln(),
                    Basis::Mass => (a.powi(-3) - d.powi(-3)) / (a.powi(-3) - b.powi(-3)),
                };
                return acc + wk * t;
            }
            acc += wk;
        }
        1.0
    }

    /// Fraction passing `d` in the gradation's own basis (renormalised above the fines).
    pub fn passing(&self, d: f64) -> f64 {
        match &self.law {
            Law::LogNormal { d50, sigma } => {
                if d <= 0.0 {
                    0.0
                } else {
                    Normal::new(0.0, 1.0).expect("unit normal").cdf((d / d50).ln() / sigma)
                }
            }
            Law::Table { sizes, passing } => {
                if d <= sizes[0] {
                    return 0.0;
                }
                for k in 0..sizes.len() - 1 {
                    if d < sizes[k + 1] {
                        let t = (d / sizes[k]).ln() / (sizes[k + 1] / sizes[k]).ln();
                        return passing[k] + t * (passing[k + 1] - passing[k]);
                    }
                }
                1.0
            }
        }
    }

    /// Checks that the gradation lies within sizes `[lo, hi]` (e.g. those a model was fitted
    /// on); `what` names that range in the message.
    ///
    /// # Errors
    /// [`Error::Param`] naming both ranges when the gradation reaches outside.
    pub fn check_within(&self, lo: f64, hi: f64, what: &str) -> Result<()> {
        let (a, b) = self.range();
        let tol = 1e-9 * hi.abs().max(1.0);
        if a < lo - tol || b > hi + tol {
            return Err(Error::Param(format!(
                "the gradation spans sizes {a:.6} … {b:.6}, outside {what} {lo:.6} … {hi:.6} (equivalent-sphere diameters)"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean of `f` over the number law, by the midpoint rule on the quantile function.
    fn number_mean(g: &Gradation, f: impl Fn(f64) -> f64) -> f64 {
        let n = 200_000;
        (0..n).map(|i| f(g.number_quantile((i as f64 + 0.5) / n as f64))).sum::<f64>() / n as f64
    }

    #[test]
    fn mass_table_converts_to_the_number_law_exactly() {
        // mass passing from the number law: F_mass(d) = ∫_{<d} x³ dN / ∫ x³ dN
        let g = Gradation::from_passing(&[1.0, 2.0, 4.0, 8.0], &[0.0, 0.2, 0.7, 1.0], Basis::Mass).unwrap();
        let total = number_mean(&g, |x| x.powi(3));
        for (d, want) in [(2.0, 0.2), (4.0, 0.7), (8.0, 1.0), (2.0f64.sqrt() * 2.0, g.passing(2.0f64.sqrt() * 2.0))] {
            let below = number_mean(&g, |x| if x < d { x.powi(3) } else { 0.0 });
            assert!((below / total - want).abs() < 2e-4, "d {d}: {} vs {want}", below / total);
        }
        // quantile inverts the CDF
        for u in [0.01, 0.3, 0.5, 0.77, 0.999] {
            assert!((g.number_cdf(g.number_quantile(u)) - u).abs() < 1e-12, "{u}");
        }
    }

    #[test]
    fn lognormal_mass_law_follows_hatch_choate() {
        let g = Gradation::lognormal(2.0, 0.4, Basis::Mass).unwrap();
        // the mass median of the number law is d50: half the mass below 2.0
        let total = number_mean(&g, |x| x.powi(3));
        let below = number_mean(&g, |x| if x < 2.0 { x.powi(3) } else { 0.0 });
        assert!((below / total - 0.5).abs() < 1e-3, "{}", below / total);
        assert!((g.passing(2.0) - 0.5).abs() < 1e-15);
        let n = Gradation::lognormal(2.0, 0.4, Basis::Number).unwrap();
        assert!((n.number_quantile(0.5) - 2.0).abs() < 1e-12);
        assert!((g.number_quantile(0.5) - 2.0 * (-3.0 * 0.16f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn fines_are_left_out_and_renormalised() {
        let g = Gradation::from_passing(&[1.0, 2.0], &[0.25, 1.0], Basis::Number).unwrap();
        assert_eq!(g.fines_excluded, 0.25);
        assert!((g.number_quantile(0.5) - 2.0f64.sqrt()).abs() < 1e-12);
        assert_eq!(g.range(), (1.0, 2.0));
    }

    #[test]
    fn bad_tables_are_refused_with_the_row() {
        let e = Gradation::from_passing(&[1.0, 2.0, 3.0], &[0.0, 0.6, 0.5], Basis::Mass).unwrap_err();
        assert!(e.to_string().contains("row 3") && e.to_string().contains("decrease"), "{e}");
        let e = Gradation::from_passing(&[1.0, 0.5], &[0.0, 1.0], Basis::Mass).unwrap_err();
        assert!(e.to_string().contains("row 2") && e.to_string().contains("increase"), "{e}");
        assert!(Gradation::from_passing(&[1.0, 2.0], &[0.0, 0.9], Basis::Mass).is_err());
        assert!(Gradation::from_passing(&[1.0], &[1.0], Basis::Mass).is_err());
        assert!(Gradation::from_passing(&[1.0, 2.0], &[0.0, 1.5], Basis::Mass).is_err());
        assert!(Gradation::lognormal(-1.0, 0.3, Basis::Mass).is_err());
        assert!(Gradation::lognormal(1.0, 0.0, Basis::Mass).is_err());
        let g = Gradation::from_passing(&[1.0, 4.0], &[0.0, 1.0], Basis::Mass).unwrap();
        assert!(g.check_within(0.5, 5.0, "the model's sizes").is_ok());
        let e = g.check_within(2.0, 5.0, "the model's sizes").unwrap_err();
        assert!(e.to_string().contains("outside the model's sizes"), "{e}");
    }
}
