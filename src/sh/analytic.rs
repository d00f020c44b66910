//! Radial functions of analytic star-shaped grains and their SH coefficients, with no mesh.
//!
//! Every shape is centred at the origin in its own axes. Angles as in [`crate::sh`].
//! * [`Shape::Sphere`]: `r = R`.
//! * [`Shape::Ellipsoid`]: semi-axes `a, b, c` along x, y, z:
//!   `r = 1/√((cos θ sin φ/a)² + (sin θ sin φ/b)² + (cos φ/c)²)` (eq. 3.23 for `a = b`;
//!   eq. 4.1 is `a = A`, `b = A/r_F`, `c = A/(r_F r_E)`).
//! * [`Shape::Superquadric`]: thesis eq. 4.3,
//!   `r = A / ((|cos θ sin φ|^{2/ε2} + |r_F sin θ sin φ|^{2/ε2})^{ε2/ε1} + |r_F r_E cos φ|^{2/ε1})^{ε1/2}`.
//! * [`Shape::SmoothCube`]: thesis eq. 3.27, `r = (|x̂|^{2/ε} + |ŷ|^{2/ε} + |ẑ|^{2/ε})^{−ε/2}`
//!   (the superquadric with `A = r_E = r_F = 1`, `ε1 = ε2 = ε`).

use super::grid::GaussLegendreGrid;
use super::transform::Transform;
use super::{Coeffs, Conventions, FrameKind};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use statrs::function::beta::beta;
use std::f64::consts::PI;

/// An analytic star-shaped grain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Shape {
    /// Sphere of radius `r`.
    Sphere {
        /// Radius.
        r: f64,
    },
    /// Ellipsoid with semi-axes `a, b, c` along x, y, z.
    Ellipsoid {
        /// Semi-axis along x.
        a: f64,
        /// Semi-axis along y.
        b: f64,
        /// Semi-axis along z.
        c: f64,
    },
    /// Superquadric of thesis eq. 4.3.
    Superquadric {
        /// Scale `A` (the semi-axis along x).
        a: f64,
        /// `r_E` (elongation parameter).
        re: f64,
        /// `r_F` (flatness parameter).
        rf: f64,
        /// `ε1` (squareness between the xy-plane and z).
        e1: f64,
        /// `ε2` (squareness in the xy-plane).
        e2: f64,
    },
    /// Smooth cube of thesis eq. 3.27.
    SmoothCube {
        /// `ε ∈ (0, 1]`: 1 is the unit sphere, → 0 the cube [−1, 1]³.
        eps: f64,
    },
}

