//! Forward and inverse SH transforms.
//!
//! [`Transform`] is a plan for one degree and one [`GaussLegendreGrid`]: the normalised Legendre values at
//! the grid's latitudes and FFT plans in θ, made once and shared by every grain (it is `Sync`).
//! Analysis (`samples → coefficients`) is exact for band-limited samples of degree ≤ lmax
//! when `nlat ≥ lmax+1` and `nlon ≥ 2·lmax+1`; it costs `O(nlat·nlon log nlon +
//! nlat·lmax²)`. Synthesis needs only `nlon > lmax`.
//!
//! [`PointEval`] evaluates a series and its derivatives at arbitrary `(θ, φ)` in
//! `O(lmax²)` per point (one scratch buffer per thread).

use super::grid::GaussLegendreGrid;
use super::legendre::{n_tri, tri, Legendre};
use super::n_coeffs;
use crate::error::{Error, Result};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::{PI, SQRT_2};
use std::sync::{Arc, OnceLock};

/// A transform plan: degree, grid, Legendre tables and FFTs.
pub struct Transform {
    lmax: usize,
    grid: GaussLegendreGrid,
    /// `N_l^m(φ_j)` packed per latitude: `plm[j * n_tri + tri(l, m)]`.
    plm: Vec<f64>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    /// `N_l^m`, `∂φN`, `∂²φN` of [`Legendre::eval_d2`] per latitude (`3·n_tri` per row: values,
    /// first, second), made on the first derivative synthesis and kept: a plan shared by many
    /// grains (descriptors of a population) evaluates the recurrence once instead of per grain.
    d2: OnceLock<Vec<f64>>,
}

/// How many derivatives a synthesis returns.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Derivs {
    /// `r` only.
    None,
    /// `r`, `r_θ`, `r_φ`.
    First,
    /// And `r_θθ`, `r_θφ`, `r_φφ`.
    Second,
}

impl std::fmt::Debug for Transform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Transform(lmax={}, grid {}x{})", self.lmax, self.grid.nlat, self.grid.nlon)
    }
}

/// Samples of a series and its first and second derivatives on a grid (row-major).
#[derive(Debug, Clone, Default)]
pub struct GridDerivs {
    /// `r`.
    pub r: Vec<f64>,
    /// `∂r/∂θ`.
    pub r_t: Vec<f64>,
    /// `∂r/∂φ`.
    pub r_p: Vec<f64>,
    /// `∂²r/∂θ²`.
    pub r_tt: Vec<f64>,
    /// `∂²r/∂θ∂φ`.
    pub r_tp: Vec<f64>,
    /// `∂²r/∂φ²`.
    pub r_pp: Vec<f64>,
}

impl Transform {
    /// A plan for degree `lmax` on `grid`.
    ///
    /// # Errors
    /// [`Error::Param`] when the grid cannot carry degree `lmax` (`nlon ≤ lmax`) or lmax is
    /// absurd (> 2000).
    pub fn new(lmax: usize, grid: GaussLegendreGrid) -> Result<Self> {
        if lmax > 2000 {
            return Err(Error::Param(format!("lmax {lmax} is out of range (0..=2000)")));
        }
        if grid.nlon <= lmax {
            return Err(Error::Param(format!("grid of {} azimuths cannot carry degree {lmax}", grid.nlon)));
        }
        crate::limits::check(&crate::limits::Request::LegendreTable { lmax, nlat: grid.nlat })?;
        let nt = n_tri(lmax);
        let lg = Legendre::new(lmax);
        let mut plm = vec![0.0; grid.nlat * nt];
        for j in 0..grid.nlat {
            lg.eval(grid.cos_phi[j], grid.sin_phi[j], &mut plm[j * nt..(j + 1) * nt]);
        }
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(grid.nlon);
        let inv = planner.plan_fft_inverse(grid.nlon);
        Ok(Transform { lmax, grid, plm, fwd, inv, d2: OnceLock::new() })
    }

