//! Normalised associated Legendre functions `N_l^m(φ) = C(l,m) P_l^m(cos φ)` (no
//! Condon–Shortley phase) and their first and second derivatives with respect to the polar
//! angle φ.
//!
//! Recurrences (all factors precomputed per degree by [`Legendre::new`]):
//! `N_0^0 = 1/√(4π)`, `N_m^m = √((2m+1)/(2m)) sin φ N_{m−1}^{m−1}`,
//! `N_{m+1}^m = √(2m+3) cos φ N_m^m`,
//! `N_l^m = a_lm (cos φ N_{l−1}^m − b_lm N_{l−2}^m)` with
//! `a_lm = √((4l²−1)/(l²−m²))`, `b_lm = √(((l−1)²−m²)/(4(l−1)²−1))`.
//! Derivatives follow by differentiating the same recurrences (`d cos φ/dφ = −sin φ`,
//! `d sin φ/dφ = cos φ`), which stays finite at the poles. This is the standard stable
//! column recurrence of geodesy; in double precision it holds to about 1e-14 relative up to
//! several hundred degrees (the sectoral seed `sinᵐφ` underflows only for m ≳ 700 near the
//! poles).
//!
//! Values are packed by `tri(l, m) = l(l+1)/2 + m`, `0 ≤ m ≤ l ≤ lmax`.

/// Packed index of `(l, m)`, `0 ≤ m ≤ l`.
#[inline]
pub const fn tri(l: usize, m: usize) -> usize {
    l * (l + 1) / 2 + m
}

/// Number of packed values up to `lmax`.
#[inline]
pub const fn n_tri(lmax: usize) -> usize {
    (lmax + 1) * (lmax + 2) / 2
}

/// Precomputed recurrence factors up to `lmax`.
#[derive(Debug, Clone)]
pub struct Legendre {
    lmax: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    sect: Vec<f64>,
    first: Vec<f64>,
}

impl Legendre {
    /// Factors for degrees `0..=lmax`.
    pub fn new(lmax: usize) -> Self {
        let n = n_tri(lmax);
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        for m in 0..=lmax {
            for l in (m + 2)..=lmax {
                let (lf, mf) = (l as f64, m as f64);
                a[tri(l, m)] = ((4.0 * lf * lf - 1.0) / (lf * lf - mf * mf)).sqrt();
                b[tri(l, m)] = (((lf - 1.0) * (lf - 1.0) - mf * mf) / (4.0 * (lf - 1.0) * (lf - 1.0) - 1.0)).sqrt();
            }
        }
        let sect = (0..=lmax).map(|m| if m == 0 { 0.0 } else { ((2 * m + 1) as f64 / (2 * m) as f64).sqrt() }).collect();
        let first = (0..=lmax).map(|m| ((2 * m + 3) as f64).sqrt()).collect();
        Legendre { lmax, a, b, sect, first }
    }

    /// Highest degree.
    pub fn lmax(&self) -> usize {
        self.lmax
    }

    /// `N_l^m(φ)` for all `0 ≤ m ≤ l ≤ lmax` into `p` (length ≥ `n_tri(lmax)`), given
    /// `x = cos φ` and `s = sin φ ≥ 0`.
    pub fn eval(&self, x: f64, s: f64, p: &mut [f64]) {
        let lmax = self.lmax;
        let mut pmm = 0.5 / std::f64::consts::PI.sqrt();
        for m in 0..=lmax {
            if m > 0 {
                pmm *= self.sect[m] * s;
            }
            p[tri(m, m)] = pmm;
            if m < lmax {
                p[tri(m + 1, m)] = self.first[m] * x * pmm;
            }
            for l in (m + 2)..=lmax {
                let k = tri(l, m);
                p[k] = self.a[k] * (x * p[tri(l - 1, m)] - self.b[k] * p[tri(l - 2, m)]);
            }
        }
    }

