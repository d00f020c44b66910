//! Size classes of a gradation and the graded template mix of a DEM assembly.
//!
//! A DEM code inserts copies of a finite set of templates, so a gradation
//! ([`crate::psd::Gradation`]) is met by size classes: `K` classes of equal **number**
//! probability `1/K`, class `c` holding the sizes between the number quantiles `c/K` and
//! `(c+1)/K` (the first class starts at the gradation's smallest size, the last ends at its
//! largest, [`Gradation::range`]). Each class is represented by one size `d_c`, the cube root
//! of the class's mean `d³`, so that every class carries exactly its expected share of the
//! solid volume (and mass) while its grains count `1/K` of the number; the inserted number
//! CDF then stays within `1/K` of the gradation's everywhere. Every template gets one scaled
//! copy per class (its equivalent-sphere diameter `(6V/π)^(1/3)` set to `d_c`), named
//! `<template>-d<c>`, with number fraction `p_t / K` (`p_t` the template's own fraction), so
//! shape and size are drawn independently. Sizes are in the data's length unit (that of the
//! templates); [`super::setup`] converts both to metres together.

use super::Template;
use crate::error::{Error, Result};
use crate::psd::Gradation;

/// Most size classes accepted (LIGGGHTS' material tables grow as the square of the
/// number of templates times classes).
pub const MAX_CLASSES: usize = 64;

/// Default number of size classes.
pub const DEFAULT_CLASSES: usize = 8;

/// Number-quantile points per class of the midpoint rule behind [`SizeClass::d`].
const POINTS_PER_CLASS: usize = 4096;

/// One size class (equivalent-sphere diameters, in the gradation's length unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SizeClass {
    /// Smallest size of the class.
    pub lo: f64,
    /// Largest size of the class.
    pub hi: f64,
    /// The size every grain of the class gets: `(E[d³ | class])^(1/3)`.
    pub d: f64,
    /// Number fraction of the class (`1/K`).
    pub fraction: f64,
}

/// The `k` equal-number size classes of `g` (see the module documentation). `E[d³ | class]`
/// is the midpoint rule on the number quantile function with 4096 points per class.
///
/// # Errors
/// [`Error::Param`] unless `1 ≤ k ≤` [`MAX_CLASSES`].
pub fn size_classes(g: &Gradation, k: usize) -> Result<Vec<SizeClass>> {
    if !(1..=MAX_CLASSES).contains(&k) {
        return Err(Error::Param(format!("--psd-classes {k} must be between 1 and {MAX_CLASSES}")));
    }
    let (lo, hi) = g.range();
    let m = POINTS_PER_CLASS;
    Ok((0..k)
        .map(|c| {
            let d3 = (0..m).map(|i| g.number_quantile((c as f64 + (i as f64 + 0.5) / m as f64) / k as f64).powi(3)).sum::<f64>() / m as f64;
            let a = if c == 0 { lo } else { g.number_quantile(c as f64 / k as f64) };
            let b = if c + 1 == k { hi } else { g.number_quantile((c + 1) as f64 / k as f64) };
            SizeClass { lo: a, hi: b, d: d3.cbrt(), fraction: 1.0 / k as f64 }
        })
        .collect())
}

/// Equivalent-sphere diameter `(6V/π)^(1/3)` of a template.
pub fn equivalent_diameter(t: &Template) -> f64 {
    (6.0 * t.volume / std::f64::consts::PI).cbrt()
}