    /// The plan `fit` uses: `GaussLegendreGrid::for_lmax(lmax, oversampling)`.
    ///
    /// # Errors
    /// As [`GaussLegendreGrid::for_lmax`] and [`Transform::new`].
    pub fn for_lmax(lmax: usize, oversampling: f64) -> Result<Self> {
        Transform::new(lmax, GaussLegendreGrid::for_lmax(lmax, oversampling)?)
    }

    /// Degree of the plan.
    pub fn lmax(&self) -> usize {
        self.lmax
    }

    /// The grid.
    pub fn grid(&self) -> &GaussLegendreGrid {
        &self.grid
    }

    /// Whether analysis is exact for band-limited input of degree lmax on this grid.
    pub fn is_exact(&self) -> bool {
        self.grid.nlat > self.lmax && self.grid.nlon > 2 * self.lmax
    }

    /// Coefficients `c_i = ⟨r, Y_i⟩` of grid samples `r` (row-major, `nlat·nlon`) by
    /// Gauss–Legendre quadrature in cos φ and an FFT in θ.
    ///
    /// # Errors
    /// [`Error::Mismatch`] for a wrong sample count, [`Error::Numeric`] for non-finite samples.
    pub fn analyze(&self, r: &[f64]) -> Result<Vec<f64>> {
        let g = &self.grid;
        if r.len() != g.len() {
            return Err(Error::Mismatch(format!("{} samples for a {}x{} grid", r.len(), g.nlat, g.nlon)));
        }
        if let Some(i) = r.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numeric(format!("sample {i} (row {}, column {}) is {}", i / g.nlon, i % g.nlon, r[i])));
        }
        let (lmax, nt, n) = (self.lmax, n_tri(self.lmax), g.nlon);
        let mut out = vec![0.0; n_coeffs(lmax)];
        let mut buf = vec![Complex::new(0.0, 0.0); n];
        let mut scratch = vec![Complex::new(0.0, 0.0); self.fwd.get_inplace_scratch_len()];
        let dth = 2.0 * PI / n as f64;
        // the spectra (m ≤ lmax) of the northern rows: a southern row equal to its mirror row
        // (a grain symmetric about the equator, e.g. a manufactured family member) reuses it
        // instead of a second FFT of the same numbers
        let half = g.nlat / 2;
        let mut north = vec![Complex::new(0.0, 0.0); half * (lmax + 1)];
        for j in 0..g.nlat {
            let row = &r[j * n..(j + 1) * n];
            let mirror = g.nlat - 1 - j;
            if mirror < j && row.iter().zip(&r[mirror * n..(mirror + 1) * n]).all(|(a, b)| a.to_bits() == b.to_bits()) {
                buf[..=lmax].copy_from_slice(&north[mirror * (lmax + 1)..(mirror + 1) * (lmax + 1)]);
            } else {
                for (b, &v) in buf.iter_mut().zip(row) {
                    *b = Complex::new(v, 0.0);
                }
                self.fwd.process_with_scratch(&mut buf, &mut scratch);
                if j < half {
                    north[j * (lmax + 1)..(j + 1) * (lmax + 1)].copy_from_slice(&buf[..=lmax]);
                }
            }
            let w = g.lat_weights[j] * dth;
            let p = &self.plm[j * nt..(j + 1) * nt];
            for m in 0..=lmax {
                let (re, im) = (buf[m].re * w, -buf[m].im * w);
                if m == 0 {
                    for l in 0..=lmax {
                        out[l * l + l] += p[tri(l, 0)] * re;
                    }
                } else {
                    let (re, im) = (re * SQRT_2, im * SQRT_2);
                    for l in m..=lmax {
                        let pl = p[tri(l, m)];
                        out[l * l + l + m] += pl * re;
                        out[l * l + l - m] += pl * im;
                    }
                }
            }
        }
        Ok(out)
    }

    /// Samples of the series `c` (degree ≤ plan degree; shorter sets are zero-padded) on the
    /// grid, row-major.
    ///
    /// # Errors
    /// [`Error::Mismatch`] when `c` is longer than the plan's degree allows or not a square.
    pub fn synthesize(&self, c: &[f64]) -> Result<Vec<f64>> {
        Ok(self.synth_impl(c, Derivs::None)?.r)
    }

    /// Samples of `r` and its first and second θ/φ derivatives on the grid.
    ///
    /// # Errors
    /// As [`Transform::synthesize`].
    pub fn synthesize_d2(&self, c: &[f64]) -> Result<GridDerivs> {
        self.synth_impl(c, Derivs::Second)
    }

    /// Samples of `r`, `r_θ` and `r_φ` on the grid (the second-derivative fields of the
    /// result are empty): the same values as [`Transform::synthesize_d2`], bit for bit, with
    /// half the FFTs.
    ///
    /// # Errors
    /// As [`Transform::synthesize`].
    pub fn synthesize_d1(&self, c: &[f64]) -> Result<GridDerivs> {
        self.synth_impl(c, Derivs::First)
    }

    /// The [`Legendre::eval_d2`] tables of every latitude (see the `d2` field).
    fn d2_tables(&self) -> &[f64] {
        self.d2.get_or_init(|| {
            let nt = n_tri(self.lmax);
            let lg = Legendre::new(self.lmax);
            let g = &self.grid;
            let mut t = vec![0.0; 3 * nt * g.nlat];
            for (j, row) in t.chunks_exact_mut(3 * nt).enumerate() {
                let (p, rest) = row.split_at_mut(nt);
                let (dp, d2p) = rest.split_at_mut(nt);
                lg.eval_d2(g.cos_phi[j], g.sin_phi[j], p, dp, d2p);
            }
            t
        })
    }

    fn synth_impl(&self, c: &[f64], level: Derivs) -> Result<GridDerivs> {
        let lc = super::lmax_of_len(c.len()).ok_or_else(|| Error::Mismatch(format!("{} coefficients is not (lmax+1)^2", c.len())))?;
        if lc > self.lmax {
            return Err(Error::Mismatch(format!("coefficients of degree {lc} on a degree-{} plan", self.lmax)));
        }
        let g = &self.grid;
        let (n, nt) = (g.nlon, n_tri(self.lmax));
        let derivs = level > Derivs::None;
        let second = level == Derivs::Second;
        // the derivative tables (values from the same recurrence) only for the derivatives
        let tables = if derivs { self.d2_tables() } else { &[] };
        let mut out = GridDerivs { r: vec![0.0; g.len()], ..Default::default() };
        if derivs {
            for v in [&mut out.r_t, &mut out.r_p] {
                *v = vec![0.0; g.len()];
            }
        }
        if second {
            for v in [&mut out.r_tt, &mut out.r_tp, &mut out.r_pp] {
                *v = vec![0.0; g.len()];
            }
        }
        let mut scratch = vec![Complex::new(0.0, 0.0); self.inv.get_inplace_scratch_len()];
        let nb = match level {
            Derivs::None => 1,
            Derivs::First => 3,
            Derivs::Second => 6,
        };
        let mut bufs = vec![vec![Complex::new(0.0, 0.0); n]; nb];
        for j in 0..g.nlat {
            let (pj, dp, d2p): (&[f64], &[f64], &[f64]) = if derivs {
                let row = &tables[3 * nt * j..3 * nt * (j + 1)];
                (&row[..nt], &row[nt..2 * nt], &row[2 * nt..])
            } else {
                (&self.plm[j * nt..(j + 1) * nt], &[], &[])
            };
            for b in bufs.iter_mut() {
                b.iter_mut().for_each(|z| *z = Complex::new(0.0, 0.0));
            }
            for m in 0..=lc {
                // r(θ) row = Σ_m A_m cos mθ + B_m sin mθ = Re Σ (A_m − i B_m) e^{imθ}
                let (mut a, mut b, mut da, mut db, mut dda, mut ddb) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                let f = if m == 0 { 1.0 } else { SQRT_2 };
                for l in m..=lc {
                    let k = tri(l, m);
                    let cp = c[l * l + l + m] * f;
                    let cm = if m == 0 { 0.0 } else { c[l * l + l - m] * f };
                    a += cp * pj[k];
                    b += cm * pj[k];
                    if derivs {
                        da += cp * dp[k];
                        db += cm * dp[k];
                    }
                    if second {
                        dda += cp * d2p[k];
                        ddb += cm * d2p[k];
                    }
                }
                let mf = m as f64;
                bufs[0][m] = Complex::new(a, -b);
                if derivs {
                    // ∂θ: A cos + B sin → m(B cos − A sin)
                    bufs[1][m] = Complex::new(mf * b, mf * a);
                    bufs[2][m] = Complex::new(da, -db);
                }
                if second {
                    bufs[3][m] = Complex::new(-mf * mf * a, mf * mf * b);
                    bufs[4][m] = Complex::new(mf * db, mf * da);
                    bufs[5][m] = Complex::new(dda, -ddb);
                }
            }
            let targets: Vec<&mut Vec<f64>> = match level {
                Derivs::None => vec![&mut out.r],
                Derivs::First => vec![&mut out.r, &mut out.r_t, &mut out.r_p],
                Derivs::Second => vec![&mut out.r, &mut out.r_t, &mut out.r_p, &mut out.r_tt, &mut out.r_tp, &mut out.r_pp],
            };
            for (buf, t) in bufs.iter_mut().zip(targets) {
                self.inv.process_with_scratch(buf, &mut scratch);
                for (o, z) in t[j * n..(j + 1) * n].iter_mut().zip(buf.iter()) {
                    *o = z.re;
                }
            }
        }
        Ok(out)
    }
}

