//! Integrals over an SH surface on a Gauss–Legendre grid (thesis eqs. 3.3, 3.6, B.8) and the
//! surface samples (points, normals, curvatures, areas) the other descriptors use.
//!
//! # Accuracy
//! With the series of degree `L`, `r³` is band-limited to `3L`, the centroid integrand
//! `r⁴u` to `4L+1` and the second-moment integrand `r⁵uuᵀ` to `5L+2`. A Gauss–Legendre ×
//! uniform grid with `nlat` latitudes and `nlon = 2·nlat − 1` azimuths integrates every
//! degree `≤ 2·nlat − 2` exactly, so [`SurfaceGrid::for_lmax`] takes
//! `nlat ≥ ⌈(5L+3)/2⌉`: **volume, centroid and inertia are exact up to rounding** (≈1e-15
//! relative). The area element `r√(r_θ² + (r² + r_φ²) sin²φ)` and the curvatures are not
//! band-limited; they converge spectrally with the grid for a smooth `r > 0`, and the grid is
//! oversampled (`nlat ≥ oversampling·(L+1)`, default 4). Measured on the revolution
//! ellipsoid a = 1, c = 2 at L = 20 (docs/desc.md): the area of the series at oversampling 4
//! differs from oversampling 16 by < 1e-13 relative; ⟨H⟩ and ∫K dA by < 1e-10.

use super::curvature_sh::{radial_curvature_trig, radial_point, RadialCurvature, Trig};
use crate::error::{Error, Result};
use crate::mesh::mass::{inertia_from_second_moment, MassProperties};
use crate::mesh::Mesh;
use crate::sh::grid::GaussLegendreGrid;
use crate::sh::transform::{PointDerivs, PointEval, Transform};
use crate::sh::Coeffs;
use std::f64::consts::PI;

/// The size of the Gauss–Legendre grid that the surface integrals of a degree-`lmax` series use:
/// exact for volume and inertia, oversampled for the rest ([`ShSurface::new`] builds the
/// [`GaussLegendreGrid`] of this size).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceGrid {
    /// Degree of the series.
    pub lmax: usize,
    /// Latitudes (Gauss–Legendre in cos φ).
    pub nlat: usize,
    /// Azimuths (`2·nlat − 1`).
    pub nlon: usize,
}

/// The grid oversampling range of SH descriptors: finite and ≥ 1 (the one check behind
/// [`SurfaceGrid::for_lmax`], `describe --oversampling` and `shg_coeffs_descriptors`).
///
/// # Errors
/// [`Error::Param`] naming the value.
pub fn check_oversampling(oversampling: f64) -> Result<()> {
    if !(oversampling >= 1.0) || !oversampling.is_finite() {
        return Err(Error::Param(format!("oversampling {oversampling} must be a finite number ≥ 1")));
    }
    Ok(())
}

impl SurfaceGrid {
    /// `nlat = max(⌈(5L+3)/2⌉, ⌈oversampling·(L+1)⌉)`, `nlon = 2·nlat − 1`.
    ///
    /// # Errors
    /// [`Error::Param`] for an oversampling below 1 or not finite.
    pub fn for_lmax(lmax: usize, oversampling: f64) -> Result<Self> {
        check_oversampling(oversampling)?;
        let exact = (5 * lmax + 3).div_ceil(2);
        let nlat = exact.max((oversampling * (lmax + 1) as f64).ceil() as usize).max(2);
        Ok(SurfaceGrid { lmax, nlat, nlon: 2 * nlat - 1 })
    }
}

