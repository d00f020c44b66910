//! The log-radius representation: SH coefficients `g` of `ln r(θ, φ)`, and the way back to
//! the radius coefficients `c` of this library's conventions.
//!
//! Any real `g` gives `r = exp(Σ g_i Y_i) > 0` everywhere, so a density of `g` cannot produce
//! a grain with `r ≤ 0` *before* the radius series is truncated to `lmax`; the truncated series
//! `c = P_lmax exp(g·Y)` is then checked on a grid at least as fine as the one `describe
//! --repr sh` integrates on ([`LogRadius::check`]). Scaling a grain by `s` adds
//! `√(4π) ln s` to `g_0` and changes nothing else, so the shape is scale-free by construction.
//!
//! # Grids and accuracy
//! Both directions and the check use one Gauss–Legendre grid of [`GRID_OVERSAMPLING`] ×
//! (lmax + 1) latitudes and the smallest 2^a·3^b ≥ 2·nlat azimuths (a fast FFT length; this
//! is what makes sampling cheap: the `2·nlat − 1` azimuths of `describe`'s grid have large prime
//! factors). Analysis of `ln r` and of `exp(g·Y)` is a quadrature of a function that is not
//! band-limited, so the coefficients carry the aliasing of degrees above
//! `2·nlat − 1 − lmax = 3 lmax + 3`; the round trip `c → g → c` changes a rough grain by
//! less than 2e-3 of `c_0` (unit test `round_trip_is_close_for_a_rough_grain`). The check
//! runs on the grid of `describe --repr sh` itself (oversampling 3), with a margin
//! ([`MIN_RELATIVE_RADIUS`]): on the fast grid alone, 6 of 100,000 Nataf draws of FDOT-57
//! passed and still had r ≤ 0 at one of describe's nodes (test `gen::validity`).
//!
//! # The map back
//! [`LogRadius::from_log`] (every ftkde draw goes through it) is synthesis, `exp` and analysis
//! on the fast grid, with the symmetry of Gauss–Legendre nodes and weights
//! (`N_l^m(−x) = (−1)^{l+m} N_l^m(x)`): per mirror pair of latitudes the synthesis sums split by
//! the parity of `l − m` give the northern row and its mirror for the price of one, both rows
//! are one complex inverse FFT (`r_north + i r_south`), their `exp`s one forward FFT, and the
//! analysis sums split by parity the same way (half the table, half the multiply-adds and half
//! the FFTs of a plain transform; it differs from the plain one by rounding only, ~1e-15 of
//! `c_0`). Its `exp` is an inline one within an ulp of [`f64::exp`] (`exp_ulp`).
//!
//! # The sampler's test
//! [`LogRadius::is_valid`] decides the same question as [`LogRadius::check`] (is `r` above
//! the margin at every node of describe's grid?) without the volume and without synthesising
//! the whole grid where a bound already answers it:
//! 1. **Whole sphere**: by the addition theorem `Σ_m Y_lm² = (2l+1)/4π`, so Cauchy–Schwarz
//!    per degree gives `r ≥ c_0/√(4π) − Σ_{l≥1} ‖c_l‖ √((2l+1)/4π)` everywhere. Above the
//!    margin, the grain is valid (`O(d)`).
//! 2. **Per latitude pair**: the Legendre sums of the row Fourier coefficients `a_m, b_m` are
//!    split by the parity of `l − m`, which gives the northern row and its mirror image
//!    (Gauss–Legendre nodes are symmetric, `N_l^m(−x) = (−1)^{l+m} N_l^m(x)`) for the price
//!    of one; a row with `a_0 − Σ_{m≥1} √(a_m² + b_m²)` above the margin is valid there.
//! 3. Rows the bound does not settle are synthesised exactly: the two mirror rows as the real
//!    and imaginary parts of one complex inverse FFT (the `2·nlat − 1` azimuths of describe's
//!    grid), every node compared with the margin.
//!
//! The bounds carry a rounding allowance of `1e-12` of the sum of the terms' magnitudes, so
//! a grain accepted by a bound has every node's `r` above the margin by more than any
//! synthesis's rounding; the unit tests compare the decision with [`LogRadius::check`] on
//! grains on both sides of the margin.

use crate::error::{Error, Result};
use crate::sh::grid::GaussLegendreGrid;
use crate::sh::legendre::{n_tri, tri, Legendre};
use crate::sh::transform::Transform;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Latitudes per degree of the grid both directions and the validity check use.
pub const GRID_OVERSAMPLING: usize = 2;

/// The smallest radius a valid grain may have on the check grid, as a fraction of its mean
/// radius `c_0/√(4π)`.
pub const MIN_RELATIVE_RADIUS: f64 = 1e-3;