/// Value and derivatives of a series at one point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PointDerivs {
    /// `r`.
    pub r: f64,
    /// `∂r/∂θ`.
    pub r_t: f64,
    /// `∂r/∂φ`.
    pub r_p: f64,
    /// `∂²r/∂θ²`.
    pub r_tt: f64,
    /// `∂²r/∂θ∂φ`.
    pub r_tp: f64,
    /// `∂²r/∂φ²`.
    pub r_pp: f64,
}

/// Evaluates series of one degree at arbitrary points (holds scratch buffers: one per thread).
#[derive(Debug, Clone)]
pub struct PointEval {
    lg: Legendre,
    p: Vec<f64>,
    dp: Vec<f64>,
    d2p: Vec<f64>,
}

impl PointEval {
    /// An evaluator for degree `lmax`.
    pub fn new(lmax: usize) -> Self {
        let nt = n_tri(lmax);
        PointEval { lg: Legendre::new(lmax), p: vec![0.0; nt], dp: vec![0.0; nt], d2p: vec![0.0; nt] }
    }

    /// `Σ c_i Y_i(θ, φ)`; `c` may be of any degree ≤ the evaluator's (shorter is zero-padded).
    pub fn eval(&mut self, c: &[f64], theta: f64, phi: f64) -> f64 {
        self.eval_trig(c, phi.cos(), phi.sin().abs(), theta.sin_cos())
    }