/// A [`SurfaceGrid`] made ready for many series of its degree: the Gauss–Legendre grid, the
/// transform (Legendre tables, FFT plans) and the angles and their `sin`/`cos` of the grid's
/// rows and columns, built once and shared by every grain (it is `Sync`). [`ShSurface::new`]
/// builds one per call; a population builds one and calls [`ShSurface::with_plan`] or
/// [`SurfacePlan::mass_and_area`] per grain, with the same numbers.
#[derive(Debug)]
pub struct SurfacePlan {
    q: SurfaceGrid,
    grid: GaussLegendreGrid,
    t: Transform,
    /// `θ_k` of each column.
    theta: Vec<f64>,
    /// `φ_j` of each row.
    phi: Vec<f64>,
    /// `θ_k.sin_cos()`.
    col_trig: Vec<(f64, f64)>,
    /// `φ_j.sin_cos()`.
    row_trig: Vec<(f64, f64)>,
}

impl SurfacePlan {
    /// The plan of `q`.
    ///
    /// # Errors
    /// Errors of [`GaussLegendreGrid::new`] and [`Transform::new`].
    pub fn new(q: SurfaceGrid) -> Result<Self> {
        let grid = GaussLegendreGrid::new(q.nlat, q.nlon)?;
        let t = Transform::new(q.lmax, grid.clone())?;
        let theta: Vec<f64> = (0..grid.nlon).map(|k| grid.theta(k)).collect();
        let phi: Vec<f64> = (0..grid.nlat).map(|j| grid.phi(j)).collect();
        let col_trig = theta.iter().map(|t| t.sin_cos()).collect();
        let row_trig = phi.iter().map(|p| p.sin_cos()).collect();
        Ok(SurfacePlan { q, grid, t, theta, phi, col_trig, row_trig })
    }

    /// The grid size.
    pub fn surface_grid(&self) -> SurfaceGrid {
        self.q
    }

    fn trig(&self, j: usize, k: usize) -> Trig {
        Trig { theta: self.col_trig[k], phi: self.row_trig[j] }
    }

    /// The error of a node where `r` is not positive or not finite.
    fn check_radius(&self, r: f64, j: usize, k: usize) -> Result<()> {
        if !(r > 0.0) || !r.is_finite() {
            return Err(Error::Numeric(format!(
                "SH radius r = {r:.6e} at θ = {:.4}, φ = {:.4}: the series is not a star-shaped surface (r must be > 0 everywhere)",
                self.theta[k], self.phi[j]
            )));
        }
        Ok(())
    }

    /// `r` at the north and south poles, checked positive.
    fn poles(&self, c: &Coeffs) -> Result<[f64; 2]> {
        let mut pe = PointEval::new(self.q.lmax);
        let poles = [pe.eval(&c.values, 0.0, 0.0), pe.eval(&c.values, 0.0, PI)];
        if poles.iter().any(|p| !(*p > 0.0)) {
            return Err(Error::Numeric(format!("SH radius at a pole is {poles:?}: the series is not a star-shaped surface")));
        }
        Ok(poles)
    }

    /// [`ShSurface::mass_properties`] and [`ShSurface::area`] of `c` on this grid, the same
    /// values bit for bit, without the curvatures (first derivatives only: half the FFTs).
    ///
    /// # Errors
    /// As [`ShSurface::new`].
    pub fn mass_and_area(&self, c: &Coeffs) -> Result<(MassProperties, f64)> {
        let d = self.t.synthesize_d1(&c.values)?;
        let grid = &self.grid;
        let dth = 2.0 * PI / grid.nlon as f64;
        let mut mass = MassSums::default();
        // a left fold in node order, as `Iterator::sum` of the area weights
        let mut area = -0.0;
        for j in 0..grid.nlat {
            let w = grid.lat_weights[j] * dth;
            for k in 0..grid.nlon {
                let i = j * grid.nlon + k;
                self.check_radius(d.r[i], j, k)?;
                let (point, jacobian) = radial_point(d.r[i], d.r_t[i], d.r_p[i], &self.trig(j, k));
                mass.add(d.r[i], point, w);
                area += w * jacobian / grid.sin_phi[j];
            }
        }
        self.poles(c)?;
        Ok((mass.finish(), area))
    }
}