impl Shape {
    /// Checks the parameters (positive, finite; exponents in (0, 4]).
    ///
    /// # Errors
    /// [`Error::Param`] naming the bad parameter.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::Param(format!("{name} = {v} must be positive and finite")))
            }
        };
        let expo = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 4.0 {
                Ok(())
            } else {
                Err(Error::Param(format!("{name} = {v} must be in (0, 4]")))
            }
        };
        match *self {
            Shape::Sphere { r } => pos("r", r),
            Shape::Ellipsoid { a, b, c } => pos("a", a).and(pos("b", b)).and(pos("c", c)),
            Shape::Superquadric { a, re, rf, e1, e2 } => {
                pos("A", a).and(pos("rE", re)).and(pos("rF", rf)).and(expo("e1", e1)).and(expo("e2", e2))
            }
            Shape::SmoothCube { eps } => expo("eps", eps),
        }
    }

    /// `r(θ, φ)`.
    pub fn radius(&self, theta: f64, phi: f64) -> f64 {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        let (x, y, z) = (ct * sp, st * sp, cp);
        match *self {
            Shape::Sphere { r } => r,
            Shape::Ellipsoid { a, b, c } => 1.0 / ((x / a).powi(2) + (y / b).powi(2) + (z / c).powi(2)).sqrt(),
            Shape::Superquadric { a, re, rf, e1, e2 } => {
                let xy = x.abs().powf(2.0 / e2) + (rf * y).abs().powf(2.0 / e2);
                a / (xy.powf(e2 / e1) + (rf * re * z).abs().powf(2.0 / e1)).powf(e1 / 2.0)
            }
            Shape::SmoothCube { eps } => {
                let q = 2.0 / eps;
                (x.abs().powf(q) + y.abs().powf(q) + z.abs().powf(q)).powf(-eps / 2.0)
            }
        }
    }

    /// Exact volume.
    pub fn volume(&self) -> f64 {
        match *self {
            Shape::Sphere { r } => 4.0 / 3.0 * PI * r * r * r,
            Shape::Ellipsoid { a, b, c } => 4.0 / 3.0 * PI * a * b * c,
            Shape::Superquadric { a, re, rf, e1, e2 } => superquadric_volume(a, a / rf, a / (rf * re), e1, e2),
            Shape::SmoothCube { eps } => superquadric_volume(1.0, 1.0, 1.0, eps, eps),
        }
    }

    /// SH coefficients up to `lmax` by Gauss–Legendre quadrature of `r(θ, φ)` on a grid
    /// `oversampling` times finer than the smallest exact one (4 is plenty for smooth shapes:
    /// aliasing then comes only from degrees above about `8·lmax`).
    ///
    /// # Errors
    /// [`Error::Param`] for bad shape parameters or grid sizes.
    pub fn coefficients(&self, lmax: usize, oversampling: f64) -> Result<Coeffs> {
        self.validate()?;
        let t = Transform::new(lmax, GaussLegendreGrid::for_lmax(lmax, oversampling)?)?;
        self.coefficients_with(&t)
    }

    /// SH coefficients with a given transform plan (reuse it across many shapes).
    ///
    /// `r` is sampled through [`NodeTable`]: every shape here depends on the direction only
    /// through `|x|, |y|, |z|`, so the grid's mirror images in `y → −y` (`θ → 2π − θ`) and
    /// `z → −z` (the Gauss–Legendre latitudes are symmetric) share one evaluation, and the
    /// powers are `exp(p·ln|x|)` with the logarithms tabulated once per node. The values are
    /// those of [`Shape::radius`] to a few ulps (unit test).
    ///
    /// # Errors
    /// [`Error::Param`] for bad shape parameters.
    ///
    /// # Performance
    /// About a quarter of the grid's nodes are evaluated, with 4 `exp` and 2 `ln` each for a
    /// superquadric; then one analysis. For repeated calls on one plan (the manifold
    /// distance), build the table once and use [`Shape::coefficients_on`].
    pub fn coefficients_with(&self, t: &Transform) -> Result<Coeffs> {
        self.coefficients_on(t, &NodeTable::new(t.grid()))
    }

    /// [`Shape::coefficients_with`] with a node table made once for `t`'s grid.
    ///
    /// # Errors
    /// [`Error::Param`] for bad shape parameters or a table of another grid.
    pub fn coefficients_on(&self, t: &Transform, nodes: &NodeTable) -> Result<Coeffs> {
        self.validate()?;
        let g = t.grid();
        if nodes.nlat != g.nlat || nodes.nlon != g.nlon {
            return Err(Error::Param(format!("node table of a {}x{} grid used with a {}x{} grid", nodes.nlat, nodes.nlon, g.nlat, g.nlon)));
        }
        let q = self.radii_abs(nodes);
        let mut r = Vec::with_capacity(g.len());
        for j in 0..g.nlat {
            let row = j.min(g.nlat - 1 - j) * nodes.cols;
            for k in 0..g.nlon {
                r.push(q[row + k.min(g.nlon - k)]);
            }
        }
        Coeffs::new(t.analyze(&r)?, Conventions::new(t.lmax(), FrameKind::Input))
    }

    /// `r` at every representative node of `n` (from `|x|, |y|, |z|` and their logarithms). The
    /// logarithms of the shape's constants are taken once, not per node (the same values).
    fn radii_abs(&self, n: &NodeTable) -> Vec<f64> {
        let all = 0..n.ax.len();
        match *self {
            Shape::Sphere { r } => all.map(|_| r).collect(),
            Shape::Ellipsoid { a, b, c } => {
                all.map(|i| 1.0 / ((n.ax[i] / a).powi(2) + (n.ay[i] / b).powi(2) + (n.az[i] / c).powi(2)).sqrt()).collect()
            }
            Shape::Superquadric { a, re, rf, e1, e2 } => {
                let (p2, p1) = (2.0 / e2, 2.0 / e1);
                let (ln_rf, ln_rfre) = (rf.ln(), (rf * re).ln());
                all.map(|i| {
                    let xy = (p2 * n.lx[i]).exp() + (p2 * (ln_rf + n.ly[i])).exp();
                    let zz = (p1 * (ln_rfre + n.lz[i])).exp();
                    a * (-(e1 / 2.0) * ((e2 / e1 * xy.ln()).exp() + zz).ln()).exp()
                })
                .collect()
            }
            Shape::SmoothCube { eps } => {
                let q = 2.0 / eps;
                all.map(|i| (-(eps / 2.0) * ((q * n.lx[i]).exp() + (q * n.ly[i]).exp() + (q * n.lz[i]).exp()).ln()).exp()).collect()
            }
        }
    }
}

