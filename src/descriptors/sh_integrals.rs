//! Integrals over an SH surface on a Gauss–Legendre grid (thesis eqs. 3.3, 3.6, B.8) and the
//! surface samples (points, normals, curvatures, areas) the other descriptors use.
//!
//! # Accuracy
//! With the series of degree `L`, `r³` is band-limited to `3L`, the centroid integrand
//! `r⁴u` to `4L+1` and the second-moment integrand `r⁵uuᵀ` to `5L+2`. A Gauss–Legendre ×
//! uniform grid with `nlat` latitudes and `nlon = 2·nlat − 1` azimuths integrates every
//! degree `≤ 2·nlat − 2` exactly, so [`ShQuadrature::for_lmax`] takes
//! `nlat ≥ ⌈(5L+3)/2⌉`: **volume, centroid and inertia are exact up to rounding** (≈1e-15
//! relative). The area element `r√(r_θ² + (r² + r_φ²) sin²φ)` and the curvatures are not
//! band-limited; they converge spectrally with the grid for a smooth `r > 0`, and the grid is
//! oversampled (`nlat ≥ oversampling·(L+1)`, default 4). Measured on the revolution
//! ellipsoid a = 1, c = 2 at L = 20 (docs/desc.md): the area of the series at oversampling 4
//! differs from oversampling 16 by < 1e-13 relative; ⟨H⟩ and ∫K dA by < 1e-10.

use super::curvature_sh::{radial_curvature, RadialCurvature};
use crate::error::{Error, Result};
use crate::mesh::mass::{inertia_from_second_moment, MassProperties};
use crate::mesh::Mesh;
use crate::sh::grid::Grid;
use crate::sh::transform::{PointDerivs, PointEval, Transform};
use crate::sh::Coeffs;
use std::f64::consts::PI;

/// The grid used for one degree: exact for volume and inertia, oversampled for the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShQuadrature {
    /// Degree of the series.
    pub lmax: usize,
    /// Latitudes (Gauss–Legendre in cos φ).
    pub nlat: usize,
    /// Azimuths (`2·nlat − 1`).
    pub nlon: usize,
}

impl ShQuadrature {
    /// `nlat = max(⌈(5L+3)/2⌉, ⌈oversampling·(L+1)⌉)`, `nlon = 2·nlat − 1`.
    ///
    /// # Errors
    /// [`Error::Param`] for an oversampling below 1 or not finite.
    pub fn for_lmax(lmax: usize, oversampling: f64) -> Result<Self> {
        if !(oversampling >= 1.0) || !oversampling.is_finite() {
            return Err(Error::Param(format!("oversampling {oversampling} must be a finite number ≥ 1")));
        }
        let exact = (5 * lmax + 3).div_ceil(2);
        let nlat = exact.max((oversampling * (lmax + 1) as f64).ceil() as usize).max(2);
        Ok(ShQuadrature { lmax, nlat, nlon: 2 * nlat - 1 })
    }
}

/// Samples of an SH surface on a [`ShQuadrature`] grid, row-major (`j·nlon + k`).
#[derive(Debug, Clone)]
pub struct ShSurface {
    /// The grid.
    pub grid: Grid,
    /// `r` at each node.
    pub r: Vec<f64>,
    /// Curvature and geometry at each node.
    pub curv: Vec<RadialCurvature>,
    /// Solid-angle weight `w_j·2π/nlon` of each node (`Σ = 4π`).
    pub solid_weight: Vec<f64>,
    /// Area weight of each node: `solid_weight · |x_φ × x_θ| / sin φ` (`Σ = S`, eq. 3.3).
    pub area_weight: Vec<f64>,
    /// `r` at the north (`φ = 0`) and south (`φ = π`) poles (to close the grid mesh).
    pub poles: [f64; 2],
}