/// Samples of an SH surface on a [`SurfaceGrid`] grid, row-major (`j·nlon + k`).
#[derive(Debug, Clone)]
pub struct ShSurface {
    /// The grid.
    pub grid: GaussLegendreGrid,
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
    /// Samples `c` on the grid of `q` ([`ShSurface::with_plan`] with the plan of `q`).
    ///
    /// # Errors
    /// [`Error::Mismatch`] when `c` has a higher degree than `q.lmax`; [`Error::Numeric`] when
    /// the radius is not positive or not finite at some node (the series is not a star-shaped
    /// surface there: the message gives θ, φ and r).
    pub fn new(c: &Coeffs, q: SurfaceGrid) -> Result<Self> {
        Self::with_plan(c, &SurfacePlan::new(q)?)
    }

    /// Samples `c` on the grid of `plan`.
    ///
    /// # Errors
    /// As [`ShSurface::new`].
    pub fn with_plan(c: &Coeffs, plan: &SurfacePlan) -> Result<Self> {
        let d = plan.t.synthesize_d2(&c.values)?;
        let grid = &plan.grid;
        let n = grid.len();
        let mut curv = Vec::with_capacity(n);
        let mut solid_weight = Vec::with_capacity(n);
        let mut area_weight = Vec::with_capacity(n);
        let dth = 2.0 * PI / grid.nlon as f64;
        for j in 0..grid.nlat {
            let w = grid.lat_weights[j] * dth;
            for k in 0..grid.nlon {
                let i = j * grid.nlon + k;
                plan.check_radius(d.r[i], j, k)?;
                let pd = PointDerivs { r: d.r[i], r_t: d.r_t[i], r_p: d.r_p[i], r_tt: d.r_tt[i], r_tp: d.r_tp[i], r_pp: d.r_pp[i] };
                let rc = radial_curvature_trig(&pd, &plan.trig(j, k));
                curv.push(rc);
                solid_weight.push(w);
                area_weight.push(w * rc.jacobian / grid.sin_phi[j]);
            }
        }
        let poles = plan.poles(c)?;
        Ok(ShSurface { grid: grid.clone(), r: d.r, curv, solid_weight, area_weight, poles })
    }

    /// Exact (band-limited) volume `⅓∫r³dΩ`, centroid `¼∫r⁴u dΩ / V` and inertia about the
    /// centroid from `⅕∫r⁵uuᵀdΩ` (eqs. 3.6, 3.8, B.8), in the coefficients' frame.
    pub fn mass_properties(&self) -> MassProperties {
        mass_from(self.curv.iter().zip(&self.r).zip(&self.solid_weight).map(|((c, &r), &w)| (r, c.point, w)))
    }

    /// Third central moments `T_abc = ∫ (x − x̄)_a (x − x̄)_b (x − x̄)_c dV` about `centroid`
    /// (length⁶), in the coefficients' frame, from the raw moments `⅙∫r⁶ u⊗u⊗u dΩ`,
    /// `⅕∫r⁵uuᵀdΩ`, `¼∫r⁴u dΩ` and the volume. The integrand `r⁶u⊗u⊗u` has degree `6L+3`, so
    /// the values are **exact up to rounding when `nlat ≥ 3L+2`** ([`SurfaceGrid::for_lmax`]
    /// with oversampling ≥ 3); on a coarser grid they are a quadrature estimate. The third moment
    /// along a unit axis `u` is `Σ T_abc u_a u_b u_c` (the sign rule of [`crate::frame`]).
    pub fn third_moments(&self, centroid: [f64; 3]) -> [[[f64; 3]; 3]; 3] {
        let (mut v, mut s1, mut s2, mut s3) = (0.0, [0.0; 3], [[0.0; 3]; 3], [[[0.0; 3]; 3]; 3]);
        for (i, c) in self.curv.iter().enumerate() {
            let r = self.r[i];
            let w = self.solid_weight[i];
            let u = [c.point[0] / r, c.point[1] / r, c.point[2] / r];
            let r3 = r * r * r;
            v += w * r3 / 3.0;
            for a in 0..3 {
                s1[a] += w * r3 * r / 4.0 * u[a];
                for b in 0..3 {
                    s2[a][b] += w * r3 * r * r / 5.0 * u[a] * u[b];
                    for (cc, t) in s3[a][b].iter_mut().enumerate() {
                        *t += w * r3 * r3 / 6.0 * u[a] * u[b] * u[cc];
                    }
                }
            }
        }
        // ∫(x−c)⊗3 = S3 − Σ_sym c⊗S2 + Σ_sym c⊗c⊗S1 − V c⊗c⊗c
        let x = centroid;
        let mut t = [[[0.0; 3]; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                for c in 0..3 {
                    t[a][b][c] = s3[a][b][c] - (x[a] * s2[b][c] + x[b] * s2[a][c] + x[c] * s2[a][b])
                        + (x[a] * x[b] * s1[c] + x[a] * x[c] * s1[b] + x[b] * x[c] * s1[a])
                        - v * x[a] * x[b] * x[c];
                }
            }
        }
        t
    }

