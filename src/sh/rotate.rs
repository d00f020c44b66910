//! Exact rotation of a real SH coefficient set: Wigner-D matrices for this library's real
//! basis by the Ivanic–Ruedenberg recurrence.
//!
//! # Conventions
//! * Basis: the real orthonormal harmonics of [`crate::sh`] (no Condon–Shortley phase,
//!   `i = l² + l + m`), for which `(Y_1^{−1}, Y_1^0, Y_1^1) ∝ (y, z, x)`.
//! * A rotation is a proper orthogonal 3 × 3 matrix `R` acting on points, `p ↦ R·p`
//!   (row-major `r[i][j] = R_ij`). [`WignerD::new`] builds, for each degree `l`, the
//!   `(2l+1) × (2l+1)` orthogonal matrix `D^l(R)` with `Y_l(R·u) = D^l(R) Y_l(u)` (the
//!   vector of the `2l+1` harmonics of degree `l`, ordered `m = −l … l`).
//! * [`rotate`] returns the coefficients of the **rotated shape**: if `c` describes
//!   `r = f(u)`, the result describes `g(u) = f(Rᵀ·u)` (the surface point `x` moves to
//!   `R·x`), and `g_l = D^l(R) c_l`. To express a grain in a frame whose axes are the rows of
//!   `R` (local coordinates `R·x`, as [`crate::frame::Frame::rotation`]), rotate by that `R`.
//!
//! # Method and accuracy
//! `D^1` is `R` itself in the order `(y, z, x)`; `D^l` follows from `D^1` and `D^{l−1}` by
//! the recurrence of Ivanic & Ruedenberg (J. Phys. Chem. 100, 6342, 1996; erratum 102, 9099,
//! 1998), with no trigonometric functions and no Euler-angle singularities. Rotation keeps each
//! degree, so the result is exact up to rounding **at the degrees of real grains**: measured
//! against point synthesis (tests below) the rotated series agrees with the original at rotated
//! points to < 1e-13 of its RMS value up to lmax 30, but the recurrence's rounding grows with
//! the degree: 1.0e-11 at lmax 60, 3.3e-8 at lmax 100, `D^l` orthogonal to 1.2e-8 for l < 100 (known
//! gap: a stabler construction, e.g. Pinchon–Hoggan's, is needed for lmax ≥ 100).
//!
//! # Performance
//! Building the matrices costs `O(lmax³)` (`Σ (2l+1)²` entries, ≈ 40 k at lmax 30);
//! applying them to one set costs the same. Build once per rotation; [`WignerD::apply`] can
//! then be used on any number of sets of degree ≤ the built one.

use super::{n_coeffs, Coeffs};
use crate::error::{Error, Result};

/// The Wigner-D matrices `D^0 … D^lmax` of one rotation in the real basis.
#[derive(Debug, Clone, PartialEq)]
pub struct WignerD {
    lmax: usize,
    /// `blocks[l]`: row-major `(2l+1)²`, entry `(m + l, m' + l)`.
    blocks: Vec<Vec<f64>>,
}

/// Checks that `r` is a rotation: finite, `RᵀR = 𝟙` and `det R = +1` within `1e-9`.
///
/// # Errors
/// [`Error::Param`] naming what is wrong (a reflection is refused: it is not a rotation of a
/// series in this sense).
pub fn check_rotation(r: &[[f64; 3]; 3]) -> Result<()> {
    if r.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::Param(format!("rotation matrix {r:?} has a non-finite entry")));
    }
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let d: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
            worst = worst.max((d - if i == j { 1.0 } else { 0.0 }).abs());
        }
    }
    if worst > 1e-9 {
        return Err(Error::Param(format!("matrix {r:?} is not orthogonal (|RᵀR − I| = {worst:.3e} > 1e-9)")));
    }
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    if det < 0.0 {
        return Err(Error::Param(format!("matrix {r:?} has determinant {det:.6}: a reflection, not a rotation")));
    }
    Ok(())
}

