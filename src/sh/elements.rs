//! Element rules on the sphere (the thesis's element meshes, section 2.2.3, eq. 2.23):
//! rectangles in the (θ, φ) plane with `ng × ng` tensor Gauss points each, in three layouts.
//! An [`ElementRule`] is a node rule (directions and weights), the alternative to the
//! Gauss–Legendre grid of [`super::grid`].
//!
//! * [`ElementLayout::Uniform`]: constant Δθ and Δφ.
//! * [`ElementLayout::SemiUniform`]: constant Δθ, φ bands uniform in `α` with
//!   `φ = acos(1 − 2α)` (equal-area bands).
//! * [`ElementLayout::Igloo`]: every element has the same area: equal-Δφ bands are given
//!   `round(area / target)` elements each, then the band edges are moved so that every band's
//!   area is exactly its element count times `4π/N`.
//!
//! The rule integrates `∫∫ f(θ, φ) sin φ dφ dθ`; weights include `sin φ` and the Jacobian.
//! These meshes reproduce thesis Figs 2.11–2.13; `fit` uses the Gauss–Legendre grid of
//! [`super::grid`] by default, which is exact for band-limited functions.

use super::grid::gauss_legendre;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Layout of the elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementLayout {
    /// Constant Δθ and Δφ.
    Uniform,
    /// Constant Δθ, equal-area φ bands (φ = acos(1 − 2α), α uniform).
    SemiUniform,
    /// Equal-area elements.
    Igloo,
}

impl std::str::FromStr for ElementLayout {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "uniform" => Ok(ElementLayout::Uniform),
            "semi-uniform" | "semiuniform" => Ok(ElementLayout::SemiUniform),
            "igloo" => Ok(ElementLayout::Igloo),
            _ => Err(Error::Param(format!("unknown element layout {s:?} (uniform, semi-uniform, igloo)"))),
        }
    }
}

/// The nodes of an element mesh: points `(θ, φ)` and weights for `∫ f dΩ`.
#[derive(Debug, Clone, Default)]
pub struct ElementRule {
    /// Azimuths θ.
    pub theta: Vec<f64>,
    /// Polar angles φ.
    pub phi: Vec<f64>,
    /// Weights (including `sin φ`), summing to about 4π.
    pub weight: Vec<f64>,
    /// Number of elements.
    pub n_elements: usize,
}

impl ElementRule {
    /// `Σ w f(θ, φ)`.
    pub fn integrate(&self, mut f: impl FnMut(f64, f64) -> f64) -> f64 {
        self.theta.iter().zip(&self.phi).zip(&self.weight).map(|((&t, &p), &w)| w * f(t, p)).sum()
    }
}

/// An element mesh with about `n_elements` elements (`n_φ` bands, about `2 n_φ` elements
/// per band, `n_φ = round(√(n_elements/2))`) and `ng × ng` Gauss points per element.
///
/// # Errors
/// [`Error::Param`] when `n_elements < 2`, `ng = 0` or either is absurd.
pub fn element_rule(layout: ElementLayout, n_elements: usize, ng: usize) -> Result<ElementRule> {
    if !(2..=10_000_000).contains(&n_elements) || !(1..=64).contains(&ng) {
        return Err(Error::Param(format!("element mesh of {n_elements} elements x {ng}^2 points is out of range")));
    }
    crate::limits::check(&crate::limits::Request::Points { points: n_elements.saturating_mul(ng * ng), lmax: 0 })?;
    let nphi = ((n_elements as f64 / 2.0).sqrt().round() as usize).max(1);
    let ntheta = (n_elements / nphi).max(1);
    // bands: (phi_lo, phi_hi, elements in the band)
    let bands: Vec<(f64, f64, usize)> = match layout {
        ElementLayout::Uniform => (0..nphi).map(|i| (PI * i as f64 / nphi as f64, PI * (i + 1) as f64 / nphi as f64, ntheta)).collect(),
        ElementLayout::SemiUniform => {
            let edge = |i: usize| (1.0 - 2.0 * i as f64 / nphi as f64).clamp(-1.0, 1.0).acos();
            (0..nphi).map(|i| (edge(i), edge(i + 1), ntheta)).collect()
        }
        ElementLayout::Igloo => {
            let target = 4.0 * PI / (nphi * ntheta) as f64;
            let counts: Vec<usize> = (0..nphi)
                .map(|i| {
                    let (a, b) = (PI * i as f64 / nphi as f64, PI * (i + 1) as f64 / nphi as f64);
                    ((2.0 * PI * (a.cos() - b.cos()) / target).round() as usize).max(1)
                })
                .collect();
            let total: usize = counts.iter().sum();
            let mut z = 1.0;
            let mut out = Vec::with_capacity(nphi);
            for &n in &counts {
                let z1 = (z - 2.0 * n as f64 / total as f64).max(-1.0);
                out.push((z.clamp(-1.0, 1.0).acos(), z1.acos(), n));
                z = z1;
            }
            out
        }
    };
    let (xg, wg) = gauss_legendre(ng);
    let mut rule = ElementRule::default();
    for (p0, p1, nt) in bands {
        let dp = p1 - p0;
        let dt = 2.0 * PI / nt as f64;
        for e in 0..nt {
            let t0 = dt * e as f64;
            for (xj, wj) in xg.iter().zip(&wg) {
                let t = t0 + 0.5 * dt * (xj + 1.0);
                for (xk, wk) in xg.iter().zip(&wg) {
                    let p = p0 + 0.5 * dp * (xk + 1.0);
                    rule.theta.push(t);
                    rule.phi.push(p);
                    rule.weight.push(0.25 * dt * dp * wj * wk * p.sin());
                }
            }
            rule.n_elements += 1;
        }
    }
    Ok(rule)
}