    /// Surface area `Σ area_weight` (eq. 3.3).
    pub fn area(&self) -> f64 {
        self.area_weight.iter().sum()
    }

    /// The closed triangle mesh through the grid nodes and the two poles (outward,
    /// `2 + nlat·nlon` vertices: north pole, rows north to south, south pole):
    /// [`Self::sub_grid_mesh`] with stride 1.
    pub fn grid_mesh(&self) -> Mesh {
        self.sub_grid_mesh(1).0
    }

    /// [`Self::grid_mesh`] through every `stride`-th row and every `stride`-th column only (rows
    /// `0, s, 2s, …`, columns likewise: a grid about `stride` times coarser, for the Richardson
    /// extrapolation of the convexity), with its numbers of rows and columns.
    pub fn sub_grid_mesh(&self, stride: usize) -> (Mesh, usize, usize) {
        let (nlat, nlon) = (self.grid.nlat, self.grid.nlon);
        let stride = stride.max(1);
        let rows: Vec<usize> = (0..nlat).step_by(stride).collect();
        let cols: Vec<usize> = (0..nlon).step_by(stride).collect();
        let (nr, nc) = (rows.len(), cols.len());
        let mut p = Vec::with_capacity(2 + nr * nc);
        p.push([0.0, 0.0, self.poles[0]]);
        for &j in &rows {
            p.extend(cols.iter().map(|&k| self.curv[j * nlon + k].point));
        }
        p.push([0.0, 0.0, -self.poles[1]]);
        let v = |j: usize, k: usize| (1 + j * nc + k % nc) as u32;
        let s = (1 + nr * nc) as u32;
        let mut t = Vec::with_capacity(2 * nr * nc);
        for k in 0..nc {
            t.push([0, v(0, k), v(0, k + 1)]);
            t.push([v(nr - 1, k), s, v(nr - 1, k + 1)]);
        }
        for j in 0..nr - 1 {
            for k in 0..nc {
                t.push([v(j, k), v(j + 1, k), v(j, k + 1)]);
                t.push([v(j + 1, k), v(j + 1, k + 1), v(j, k + 1)]);
            }
        }
        (Mesh { positions: p, triangles: t }, nr, nc)
    }