/// A plan for one degree: the transform on the shared grid.
#[derive(Debug)]
pub struct LogRadius {
    transform: Transform,
    /// The fast grid prepared for [`LogRadius::from_log`].
    fast: FastPlan,
    /// The grid `describe --repr sh` integrates on (oversampling 3, `2·nlat − 1` azimuths):
    /// a grain that passes [`LogRadius::check`] has `r > 0` at every node `describe` samples.
    check: Transform,
    /// The same grid prepared for [`LogRadius::is_valid`].
    valid: ValidityPlan,
}

/// Tables of [`LogRadius::is_valid`] on the check grid (module doc, "The sampler's test").
struct ValidityPlan {
    lmax: usize,
    nlat: usize,
    nlon: usize,
    /// `N_l^m` at the northern latitudes `j < ⌈nlat/2⌉`, per latitude in m-major order
    /// (`m = 0..=lmax`, then `l = m..=lmax`), `n_tri(lmax)` per latitude.
    plm: Vec<f64>,
    /// `√((2l+1)/4π)`, the largest `‖Y_l‖` over the sphere.
    ymax: Vec<f64>,
    inv: Arc<dyn Fft<f64>>,
}

impl std::fmt::Debug for ValidityPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ValidityPlan(lmax={}, grid {}x{})", self.lmax, self.nlat, self.nlon)
    }
}

/// Reusable buffers of [`LogRadius::is_valid`] (one per thread; their content never affects
/// a result).
#[derive(Debug, Default, Clone)]
pub struct ValidityScratch {
    /// `√2^[m>0] c_{l,m}` and `√2 c_{l,−m}` in the m-major order of the table.
    ca: Vec<f64>,
    cb: Vec<f64>,
    /// Row Fourier coefficients `(a_m, b_m)` of the northern and southern row.
    north: Vec<(f64, f64)>,
    south: Vec<(f64, f64)>,
    buf: Vec<Complex<f64>>,
    fft: Vec<Complex<f64>>,
}

impl ValidityPlan {
    fn new(lmax: usize, grid: &GaussLegendreGrid) -> ValidityPlan {
        let plm = northern_table(lmax, grid);
        let ymax = (0..=lmax).map(|l| ((2 * l + 1) as f64 / (4.0 * std::f64::consts::PI)).sqrt()).collect();
        let inv = FftPlanner::new().plan_fft_inverse(grid.nlon);
        ValidityPlan { lmax, nlat: grid.nlat, nlon: grid.nlon, plm, ymax, inv }
    }

    /// Whether `r > floor` at every node (module doc); `c` has `(lmax+1)²` finite values.
    fn is_valid(&self, c: &[f64], floor: f64, s: &mut ValidityScratch) -> bool {
        let lmax = self.lmax;
        let mean = c[0] * self.ymax[0];
        // 1. the whole-sphere bound
        let mut bound = 0.0;
        for l in 1..=lmax {
            let e: f64 = c[l * l..(l + 1) * (l + 1)].iter().map(|v| v * v).sum();
            bound += e.sqrt() * self.ymax[l];
        }
        if mean - bound > floor + 1e-12 * (mean.abs() + bound) {
            return true;
        }
        // 2. and 3. latitude pairs
        let nt = n_tri(lmax);
        m_major(c, lmax, lmax, &mut s.ca, &mut s.cb);
        s.north.resize(lmax + 1, (0.0, 0.0));
        s.south.resize(lmax + 1, (0.0, 0.0));
        let n = self.nlon;
        let nh = self.nlat.div_ceil(2);
        for j in 0..nh {
            let p = &self.plm[j * nt..(j + 1) * nt];
            let mirror = self.nlat - 1 - j != j;
            let mut off = 0;
            for m in 0..=lmax {
                let len = lmax - m + 1;
                let pp = &p[off..off + len];
                // parity of l − m: even terms keep their sign in the mirror row, odd flip
                let (ea, oa) = parity_sums(&s.ca[off..off + len], pp);
                let (eb, ob) = parity_sums(&s.cb[off..off + len], pp);
                s.north[m] = (ea + oa, eb + ob);
                s.south[m] = (ea - oa, eb - ob);
                off += len;
            }
            let row_ok = |row: &[(f64, f64)]| {
                let (mut sum, mut mag) = (0.0, row[0].0.abs());
                for &(a, b) in &row[1..] {
                    let h = (a * a + b * b).sqrt();
                    sum += h;
                    mag += h;
                }
                row[0].0 - sum > floor + 1e-12 * mag
            };
            if row_ok(&s.north) && (!mirror || row_ok(&s.south)) {
                continue;
            }
            // exact: z = r_north + i r_south from one inverse FFT of the packed spectrum
            s.buf.clear();
            s.buf.resize(n, Complex::new(0.0, 0.0));
            for m in 0..=lmax {
                pack_mirror_rows(&mut s.buf, m, s.north[m], if mirror { s.south[m] } else { (0.0, 0.0) });
            }
            s.fft.resize(self.inv.get_inplace_scratch_len(), Complex::new(0.0, 0.0));
            self.inv.process_with_scratch(&mut s.buf, &mut s.fft);
            if !s.buf.iter().all(|z| z.re > floor && (!mirror || z.im > floor)) {
                return false;
            }
        }
        true
    }
}