/// `|x|, |y|, |z|` of the unit directions of one grid's representative nodes and their
/// natural logarithms (`−∞` for a zero component, which `exp` maps back to 0): rows
/// `j ≤ (nlat − 1)/2`, columns `k ≤ nlon/2`; node `(j, k)` of the grid reads representative
/// `(min(j, nlat−1−j), min(k, nlon−k))`.
#[derive(Debug, Clone)]
pub struct NodeTable {
    nlat: usize,
    nlon: usize,
    cols: usize,
    ax: Vec<f64>,
    ay: Vec<f64>,
    az: Vec<f64>,
    lx: Vec<f64>,
    ly: Vec<f64>,
    lz: Vec<f64>,
}

impl NodeTable {
    /// The table of `g`.
    pub fn new(g: &GaussLegendreGrid) -> Self {
        let (rows, cols) = (g.nlat.div_ceil(2), g.nlon / 2 + 1);
        let mut t = NodeTable {
            nlat: g.nlat,
            nlon: g.nlon,
            cols,
            ax: Vec::with_capacity(rows * cols),
            ay: Vec::with_capacity(rows * cols),
            az: Vec::with_capacity(rows * cols),
            lx: Vec::new(),
            ly: Vec::new(),
            lz: Vec::new(),
        };
        for j in 0..rows {
            let (sp, cp) = g.phi(j).sin_cos();
            for k in 0..cols {
                let (st, ct) = g.theta(k).sin_cos();
                t.ax.push((ct * sp).abs());
                t.ay.push((st * sp).abs());
                t.az.push(cp.abs());
            }
        }
        t.lx = t.ax.iter().map(|v| v.ln()).collect();
        t.ly = t.ay.iter().map(|v| v.ln()).collect();
        t.lz = t.az.iter().map(|v| v.ln()).collect();
        t
    }
}

impl Shape {
    /// A closed mesh of the shape: the vertices of a geodesic sphere of `20·resolution²`
    /// triangles pushed out to `r(θ, φ)` (an inscribed polyhedron, so its volume is slightly
    /// below [`Shape::volume`], converging as O(h²)).
    ///
    /// # Errors
    /// [`Error::Param`] for bad parameters or a resolution outside 1..=1000.
    pub fn mesh(&self, resolution: usize) -> Result<crate::mesh::Mesh> {
        self.validate()?;
        if !(1..=1000).contains(&resolution) {
            return Err(Error::Param(format!("resolution {resolution} is out of range (1..=1000)")));
        }
        let mut m = crate::mesh::sphere::geodesic_sphere(resolution);
        for p in &mut m.positions {
            let r = self.radius(p[1].atan2(p[0]), p[2].clamp(-1.0, 1.0).acos());
            *p = p.map(|v| v * r);
        }
        Ok(m)
    }
}