    /// Convexity of the series, `V_hull / V`, by Richardson extrapolation of the grid
    /// polyhedra's ratio: `C(h) = V_hull(nodes) / V(grid polyhedron)` on this grid and on its
    /// every-second-node sub-grid, `C ≈ C(h) + (C(h) − C(2h))/3`, at least 1. Both volumes of
    /// one `C(h)` come from the same polyhedron, so a convex series gives 1 at every `h`; for a
    /// non-convex one `C(h)` falls short by `O(h²)` (the hull rests on bump tops between nodes).
    /// Returns `(C, C(h))`.
    ///
    /// Measured on random L = 20 grains (docs/desc.md): `C(h)` at oversampling 3 is
    /// 1.7e-3 below the converged value, the extrapolation within 3e-4.
    ///
    /// # Errors
    /// Errors of the hull.
    pub fn convexity(&self) -> Result<(f64, f64)> {
        let ratio = |stride: usize| -> Result<f64> {
            let (m, nr, nc) = self.sub_grid_mesh(stride);
            let v = crate::mesh::mass::mass_properties(&m).volume;
            Ok(super::hull::convex_hull(&hull_candidates(&m, nr, nc))?.volume / v)
        };
        let fine = ratio(1)?;
        let coarse = ratio(2)?;
        Ok(((fine + (fine - coarse) / 3.0).max(1.0), fine))
    }
}

/// Volume, centroid and inertia from the nodes' `(r, r·u, solid-angle weight)`, in grid order
/// (the sums of [`ShSurface::mass_properties`]).
fn mass_from(nodes: impl Iterator<Item = (f64, [f64; 3], f64)>) -> MassProperties {
    let mut m = MassSums::default();
    for (r, point, w) in nodes {
        m.add(r, point, w);
    }
    m.finish()
}

/// The running sums `⅓∫r³`, `¼∫r⁴u`, `⅕∫r⁵uuᵀ` of [`mass_from`], node by node.
#[derive(Default)]
struct MassSums {
    v: f64,
    s1: [f64; 3],
    s2: [[f64; 3]; 3],
}

impl MassSums {
    #[inline]
    fn add(&mut self, r: f64, point: [f64; 3], w: f64) {
        let u = [point[0] / r, point[1] / r, point[2] / r];
        let r3 = r * r * r;
        self.v += w * r3 / 3.0;
        for a in 0..3 {
            self.s1[a] += w * r3 * r / 4.0 * u[a];
            for b in a..3 {
                self.s2[a][b] += w * r3 * r * r / 5.0 * u[a] * u[b];
            }
        }
    }

