//! Comparing virtual with real grains: two-sample statistics of descriptors, the MMD between
//! normalised coefficient sets, the copy check and the coverage.
//!
//! * [`ks_statistic`]: two-sample Kolmogorov–Smirnov `D = sup_x |F_a(x) − F_b(x)|` of the
//!   empirical CDFs (scipy's `ks_2samp` statistic).
//! * [`wasserstein1`]: `W1 = ∫ |F_a − F_b| dx` (scipy's `wasserstein_distance`).
//! * [`mmd2`]: unbiased squared maximum mean discrepancy (Gretton et al. 2012, eq. 3) with the
//!   Gaussian kernel `exp(−|x − y|²/(2ℓ²))`.
//! * [`nearest_distances`], [`copy_check`], [`coverage`]: Euclidean nearest-neighbour
//!   distances in the space of relative perturbations `ĉ1..ĉ{d−1}` (thesis eq. 4.29: this
//!   distance is the L² distance of `r/⟨r⟩` over the sphere, up to √(4π)).
//! * [`descriptors`]: volume, equivalent-ellipsoid EI and FI, sphericity of a coefficient set.

use crate::descriptors::ellipsoid::principal_moments;
use crate::descriptors::sh_integrals::{ShQuadrature, ShSurface};
use crate::descriptors::sphericity::sphericity;
use crate::error::{Error, Result};
use crate::sh::{Coeffs, Conventions, FrameKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

fn sorted_finite(v: &[f64], what: &str) -> Result<Vec<f64>> {
    if v.is_empty() {
        return Err(Error::Empty(format!("{what}: empty sample")));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Error::Numeric(format!("{what}: value {x}")));
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    Ok(s)
}

/// Two-sample Kolmogorov–Smirnov statistic.
///
/// # Errors
/// [`Error::Empty`] for an empty sample, [`Error::Numeric`] for a non-finite value.
pub fn ks_statistic(a: &[f64], b: &[f64]) -> Result<f64> {
    let (a, b) = (sorted_finite(a, "KS")?, sorted_finite(b, "KS")?);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / na - j as f64 / nb).abs());
    }
    Ok(d)
}

/// Wasserstein-1 distance between two empirical distributions on the line.
///
/// # Errors
/// As [`ks_statistic`].
pub fn wasserstein1(a: &[f64], b: &[f64]) -> Result<f64> {
    let (a, b) = (sorted_finite(a, "Wasserstein")?, sorted_finite(b, "Wasserstein")?);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let mut all: Vec<f64> = a.iter().chain(&b).copied().collect();
    all.sort_by(f64::total_cmp);
    let (mut i, mut j, mut w) = (0usize, 0usize, 0.0);
    for k in 0..all.len() - 1 {
        let x = all[k];
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        w += (i as f64 / na - j as f64 / nb).abs() * (all[k + 1] - x);
    }
    Ok(w)
}

/// Median of the pairwise Euclidean distances of `x` (the MMD bandwidth heuristic).
pub fn median_distance(x: &[Vec<f64>]) -> f64 {
    let mut d: Vec<f64> =
        (0..x.len()).flat_map(|i| (i + 1..x.len()).map(move |j| (i, j))).map(|(i, j)| super::sq_dist(&x[i], &x[j]).sqrt()).collect();
    if d.is_empty() {
        return 0.0;
    }
    let k = d.len() / 2;
    d.select_nth_unstable_by(k, f64::total_cmp);
    d[k]
}

/// Unbiased squared MMD between samples `x` and `y` with a Gaussian kernel of length `ell`.
///
/// # Errors
/// [`Error::Empty`] unless both samples have at least 2 points; [`Error::Param`] for
/// `ell ≤ 0`.
pub fn mmd2(x: &[Vec<f64>], y: &[Vec<f64>], ell: f64) -> Result<f64> {
    if x.len() < 2 || y.len() < 2 {
        return Err(Error::Empty(format!("MMD needs at least 2 points per sample, got {} and {}", x.len(), y.len())));
    }
    if !(ell.is_finite() && ell > 0.0) {
        return Err(Error::Param(format!("MMD kernel length {ell} must be positive")));
    }
    let g = -0.5 / (ell * ell);
    let k = |a: &[f64], b: &[f64]| (g * super::sq_dist(a, b)).exp();
    let within = |s: &[Vec<f64>]| -> f64 {
        let n = s.len() as f64;
        let t: f64 = (0..s.len())
            .into_par_iter()
            .map(|i| (0..s.len()).filter(|&j| j != i).map(|j| k(&s[i], &s[j])).sum::<f64>())
            .collect::<Vec<_>>()
            .iter()
            .sum();
        t / (n * (n - 1.0))
    };
    let cross: f64 =
        (0..x.len()).into_par_iter().map(|i| y.iter().map(|b| k(&x[i], b)).sum::<f64>()).collect::<Vec<_>>().iter().sum::<f64>()
            / (x.len() * y.len()) as f64;
    Ok(within(x) + within(y) - 2.0 * cross)
}