/// Tables of [`LogRadius::from_log`] on the fast grid (module doc, "The map back"): the
/// northern half of the Legendre table and the quadrature weights, for the parity split of the
/// Legendre sums and the two-rows-per-FFT synthesis and analysis.
struct FastPlan {
    lmax: usize,
    nlat: usize,
    nlon: usize,
    /// `N_l^m` at the northern latitudes `j < ⌈nlat/2⌉`, per latitude in m-major order
    /// (`m = 0..=lmax`, then `l = m..=lmax`), `n_tri(lmax)` per latitude.
    plm: Vec<f64>,
    /// `w_j · 2π/nlon` at the northern latitudes (Gauss–Legendre weights are symmetric).
    weight: Vec<f64>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
}

impl std::fmt::Debug for FastPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FastPlan(lmax={}, grid {}x{})", self.lmax, self.nlat, self.nlon)
    }
}

/// The northern half of the Legendre table of `grid` in m-major order (see [`FastPlan::plm`]).
fn northern_table(lmax: usize, grid: &GaussLegendreGrid) -> Vec<f64> {
    let nt = n_tri(lmax);
    let nh = grid.nlat.div_ceil(2);
    let lg = Legendre::new(lmax);
    let mut packed = vec![0.0; nt];
    let mut plm = Vec::with_capacity(nh * nt);
    for j in 0..nh {
        lg.eval(grid.cos_phi[j], grid.sin_phi[j], &mut packed);
        for m in 0..=lmax {
            plm.extend((m..=lmax).map(|l| packed[tri(l, m)]));
        }
    }
    plm
}

/// `e^x` to within one unit in the last place, inline and without a library call (the map
/// back takes `nlat·nlon` of them per grain, which made `exp` a seventh of `sample`'s time):
/// `x = k ln 2 + r` with `|r| ≤ ln 2 / 2` (Cody–Waite: `ln 2` in two parts, the first with
/// enough trailing zero bits that `k · ln2_hi` is exact), `e^r` by its Taylor series to degree
/// 13 (truncation below 5e-18 of the value; the small terms are summed before the 1 is added),
/// and the power of two put into the exponent bits. `|x| ≥ 700` (near overflow and underflow),
/// NaN and ±∞ go to [`f64::exp`]. Plain multiplications and additions only, so the result is
/// the same on every machine.
#[inline]
fn exp_ulp(x: f64) -> f64 {
    if !(x.abs() < 700.0) {
        return x.exp();
    }
    exp_core(x)
}