    fn finish(self) -> MassProperties {
        let (v, s2) = (self.v, self.s2);
        let centroid = self.s1.map(|x| x / v);
        let mut m = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in a..3 {
                m[a][b] = s2[a][b] - v * centroid[a] * centroid[b];
                m[b][a] = m[a][b];
            }
        }
        MassProperties { volume: v, centroid, inertia: inertia_from_second_moment(&m), second_moment: m }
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

/// Where [`refine_closest`] starts: at angles `(θ, φ)`, or at the foot point of an earlier
/// call (its position and derivatives, which depend on the angles only, are reused: one series
/// evaluation less, the same numbers).
#[derive(Debug, Clone, Copy)]
pub enum Start {
    /// At `(θ, φ)` (radians).
    Angles(f64, f64),
    /// At an earlier result.
    Foot(Foot),
}

/// A point of the surface as [`refine_closest`] leaves it: its `(θ, φ)` and `x, x_θ, x_φ, x_θθ,
/// x_θφ, x_φφ` there.
#[derive(Debug, Clone, Copy)]
pub struct Foot {
    /// `(θ, φ)` (radians).
    pub at: [f64; 2],
    geom: [[f64; 3]; 6],
}

impl Foot {
    /// The surface point `x(θ, φ)`.
    pub fn point(&self) -> [f64; 3] {
        self.geom[0]
    }
}

/// The surface point closest to `p` near the start `(θ0, φ0)`: damped Newton
/// (Levenberg–Marquardt) on `f(θ, φ) = ½|x(θ, φ) − p|²` with the exact Hessian
/// `JᵀJ + Σ (x − p)·∂²x`, each step kept only when it lowers `f`. Gauss–Newton alone (without
/// the second term) overshoots where the surface nearly osculates the sphere of radius `|x − p|`
/// — exactly at the touch points of an inscribed sphere — and stops short there. Returns the
/// distance and the point with its `(θ, φ)` (a point of the surface, so the distance is an upper bound on `p`'s
/// distance to the surface, equal to it when the start lies in the basin of the closest point).
pub fn refine_closest(pe: &mut PointEval, c: &Coeffs, p: [f64; 3], start: Start) -> (f64, Foot) {
    // x, x_θ, x_φ, x_θθ, x_θφ, x_φφ at (t, f)
    let geom = |d: &PointDerivs, t: f64, f: f64| {
        let (st, ct) = t.sin_cos();
        let (sp, cp) = f.sin_cos();
        let u = [ct * sp, st * sp, cp];
        let ut = [-st * sp, ct * sp, 0.0];
        let uf = [ct * cp, st * cp, -sp];
        let utt = [-ct * sp, -st * sp, 0.0];
        let utf = [-st * cp, ct * cp, 0.0];
        let lin = |a: f64, x: [f64; 3], b: f64, y: [f64; 3], cc: f64, z: [f64; 3]| [0, 1, 2].map(|i| a * x[i] + b * y[i] + cc * z[i]);
        let x = u.map(|v| d.r * v);
        let xt = lin(d.r_t, u, d.r, ut, 0.0, u);
        let xf = lin(d.r_p, u, d.r, uf, 0.0, u);
        let xtt = lin(d.r_tt, u, 2.0 * d.r_t, ut, d.r, utt);
        let xtf = [0, 1, 2].map(|i| d.r_tp * u[i] + d.r_t * uf[i] + d.r_p * ut[i] + d.r * utf[i]);
        let xff = lin(d.r_pp, u, 2.0 * d.r_p, uf, -d.r, u);
        [x, xt, xf, xtt, xtf, xff]
    };
    let half_d2 = |x: [f64; 3]| 0.5 * ((x[0] - p[0]).powi(2) + (x[1] - p[1]).powi(2) + (x[2] - p[2]).powi(2));
    let [theta0, phi0] = match start {
        Start::Angles(t, f) => [t, f],
        Start::Foot(foot) => foot.at,
    };
    let (mut t, mut f) = (theta0, phi0.clamp(1e-6, PI - 1e-6));
    let mut g = match start {
        Start::Foot(foot) if foot.at == [t, f] => foot.geom,
        _ => geom(&pe.eval_d2(&c.values, t, f), t, f),
    };
    let mut fx = half_d2(g[0]);
    let mut mu = 0.0f64;
    for _ in 0..30 {
        let e = [g[0][0] - p[0], g[0][1] - p[1], g[0][2] - p[2]];
        let grad = [dot(g[1], e), dot(g[2], e)];
        let (h11, h12, h22) = (dot(g[1], g[1]) + dot(g[3], e), dot(g[1], g[2]) + dot(g[4], e), dot(g[2], g[2]) + dot(g[5], e));
        let scale = (dot(g[1], g[1]) + dot(g[2], g[2])).max(1e-300);
        // smallest eigenvalue of the Hessian: damp to keep the step a descent direction
        let lmin = 0.5 * (h11 + h22) - (0.25 * (h11 - h22).powi(2) + h12 * h12).sqrt();
        mu = mu.max(if lmin > 1e-8 * scale { 0.0 } else { 1e-3 * scale - lmin });
        let mut accepted = false;
        for _ in 0..12 {
            let (a11, a22) = (h11 + mu, h22 + mu);
            let det = a11 * a22 - h12 * h12;
            if !(det > 0.0) {
                mu = mu.max(1e-3 * scale) * 4.0;
                continue;
            }
            let dt = -(a22 * grad[0] - h12 * grad[1]) / det;
            let df = -(a11 * grad[1] - h12 * grad[0]) / det;
            let (nt, nf) = (t + dt, (f + df).clamp(1e-9, PI - 1e-9));
            let ng = geom(&pe.eval_d2(&c.values, nt, nf), nt, nf);
            let nfx = half_d2(ng[0]);
            if nfx < fx {
                // Newton converges quadratically: after a step of 1e-7 the point is good to
                // ~1e-14 and the distance (stationary there) to rounding
                let small = dt.abs() + df.abs() < 1e-7;
                (t, f, g, fx) = (nt, nf, ng, nfx);
                mu *= 0.25;
                accepted = !small;
                break;
            }
            mu = mu.max(1e-6 * scale) * 4.0;
        }
        if !accepted {
            break;
        }
    }
    ((2.0 * fx).sqrt(), Foot { at: [t, f], geom: g })
}

use crate::mesh::mass::{cross, dot};

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sh::analytic::Shape;