impl ShSurface {
    /// Samples `c` on the grid of `q`.
    ///
    /// # Errors
    /// [`Error::Mismatch`] when `c` has a higher degree than `q.lmax`; [`Error::Numeric`] when
    /// the radius is not positive or not finite at some node (the series is not a star-shaped
    /// surface there: the message gives θ, φ and r).
    pub fn new(c: &Coeffs, q: ShQuadrature) -> Result<Self> {
        let grid = Grid::new(q.nlat, q.nlon)?;
        let t = Transform::new(q.lmax, grid.clone())?;
        let d = t.synthesize_d2(&c.values)?;
        let n = grid.len();
        let mut curv = Vec::with_capacity(n);
        let mut solid_weight = Vec::with_capacity(n);
        let mut area_weight = Vec::with_capacity(n);
        let dth = 2.0 * PI / grid.nlon as f64;
        for j in 0..grid.nlat {
            let phi = grid.phi(j);
            let w = grid.lat_weights[j] * dth;
            for k in 0..grid.nlon {
                let i = j * grid.nlon + k;
                let theta = grid.theta(k);
                if !(d.r[i] > 0.0) || !d.r[i].is_finite() {
                    return Err(Error::Numeric(format!(
                        "SH radius r = {:.6e} at θ = {theta:.4}, φ = {phi:.4}: the series is not a star-shaped surface (r must be > 0 everywhere)",
                        d.r[i]
                    )));
                }
                let pd = PointDerivs { r: d.r[i], r_t: d.r_t[i], r_p: d.r_p[i], r_tt: d.r_tt[i], r_tp: d.r_tp[i], r_pp: d.r_pp[i] };
                let rc = radial_curvature(&pd, theta, phi);
                curv.push(rc);
                solid_weight.push(w);
                area_weight.push(w * rc.jacobian / grid.sin_phi[j]);
            }
        }
        let mut pe = PointEval::new(q.lmax);
        let poles = [pe.eval(&c.values, 0.0, 0.0), pe.eval(&c.values, 0.0, PI)];
        if poles.iter().any(|p| !(*p > 0.0)) {
            return Err(Error::Numeric(format!("SH radius at a pole is {poles:?}: the series is not a star-shaped surface")));
        }
        Ok(ShSurface { grid, r: d.r, curv, solid_weight, area_weight, poles })
    }

    /// Exact (band-limited) volume `⅓∫r³dΩ`, centroid `¼∫r⁴u dΩ / V` and inertia about the
    /// centroid from `⅕∫r⁵uuᵀdΩ` (eqs. 3.6, 3.8, B.8), in the coefficients' frame.
    pub fn mass_properties(&self) -> MassProperties {
        let (mut v, mut s1, mut s2) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
        for (i, c) in self.curv.iter().enumerate() {
            let r = self.r[i];
            let w = self.solid_weight[i];
            let u = [c.point[0] / r, c.point[1] / r, c.point[2] / r];
            let r3 = r * r * r;
            v += w * r3 / 3.0;
            for a in 0..3 {
                s1[a] += w * r3 * r / 4.0 * u[a];
                for b in a..3 {
                    s2[a][b] += w * r3 * r * r / 5.0 * u[a] * u[b];
                }
            }
        }
        let centroid = s1.map(|x| x / v);
        let mut m = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in a..3 {
                m[a][b] = s2[a][b] - v * centroid[a] * centroid[b];
                m[b][a] = m[a][b];
            }
        }
        MassProperties { volume: v, centroid, inertia: inertia_from_second_moment(&m), second_moment: m }
    }

    /// Surface area `Σ area_weight` (eq. 3.3).
    pub fn area(&self) -> f64 {
        self.area_weight.iter().sum()
    }

    /// The closed triangle mesh through the grid nodes and the two poles (outward,
    /// `2 + nlat·nlon` vertices: north pole, rows north to south, south pole). Used for the
    /// convex hull and as the start of the inscribed-sphere search.
    pub fn grid_mesh(&self) -> Mesh {
        let (nlat, nlon) = (self.grid.nlat, self.grid.nlon);
        let mut p = Vec::with_capacity(2 + nlat * nlon);
        p.push([0.0, 0.0, self.poles[0]]);
        p.extend(self.curv.iter().map(|c| c.point));
        p.push([0.0, 0.0, -self.poles[1]]);
        let v = |j: usize, k: usize| (1 + j * nlon + k % nlon) as u32;
        let s = (1 + nlat * nlon) as u32;
        let mut t = Vec::with_capacity(2 * nlat * nlon);
        for k in 0..nlon {
            t.push([0, v(0, k), v(0, k + 1)]);
            t.push([v(nlat - 1, k), s, v(nlat - 1, k + 1)]);
        }
        for j in 0..nlat - 1 {
            for k in 0..nlon {
                t.push([v(j, k), v(j + 1, k), v(j, k + 1)]);
                t.push([v(j + 1, k), v(j + 1, k + 1), v(j, k + 1)]);
            }
        }
        Mesh { positions: p, triangles: t }
    }
}

