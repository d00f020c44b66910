//! Sampling grids on the sphere: Gauss–Legendre nodes in `cos φ` × uniform θ.
//!
//! A [`GaussLegendreGrid`] of `nlat` Gauss–Legendre latitudes and `nlon` equally spaced azimuths
//! `θ_k = 2πk/nlon` integrates exactly every band-limited function of degree
//! `≤ min(2·nlat − 1, nlon − 1)`; the transform of degree `lmax` is exact on a grid with
//! `nlat ≥ lmax + 1` and `nlon ≥ 2·lmax + 1` ([`GaussLegendreGrid::for_lmax`] with oversampling 1).
//! Rows run north to south (`cos φ` descending), as in SHTOOLS/ducc0's "GL" layout.

use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Gauss–Legendre nodes and weights on [−1, 1], nodes descending (Newton iteration on the
/// Legendre recurrence; accurate to a few ulp for n up to several thousand).
///
/// # Panics
/// Never; `n = 0` gives empty vectors.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { z } else { p1 };
            let pn1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pn1) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        if n == 1 {
            z = 0.0;
            dp = 1.0;
        }
        x[i] = z;
        x[n - 1 - i] = -z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    if n % 2 == 1 {
        x[n / 2] = 0.0;
    }
    (x, w)
}

/// The nodes of a Gauss–Legendre (cos φ) × uniform (θ) grid and their latitude weights: the
/// grid every SH transform ([`super::transform::Transform`]) samples on.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussLegendreGrid {
    /// Number of latitudes (Gauss–Legendre nodes in cos φ).
    pub nlat: usize,
    /// Number of azimuths.
    pub nlon: usize,
    /// `cos φ_j`, descending (north to south).
    pub cos_phi: Vec<f64>,
    /// `sin φ_j ≥ 0`.
    pub sin_phi: Vec<f64>,
    /// Gauss–Legendre weights `w_j` (sum 2).
    pub lat_weights: Vec<f64>,
}

impl GaussLegendreGrid {
    /// A grid of `nlat` latitudes and `nlon` azimuths.
    ///
    /// # Errors
    /// [`Error::Param`] when either is zero or absurdly large (> 100 000).
    pub fn new(nlat: usize, nlon: usize) -> Result<Self> {
        if nlat == 0 || nlon == 0 || nlat > 100_000 || nlon > 200_000 {
            return Err(Error::Param(format!("grid size {nlat} x {nlon} is out of range (1..=100000 x 1..=200000)")));
        }
        crate::limits::check(&crate::limits::Request::Grid { nlat, nlon })?;
        let (cos_phi, lat_weights) = gauss_legendre(nlat);
        let sin_phi = cos_phi.iter().map(|&x: &f64| (1.0 - x * x).max(0.0).sqrt()).collect();
        Ok(GaussLegendreGrid { nlat, nlon, cos_phi, sin_phi, lat_weights })
    }

    /// The grid for a degree-`lmax` transform with `oversampling ≥ 1`:
    /// `nlat = ⌈oversampling·(lmax+1)⌉`, `nlon = 2·nlat − 1`. Oversampling 1 is the smallest
    /// exact grid; 2 (the default of `fit`) is the 42 × 83 grid at lmax 20.
    ///
    /// # Errors
    /// [`Error::Param`] for an oversampling below 1 or not finite.
    pub fn for_lmax(lmax: usize, oversampling: f64) -> Result<Self> {
        if !(oversampling.is_finite() && (1.0..=64.0).contains(&oversampling)) {
            return Err(Error::Param(format!("oversampling {oversampling} must be in [1, 64]")));
        }
        let nlat = (oversampling * (lmax + 1) as f64 - 1e-9).ceil() as usize;
        GaussLegendreGrid::new(nlat, 2 * nlat - 1)
    }

    /// Azimuth `θ_k = 2πk/nlon`.
    #[inline]
    pub fn theta(&self, k: usize) -> f64 {
        2.0 * PI * k as f64 / self.nlon as f64
    }

    /// Polar angle `φ_j`.
    #[inline]
    pub fn phi(&self, j: usize) -> f64 {
        self.cos_phi[j].acos()
    }

    /// Quadrature weight of node `(j, k)` for `∫ f dΩ`.
    #[inline]
    pub fn weight(&self, j: usize) -> f64 {
        self.lat_weights[j] * 2.0 * PI / self.nlon as f64
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nlat * self.nlon
    }

    /// Whether the grid has no nodes (never, for a grid made by [`GaussLegendreGrid::new`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Unit direction of node `(j, k)`, row-major index `j·nlon + k`.
    #[inline]
    pub fn direction(&self, j: usize, k: usize) -> [f64; 3] {
        let t = self.theta(k);
        [t.cos() * self.sin_phi[j], t.sin() * self.sin_phi[j], self.cos_phi[j]]
    }

    /// All node directions, row-major (`j·nlon + k`).
    pub fn directions(&self) -> Vec<[f64; 3]> {
        let (c, s): (Vec<f64>, Vec<f64>) = (0..self.nlon).map(|k| (self.theta(k).cos(), self.theta(k).sin())).unzip();
        let mut out = Vec::with_capacity(self.len());
        for j in 0..self.nlat {
            for k in 0..self.nlon {
                out.push([c[k] * self.sin_phi[j], s[k] * self.sin_phi[j], self.cos_phi[j]]);
            }
        }
        out
    }

    /// `∫ f dΩ` of samples on this grid (row-major).
    pub fn integrate(&self, f: &[f64]) -> f64 {
        let mut total = 0.0;
        for j in 0..self.nlat {
            let row: f64 = f[j * self.nlon..(j + 1) * self.nlon].iter().sum();
            total += self.lat_weights[j] * row;
        }
        total * 2.0 * PI / self.nlon as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in [1usize, 2, 5, 20, 61, 200] {
            let (x, w) = gauss_legendre(n);
            assert!(x.windows(2).all(|p| p[0] > p[1]), "nodes must descend");
            for k in 0..(2 * n) {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
                let exact = if k % 2 == 1 { 0.0 } else { 2.0 / (k as f64 + 1.0) };
                assert!((q - exact).abs() < 1e-13, "n={n} k={k}: {q} vs {exact}");
            }
        }
    }

    #[test]
    fn known_nodes() {
        // n = 3: 0, ±√(3/5), weights 8/9, 5/9
        let (x, w) = gauss_legendre(3);
        assert!((x[0] - (0.6f64).sqrt()).abs() < 1e-16 && x[1] == 0.0);
        assert!((w[1] - 8.0 / 9.0).abs() < 1e-15 && (w[0] - 5.0 / 9.0).abs() < 1e-15);
    }

    #[test]
    fn grid_sizes_and_area() {
        let g = GaussLegendreGrid::for_lmax(20, 2.0).unwrap();
        assert_eq!((g.nlat, g.nlon), (42, 83));
        let ones = vec![1.0; g.len()];
        assert!((g.integrate(&ones) - 4.0 * PI).abs() < 1e-13);
        assert!(GaussLegendreGrid::for_lmax(20, 0.5).is_err());
        assert!(GaussLegendreGrid::new(0, 3).is_err());
    }
}
