//! The manifold distance of a grain to a manufactured family (thesis 4.1: each family's
//! coefficients lie on a manifold of dimension equal to its degrees of freedom).
//!
//! `d(c) = min_p ‖c − P_L r_p‖ / ‖c‖`: the relative L² residual (over the sphere) between the
//! grain's `r(θ, φ)` and the best-fitting family member `r_p`, both band-limited to the
//! grain's degree `L` (the member is projected by the same quadrature that manufactures the
//! family, so a manufactured grain is at distance ≈ 0 from its own family; by Parseval the
//! coefficient norm is the L² norm of `r`).
//!
//! The member's size enters linearly (`r_p = L·r_p|_{L=1}`), so the best `L` is the least
//! squares factor `⟨c, u⟩/⟨u, u⟩` and only the shape parameters are searched, by Nelder–Mead
//! on an unbounded reparametrisation `p = lo + (hi − lo)/(1 + e^{−t})` of the family's support
//! (thesis Tables 4.1, 4.2), from the centre of the support, then restarted once from the best
//! point.
//!
//! Cost: each objective evaluation samples the member on the plan's grid through one
//! [`NodeTable`] per grain (a quarter of the nodes, tabulated logarithms instead of `powf`) and
//! analyses it; about 100–300 evaluations per grain.

use crate::error::{Error, Result};
use crate::sh::analytic::NodeTable;
use crate::sh::transform::Transform;
use crate::stats::manufacture::{Family, GrainParams};

/// The support of a family's free shape parameters: [`Family::support`] (thesis Tables 4.1,
/// 4.2, one home with the sampler of [`GrainParams::sample`]).
pub fn support(f: Family) -> (&'static [&'static str], &'static [(f64, f64)]) {
    f.support()
}

/// `(rE, rF, ε1, ε2)` of the family member with free parameters `p` ([`Family::full_params`]).
fn full_params(f: Family, p: &[f64]) -> (f64, f64, f64, f64) {
    f.full_params(p)
}

/// The best-fitting member of a family.
#[derive(Debug, Clone, PartialEq)]
pub struct MemberFit {
    /// Relative L² residual `‖c − P_L r_p‖ / ‖c‖`.
    pub distance: f64,
    /// The member's generating parameters.
    pub params: GrainParams,
    /// Objective evaluations used.
    pub evaluations: usize,
}

/// Minimises `f` by Nelder–Mead from `x0` with initial step `step`; returns `(x, f(x), evals)`.
pub fn nelder_mead(f: &dyn Fn(&[f64]) -> f64, x0: &[f64], step: f64, max_evals: usize, ftol: f64) -> (Vec<f64>, f64, usize) {
    let n = x0.len();
    let mut s: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        s.push(x);
    }
    let mut fv: Vec<f64> = s.iter().map(|x| f(x)).collect();
    let mut evals = n + 1;
    while evals < max_evals {
        let mut order: Vec<usize> = (0..=n).collect();
        order.sort_by(|&a, &b| fv[a].total_cmp(&fv[b]));
        s = order.iter().map(|&i| s[i].clone()).collect();
        fv = order.iter().map(|&i| fv[i]).collect();
        if (fv[n] - fv[0]).abs() <= ftol * (fv[0].abs() + 1e-30) {
            break;
        }
        let cen: Vec<f64> = (0..n).map(|i| s[..n].iter().map(|x| x[i]).sum::<f64>() / n as f64).collect();
        let at = |t: f64| -> Vec<f64> { (0..n).map(|i| cen[i] + t * (s[n][i] - cen[i])).collect() };
        let xr = at(-1.0);
        let fr = f(&xr);
        evals += 1;
        if fr < fv[0] {
            let xe = at(-2.0);
            let fe = f(&xe);
            evals += 1;
            if fe < fr {
                s[n] = xe;
                fv[n] = fe;
            } else {
                s[n] = xr;
                fv[n] = fr;
            }
        } else if fr < fv[n - 1] {
            s[n] = xr;
            fv[n] = fr;
        } else {
            let (xc, fc) = if fr < fv[n] {
                let x = at(-0.5);
                let v = f(&x);
                (x, v)
            } else {
                let x = at(0.5);
                let v = f(&x);
                (x, v)
            };
            evals += 1;
            if fc < fv[n].min(fr) {
                s[n] = xc;
                fv[n] = fc;
            } else {
                for i in 1..=n {
                    s[i] = (0..n).map(|k| s[0][k] + 0.5 * (s[i][k] - s[0][k])).collect();
                    fv[i] = f(&s[i]);
                }
                evals += n;
            }
        }
    }
    let b = (0..=n).min_by(|&a, &b| fv[a].total_cmp(&fv[b])).unwrap_or(0);
    (s[b].clone(), fv[b], evals)
}