/// For each point of `from`, the Euclidean distance to its nearest point of `to`; with
/// `leave_one_out`, `from` and `to` are the same set and a point is not its own neighbour.
pub fn nearest_distances(from: &[Vec<f64>], to: &[Vec<f64>], leave_one_out: bool) -> Vec<f64> {
    from.par_iter()
        .enumerate()
        .map(|(i, a)| {
            to.iter()
                .enumerate()
                .filter(|&(j, _)| !(leave_one_out && j == i))
                .map(|(_, b)| super::sq_dist(a, b))
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .collect()
}

/// Quantile `q ∈ [0, 1]` of `v` (linear interpolation between order statistics, numpy's
/// default).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let p = q * (s.len() - 1) as f64;
    let (lo, hi) = (p.floor() as usize, p.ceil() as usize);
    s[lo] + (s[hi] - s[lo]) * (p - lo as f64)
}

/// The copy check: are virtual grains copies of real ones?
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CopyCheck {
    /// Median distance of a virtual grain to its nearest real grain.
    pub virtual_median: f64,
    /// Median leave-one-out nearest-neighbour distance among the real grains.
    pub real_median: f64,
    /// 5% quantile of the real leave-one-out distances.
    pub real_q05: f64,
    /// Fraction of virtual grains nearer to a real grain than `real_q05`. A model drawing new
    /// grains from the real distribution gives about 0.05; copies push it towards 1.
    pub copy_fraction: f64,
    /// Smallest virtual-to-real distance.
    pub min_distance: f64,
}

/// The copy check of `virt` against `real` (both relative perturbations).
///
/// # Errors
/// [`Error::Empty`] for fewer than 2 real or no virtual grains.
pub fn copy_check(real: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<CopyCheck> {
    if real.len() < 2 || virt.is_empty() {
        return Err(Error::Empty(format!("copy check needs ≥ 2 real and ≥ 1 virtual grains ({} and {})", real.len(), virt.len())));
    }
    let dv = nearest_distances(virt, real, false);
    let dr = nearest_distances(real, real, true);
    let q05 = quantile(&dr, 0.05);
    Ok(CopyCheck {
        virtual_median: quantile(&dv, 0.5),
        real_median: quantile(&dr, 0.5),
        real_q05: q05,
        copy_fraction: dv.iter().filter(|&&d| d < q05).count() as f64 / dv.len() as f64,
        min_distance: dv.iter().cloned().fold(f64::INFINITY, f64::min),
    })
}

/// Coverage: the fraction of real grains whose nearest virtual grain is closer than their
/// own nearest real neighbour.
///
/// # Errors
/// [`Error::Empty`] for fewer than 2 real or no virtual grains.
pub fn coverage(real: &[Vec<f64>], virt: &[Vec<f64>]) -> Result<f64> {
    if real.len() < 2 || virt.is_empty() {
        return Err(Error::Empty(format!("coverage needs ≥ 2 real and ≥ 1 virtual grains ({} and {})", real.len(), virt.len())));
    }
    let to_v = nearest_distances(real, virt, false);
    let to_r = nearest_distances(real, real, true);
    Ok(to_v.iter().zip(&to_r).filter(|(a, b)| a < b).count() as f64 / real.len() as f64)
}

/// Relative perturbations `ĉ1..ĉ{d−1}` of coefficient rows (eq. 4.9).
///
/// # Errors
/// [`Error::Numeric`] for non-finite values, [`Error::Param`] for `c0 ≤ 0`.
pub fn relative(rows: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    rows.iter()
        .enumerate()
        .map(|(j, c)| {
            if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                return Err(Error::Numeric(format!("grain {j}: coefficient c{i} = {}", c[i])));
            }
            if c[0] <= 0.0 {
                return Err(Error::Param(format!("grain {j}: c0 = {} must be positive", c[0])));
            }
            Ok(c[1..].iter().map(|v| v / c[0]).collect())
        })
        .collect()
}

/// Shape descriptors of one grain from its coefficients (thesis 3.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Descriptors {
    /// Volume `V = (1/3) ∫ r³ dΩ`.
    pub volume: f64,
    /// Elongation index `b/c` of the equivalent ellipsoid (eq. 3.16).
    pub ei: f64,
    /// Flatness index `a/b` (eq. 3.16).
    pub fi: f64,
    /// Sphericity `∛(36π V²)/S` (eq. 3.18).
    pub sphericity: f64,
}