/// The graded mix: for every class (outer) and template (inner), the template scaled to the
/// class size and its number fraction `fractions[t] · class.fraction` (`fractions` summing
/// to 1, one per template). Template `c·T + t` is template `t` in class `c`.
pub fn graded(templates: &[Template], fractions: &[f64], classes: &[SizeClass]) -> (Vec<Template>, Vec<f64>) {
    let mut out = Vec::with_capacity(templates.len() * classes.len());
    let mut frac = Vec::with_capacity(out.capacity());
    for (c, cl) in classes.iter().enumerate() {
        for (t, pt) in templates.iter().zip(fractions) {
            let mut s = t.scaled(cl.d / equivalent_diameter(t));
            s.name = format!("{}-d{c}", t.name);
            out.push(s);
            frac.push(pt * cl.fraction);
        }
    }
    (out, frac)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clump::Sphere;
    use crate::psd::Basis;
    use statrs::distribution::{ContinuousCDF, Normal};

    #[test]
    fn classes_carry_the_lognormal_volume_exactly_and_split_the_number_evenly() {
        // number law ln d ~ N(μ, σ²): E[d³ 1{a < d < b}] = e^{3μ + 9σ²/2} [Φ(z_b − 3σ) − Φ(z_a − 3σ)]
        let (d50, sigma) = (2.0, 0.4);
        let g = Gradation::lognormal(d50, sigma, Basis::Mass).unwrap();
        let mu = (d50 * (-3.0 * sigma * sigma).exp()).ln();
        let phi = |z: f64| Normal::new(0.0, 1.0).unwrap().cdf(z);
        let k = 8;
        let cl = size_classes(&g, k).unwrap();
        let mut total = 0.0;
        for (c, x) in cl.iter().enumerate() {
            let za = if c == 0 { f64::NEG_INFINITY } else { ((x.lo).ln() - mu) / sigma };
            let zb = if c + 1 == k { f64::INFINITY } else { ((x.hi).ln() - mu) / sigma };
            let exact = (3.0 * mu + 4.5 * sigma * sigma).exp() * (phi(zb - 3.0 * sigma) - phi(za - 3.0 * sigma)) * k as f64;
            // the midpoint rule in u: 1e-5 inside, the top class's tail beyond u = 1 − 1/(2·4096·8) costs 1e-3
            let tol = if c + 1 == k { 2e-3 } else { 1e-5 };
            assert!((x.d.powi(3) / exact - 1.0).abs() < tol, "class {c}: d³ {} vs exact {exact}", x.d.powi(3));
            assert!(x.lo < x.d && x.d < x.hi, "class {c}: {x:?}");
            // (statrs' inverse normal CDF and CDF agree to ~1e-9, not to rounding)
            let edge = g.number_cdf(x.lo) - c as f64 / k as f64;
            assert!(c == 0 || edge.abs() < 1e-6, "class {c}: lower edge at F = c/K {edge:+e}");
            total += x.d.powi(3) / k as f64;
        }
        // the whole law: E[d³] = e^{3μ + 9σ²/2}
        assert!((total / (3.0 * mu + 4.5 * sigma * sigma).exp() - 1.0).abs() < 3e-4, "{total}");
        assert!(size_classes(&g, 0).is_err() && size_classes(&g, MAX_CLASSES + 1).is_err());
    }

    #[test]
    fn graded_templates_have_the_class_sizes_and_fractions() {
        let a = Template::new("a", &[Sphere { c: [0.0; 3], r: 1.0 }, Sphere { c: [1.0, 0.0, 0.0], r: 0.7 }]).unwrap();
        let b = Template::new("b", &[Sphere { c: [0.0; 3], r: 0.5 }]).unwrap();
        // a table by number, uniform in ln d on [1, 4]: class c of 4 is [2^{c/2}, 2^{(c+1)/2}]
        let g = Gradation::from_passing(&[1.0, 4.0], &[0.0, 1.0], Basis::Number).unwrap();
        let cl = size_classes(&g, 4).unwrap();
        for (c, x) in cl.iter().enumerate() {
            let (lo, hi) = (2f64.powf(c as f64 / 2.0), 2f64.powf((c + 1) as f64 / 2.0));
            // E[d³] of a log-uniform law on [lo, hi]: (hi³ − lo³) / (3 ln(hi/lo))
            let exact = (hi.powi(3) - lo.powi(3)) / (3.0 * (hi / lo).ln());
            assert!((x.lo - lo).abs() < 1e-12 && (x.hi - hi).abs() < 1e-12, "{x:?}");
            assert!((x.d.powi(3) / exact - 1.0).abs() < 1e-7, "class {c}");
        }
        let (t, f) = graded(&[a.clone(), b.clone()], &[0.75, 0.25], &cl);
        assert_eq!(t.len(), 8);
        for (i, (ti, fi)) in t.iter().zip(&f).enumerate() {
            let (c, k) = (i / 2, i % 2);
            assert!((equivalent_diameter(ti) / cl[c].d - 1.0).abs() < 1e-12);
            assert_eq!(ti.name, format!("{}-d{c}", ["a", "b"][k]));
            assert!((fi - [0.75, 0.25][k] / 4.0).abs() < 1e-15);
            assert_eq!(ti.spheres.len(), [&a, &b][k].spheres.len());
        }
    }
}