impl WignerD {
    /// The matrices of rotation `r` up to degree `lmax`.
    ///
    /// # Errors
    /// As [`check_rotation`]; [`Error::Param`] for lmax > 2000.
    ///
    /// # Performance
    /// `O(lmax³)`.
    pub fn new(r: &[[f64; 3]; 3], lmax: usize) -> Result<Self> {
        check_rotation(r)?;
        if lmax > 2000 {
            return Err(Error::Param(format!("lmax {lmax} is out of range (0..=2000)")));
        }
        let mut blocks = Vec::with_capacity(lmax + 1);
        blocks.push(vec![1.0]);
        if lmax >= 1 {
            // (m = −1, 0, 1) ↔ (y, z, x): axis index 1, 2, 0
            let ax = [1usize, 2, 0];
            let mut d1 = vec![0.0; 9];
            for a in 0..3 {
                for b in 0..3 {
                    d1[a * 3 + b] = r[ax[a]][ax[b]];
                }
            }
            blocks.push(d1);
        }
        for l in 2..=lmax {
            let next = next_block(&blocks[1], &blocks[l - 1], l);
            blocks.push(next);
        }
        Ok(WignerD { lmax, blocks })
    }

    /// Highest degree built.
    pub fn lmax(&self) -> usize {
        self.lmax
    }

    /// `D^l` row-major, `(2l+1)²` values, entry `(m + l, m' + l)`.
    ///
    /// # Panics
    /// When `l > lmax` (a programming error).
    pub fn block(&self, l: usize) -> &[f64] {
        &self.blocks[l]
    }

    /// The rotated values `g_l = D^l c_l` of a flat coefficient vector of degree ≤ `lmax`.
    ///
    /// # Errors
    /// [`Error::Mismatch`] when `c` is not `(L+1)²` long for some `L ≤ lmax`.
    pub fn apply(&self, c: &[f64]) -> Result<Vec<f64>> {
        let l_c = super::lmax_of_len(c.len()).ok_or_else(|| Error::Mismatch(format!("{} coefficients is not (lmax+1)^2", c.len())))?;
        if l_c > self.lmax {
            return Err(Error::Mismatch(format!("coefficients of degree {l_c} for Wigner-D matrices built to degree {}", self.lmax)));
        }
        let mut out = vec![0.0; n_coeffs(l_c)];
        for l in 0..=l_c {
            let (n, o) = (2 * l + 1, l * l);
            let d = &self.blocks[l];
            let x = &c[o..o + n];
            for (a, y) in out[o..o + n].iter_mut().enumerate() {
                *y = d[a * n..(a + 1) * n].iter().zip(x).map(|(p, q)| p * q).sum();
            }
        }
        Ok(out)
    }
}

/// `D^l` from `D^1` and `D^{l−1}` (Ivanic–Ruedenberg, with the 1998 erratum).
fn next_block(d1: &[f64], prev: &[f64], l: usize) -> Vec<f64> {
    let li = l as isize;
    let n = 2 * l + 1;
    let np = 2 * l - 1;
    let r1 = |i: isize, j: isize| d1[((i + 1) * 3 + j + 1) as usize];
    let rp = |a: isize, b: isize| prev[((a + li - 1) * np as isize + b + li - 1) as usize];
    // P(i, a, b) of the recurrence; a ∈ [−(l−1), l−1], b ∈ [−l, l]
    let p = |i: isize, a: isize, b: isize| -> f64 {
        if b == li {
            r1(i, 1) * rp(a, li - 1) - r1(i, -1) * rp(a, 1 - li)
        } else if b == -li {
            r1(i, 1) * rp(a, 1 - li) + r1(i, -1) * rp(a, li - 1)
        } else {
            r1(i, 0) * rp(a, b)
        }
    };
    let mut out = vec![0.0; n * n];
    for m in -li..=li {
        let am = m.abs();
        let d0 = if m == 0 { 1.0 } else { 0.0 };
        for mp in -li..=li {
            let denom = if mp.abs() < li { ((li + mp) * (li - mp)) as f64 } else { (2 * li * (2 * li - 1)) as f64 };
            let u = (((li + m) * (li - m)) as f64 / denom).sqrt();
            let v = 0.5 * ((1.0 + d0) * ((li + am - 1) * (li + am)) as f64 / denom).sqrt() * (1.0 - 2.0 * d0);
            let w = -0.5 * (((li - am - 1) * (li - am)) as f64 / denom).sqrt() * (1.0 - d0);
            let mut x = 0.0;
            if u != 0.0 {
                x += u * p(0, m, mp);
            }
            if v != 0.0 {
                let vv = if m == 0 {
                    p(1, 1, mp) + p(-1, -1, mp)
                } else if m > 0 {
                    let d: f64 = if m == 1 { 1.0 } else { 0.0 };
                    p(1, m - 1, mp) * (1.0 + d).sqrt() - p(-1, 1 - m, mp) * (1.0 - d)
                } else {
                    let d: f64 = if m == -1 { 1.0 } else { 0.0 };
                    p(1, m + 1, mp) * (1.0 - d) + p(-1, -m - 1, mp) * (1.0 + d).sqrt()
                };
                x += v * vv;
            }
            if w != 0.0 {
                let ww = if m > 0 { p(1, m + 1, mp) + p(-1, -m - 1, mp) } else { p(1, m - 1, mp) - p(-1, 1 - m, mp) };
                x += w * ww;
            }
            out[((m + li) as usize) * n + (mp + li) as usize] = x;
        }
    }
    out
}