    /// The series sums of one point, order by order, without storing the `N_l^m`: for each
    /// `m ≤ lc` (`lc ≤ lmax`), `f(m, a, b)` with `a = Σ_{l=m..=lc} c[l² + l + m]·N_l^m` and
    /// `b = Σ_{l=m..=lc} c[l² + l − m]·N_l^m` (`b = 0` for `m = 0`), summed in increasing `l`;
    /// the values are those of [`Legendre::eval`], bit for bit (the same recurrence).
    pub fn series(&self, x: f64, s: f64, c: &[f64], lc: usize, mut f: impl FnMut(usize, f64, f64)) {
        let mut pmm = 0.5 / std::f64::consts::PI.sqrt();
        for m in 0..=lc.min(self.lmax) {
            if m > 0 {
                pmm *= self.sect[m] * s;
            }
            let (mut a, mut b) = (0.0, 0.0);
            let mut add = |l: usize, pl: f64| {
                a += c[l * l + l + m] * pl;
                if m > 0 {
                    b += c[l * l + l - m] * pl;
                }
            };
            add(m, pmm);
            if m < lc {
                let (mut p2, mut p1) = (pmm, self.first[m] * x * pmm);
                add(m + 1, p1);
                for l in (m + 2)..=lc {
                    let k = tri(l, m);
                    let p = self.a[k] * (x * p1 - self.b[k] * p2);
                    add(l, p);
                    (p2, p1) = (p1, p);
                }
            }
            f(m, a, b);
        }
    }

    /// [`Legendre::series`] at `N` points at once (`x`, `s` per point), with the same
    /// coefficients: each lane's sums are those of `series` at its point, bit for bit (the
    /// same operations in the same order, lane by lane, which the compiler can do in SIMD).
    pub fn series_lanes<const N: usize>(
        &self,
        x: [f64; N],
        s: [f64; N],
        c: &[f64],
        lc: usize,
        mut f: impl FnMut(usize, [f64; N], [f64; N]),
    ) {
        let lc = lc.min(self.lmax);
        let mut pmm = [0.5 / std::f64::consts::PI.sqrt(); N];
        for m in 0..=lc {
            if m > 0 {
                for i in 0..N {
                    pmm[i] *= self.sect[m] * s[i];
                }
            }
            let (mut a, mut b) = ([0.0; N], [0.0; N]);
            let mut add = |l: usize, pl: &[f64; N]| {
                let ca = c[l * l + l + m];
                for i in 0..N {
                    a[i] += ca * pl[i];
                }
                if m > 0 {
                    let cb = c[l * l + l - m];
                    for i in 0..N {
                        b[i] += cb * pl[i];
                    }
                }
            };
            add(m, &pmm);
            if m < lc {
                let mut p2 = pmm;
                let mut p1 = [0.0; N];
                for i in 0..N {
                    p1[i] = self.first[m] * x[i] * pmm[i];
                }
                add(m + 1, &p1);
                for l in (m + 2)..=lc {
                    let k = tri(l, m);
                    let (ak, bk) = (self.a[k], self.b[k]);
                    let mut p = [0.0; N];
                    for i in 0..N {
                        p[i] = ak * (x[i] * p1[i] - bk * p2[i]);
                    }
                    add(l, &p);
                    (p2, p1) = (p1, p);
                }
            }
            f(m, a, b);
        }
    }