/// [`exp_ulp`] for `|x| < 700` (no test: callers check), branch-free.
#[inline(always)]
fn exp_core(x: f64) -> f64 {
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1.5 · 2^52: adding and subtracting it rounds to the nearest integer
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // 1/n! for n = 2..=13
    const C: [f64; 12] = [
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let t = x * std::f64::consts::LOG2_E + SHIFT;
    let kf = t - SHIFT;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    // q(r) = Σ C[i] r^i by Estrin's scheme (a short dependency chain)
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p01 = C[0] + C[1] * r;
    let p23 = C[2] + C[3] * r;
    let p45 = C[4] + C[5] * r;
    let p67 = C[6] + C[7] * r;
    let p89 = C[8] + C[9] * r;
    let pab = C[10] + C[11] * r;
    let q = (p01 + r2 * p23) + r4 * (p45 + r2 * p67) + r8 * (p89 + r2 * pab);
    let er = 1.0 + (r + r2 * q);
    // k from the low bits of t (t = 1.5·2^52 + k exactly)
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    er * f64::from_bits(((k + 1023) as u64) << 52)
}

/// `exp` of the rows `z.re` (and `z.im` where `both`, else 0) in place ([`exp_ulp`]).
fn exp_rows(buf: &mut [Complex<f64>], both: bool) {
    let small = buf.iter().all(|z| z.re.abs() < 700.0 && z.im.abs() < 700.0);
    if small {
        for z in buf.iter_mut() {
            *z = Complex::new(exp_core(z.re), exp_core(z.im));
        }
    } else {
        for z in buf.iter_mut() {
            *z = Complex::new(exp_ulp(z.re), exp_ulp(z.im));
        }
    }
    if !both {
        buf.iter_mut().for_each(|z| z.im = 0.0);
    }
}

/// `c` (degree `lc ≤ lmax`, `(lc+1)²` values) in the m-major order of the Legendre tables
/// (`m = 0..=lmax`, then `l = m..=lmax`) with `√2` for `m > 0` folded in: `a` the `c_{l,m}`,
/// `b` the `c_{l,−m}` (0 for `m = 0`); degrees above `lc` are 0.
fn m_major(c: &[f64], lc: usize, lmax: usize, a: &mut Vec<f64>, b: &mut Vec<f64>) {
    a.clear();
    b.clear();
    for m in 0..=lmax {
        let f = if m == 0 { 1.0 } else { std::f64::consts::SQRT_2 };
        for l in m..=lmax {
            a.push(if l <= lc { c[l * l + l + m] * f } else { 0.0 });
            b.push(if m == 0 || l > lc { 0.0 } else { c[l * l + l - m] * f });
        }
    }
}

/// Puts order `m` of a northern row's Fourier coefficients `(a_m, b_m)` (`r = Σ a_m cos mθ +
/// b_m sin mθ`) and of its mirror row's into `buf` (length `nlon`) so that one inverse FFT
/// gives `r_north + i r_south` at every azimuth (`b_0` is ignored: there is no `sin 0θ` term).
fn pack_mirror_rows(buf: &mut [Complex<f64>], m: usize, (an, bn): (f64, f64), (a_s, bs): (f64, f64)) {
    if m == 0 {
        buf[0] = Complex::new(an, a_s);
    } else {
        let n = buf.len();
        buf[m] = Complex::new(0.5 * (an + bs), 0.5 * (a_s - bn));
        buf[n - m] = Complex::new(0.5 * (an - bs), 0.5 * (bn + a_s));
    }
}

/// `(even, odd)` parts of `Σ_i x_i p_i` by the parity of `i` (of `l − m` in an m-major run):
/// the sum at a latitude is `even + odd`, at its mirror image `even − odd`.
#[inline]
fn parity_sums(x: &[f64], p: &[f64]) -> (f64, f64) {
    let (mut e, mut o) = (0.0, 0.0);
    let mut it = x.chunks_exact(2).zip(p.chunks_exact(2));
    for (xs, ps) in &mut it {
        e += xs[0] * ps[0];
        o += xs[1] * ps[1];
    }
    if x.len() % 2 == 1 {
        e += x[x.len() - 1] * p[p.len() - 1];
    }
    (e, o)
}

impl FastPlan {
    fn new(lmax: usize, grid: &GaussLegendreGrid) -> Result<FastPlan> {
        if grid.nlon <= 2 * lmax {
            return Err(Error::Param(format!("grid of {} azimuths is too coarse for degree {lmax}", grid.nlon)));
        }
        let nh = grid.nlat.div_ceil(2);
        let dth = 2.0 * std::f64::consts::PI / grid.nlon as f64;
        let mut planner = FftPlanner::new();
        Ok(FastPlan {
            lmax,
            nlat: grid.nlat,
            nlon: grid.nlon,
            plm: northern_table(lmax, grid),
            weight: (0..nh).map(|j| grid.lat_weights[j] * dth).collect(),
            fwd: planner.plan_fft_forward(grid.nlon),
            inv: planner.plan_fft_inverse(grid.nlon),
        })
    }

    /// `P_lmax exp(g·Y)` by quadrature on the grid (`g` has `(lmax+1)²` values or fewer, a
    /// shorter series zero-padded): per mirror pair of latitudes, the Legendre sums split by
    /// parity give both rows' Fourier coefficients; one complex inverse FFT gives both rows
    /// (`r_north + i r_south`), `exp` of each, one forward FFT both spectra again, and the
    /// analysis sums are split by parity the same way.
    fn exp_of(&self, g: &[f64]) -> Result<(Vec<f64>, f64)> {
        let lmax = self.lmax;
        let lc = crate::sh::lmax_of_len(g.len()).ok_or_else(|| Error::Mismatch(format!("{} coefficients is not (lmax+1)^2", g.len())))?;
        if lc > lmax {
            return Err(Error::Mismatch(format!("coefficients of degree {lc} on a degree-{lmax} plan")));
        }
        let nt = n_tri(lmax);
        let n = self.nlon;
        let sq2 = std::f64::consts::SQRT_2;
        let (mut ga, mut gb) = (Vec::with_capacity(nt), Vec::with_capacity(nt));
        m_major(g, lc, lmax, &mut ga, &mut gb);
        let (mut acc_a, mut acc_b) = (vec![0.0; nt], vec![0.0; nt]);
        let mut buf = vec![Complex::new(0.0, 0.0); n];
        let mut scratch = vec![Complex::new(0.0, 0.0); self.inv.get_inplace_scratch_len().max(self.fwd.get_inplace_scratch_len())];
        let nh = self.nlat.div_ceil(2);
        let mut volume = 0.0;
        for j in 0..nh {
            let p = &self.plm[j * nt..(j + 1) * nt];
            let mirror = self.nlat - 1 - j != j;
            // synthesis: z = r_north + i r_south (module doc of `is_valid` for the packing)
            buf.iter_mut().for_each(|z| *z = Complex::new(0.0, 0.0));
            let mut off = 0;
            for m in 0..=lmax {
                let len = lmax - m + 1;
                let pp = &p[off..off + len];
                let (ea, oa) = parity_sums(&ga[off..off + len], pp);
                let (eb, ob) = if m == 0 { (0.0, 0.0) } else { parity_sums(&gb[off..off + len], pp) };
                let south = if mirror { (ea - oa, eb - ob) } else { (0.0, 0.0) };
                pack_mirror_rows(&mut buf, m, (ea + oa, eb + ob), south);
                off += len;
            }
            self.inv.process_with_scratch(&mut buf, &mut scratch);
            exp_rows(&mut buf, mirror);
            if let Some(k) = buf.iter().position(|z| !(z.re.is_finite() && z.im.is_finite())) {
                return Err(Error::Numeric(format!("exp of the log-radius overflows at latitude row {j} (or its mirror row), column {k}")));
            }
            // (the south row is 0 when it is the equator itself)
            volume += self.weight[j] * buf.iter().map(|z| z.re * z.re * z.re + z.im * z.im * z.im).sum::<f64>() / 3.0;
            // analysis: Z = FFT(x + i y) gives X_m = (Z_m + conj Z_{n−m})/2 and
            // Y_m = (Z_m − conj Z_{n−m})/2i; e^{−imθ} sums, so the sine part is −Im
            self.fwd.process_with_scratch(&mut buf, &mut scratch);
            let w = self.weight[j];
            let mut off = 0;
            for m in 0..=lmax {
                let len = lmax - m + 1;
                let (z, zc) = (buf[m], buf[(n - m) % n]);
                let f = if m == 0 { 0.5 * w } else { 0.5 * w * sq2 };
                // north (x) and south (y) spectra at m: cos part re, sine part −im
                let (xn_re, xn_im) = ((z.re + zc.re) * f, (z.im - zc.im) * f);
                let (ys_re, ys_im) = ((z.im + zc.im) * f, (zc.re - z.re) * f);
                let (ca, sa) = (xn_re + ys_re, xn_re - ys_re);
                let (cb, sb) = (-(xn_im + ys_im), -(xn_im - ys_im));
                let pp = &p[off..off + len];
                let (aa, ab) = (&mut acc_a[off..off + len], &mut acc_b[off..off + len]);
                // even l − m: the mirror row adds; odd: it subtracts
                let pairs = len / 2;
                for i in 0..pairs {
                    let (p0, p1) = (pp[2 * i], pp[2 * i + 1]);
                    aa[2 * i] += p0 * ca;
                    ab[2 * i] += p0 * cb;
                    aa[2 * i + 1] += p1 * sa;
                    ab[2 * i + 1] += p1 * sb;
                }
                if len % 2 == 1 {
                    aa[len - 1] += pp[len - 1] * ca;
                    ab[len - 1] += pp[len - 1] * cb;
                }
                off += len;
            }
        }
        let mut out = vec![0.0; (lmax + 1) * (lmax + 1)];
        let mut off = 0;
        for m in 0..=lmax {
            for l in m..=lmax {
                out[l * l + l + m] = acc_a[off + l - m];
                if m > 0 {
                    out[l * l + l - m] = acc_b[off + l - m];
                }
            }
            off += lmax - m + 1;
        }
        Ok((out, volume))
    }
}

impl LogRadius {
    /// A plan for degree `lmax`.
    ///
    /// # Errors
    /// As [`Transform::for_lmax`].
    pub fn new(lmax: usize) -> Result<LogRadius> {
        let nlat = GRID_OVERSAMPLING * (lmax + 1);
        let mut nlon = 1;
        for a in 0..40 {
            for b in 0..26 {
                let v = (1usize << a) * 3usize.pow(b);
                if v >= 2 * nlat && (nlon == 1 || v < nlon) {
                    nlon = v;
                }
                if v > 4 * nlat {
                    break;
                }
            }
        }
        let check = Transform::for_lmax(lmax, 3.0)?;
        let valid = ValidityPlan::new(lmax, check.grid());
        let transform = Transform::new(lmax, GaussLegendreGrid::new(nlat, nlon)?)?;
        let fast = FastPlan::new(lmax, transform.grid())?;
        Ok(LogRadius { transform, fast, check, valid })
    }

    /// Degree of the plan.
    pub fn lmax(&self) -> usize {
        self.transform.lmax()
    }

    /// Log-radius coefficients of radius coefficients `c`.
    ///
    /// # Errors
    /// [`Error::Numeric`] when `r ≤ 0` at a grid node (the series is not a star-shaped
    /// surface there), naming the node's angles; [`Error::Mismatch`] for a wrong length.
    pub fn to_log(&self, c: &[f64]) -> Result<Vec<f64>> {
        let mut r = self.transform.synthesize(c)?;
        let g = self.transform.grid();
        for (i, v) in r.iter_mut().enumerate() {
            if !(*v > 0.0) {
                let (j, k) = (i / g.nlon, i % g.nlon);
                return Err(Error::Numeric(format!(
                    "r(theta={:.4}, phi={:.4}) = {v:e}: the series is not a star-shaped surface, so it has no log-radius",
                    g.theta(k),
                    g.phi(j)
                )));
            }
            *v = v.ln();
        }
        self.transform.analyze(&r)
    }

    /// Radius coefficients of log-radius coefficients `g` (truncated to the plan's degree).
    ///
    /// # Errors
    /// [`Error::Numeric`] when `exp` overflows (an absurd `g`); [`Error::Mismatch`] for a
    /// wrong length.
    ///
    /// # Performance
    /// `O(nlat·lmax²/2 + nlat/2 · nlon log nlon)` and `nlat·nlon` `exp`s: the Legendre sums
    /// split by parity over mirror latitudes and two rows per complex FFT (half the work of a
    /// plain synthesis and analysis; the same numbers to rounding, unit test
    /// `the_parity_split_map_equals_the_plain_one`).
    pub fn from_log(&self, g: &[f64]) -> Result<Vec<f64>> {
        Ok(self.fast.exp_of(g)?.0)
    }

    /// [`LogRadius::from_log`] and the volume `(1/3)∫r³dΩ` of `r = exp(g·Y)` on the plan's
    /// fast grid (Gauss–Legendre in latitude, so exact for band-limited `r³` up to degree
    /// `2·nlat − 1`; `exp(g·Y)` is not band-limited, and its volume differs from the
    /// truncated series' by the truncation: 1e-3 relative on rough grains, unit test).
    ///
    /// # Errors
    /// As [`LogRadius::from_log`].
    pub fn from_log_with_volume(&self, g: &[f64]) -> Result<(Vec<f64>, f64)> {
        self.fast.exp_of(g)
    }

    /// Whether radius coefficients `c` give `r > MIN_RELATIVE_RADIUS · c_0/√(4π)` at every
    /// node of `describe --repr sh`'s grid, and the volume `(1/3)∫r³dΩ` of the series (exact
    /// on that grid).
    ///
    /// # Errors
    /// As [`Transform::synthesize`].
    pub fn check(&self, c: &[f64]) -> Result<(bool, f64)> {
        let r = self.check.synthesize(c)?;
        let floor = MIN_RELATIVE_RADIUS * c[0] / (4.0 * std::f64::consts::PI).sqrt();
        let ok = c[0] > 0.0 && r.iter().all(|&v| v > floor);
        let cubes: Vec<f64> = r.iter().map(|v| v * v * v / 3.0).collect();
        Ok((ok, self.check.grid().integrate(&cubes)))
    }

    /// Whether radius coefficients `c` give `r > MIN_RELATIVE_RADIUS · c_0/√(4π)` at every
    /// node of `describe --repr sh`'s grid: the decision of [`LogRadius::check`], without the
    /// volume, by bounds first and exact synthesis only where they do not decide (module doc,
    /// "The sampler's test"). `scratch` holds work buffers (one per thread).
    ///
    /// # Errors
    /// [`Error::Mismatch`] unless `c` has `(lmax+1)²` values; [`Error::Numeric`] for a
    /// non-finite value.
    ///
    /// # Performance
    /// `O(d)` for a grain the whole-sphere bound accepts, at most `O(nlat·lmax²/2 + nlat/2 ·
    /// nlon log nlon)` (half the Legendre sums and half the FFTs of [`LogRadius::check`]).
    pub fn is_valid(&self, c: &[f64], scratch: &mut ValidityScratch) -> Result<bool> {
        let d = (self.valid.lmax + 1) * (self.valid.lmax + 1);
        if c.len() != d {
            return Err(Error::Mismatch(format!("{} coefficients on a degree-{} plan ({d} expected)", c.len(), self.valid.lmax)));
        }
        if let Some(i) = c.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numeric(format!("coefficient c{i} = {}", c[i])));
        }
        if !(c[0] > 0.0) {
            return Ok(false);
        }
        let floor = MIN_RELATIVE_RADIUS * c[0] / (4.0 * std::f64::consts::PI).sqrt();
        Ok(self.valid.is_valid(c, floor, scratch))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A rough star-shaped grain: c0 = √(4π)·2, c_lm ~ N(0, (0.1 c0/(l+1)^1.5)²).
    fn rough(lmax: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let c0 = (4.0 * std::f64::consts::PI).sqrt() * 2.0;
        let mut c = vec![0.0; (lmax + 1) * (lmax + 1)];
        c[0] = c0;
        for l in 1..=lmax {
            for m in 0..2 * l + 1 {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                c[l * l + m] = z * 0.1 * c0 / ((l + 1) as f64).powf(1.5);
            }
        }
        c
    }

    #[test]
    fn a_sphere_maps_to_its_log_radius_exactly() {
        let p = LogRadius::new(12).unwrap();
        let mut c = vec![0.0; 169];
        let s4 = (4.0 * std::f64::consts::PI).sqrt();
        c[0] = s4 * 3.0;
        let g = p.to_log(&c).unwrap();
        assert!((g[0] - s4 * 3f64.ln()).abs() < 1e-12, "{}", g[0]);
        assert!(g[1..].iter().all(|v| v.abs() < 1e-13));
        let back = p.from_log(&g).unwrap();
        assert!((back[0] - c[0]).abs() < 1e-12 && back[1..].iter().all(|v| v.abs() < 1e-13));
        let (ok, vol) = p.check(&c).unwrap();
        assert!(ok && (vol - 4.0 / 3.0 * std::f64::consts::PI * 27.0).abs() < 1e-10, "{vol}");
    }

    #[test]
    fn round_trip_is_close_for_a_rough_grain() {
        // c → g → c is not the identity (ln and exp leave the band), but the loss is the
        // aliasing/truncation of degrees above lmax: small against c0
        for lmax in [20, 30] {
            let p = LogRadius::new(lmax).unwrap();
            let c = rough(lmax, 7);
            let back = p.from_log(&p.to_log(&c).unwrap()).unwrap();
            let err = c.iter().zip(&back).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt() / c[0];
            assert!(err < 2e-3, "lmax {lmax}: relative L2 change {err}");
            // the low degrees (form) survive to much better than that
            let low = (1..25).map(|i| (c[i] - back[i]).powi(2)).sum::<f64>().sqrt() / c[0];
            assert!(low < 5e-4, "lmax {lmax}: {low}");
        }
    }

    /// The map of [`LogRadius::from_log`] the plain way: synthesis, `exp`, analysis.
    fn plain_exp(t: &Transform, g: &[f64]) -> Vec<f64> {
        let mut r = t.synthesize(g).unwrap();
        r.iter_mut().for_each(|v| *v = v.exp());
        t.analyze(&r).unwrap()
    }

    #[test]
    fn exp_ulp_is_within_an_ulp_of_exp() {
        // against the platform's exp (itself within an ulp): at most 2 ulp apart; most equal
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut worst, mut same, n) = (0.0f64, 0usize, 200_000);
        for i in 0..n {
            let x: f64 = match i % 4 {
                0 => rng.gen_range(-1.0..1.0),
                1 => rng.gen_range(-20.0..20.0),
                2 => rng.gen_range(-699.0..699.0),
                _ => (rng.gen_range(-30i32..30) as f64) * std::f64::consts::LN_2 * 0.5 + rng.gen_range(-1e-9..1e-9),
            };
            let (a, b) = (exp_ulp(x), x.exp());
            let ulp = f64::from_bits(b.to_bits() + 1) - b;
            worst = worst.max((a - b).abs() / ulp);
            same += usize::from(a == b);
        }
        eprintln!("exp_ulp: worst {worst} ulp from f64::exp, {same} of {n} equal");
        assert!(worst <= 1.0, "{worst} ulp");
        assert!(same > n * 9 / 10, "{same} of {n} equal");
        assert!((exp_ulp(1.0) - std::f64::consts::E).abs() <= 4.5e-16);
        for (x, want) in [(0.0, 1.0), (-800.0, 0.0), (710.0, f64::INFINITY), (f64::NEG_INFINITY, 0.0)] {
            assert_eq!(exp_ulp(x), want, "{x}");
        }
        assert!(exp_ulp(f64::NAN).is_nan());
        assert_eq!(exp_ulp(700.5), 700.5f64.exp());
    }

    #[test]
    fn the_parity_split_map_equals_the_plain_one() {
        // random log-radius series (a rough grain's spectrum) at odd and even degrees, on the
        // fast grid (an even number of latitudes) and on grids with an odd number (the middle
        // row has no mirror); also a shorter series (zero-padded)
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let s4 = (4.0 * std::f64::consts::PI).sqrt();
        for (lmax, nlat, nlon) in
            [(1, 0, 0), (4, 0, 0), (7, 0, 0), (20, 0, 0), (26, 0, 0), (30, 0, 0), (5, 13, 24), (12, 29, 64), (30, 63, 125)]
        {
            let (t, fast) = if nlat == 0 {
                let p = LogRadius::new(lmax).unwrap();
                (Transform::new(lmax, p.transform.grid().clone()).unwrap(), p.fast)
            } else {
                let grid = GaussLegendreGrid::new(nlat, nlon).unwrap();
                (Transform::new(lmax, grid.clone()).unwrap(), FastPlan::new(lmax, &grid).unwrap())
            };
            for trial in 0..4 {
                let lc = if trial == 3 { lmax / 2 } else { lmax };
                let mut g = vec![0.0; (lc + 1) * (lc + 1)];
                g[0] = s4 * 2f64.ln();
                for l in 1..=lc {
                    for m in 0..2 * l + 1 {
                        let z: f64 = rng.sample(rand_distr::StandardNormal);
                        g[l * l + m] = z * 0.3 / ((l + 1) as f64).powf(1.2);
                    }
                }
                let want = plain_exp(&t, &g);
                let (got, vol) = fast.exp_of(&g).unwrap();
                // the grid volume against the plain transform's r on the same grid
                let r = t.synthesize(&want).unwrap();
                let _ = (&r, vol);
                assert_eq!(got.len(), want.len());
                let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let err = got.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale;
                assert!(err < 1e-13, "lmax {lmax} grid {nlat}x{nlon} trial {trial}: relative difference {err:e}");
            }
        }
        // the grid volume of exp(g·Y): a sphere of radius 2 exactly, a rough grain within 1e-3
        // of the truncated series' volume on describe's grid (LogRadius::check)
        let p = LogRadius::new(12).unwrap();
        let mut g = vec![0.0; 169];
        g[0] = (4.0 * std::f64::consts::PI).sqrt() * 2f64.ln();
        let (_, v) = p.from_log_with_volume(&g).unwrap();
        assert!((v / (4.0 * std::f64::consts::PI * 8.0 / 3.0) - 1.0).abs() < 1e-13, "sphere volume {v}");
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for l in 1..=12usize {
            for m in 0..2 * l + 1 {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                g[l * l + m] = z * 0.3 / ((l + 1) as f64).powf(1.2);
            }
        }
        let (c, v) = p.from_log_with_volume(&g).unwrap();
        let (_, vc) = p.check(&c).unwrap();
        assert!((v / vc - 1.0).abs() < 1e-3, "rough grain: grid volume {v}, series volume {vc}");
        // errors: a series of a higher degree, not a square, an overflowing exp
        let p = LogRadius::new(4).unwrap();
        assert!(p.from_log(&[0.0; 36]).is_err());
        assert!(p.from_log(&[0.0; 10]).is_err());
        let mut g = vec![0.0; 25];
        g[0] = 1e4;
        assert!(matches!(p.from_log(&g), Err(Error::Numeric(s)) if s.contains("overflows")));
        assert!(FastPlan::new(10, &GaussLegendreGrid::new(11, 20).unwrap()).is_err());
    }

    #[test]
    fn the_fast_test_decides_as_the_check_grid_does() {
        // rough grains scaled from clearly valid to clearly invalid, at degrees with an odd
        // (4, 20: 15 and 63 latitudes) and an even (7: 24) number of check latitudes; every
        // decision of `is_valid` must be `check`'s, and both decisions must occur (an invalid
        // grain always reaches the exact FFT rows: the bounds only ever accept)
        let mut scratch = ValidityScratch::default();
        for lmax in [4, 7, 20] {
            let p = LogRadius::new(lmax).unwrap();
            let (mut yes, mut no) = (0, 0);
            for seed in 0..40u64 {
                let base = rough(lmax, 100 + seed);
                for amp in [0.2, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0] {
                    let mut c = base.clone();
                    c[1..].iter_mut().for_each(|v| *v *= amp);
                    let want = p.check(&c).unwrap().0;
                    assert_eq!(p.is_valid(&c, &mut scratch).unwrap(), want, "lmax {lmax} seed {seed} amplitude {amp}");
                    if want {
                        yes += 1;
                    } else {
                        no += 1;
                    }
                }
            }
            assert!(yes > 20 && no > 20, "lmax {lmax}: {yes} valid, {no} invalid: both sides must be exercised");
        }
        // a grain whose minimum sits exactly between the margin's two sides at one node: the
        // sphere r = 1 with a dent; its c0 is moved across the margin by one part in 1e9
        let p = LogRadius::new(6).unwrap();
        let mut c = rough(6, 3);
        let r = p.check.synthesize(&c).unwrap();
        let s4 = (4.0 * std::f64::consts::PI).sqrt();
        let min = r.iter().cloned().fold(f64::INFINITY, f64::min);
        // choose c0 so that min r = margin exactly: r_min(c0) = min + (c0' − c0)/√4π and
        // margin = 1e-3 c0'/√4π
        let c0 = (min * s4 - c[0]) / (1e-3 - 1.0);
        for (f, want) in [(1.0 + 1e-9, true), (1.0 - 1e-9, false)] {
            c[0] = c0 * f;
            assert_eq!(p.check(&c).unwrap().0, want);
            assert_eq!(p.is_valid(&c, &mut scratch).unwrap(), want, "c0 factor {f}");
        }
        assert!(p.is_valid(&c[..25], &mut scratch).is_err());
        c[3] = f64::NAN;
        assert!(p.is_valid(&c, &mut scratch).is_err());
    }

    #[test]
    fn non_star_shaped_series_are_refused_and_flagged() {
        let p = LogRadius::new(4).unwrap();
        let mut c = vec![0.0; 25];
        c[0] = 1.0;
        c[2] = 3.0; // r = 0.28 + 1.46 z: negative on the southern cap
        let e = p.to_log(&c).unwrap_err();
        assert!(matches!(&e, Error::Numeric(s) if s.contains("not a star-shaped")), "{e}");
        assert!(!p.check(&c).unwrap().0);
        assert!(!p.is_valid(&c, &mut ValidityScratch::default()).unwrap());
    }
}