    /// [`PointEval::eval`] from `cos φ`, `|sin φ|` and `(sin θ, cos θ)` (the same value, bit
    /// for bit, for callers that evaluate many series at the same directions).
    pub fn eval_trig(&mut self, c: &[f64], cos_phi: f64, sin_phi: f64, (s1, c1): (f64, f64)) -> f64 {
        let lc = super::lmax_of_len(c.len()).unwrap_or(0).min(self.lg.lmax());
        let mut r = 0.0;
        let (mut cm, mut sm) = (1.0, 0.0);
        self.lg.series(cos_phi, sin_phi, c, lc, |m, a, b| {
            if m > 0 {
                let t = cm * c1 - sm * s1;
                sm = sm * c1 + cm * s1;
                cm = t;
            }
            r += if m == 0 { a } else { SQRT_2 * (a * cm + b * sm) };
        });
        r
    }

    /// [`PointEval::eval_trig`] at `N` directions at once (per lane `cos φ`, `|sin φ|`,
    /// `(sin θ, cos θ)`): each lane's value is `eval_trig`'s, bit for bit.
    pub fn eval_trig_lanes<const N: usize>(&mut self, c: &[f64], cos_phi: [f64; N], sin_phi: [f64; N], trig: [(f64, f64); N]) -> [f64; N] {
        let lc = super::lmax_of_len(c.len()).unwrap_or(0).min(self.lg.lmax());
        let mut r = [0.0; N];
        let (mut cm, mut sm) = ([1.0; N], [0.0; N]);
        self.lg.series_lanes(cos_phi, sin_phi, c, lc, |m, a, b| {
            for i in 0..N {
                let (s1, c1) = trig[i];
                if m > 0 {
                    let t = cm[i] * c1 - sm[i] * s1;
                    sm[i] = sm[i] * c1 + cm[i] * s1;
                    cm[i] = t;
                }
                r[i] += if m == 0 { a[i] } else { SQRT_2 * (a[i] * cm[i] + b[i] * sm[i]) };
            }
        });
        r
    }