    #[test]
    fn sphere_integrals_are_exact() {
        let c = Shape::Sphere { r: 1.5 }.coefficients(8, 2.0).unwrap();
        let s = ShSurface::new(&c, SurfaceGrid::for_lmax(8, 4.0).unwrap()).unwrap();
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

    /// A bumpy degree-12 grain (concave dimples between bumps), shared by the tests.
    pub(crate) fn bumpy_grain() -> Coeffs {
        let mut c = Coeffs::zeros(12, crate::sh::FrameKind::Input);
        c.values[0] = (4.0 * PI).sqrt();
        for (i, v) in c.values.iter_mut().enumerate().skip(1) {
            let l = (i as f64).sqrt().floor();
            *v = 0.08 / l * ((i as f64) * 2.399).sin();
        }
        c
    }

    #[test]
    fn hull_of_the_candidates_is_the_hull_of_every_node() {
        // a bumpy grain (concave dimples between bumps): the filter must drop nodes and keep the hull
        let c = bumpy_grain();
        let s = ShSurface::new(&c, SurfaceGrid::for_lmax(12, 4.0).unwrap()).unwrap();
        let m = s.grid_mesh();
        let cand = hull_candidates(&m, s.grid.nlat, s.grid.nlon);
        assert!(cand.len() < m.positions.len() * 9 / 10, "{} of {}", cand.len(), m.positions.len());
        let (all, some) = (super::super::hull::convex_hull(&m.positions).unwrap(), super::super::hull::convex_hull(&cand).unwrap());
        assert!((all.volume / some.volume - 1.0).abs() < 1e-14, "{} vs {}", all.volume, some.volume);
        assert!((all.area / some.area - 1.0).abs() < 1e-13, "{} vs {}", all.area, some.area);
    }

    #[test]
    fn extrapolated_convexity_converges_faster_than_the_grid_ratio() {
        // the bumpy grain of the previous test: against a dense-grid reference (nlat 240, itself
        // extrapolated; its raw ratio differs from it by < 1e-4), the default grid's extrapolated
        // convexity must be several times closer than its raw ratio, and both ≥ 1
        let c = bumpy_grain();
        let (reference, dense_raw) = ShSurface::new(&c, SurfaceGrid { lmax: 12, nlat: 240, nlon: 479 }).unwrap().convexity().unwrap();
        assert!((reference - dense_raw).abs() < 1e-4, "{reference} vs {dense_raw}");
        let (rich, raw) = ShSurface::new(&c, SurfaceGrid::for_lmax(12, 3.0).unwrap()).unwrap().convexity().unwrap();
        assert!(raw >= 1.0 && rich >= raw, "{rich} {raw}");
        assert!((rich - reference).abs() * 4.0 < (raw - reference).abs(), "extrapolated {rich}, raw {raw}, reference {reference}");
    }

    #[test]
    fn negative_radius_is_an_error() {
        let mut c = Coeffs::zeros(2, crate::sh::FrameKind::Input);
        c.values[0] = 1.0; // mean radius 0.28
        c.values[2] = 2.0; // strong Y_1^0: r < 0 in the south
        let e = ShSurface::new(&c, SurfaceGrid::for_lmax(2, 4.0).unwrap()).unwrap_err();
        assert!(e.to_string().contains("star-shaped"), "{e}");
    }
}