/// Coefficients `c_i = Σ_q w_q Y_i(θ_q, φ_q) f_q` of samples `f` at the points of `rule`
/// (thesis eq. 2.23), up to degree `lmax`.
///
/// # Errors
/// [`Error::Param`] for a sample count that differs from the rule's point count, or
/// non-finite samples.
///
/// # Performance
/// O(points × (lmax+1)²).
pub fn analyze_rule(rule: &ElementRule, f: &[f64], lmax: usize) -> Result<Vec<f64>> {
    if f.len() != rule.weight.len() {
        return Err(Error::Param(format!("{} samples for a rule of {} points", f.len(), rule.weight.len())));
    }
    if let Some(i) = f.iter().position(|v| !v.is_finite()) {
        return Err(Error::Param(format!("sample {i} is {}", f[i])));
    }
    let lg = super::legendre::Legendre::new(lmax);
    let mut p = vec![0.0; super::legendre::n_tri(lmax)];
    let mut c = vec![0.0; super::n_coeffs(lmax)];
    for q in 0..f.len() {
        let (t, ph, w) = (rule.theta[q], rule.phi[q], rule.weight[q] * f[q]);
        lg.eval(ph.cos(), ph.sin(), &mut p);
        for l in 0..=lmax {
            c[l * l + l] += w * p[super::legendre::tri(l, 0)];
            for m in 1..=l {
                let (s, cs) = (m as f64 * t).sin_cos();
                let pl = std::f64::consts::SQRT_2 * p[super::legendre::tri(l, m)] * w;
                c[l * l + l + m] += pl * cs;
                c[l * l + l - m] += pl * s;
            }
        }
    }
    Ok(c)
}

/// Unit directions of the points of `rule`.
pub fn rule_directions(rule: &ElementRule) -> Vec<[f64; 3]> {
    rule.theta.iter().zip(&rule.phi).map(|(&t, &p)| [t.cos() * p.sin(), t.sin() * p.sin(), p.cos()]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::transform::basis_at;

    fn norm_error(layout: ElementLayout, ne: usize, l: usize, m: isize) -> f64 {
        let r = element_rule(layout, ne, 3).unwrap();
        let i = crate::sh::index(l, m);
        (r.integrate(|t, p| basis_at(l, t, p)[i].powi(2)) - 1.0).abs()
    }

    #[test]
    fn area_is_four_pi() {
        for layout in [ElementLayout::Uniform, ElementLayout::SemiUniform, ElementLayout::Igloo] {
            let r = element_rule(layout, 800, 3).unwrap();
            assert!((r.weight.iter().sum::<f64>() - 4.0 * PI).abs() < 1e-6, "{layout:?}");
        }
    }

    #[test]
    fn igloo_elements_have_equal_area() {
        let r = element_rule(ElementLayout::Igloo, 500, 4).unwrap();
        let per = 16;
        let areas: Vec<f64> = r.weight.chunks(per).map(|c| c.iter().sum()).collect();
        let mean = 4.0 * PI / areas.len() as f64;
        assert!(areas.iter().all(|a| (a / mean - 1.0).abs() < 1e-6), "areas differ");
    }

    #[test]
    fn thesis_quadrature_study_converges() {
        // thesis Figs 2.11-2.13: 3x3 Gauss points per element, ||Y||^2 = 1. Every layout
        // converges; the uniform mesh is never worse than the semi-uniform one (which starves
        // the poles). The thesis also found uniform <= igloo on its meshes; with this igloo
        // construction the igloo wins for the equatorial Y_10^10, so that is not asserted.
        for (l, m) in [(15usize, 0isize), (20, 10), (10, 10)] {
            for layout in [ElementLayout::Uniform, ElementLayout::SemiUniform, ElementLayout::Igloo] {
                let errs: Vec<f64> = [200, 800, 3200, 12800].iter().map(|&ne| norm_error(layout, ne, l, m)).collect();
                if layout == ElementLayout::SemiUniform {
                    // starved poles: slow, not monotone (0.10, 0.12, 0.044, 0.0017 for Y_15^0)
                    assert!(errs[3] < 0.1 * errs[0] && errs[3] < 1e-2, "Y_{l}^{m} {layout:?}: {errs:?}");
                } else {
                    assert!(errs.windows(2).all(|w| w[1] < w[0] || w[1] < 1e-13), "Y_{l}^{m} {layout:?}: {errs:?}");
                    assert!(errs[3] < 1e-6, "Y_{l}^{m} {layout:?}: {errs:?}");
                }
            }
            for ne in [800, 3200] {
                let u = norm_error(ElementLayout::Uniform, ne, l, m);
                let s = norm_error(ElementLayout::SemiUniform, ne, l, m);
                assert!(u <= 1.01 * s, "Y_{l}^{m} Ne={ne}: uniform {u:e} semi-uniform {s:e}");
            }
        }
    }
}