    /// Values and first and second φ-derivatives of `N_l^m` into `p`, `dp`, `d2p`.
    pub fn eval_d2(&self, x: f64, s: f64, p: &mut [f64], dp: &mut [f64], d2p: &mut [f64]) {
        let lmax = self.lmax;
        let (mut q, mut dq, mut d2q) = (0.5 / std::f64::consts::PI.sqrt(), 0.0, 0.0);
        for m in 0..=lmax {
            if m > 0 {
                let k = self.sect[m];
                let (q0, dq0, d2q0) = (q, dq, d2q);
                q = k * s * q0;
                dq = k * (x * q0 + s * dq0);
                d2q = k * (-s * q0 + 2.0 * x * dq0 + s * d2q0);
            }
            let kmm = tri(m, m);
            p[kmm] = q;
            dp[kmm] = dq;
            d2p[kmm] = d2q;
            if m < lmax {
                let f = self.first[m];
                let k = tri(m + 1, m);
                p[k] = f * x * q;
                dp[k] = f * (-s * q + x * dq);
                d2p[k] = f * (-x * q - 2.0 * s * dq + x * d2q);
            }
            for l in (m + 2)..=lmax {
                let k = tri(l, m);
                let (k1, k2) = (tri(l - 1, m), tri(l - 2, m));
                let (a, b) = (self.a[k], self.b[k]);
                p[k] = a * (x * p[k1] - b * p[k2]);
                dp[k] = a * (-s * p[k1] + x * dp[k1] - b * dp[k2]);
                d2p[k] = a * (-x * p[k1] - 2.0 * s * dp[k1] + x * d2p[k1] - b * d2p[k2]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Closed forms of C(l,m) P_l^m (no Condon–Shortley phase) for low degrees.
    fn closed(l: usize, m: usize, x: f64, s: f64) -> f64 {
        let c = |l: usize, m: usize| {
            let mut r = (2 * l + 1) as f64 / (4.0 * PI);
            for k in (l - m + 1)..=(l + m) {
                r /= k as f64;
            }
            r.sqrt()
        };
        let p = match (l, m) {
            (0, 0) => 1.0,
            (1, 0) => x,
            (1, 1) => s,
            (2, 0) => 0.5 * (3.0 * x * x - 1.0),
            (2, 1) => 3.0 * x * s,
            (2, 2) => 3.0 * s * s,
            (3, 0) => 0.5 * (5.0 * x * x * x - 3.0 * x),
            (3, 1) => 1.5 * (5.0 * x * x - 1.0) * s,
            (3, 2) => 15.0 * x * s * s,
            (3, 3) => 15.0 * s * s * s,
            _ => unreachable!(),
        };
        c(l, m) * p
    }

    #[test]
    fn series_sums_equal_the_stored_values_bit_for_bit() {
        let lg = Legendre::new(12);
        let mut p = vec![0.0; n_tri(12)];
        let c: Vec<f64> = (0..13 * 13).map(|i| ((i * 37 % 101) as f64 - 50.0) / 17.0).collect();
        for phi in [0.0, 0.3, 1.2, PI / 2.0, 2.9, PI] {
            let (x, s) = (f64::cos(phi), f64::sin(phi).abs());
            lg.eval(x, s, &mut p);
            for lc in [0, 5, 12] {
                let mut seen = 0;
                lg.series(x, s, &c, lc, |m, a, b| {
                    let (mut ea, mut eb) = (0.0, 0.0);
                    for l in m..=lc {
                        ea += c[l * l + l + m] * p[tri(l, m)];
                        if m > 0 {
                            eb += c[l * l + l - m] * p[tri(l, m)];
                        }
                    }
                    assert_eq!((a.to_bits(), b.to_bits()), (ea.to_bits(), eb.to_bits()), "phi {phi}, lc {lc}, m {m}");
                    seen += 1;
                });
                assert_eq!(seen, lc + 1);
            }
        }
    }

    #[test]
    fn matches_closed_forms() {
        let lg = Legendre::new(3);
        let mut p = vec![0.0; n_tri(3)];
        for phi in [0.0, 0.3, 1.1, PI / 2.0, 2.5, PI] {
            let (x, s) = (f64::cos(phi), f64::sin(phi));
            lg.eval(x, s, &mut p);
            for l in 0..=3 {
                for m in 0..=l {
                    let e = closed(l, m, x, s);
                    assert!((p[tri(l, m)] - e).abs() < 1e-15, "l={l} m={m} phi={phi}: {} vs {e}", p[tri(l, m)]);
                }
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let lmax = 40;
        let lg = Legendre::new(lmax);
        let n = n_tri(lmax);
        let (mut p, mut dp, mut d2p) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut pp, mut pm) = (vec![0.0; n], vec![0.0; n]);
        let (mut dpp, mut dpm, mut scratch) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let h: f64 = 1e-5;
        for phi in [0.2f64, 0.9, 1.7, 2.9] {
            lg.eval_d2(phi.cos(), phi.sin(), &mut p, &mut dp, &mut d2p);
            lg.eval_d2((phi + h).cos(), (phi + h).sin(), &mut pp, &mut dpp, &mut scratch);
            lg.eval_d2((phi - h).cos(), (phi - h).sin(), &mut pm, &mut dpm, &mut scratch);
            let mut vals = vec![0.0; n];
            lg.eval(phi.cos(), phi.sin(), &mut vals);
            for k in 0..n {
                assert!((vals[k] - p[k]).abs() < 1e-14);
                let fd1 = (pp[k] - pm[k]) / (2.0 * h);
                let fd2 = (dpp[k] - dpm[k]) / (2.0 * h);
                let scale = 1.0 + (lmax * lmax) as f64;
                assert!((fd1 - dp[k]).abs() < 1e-7 * scale, "k={k} {fd1} {}", dp[k]);
                assert!((fd2 - d2p[k]).abs() < 1e-7 * scale * lmax as f64, "k={k} {fd2} {}", d2p[k]);
            }
        }
    }
}