/// The grid-mesh points (same order as [`ShSurface::grid_mesh`]) that can be vertices of its
/// convex hull: the poles, the first and last rows, and every node that is not strictly inside
/// a tetrahedron `(o, a, b, c)` of the origin and three of its four grid neighbours. The origin
/// is in the hull (on the segment between the poles), so a node strictly inside such a
/// tetrahedron is a strict convex combination of hull points and not a vertex: the hull of the
/// candidates is the hull of all nodes (exact; a node is kept unless its barycentric
/// coordinates are all > 0 with `Σλ < 1 − 1e-12`, so rounding never drops a vertex).
///
/// # Performance
/// O(n); on a bumpy grain it drops the concave half of the nodes.
pub fn hull_candidates(mesh: &Mesh, nlat: usize, nlon: usize) -> Vec<[f64; 3]> {
    let p = &mesh.positions;
    let at = |j: usize, k: usize| p[1 + j * nlon + k % nlon];
    let mut out = Vec::with_capacity(p.len());
    out.push(p[0]);
    out.push(p[p.len() - 1]);
    for j in 0..nlat {
        for k in 0..nlon {
            let x = at(j, k);
            if j == 0 || j + 1 == nlat {
                out.push(x);
                continue;
            }
            let (n, e, s, w) = (at(j - 1, k), at(j, k + 1), at(j + 1, k), at(j, k + nlon - 1));
            if ![[n, e, s], [n, s, w], [e, s, w], [e, w, n]].iter().any(|t| in_origin_tetra(x, t)) {
                out.push(x);
            }
        }
    }
    out
}

/// Whether `x = Σ λ_i t_i` with every `λ_i > 0` and `Σλ_i < 1 − 1e-12` (strictly inside the
/// tetrahedron of the origin and `t`).
fn in_origin_tetra(x: [f64; 3], t: &[[f64; 3]; 3]) -> bool {
    let det = dot(t[0], cross(t[1], t[2]));
    if !(det.abs() > 0.0) {
        return false;
    }
    // Cramer's rule
    let l = [dot(x, cross(t[1], t[2])) / det, dot(t[0], cross(x, t[2])) / det, dot(t[0], cross(t[1], x)) / det];
    l.iter().all(|&v| v > 0.0) && l[0] + l[1] + l[2] < 1.0 - 1e-12
}