    /// Value and first and second derivatives at `(θ, φ)`, `φ ∈ [0, π]`.
    pub fn eval_d2(&mut self, c: &[f64], theta: f64, phi: f64) -> PointDerivs {
        let lc = super::lmax_of_len(c.len()).unwrap_or(0).min(self.lg.lmax());
        self.lg.eval_d2(phi.cos(), phi.sin(), &mut self.p, &mut self.dp, &mut self.d2p);
        let mut o = PointDerivs::default();
        let (s1, c1) = theta.sin_cos();
        let (mut cm, mut sm) = (1.0, 0.0);
        for m in 0..=lc {
            if m > 0 {
                // cos, sin of mθ by the angle-addition recurrence (one sin_cos per point)
                let t = cm * c1 - sm * s1;
                sm = sm * c1 + cm * s1;
                cm = t;
            }
            let f = if m == 0 { 1.0 } else { SQRT_2 };
            let mf = m as f64;
            for l in m..=lc {
                let k = tri(l, m);
                let cp = c[l * l + l + m] * f;
                let cn = if m == 0 { 0.0 } else { c[l * l + l - m] * f };
                let ang = cp * cm + cn * sm; // angular part
                let dang = mf * (cn * cm - cp * sm);
                let ddang = -mf * mf * ang;
                o.r += ang * self.p[k];
                o.r_t += dang * self.p[k];
                o.r_p += ang * self.dp[k];
                o.r_tt += ddang * self.p[k];
                o.r_tp += dang * self.dp[k];
                o.r_pp += ang * self.d2p[k];
            }
        }
        o
    }
}