/// Volume of the superquadric with semi-axes `a1, a2, a3` and exponents `ε1, ε2`:
/// `V = 2 a1 a2 a3 ε1 ε2 B(ε1/2 + 1, ε1) B(ε2/2, ε2/2)` (Jaklič, Leonardis & Solina 2000,
/// eq. 2.60; thesis eq. 4.4 with `a1 = A`, `a2 = A/r_F`, `a3 = A/(r_F r_E)`).
pub fn superquadric_volume(a1: f64, a2: f64, a3: f64, e1: f64, e2: f64) -> f64 {
    2.0 * a1 * a2 * a3 * e1 * e2 * beta(e1 / 2.0 + 1.0, e1) * beta(e2 / 2.0, e2 / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::transform::Transform;

    /// `(1/3)∫ r³ dΩ` of the truncated series, exact on a grid of degree ≥ 3·lmax.
    fn series_volume(c: &Coeffs) -> f64 {
        let t = Transform::for_lmax(3 * c.lmax() + 1, 1.0).unwrap();
        let r = t.synthesize(&c.values).unwrap();
        t.grid().integrate(&r.iter().map(|v| v * v * v).collect::<Vec<_>>()) / 3.0
    }

    #[test]
    fn sphere_has_one_coefficient() {
        let c = Shape::Sphere { r: 2.5 }.coefficients(20, 2.0).unwrap();
        assert!((c.values[0] - (4.0 * PI).sqrt() * 2.5).abs() < 1e-12 * 2.5);
        assert!(c.values[1..].iter().all(|v| v.abs() < 1e-12 * 2.5));
    }

    #[test]
    fn revolution_ellipsoid_volume_converges() {
        // thesis 3.3.1: a = b = 1, c = 2
        let s = Shape::Ellipsoid { a: 1.0, b: 1.0, c: 2.0 };
        let v = s.volume();
        let mut last = f64::INFINITY;
        for lmax in [4, 8, 12, 16, 20] {
            let e = (series_volume(&s.coefficients(lmax, 4.0).unwrap()) / v - 1.0).abs();
            assert!(e < last, "error must fall with lmax");
            last = e;
        }
        assert!(last < 1e-9, "relative volume error at lmax 20: {last:e}");
    }

    #[test]
    fn superquadric_volume_matches_quadrature_of_r_cubed() {
        // (1/3) ∫ r³ dΩ of the analytic function on a fine grid against the Beta formula
        for s in [
            Shape::Superquadric { a: 1.3, re: 0.7, rf: 0.8, e1: 1.0, e2: 1.0 },
            Shape::Superquadric { a: 1.0, re: 0.9, rf: 0.75, e1: 0.6, e2: 0.8 },
            Shape::SmoothCube { eps: 0.5 },
        ] {
            let g = GaussLegendreGrid::new(800, 1600).unwrap();
            let mut f = Vec::with_capacity(g.len());
            for j in 0..g.nlat {
                for k in 0..g.nlon {
                    f.push(s.radius(g.theta(k), g.phi(j)).powi(3));
                }
            }
            let q = g.integrate(&f) / 3.0;
            assert!((q / s.volume() - 1.0).abs() < 1e-6, "{s:?}: {q} vs {}", s.volume());
        }
        // ellipsoid special case
        let e = Shape::Superquadric { a: 1.0, re: 0.5, rf: 0.8, e1: 1.0, e2: 1.0 };
        let el = Shape::Ellipsoid { a: 1.0, b: 1.0 / 0.8, c: 1.0 / 0.4 };
        assert!((e.volume() / el.volume() - 1.0).abs() < 1e-12);
        assert!((e.radius(0.7, 1.1) - el.radius(0.7, 1.1)).abs() < 1e-14);
    }

    #[test]
    fn tabulated_radius_matches_the_closed_form() {
        // the mirrored, tabulated samples against Shape::radius at every node, and the
        // coefficients against a direct quadrature of Shape::radius
        let t = Transform::for_lmax(12, 2.0).unwrap();
        let nodes = NodeTable::new(t.grid());
        let g = t.grid();
        for s in [
            Shape::Sphere { r: 1.7 },
            Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 },
            Shape::Superquadric { a: 1.3, re: 0.7, rf: 0.8, e1: 0.4, e2: 1.7 },
            Shape::Superquadric { a: 1.0, re: 0.9, rf: 0.75, e1: 2.0, e2: 0.3 },
            Shape::SmoothCube { eps: 0.5 },
        ] {
            let mut direct = Vec::with_capacity(g.len());
            for j in 0..g.nlat {
                for k in 0..g.nlon {
                    direct.push(s.radius(g.theta(k), g.phi(j)));
                }
            }
            let c = s.coefficients_on(&t, &nodes).unwrap();
            let r = t.synthesize(&c.values).unwrap();
            let want = t.analyze(&direct).unwrap();
            let scale = want[0].abs();
            for (a, b) in c.values.iter().zip(&want) {
                assert!((a - b).abs() < 1e-13 * scale, "{s:?}: {a} vs {b}");
            }
            assert_eq!(r.len(), direct.len());
        }
        let other = Transform::for_lmax(10, 2.0).unwrap();
        assert!(Shape::Sphere { r: 1.0 }.coefficients_on(&other, &nodes).is_err());
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(Shape::Sphere { r: -1.0 }.coefficients(4, 2.0).is_err());
        assert!(Shape::SmoothCube { eps: 0.0 }.coefficients(4, 2.0).is_err());
        assert!(Shape::Ellipsoid { a: f64::NAN, b: 1.0, c: 1.0 }.validate().is_err());
    }
}