/// Names of the descriptors, in the order of [`Descriptors::values`].
pub const DESCRIPTOR_NAMES: [&str; 4] = ["volume", "EI", "FI", "sphericity"];

impl Descriptors {
    /// `[volume, EI, FI, sphericity]`.
    pub fn values(&self) -> [f64; 4] {
        [self.volume, self.ei, self.fi, self.sphericity]
    }
}

/// The quadrature [`descriptors`] uses for degree `lmax`: the descriptors module's grid
/// ([`ShQuadrature::for_lmax`] with oversampling 3: exact for volume and inertia).
///
/// # Errors
/// As [`ShQuadrature::for_lmax`].
pub fn descriptor_plan(lmax: usize) -> Result<ShQuadrature> {
    ShQuadrature::for_lmax(lmax, 3.0)
}

/// Volume, EI = b/c, FI = a/b and sphericity of a star-shaped grain `r(θ, φ) = Σ c_i Y_i`,
/// computed by [`crate::descriptors`] (the same integrals `shgrain describe --repr sh` uses):
/// [`ShSurface::mass_properties`], [`ShSurface::area`], the principal inertias of
/// [`principal_moments`], [`crate::frame::equivalent_ellipsoid`] and [`sphericity`].
///
/// # Errors
/// [`Error::Mismatch`] for a coefficient count that is not `(lmax+1)²` of the plan's degree or
/// below, [`Error::Numeric`] for a grain whose `r` is not positive everywhere on the grid or that
/// is flat (no equivalent ellipsoid).
pub fn descriptors(c: &[f64], plan: &ShQuadrature) -> Result<Descriptors> {
    let lmax = crate::sh::lmax_of_len(c.len()).ok_or_else(|| Error::Mismatch(format!("{} coefficients is not (lmax+1)^2", c.len())))?;
    let coeffs = Coeffs::new(c.to_vec(), Conventions::new(lmax, FrameKind::Input))?;
    let surf = ShSurface::new(&coeffs, *plan)?;
    let mp = surf.mass_properties();
    let (moments, _) = principal_moments(&mp.inertia)?;
    let [a, b, cc] = crate::frame::equivalent_ellipsoid(mp.volume, moments)?;
    Ok(Descriptors { volume: mp.volume, ei: b / cc, fi: a / b, sphericity: sphericity(mp.volume, surf.area()) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::analytic::Shape;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn ks_and_wasserstein_match_hand_values() {
        // scipy: ks_2samp([1,2,3],[2.5,4]).statistic = 2/3; wasserstein_distance = 1.25
        let (a, b) = ([1.0, 2.0, 3.0], [2.5, 4.0]);
        assert!((ks_statistic(&a, &b).unwrap() - 2.0 / 3.0).abs() < 1e-15);
        // W1 = ∫|F_a − F_b|: [1,2]: 1/3, [2,2.5]: 1/3, [2.5,3]: 2/3−1/2 = 1/6, [3,4]: 1/2
        let want = 1.25;
        assert!((wasserstein1(&a, &b).unwrap() - want).abs() < 1e-15);
        // shift: W1 of x and x + 0.3 is 0.3; KS of identical samples is 0
        let x: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let y: Vec<f64> = x.iter().map(|v| v + 0.3).collect();
        assert!((wasserstein1(&x, &y).unwrap() - 0.3).abs() < 1e-12);
        assert_eq!(ks_statistic(&x, &x).unwrap(), 0.0);
        assert!(ks_statistic(&[], &x).is_err());
        assert!(wasserstein1(&[f64::NAN], &x).is_err());
    }

    #[test]
    fn mmd_separates_shifted_samples() {
        let mut r = ChaCha8Rng::seed_from_u64(1);
        let mut draw = |s: f64| -> Vec<Vec<f64>> { (0..300).map(|_| vec![r.gen::<f64>() + s, r.gen::<f64>()]).collect() };
        let (a, b, c) = (draw(0.0), draw(0.0), draw(0.5));
        let ell = median_distance(&a);
        let same = mmd2(&a, &b, ell).unwrap();
        let diff = mmd2(&a, &c, ell).unwrap();
        assert!(same.abs() < 0.01 && diff > 0.05, "{same} {diff}");
        // identical one-point-apart sets: exact value for 2+2 points
        let x = vec![vec![0.0], vec![1.0]];
        let y = vec![vec![0.0], vec![1.0]];
        let k1 = (-0.5f64).exp();
        // within = k1 (each), cross = (2 + 2 k1)/4
        assert!((mmd2(&x, &y, 1.0).unwrap() - (2.0 * k1 - (1.0 + k1))).abs() < 1e-15);
    }

    #[test]
    fn copies_are_caught_and_coverage_is_a_fraction() {
        let mut r = ChaCha8Rng::seed_from_u64(2);
        let real: Vec<Vec<f64>> = (0..200).map(|_| vec![r.gen(), r.gen(), r.gen()]).collect();
        let copies: Vec<Vec<f64>> = real.iter().map(|p| p.iter().map(|v| v + 1e-9).collect()).collect();
        let fresh: Vec<Vec<f64>> = (0..200).map(|_| vec![r.gen(), r.gen(), r.gen()]).collect();
        assert!(copy_check(&real, &copies).unwrap().copy_fraction > 0.99);
        let f = copy_check(&real, &fresh).unwrap().copy_fraction;
        assert!(f < 0.15, "fresh draws flagged as copies: {f}");
        assert_eq!(coverage(&real, &copies).unwrap(), 1.0);
        let cv = coverage(&real, &fresh).unwrap();
        assert!(cv > 0.2 && cv < 0.8, "{cv}");
    }

    #[test]
    fn descriptors_of_an_ellipsoid_are_exact() {
        // a = 1, b = 1.5, c = 2: EI = 0.75, FI = 2/3, volume 4π, and Knud Thomsen's
        // area formula is 1% accurate, so compare the area against a fine quadrature instead
        let s = Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 };
        let c = s.coefficients(24, 4.0).unwrap();
        let d = descriptors(&c.values, &descriptor_plan(24).unwrap()).unwrap();
        assert!((d.volume / s.volume() - 1.0).abs() < 1e-6, "{}", d.volume);
        assert!((d.ei - 0.75).abs() < 1e-5 && (d.fi - 2.0 / 3.0).abs() < 1e-5, "{d:?}");
        // sphere: sphericity 1
        let sp = Shape::Sphere { r: 2.0 }.coefficients(4, 2.0).unwrap();
        let ds = descriptors(&sp.values, &descriptor_plan(4).unwrap()).unwrap();
        assert!((ds.sphericity - 1.0).abs() < 1e-12 && (ds.volume / (32.0 / 3.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12);
        // the prolate spheroid a = b = 1, c = 2 has the closed-form area
        // 2π(1 + c·asin(e)/e), e = √(1 − 1/c²)
        let pr = Shape::Ellipsoid { a: 1.0, b: 1.0, c: 2.0 };
        let e = (1.0f64 - 0.25).sqrt();
        let area = 2.0 * std::f64::consts::PI * (1.0 + 2.0 * e.asin() / e);
        let dp = descriptors(&pr.coefficients(24, 4.0).unwrap().values, &descriptor_plan(24).unwrap()).unwrap();
        let want = (36.0 * std::f64::consts::PI * pr.volume().powi(2)).cbrt() / area;
        assert!((dp.sphericity / want - 1.0).abs() < 1e-6, "{} vs {want}", dp.sphericity);
    }
}