/// All `Y_i(θ, φ)`, `i < (lmax+1)²`, at one point (used by tests and small problems).
pub fn basis_at(lmax: usize, theta: f64, phi: f64) -> Vec<f64> {
    let lg = Legendre::new(lmax);
    let mut p = vec![0.0; n_tri(lmax)];
    lg.eval(phi.cos(), phi.sin(), &mut p);
    let mut y = vec![0.0; n_coeffs(lmax)];
    for l in 0..=lmax {
        y[l * l + l] = p[tri(l, 0)];
        for m in 1..=l {
            let (s, c) = (m as f64 * theta).sin_cos();
            y[l * l + l + m] = SQRT_2 * p[tri(l, m)] * c;
            y[l * l + l - m] = SQRT_2 * p[tri(l, m)] * s;
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn orthonormal_on_the_grid_to_degree_60() {
        let lmax = 60;
        let g = GaussLegendreGrid::for_lmax(lmax, 1.0).unwrap(); // 61 x 121: exact for products of degree 120
        let t = Transform::new(lmax, g.clone()).unwrap();
        let mut worst: f64 = 0.0;
        // analyse each basis function sampled on the grid: the result must be a unit vector
        for i in 0..n_coeffs(lmax) {
            let mut c = vec![0.0; n_coeffs(lmax)];
            c[i] = 1.0;
            let r = t.synthesize(&c).unwrap();
            let back = t.analyze(&r).unwrap();
            for (k, v) in back.iter().enumerate() {
                let e = if k == i { 1.0 } else { 0.0 };
                worst = worst.max((v - e).abs());
            }
        }
        assert!(worst < 1e-12, "max |<Y_i,Y_k> - delta| = {worst:e}");
    }

    #[test]
    fn random_band_limited_round_trip() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (lmax, os) in [(20, 1.0), (20, 2.0), (100, 1.0)] {
            let c: Vec<f64> = (0..n_coeffs(lmax)).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let t = Transform::for_lmax(lmax, os).unwrap();
            let back = t.analyze(&t.synthesize(&c).unwrap()).unwrap();
            let err = c.iter().zip(&back).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-12, "lmax {lmax} os {os}: {err:e}");
        }
    }

    #[test]
    fn point_eval_and_grid_synthesis_agree_with_derivatives() {
        let lmax = 12;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let c: Vec<f64> = (0..n_coeffs(lmax)).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let t = Transform::for_lmax(lmax, 1.5).unwrap();
        let d = t.synthesize_d2(&c).unwrap();
        let mut pe = PointEval::new(lmax);
        let g = t.grid();
        for j in [0, 3, g.nlat - 1] {
            for k in [0, 5, g.nlon - 1] {
                let (th, ph) = (g.theta(k), g.phi(j));
                let p = pe.eval_d2(&c, th, ph);
                let i = j * g.nlon + k;
                for (a, b) in
                    [(p.r, d.r[i]), (p.r_t, d.r_t[i]), (p.r_p, d.r_p[i]), (p.r_tt, d.r_tt[i]), (p.r_tp, d.r_tp[i]), (p.r_pp, d.r_pp[i])]
                {
                    assert!((a - b).abs() < 1e-11, "{a} vs {b}");
                }
                assert!((pe.eval(&c, th, ph) - p.r).abs() < 1e-12);
                // finite differences in θ and φ
                let h = 1e-5;
                let fd_t = (pe.eval(&c, th + h, ph) - pe.eval(&c, th - h, ph)) / (2.0 * h);
                let fd_p = (pe.eval(&c, th, ph + h) - pe.eval(&c, th, ph - h)) / (2.0 * h);
                assert!((fd_t - p.r_t).abs() < 1e-6 && (fd_p - p.r_p).abs() < 1e-6, "{fd_t} {} {fd_p} {}", p.r_t, p.r_p);
                let fd_tp = (pe.eval_d2(&c, th, ph + h).r_t - pe.eval_d2(&c, th, ph - h).r_t) / (2.0 * h);
                assert!((fd_tp - p.r_tp).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn degree_one_is_cartesian() {
        // Y_1^1, Y_1^-1, Y_1^0 = sqrt(3/4pi) x, y, z
        let k = (3.0 / (4.0 * PI)).sqrt();
        for (th, ph) in [(0.3, 1.2), (4.0, 0.1), (2.0, 3.0)] {
            let y = basis_at(1, th, ph);
            let (x, yy, z) = (f64::cos(th) * f64::sin(ph), f64::sin(th) * f64::sin(ph), f64::cos(ph));
            assert!((y[3] - k * x).abs() < 1e-15 && (y[1] - k * yy).abs() < 1e-15 && (y[2] - k * z).abs() < 1e-15);
        }
    }
}