/// The coefficients of the shape rotated by `r` (surface points `x ↦ R·x`): `g(u) = f(Rᵀu)`.
/// Conventions (filter, frame label) are kept; callers that change the frame relabel it.
///
/// # Errors
/// As [`WignerD::new`].
///
/// # Example
/// ```
/// use shgrain::sh::{rotate::rotate, analytic::Shape};
/// let c = Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 }.coefficients(10, 4.0).unwrap();
/// // a quarter turn about x: the long axis (z) goes to −y
/// let q = rotate(&c, &[[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]).unwrap();
/// let e = |v: &[f64]| shgrain::sh::filter::energy_spectrum(v);
/// assert!((e(&q.values)[2] - e(&c.values)[2]).abs() < 1e-12);
/// ```
pub fn rotate(c: &Coeffs, r: &[[f64; 3]; 3]) -> Result<Coeffs> {
    let d = WignerD::new(r, c.lmax())?;
    Ok(Coeffs { values: d.apply(&c.values)?, conventions: c.conventions.clone() })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sh::filter::energy_spectrum;
    use crate::sh::transform::{basis_at, PointEval};
    use crate::sh::FrameKind;
    use crate::testing::{bumped_ellipsoid, rotation as rot};
    use rand::{Rng, SeedableRng};
    use std::f64::consts::PI;

    /// The coefficients of a mesh's radial function about the origin (the fit's rays and
    /// transform, without its frame).
    pub(crate) fn sample_about_origin(m: &crate::mesh::Mesh, lmax: usize) -> Coeffs {
        let t = crate::sh::transform::Transform::for_lmax(lmax, 2.0).unwrap();
        let r = crate::raycast::cast_grid(m, t.grid()).unwrap();
        Coeffs::new(t.analyze(&r.r).unwrap(), crate::sh::Conventions::new(lmax, FrameKind::Input)).unwrap()
    }

    #[test]
    fn rotating_coefficients_matches_sampling_the_rotated_mesh() {
        // within the rays' discretisation error of the polyhedron (h ≈ 0.03: ~1e-3 of c0)
        let lmax = 12;
        let m = bumped_ellipsoid(48);
        let c = sample_about_origin(&m, lmax);
        for q in [rot(0.9, -0.4, 2.3), rot(0.0, std::f64::consts::FRAC_PI_2, 0.0)] {
            let mut mq = m.clone();
            mq.transform(&q, [0.0; 3]);
            let (a, b) = (rotate(&c, &q).unwrap(), sample_about_origin(&mq, lmax));
            let e = a.values.iter().zip(&b.values).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / c.values[0];
            assert!(e < 1e-3, "max |Δc|/c0 = {e:e}");
            // and the mesh discretisation error is what it is: the unrotated samples differ by more
            let d = c.values.iter().zip(&b.values).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / c.values[0];
            assert!(d > 20.0 * e, "rotation changed little: {d:e} vs {e:e}");
        }
    }

    fn random_set(lmax: usize, seed: u64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n_coeffs(lmax)).map(|_| rng.gen_range(-1.0..1.0)).collect()
    }

    fn mat_t(r: &[[f64; 3]; 3], p: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|j| r[0][j] * p[0] + r[1][j] * p[1] + r[2][j] * p[2])
    }

    fn angles(p: [f64; 3]) -> (f64, f64) {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        (p[1].atan2(p[0]), (p[2] / n).clamp(-1.0, 1.0).acos())
    }

    /// max over random directions u of |g(u) − f(Rᵀu)|, relative to the RMS value ‖c‖/√(4π)
    fn worst_point_error(c: &[f64], r: &[[f64; 3]; 3], lmax: usize, seed: u64) -> f64 {
        let g = WignerD::new(r, lmax).unwrap().apply(c).unwrap();
        let mut pe = PointEval::new(lmax);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let rms = c.iter().map(|v| v * v).sum::<f64>().sqrt() / (4.0 * PI).sqrt();
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let (t, z): (f64, f64) = (rng.gen_range(0.0..2.0 * PI), rng.gen_range(-1.0..1.0));
            let s = (1.0 - z * z).sqrt();
            let u = [s * t.cos(), s * t.sin(), z];
            let (t0, p0) = angles(u);
            let (t1, p1) = angles(mat_t(r, u));
            worst = worst.max((pe.eval(&g, t0, p0) - pe.eval(c, t1, p1)).abs() / rms);
        }
        worst
    }

    #[test]
    fn rotated_series_equals_the_original_at_rotated_points() {
        // independent reference: point synthesis of the original series at Rᵀu
        for (lmax, tol, seed) in [(8, 1e-14, 1u64), (30, 1e-13, 2), (60, 5e-11, 3), (100, 1e-7, 4)] {
            let c = random_set(lmax, seed);
            for (k, r) in [rot(0.3, -1.1, 2.0), rot(2.9, 0.4, -0.7), rot(1e-3, 3.1, 1.5)].iter().enumerate() {
                let e = worst_point_error(&c, r, lmax, seed * 10 + k as u64);
                println!("lmax {lmax}, rotation {k}: {e:.2e}");
                assert!(e < tol, "lmax {lmax}, rotation {k}: relative error {e:e} > {tol:e}");
            }
        }
    }

    #[test]
    fn blocks_are_orthogonal_and_energy_is_invariant() {
        let lmax = 100;
        let d = WignerD::new(&rot(0.8, 1.9, -2.4), lmax).unwrap();
        let mut worst: f64 = 0.0;
        for l in (0..=lmax).step_by(11) {
            let (b, n) = (d.block(l), 2 * l + 1);
            for i in 0..n {
                for j in 0..n {
                    let s: f64 = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum();
                    worst = worst.max((s - if i == j { 1.0 } else { 0.0 }).abs());
                }
            }
        }
        println!("|D Dᵀ − I| up to l 99 = {worst:.2e}");
        assert!(worst < 1e-7, "|D Dᵀ − I| = {worst:e}");
        let c = random_set(lmax, 9);
        let (e0, e1) = (energy_spectrum(&c), energy_spectrum(&d.apply(&c).unwrap()));
        for l in 0..=lmax {
            let tol = if l <= 30 { 1e-13 } else { 1e-7 };
            assert!((e0[l] - e1[l]).abs() < tol * e0[l].max(1.0), "E({l}): {} vs {}", e0[l], e1[l]);
        }
    }

    #[test]
    fn composition_of_rotations() {
        let lmax = 60;
        let (a, b) = (rot(0.3, -1.1, 2.0), rot(-2.2, 0.9, 0.35));
        let mut ab = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                ab[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        let c = random_set(lmax, 5);
        let two = WignerD::new(&a, lmax).unwrap().apply(&WignerD::new(&b, lmax).unwrap().apply(&c).unwrap()).unwrap();
        let one = WignerD::new(&ab, lmax).unwrap().apply(&c).unwrap();
        let e = two.iter().zip(&one).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(e < 1e-10, "D(A)D(B)c vs D(AB)c: {e:e}");
        // the inverse undoes it
        let mut at = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                at[i][j] = a[j][i];
            }
        }
        let back = WignerD::new(&at, lmax).unwrap().apply(&WignerD::new(&a, lmax).unwrap().apply(&c).unwrap()).unwrap();
        let e = back.iter().zip(&c).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(e < 1e-10, "D(Aᵀ)D(A)c vs c: {e:e}");
    }

    #[test]
    fn rotation_about_z_is_a_phase_shift() {
        // closed form: g(θ) = f(θ − α): (a, b) of cos mθ, sin mθ ↦ (a cos mα − b sin mα, a sin mα + b cos mα)
        let lmax = 40;
        let al: f64 = 0.77;
        let r = [[al.cos(), -al.sin(), 0.0], [al.sin(), al.cos(), 0.0], [0.0, 0.0, 1.0]];
        let c = random_set(lmax, 11);
        let g = WignerD::new(&r, lmax).unwrap().apply(&c).unwrap();
        let mut worst: f64 = 0.0;
        for l in 0..=lmax {
            worst = worst.max((g[l * l + l] - c[l * l + l]).abs());
            for m in 1..=l {
                let (a, b) = (c[l * l + l + m], c[l * l + l - m]);
                let (s, co) = (m as f64 * al).sin_cos();
                worst = worst.max((g[l * l + l + m] - (a * co - b * s)).abs());
                worst = worst.max((g[l * l + l - m] - (a * s + b * co)).abs());
            }
        }
        assert!(worst < 1e-12, "{worst:e}");
    }

    #[test]
    fn quarter_turns_of_zonal_harmonics_match_the_addition_theorem() {
        // closed form: Y_l^0(Rᵀu) = √(4π/(2l+1)) Σ_m Y_l^m(n) Y_l^m(u), n = R e_z
        let lmax = 64;
        let turns = [
            ([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]], (-PI / 2.0, PI / 2.0)), // 90° about x: n = −y
            ([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]], (0.0, PI / 2.0)),       // 90° about y: n = +x
            ([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]], (0.0, PI)),            // 180° about x: n = −z
        ];
        let d_all: Vec<WignerD> = turns.iter().map(|(r, _)| WignerD::new(r, lmax).unwrap()).collect();
        for (d, (_, (tn, pn))) in d_all.iter().zip(&turns) {
            let y = basis_at(lmax, *tn, *pn);
            let mut worst: f64 = 0.0;
            for l in [1usize, 2, 3, 7, 20, 41, 64] {
                let mut c = vec![0.0; n_coeffs(lmax)];
                c[l * l + l] = 1.0;
                let g = d.apply(&c).unwrap();
                let k = (4.0 * PI / (2 * l + 1) as f64).sqrt();
                for (i, v) in g.iter().enumerate() {
                    let e = if i >= l * l && i < (l + 1) * (l + 1) { k * y[i] } else { 0.0 };
                    worst = worst.max((v - e).abs());
                }
            }
            assert!(worst < 1e-12, "{worst:e}");
        }
        // degree 1 is the rotation itself: c ∝ (y, z, x) components of a vector
        let r = rot(0.4, 1.3, -0.2);
        let mut c = vec![0.0; 4];
        c[1..4].copy_from_slice(&[0.2, -0.5, 0.9]); // the vector v = (0.9, 0.2, −0.5)
        let g = WignerD::new(&r, 1).unwrap().apply(&c).unwrap();
        let v = [0.9, 0.2, -0.5];
        let rv = [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2]);
        for (a, b) in [(g[3], rv[0]), (g[1], rv[1]), (g[2], rv[2])] {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
    }

    #[test]
    fn reflections_and_bad_sizes_are_refused() {
        let e = WignerD::new(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], 4).unwrap_err();
        assert!(e.to_string().contains("reflection"), "{e}");
        assert!(WignerD::new(&[[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], 4).unwrap_err().to_string().contains("orthogonal"));
        assert!(WignerD::new(&[[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], 4).is_err());
        let d = WignerD::new(&rot(0.1, 0.2, 0.3), 4).unwrap();
        assert!(d.apply(&[0.0; 5]).is_err());
        assert!(d.apply(&[0.0; 36]).is_err());
        let c = Coeffs::zeros(3, FrameKind::Input);
        assert_eq!(rotate(&c, &rot(0.1, 0.2, 0.3)).unwrap().values.len(), 16);
    }
}