/// Distance from `p` to the SH surface, refined by Gauss–Newton on `|x(θ,φ) − p|²` from the
/// start `(θ0, φ0)`; returns the distance to the best surface point found (an upper bound on
/// the true distance, equal to it at convergence).
pub fn refine_distance(pe: &mut PointEval, c: &Coeffs, p: [f64; 3], theta0: f64, phi0: f64) -> f64 {
    let pos = |d: &PointDerivs, t: f64, f: f64| {
        let (st, ct) = t.sin_cos();
        let (sp, cp) = f.sin_cos();
        let u = [ct * sp, st * sp, cp];
        let xt = [d.r_t * u[0] - d.r * st * sp, d.r_t * u[1] + d.r * ct * sp, d.r_t * u[2]];
        let xp = [d.r_p * u[0] + d.r * ct * cp, d.r_p * u[1] + d.r * st * cp, d.r_p * u[2] - d.r * sp];
        ([d.r * u[0], d.r * u[1], d.r * u[2]], xt, xp)
    };
    let (mut t, mut f) = (theta0, phi0.clamp(1e-6, PI - 1e-6));
    let mut d = pe.eval_d2(&c.values, t, f);
    let mut best = dist(pos(&d, t, f).0, p);
    for _ in 0..20 {
        let (x, xt, xp) = pos(&d, t, f);
        let e = [x[0] - p[0], x[1] - p[1], x[2] - p[2]];
        let (a11, a12, a22) = (dot(xt, xt), dot(xt, xp), dot(xp, xp));
        let (b1, b2) = (-dot(xt, e), -dot(xp, e));
        let det = a11 * a22 - a12 * a12;
        if !(det > 0.0) {
            break;
        }
        let dt = (a22 * b1 - a12 * b2) / det;
        let df = (a11 * b2 - a12 * b1) / det;
        let (nt, nf) = (t + dt, (f + df).clamp(1e-9, PI - 1e-9));
        let dnew = pe.eval_d2(&c.values, nt, nf);
        let dn = dist(pos(&dnew, nt, nf).0, p);
        if dn >= best {
            break;
        }
        best = dn;
        d = dnew;
        t = nt;
        f = nf;
        if dt.abs() + df.abs() < 1e-14 {
            break;
        }
    }
    best
}

use crate::mesh::mass::{cross, dot};
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::analytic::Shape;

    #[test]
    fn sphere_integrals_are_exact() {
        let c = Shape::Sphere { r: 1.5 }.coefficients(8, 2.0).unwrap();
        let s = ShSurface::new(&c, ShQuadrature::for_lmax(8, 4.0).unwrap()).unwrap();
        let mp = s.mass_properties();
        let v = 4.0 / 3.0 * PI * 1.5f64.powi(3);
        assert!((mp.volume / v - 1.0).abs() < 1e-14);
        assert!((s.area() / (4.0 * PI * 2.25) - 1.0).abs() < 1e-14);
        let i = 0.4 * v * 2.25;
        assert!((mp.inertia[0][0] / i - 1.0).abs() < 1e-13 && mp.inertia[0][1].abs() < 1e-13);
        let m = s.grid_mesh();
        m.validate().unwrap();
        assert!(crate::mesh::mass::mass_properties(&m).volume > 0.0, "grid mesh must be outward");
    }

    #[test]
    fn hull_of_the_candidates_is_the_hull_of_every_node() {
        // a bumpy grain (concave dimples between bumps): the filter must drop nodes and keep the hull
        let mut c = Coeffs::zeros(12, crate::sh::FrameKind::Input);
        c.values[0] = (4.0 * PI).sqrt();
        for (i, v) in c.values.iter_mut().enumerate().skip(1) {
            let l = (i as f64).sqrt().floor();
            *v = 0.08 / l * ((i as f64) * 2.399).sin();
        }
        let s = ShSurface::new(&c, ShQuadrature::for_lmax(12, 4.0).unwrap()).unwrap();
        let m = s.grid_mesh();
        let cand = hull_candidates(&m, s.grid.nlat, s.grid.nlon);
        assert!(cand.len() < m.positions.len() * 9 / 10, "{} of {}", cand.len(), m.positions.len());
        let (all, some) = (super::super::hull::convex_hull(&m.positions).unwrap(), super::super::hull::convex_hull(&cand).unwrap());
        assert!((all.volume / some.volume - 1.0).abs() < 1e-14, "{} vs {}", all.volume, some.volume);
        assert!((all.area / some.area - 1.0).abs() < 1e-13, "{} vs {}", all.area, some.area);
    }

    #[test]
    fn negative_radius_is_an_error() {
        let mut c = Coeffs::zeros(2, crate::sh::FrameKind::Input);
        c.values[0] = 1.0; // mean radius 0.28
        c.values[2] = 2.0; // strong Y_1^0: r < 0 in the south
        let e = ShSurface::new(&c, ShQuadrature::for_lmax(2, 4.0).unwrap()).unwrap_err();
        assert!(e.to_string().contains("star-shaped"), "{e}");
    }
}