/// Fits the best member of `family` to coefficients `c` (degree of `plan`).
///
/// # Errors
/// [`Error::Mismatch`] for a coefficient count that does not match the plan,
/// [`Error::Numeric`] for a non-finite or zero coefficient vector.
pub fn fit_member(c: &[f64], family: Family, plan: &Transform) -> Result<MemberFit> {
    let d = crate::sh::n_coeffs(plan.lmax());
    if c.len() != d {
        return Err(Error::Mismatch(format!("{} coefficients for a degree-{} plan", c.len(), plan.lmax())));
    }
    let cn = c.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(cn.is_finite() && cn > 0.0) {
        return Err(Error::Numeric(format!("coefficient norm {cn}: cannot fit a family member")));
    }
    let (_, bounds) = support(family);
    let nodes = NodeTable::new(plan.grid());
    let map = |t: &[f64]| -> Vec<f64> { t.iter().zip(bounds).map(|(t, (lo, hi))| lo + (hi - lo) / (1.0 + (-t).exp())).collect() };
    // unit-size member → (best scale L, relative residual)
    let eval = |t: &[f64]| -> Option<(f64, f64)> {
        let p = map(t);
        let (re, rf, e1, e2) = full_params(family, &p);
        let g = GrainParams::new(family, 1.0, re, rf, e1, e2).ok()?;
        let u = g.shape().coefficients_on(plan, &nodes).ok()?.values;
        let uu: f64 = u.iter().map(|v| v * v).sum();
        let cu: f64 = u.iter().zip(c).map(|(a, b)| a * b).sum();
        let l = (cu / uu).max(0.0);
        let r2: f64 = u.iter().zip(c).map(|(a, b)| (b - l * a).powi(2)).sum();
        Some((l, r2.sqrt() / cn))
    };
    let obj = |t: &[f64]| eval(t).map_or(f64::INFINITY, |v| v.1);
    let n = bounds.len();
    let (t1, _, e1) = nelder_mead(&obj, &vec![0.0; n], 1.0, 40 * n + 40, 1e-6);
    let (t2, f2, e2) = nelder_mead(&obj, &t1, 0.3, 25 * n + 25, 1e-8);
    let (l, dist) = eval(&t2).ok_or_else(|| Error::Numeric("family member evaluation failed".into()))?;
    let p = map(&t2);
    let (re, rf, ea, eb) = full_params(family, &p);
    let params = GrainParams::new(family, l.max(1e-300), re, rf, ea, eb)?;
    debug_assert!((dist - f2).abs() <= 1e-12 * (1.0 + dist));
    Ok(MemberFit { distance: dist, params, evaluations: e1 + e2 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_the_rosenbrock_minimum() {
        let f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let (x, v, _) = nelder_mead(&f, &[-1.2, 1.0], 0.5, 5000, 1e-14);
        assert!((x[0] - 1.0).abs() < 1e-4 && (x[1] - 1.0).abs() < 1e-4 && v < 1e-8, "{x:?} {v}");
    }

    #[test]
    fn a_family_member_is_at_distance_zero_and_its_parameters_are_recovered() {
        let plan = Transform::for_lmax(12, 2.0).unwrap();
        for (f, k) in [(Family::Box, 3), (Family::Diamond, 5), (Family::Prolate, 1), (Family::Cylinder, 2)] {
            let g = GrainParams::sample(f, 11, k);
            let c = g.shape().coefficients_with(&plan).unwrap().values;
            let m = fit_member(&c, f, &plan).unwrap();
            assert!(m.distance < 2e-4, "{f:?}: distance {}", m.distance);
            assert!((m.params.l / g.l - 1.0).abs() < 2e-3, "{f:?}: L {} vs {}", m.params.l, g.l);
            assert!((m.params.re - g.re).abs() < 0.02, "{f:?}: rE {} vs {}", m.params.re, g.re);
        }
    }

    #[test]
    fn another_family_is_far() {
        // a prolate is far from the box family's manifold, and a sphere far from prolates
        let plan = Transform::for_lmax(10, 2.0).unwrap();
        let g = GrainParams::sample(Family::Prolate, 2, 0);
        let c = g.shape().coefficients_with(&plan).unwrap().values;
        assert!(fit_member(&c, Family::Cube, &plan).unwrap().distance > 0.02);
        let s = crate::sh::analytic::Shape::Sphere { r: 1.0 }.coefficients_with(&plan).unwrap().values;
        assert!(fit_member(&s, Family::Prolate, &plan).unwrap().distance > 0.05);
    }

    #[test]
    fn table_draws_lie_in_the_support() {
        for f in Family::ALL {
            let (_, b) = support(f);
            for k in 0..50 {
                let g = GrainParams::sample(f, 1, k);
                let all = [g.re, g.rf, g.e1, g.e2];
                let free: Vec<f64> = match f {
                    Family::Spheroid | Family::Prolate | Family::Oblate => vec![all[0], all[1]],
                    Family::Cube | Family::Cylinder => vec![all[0], all[2]],
                    _ => all.to_vec(),
                };
                for (v, (lo, hi)) in free.iter().zip(b) {
                    assert!(v >= lo && v <= hi, "{f:?}: {v} outside [{lo}, {hi}]");
                }
            }
        }
    }
}
