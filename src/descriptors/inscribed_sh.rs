//! The largest inscribed sphere of an SH surface `x(θ, φ) = r(θ, φ)·u(θ, φ)` (star-shaped about
//! the origin): the interior point farthest from the surface, `max_p d(p)` with
//! `d(p) = min_{θ,φ} |x(θ, φ) − p|`, computed on the series itself (no polyhedron).
//!
//! * **Distance and touch points**: the nodes of the descriptor grid ([`ShSurface`]) whose
//!   distance from `p` is a local minimum over their four grid neighbours (longitude periodic,
//!   the poles closing the first and last rows), and the poles themselves, within a margin of
//!   the nearest node, are refined by damped Newton on the series ([`refine_closest`]); the
//!   refined points are the *touch points* and `d(p)` is the least of their distances. Every
//!   touch point lies on the surface, so `d(p)` is an upper bound on the distance, equal to it
//!   when the grid (oversampled, ≥ 4 nodes per wavelength of the series' highest degree) puts a
//!   node in the basin of the closest point.
//! * **Maximisation**: a proximal bundle ascent (Lemaréchal 1978; Kiwiel 1990, *Proximity
//!   control in bundle methods for convex nondifferentiable minimization*, Math. Prog. 46). At
//!   `p` each touch point `x_k` at distance `e_k ≤ d + 4ρ` gives the model
//!   `e_k + g_k·s`, `g_k = (p − x_k)/e_k`; the step maximises `min_k(e_k + g_k·s) − |s|²/2ρ`,
//!   from its dual `min_{λ ∈ simplex} Σλ_k(e_k − d) + ρ/2·|Σλ_k g_k|²`
//!   (accelerated projected gradient, Beck & Teboulle 2009), `s = ρ·Σλ_k g_k`. A step is kept
//!   when the true `d` gains at least a quarter of the model's gain; `ρ` doubles when it gains
//!   three quarters and is quartered when the step is refused (a null step: the touch points
//!   found at the refused point join the model); `ρ ≤ d/2`, so every step stays
//!   inside the sphere already found and inside the grain. It stops when the step is shorter
//!   than `tol`. Unlike a simplex search it climbs along a ridge (two opposite touch points)
//!   instead of stalling on it; the result is a local maximum of `d`.
//! * **Starts**: the caller's hint (the centroid) and the best node of a 5×5×5 lattice over the
//!   bounding box of the nodes (by the distance to every third node of every third row), each
//!   climbed to `10⁻³·d`, the better one then to `tol`. A global maximum is not guaranteed for
//!   very irregular grains with several far-apart local maxima.

use super::inscribed::InscribedSphere;
use super::sh_integrals::{refine_closest, Foot, ShSurface, Start};
use crate::error::{Error, Result};
use crate::mesh::mass::{dist2, dot, norm, sub};
use crate::sh::transform::PointEval;
use crate::sh::Coeffs;

/// At most this many touch points are refined at one point (the nearest nodes first).
const MAX_TOUCH: usize = 8;

/// A surface point near `p` that is a local minimum of the distance.
#[derive(Debug, Clone, Copy)]
struct Touch {
    point: [f64; 3],
    dist: f64,
}

/// Largest inscribed sphere of the series `c` sampled on `s` (the descriptor grid of the same
/// coefficients); `hint` is a start believed to be inside (the centroid); the centre is
/// located to `tol` (length).
///
/// # Errors
/// [`Error::Numeric`] when neither the hint nor any lattice node is inside the surface.
pub fn inscribed_sphere_sh(c: &Coeffs, s: &ShSurface, hint: [f64; 3], tol: f64) -> Result<InscribedSphere> {
    let mut f = Field::new(c, s);
    let mut starts: Vec<[f64; 3]> = Vec::new();
    if f.inside(hint) {
        starts.push(hint);
    }
    if let Some(p) = f.best_lattice_node() {
        starts.push(p);
    }
    let mut best: Option<([f64; 3], f64, [f64; 3])> = None;
    for p in starts {
        let r = f.ascend(p, None);
        if best.is_none_or(|b| r.1 > b.1) {
            best = Some(r);
        }
    }
    let (p, _, _) = best.ok_or_else(|| Error::Numeric("no interior point found for the inscribed sphere of the SH surface".into()))?;
    let (center, radius, touch) = f.ascend(p, Some(tol));
    Ok(InscribedSphere { center, radius, touch })
}

/// The distance field of one series: the grid points, a Gauss–Newton evaluator and scratch.
struct Field<'a> {
    c: &'a Coeffs,
    s: &'a ShSurface,
    pe: PointEval,
    /// The grid nodes, contiguous (the distance scan of every touch-point search reads them all).
    nodes: Vec<[f64; 3]>,
    d2: Vec<f64>,
    poles: [[f64; 3]; 2],
    /// The refined foot point of each seed node of the previous call (a warm start: the centre
    /// moves little between calls, and Newton from last time's foot point needs fewer steps).
    /// (seed node, foot point); at most [`MAX_TOUCH`] entries, one per node.
    warm: Vec<(usize, Foot)>,
    /// `h²/4` with `h` the largest distance between grid neighbours: a node within `h/√2` of the
    /// closest point `x*` (at distance `d`) is at most `d + h²/4d` from `p`.
    slack: f64,
}

impl<'a> Field<'a> {
    fn new(c: &'a Coeffs, s: &'a ShSurface) -> Self {
        let (nlat, nlon) = (s.grid.nlat, s.grid.nlon);
        let at = |j: usize, k: usize| s.curv[j * nlon + k % nlon].point;
        let mut h2 = 0.0f64;
        for j in 0..nlat {
            for k in 0..nlon {
                h2 = h2.max(dist2(at(j, k), at(j, k + 1)));
                if j + 1 < nlat {
                    h2 = h2.max(dist2(at(j, k), at(j + 1, k)));
                }
            }
        }
        let poles = [[0.0, 0.0, s.poles[0]], [0.0, 0.0, -s.poles[1]]];
        for k in 0..nlon {
            h2 = h2.max(dist2(at(0, k), poles[0])).max(dist2(at(nlat - 1, k), poles[1]));
        }
        let nodes = s.curv.iter().map(|c| c.point).collect();
        Field { c, s, pe: PointEval::new(c.lmax()), nodes, d2: vec![0.0; s.curv.len()], poles, warm: Default::default(), slack: 0.25 * h2 }
    }

    /// Whether `p` is strictly inside (star-shaped about the origin: `|p| < r(direction of p)`).
    fn inside(&mut self, p: [f64; 3]) -> bool {
        let n = norm(p);
        if !(n > 0.0) {
            return n == 0.0;
        }
        let (theta, phi) = (p[1].atan2(p[0]), (p[2] / n).clamp(-1.0, 1.0).acos());
        n < self.pe.eval(&self.c.values, theta, phi)
    }

    /// The lattice node (5×5×5 over the nodes' bounding box) farthest from a sub-sample of the
    /// nodes, among those inside the surface.
    fn best_lattice_node(&mut self) -> Option<[f64; 3]> {
        let pts = &self.nodes;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in pts {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let (nlat, nlon) = (self.s.grid.nlat, self.s.grid.nlon);
        let sub_sample: Vec<[f64; 3]> =
            (0..nlat).step_by(3).flat_map(|j| (0..nlon).step_by(3).map(move |k| j * nlon + k)).map(|i| pts[i]).chain(self.poles).collect();
        let n = 5;
        let mut cands: Vec<(f64, [f64; 3])> = Vec::with_capacity(n * n * n);
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let t = [(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64, (k as f64 + 0.5) / n as f64];
                    let p = [lo[0] + t[0] * (hi[0] - lo[0]), lo[1] + t[1] * (hi[1] - lo[1]), lo[2] + t[2] * (hi[2] - lo[2])];
                    let d2 = sub_sample.iter().map(|q| dist2(*q, p)).fold(f64::INFINITY, f64::min);
                    cands.push((d2, p));
                }
            }
        }
        cands.sort_by(|a, b| b.0.total_cmp(&a.0));
        cands.into_iter().map(|c| c.1).find(|&p| self.inside(p))
    }

    /// The touch points of `p` within `margin` of the nearest node, nearest first (never empty).
    fn touches(&mut self, p: [f64; 3], margin: f64) -> Vec<Touch> {
        let (nlat, nlon) = (self.s.grid.nlat, self.s.grid.nlon);
        let pole_d2 = self.poles.map(|q| dist2(q, p));
        let mut dmin2 = pole_d2[0].min(pole_d2[1]);
        for (d, q) in self.d2.iter_mut().zip(&self.nodes) {
            *d = dist2(*q, p);
            dmin2 = dmin2.min(*d);
        }
        let dmin = dmin2.sqrt();
        // a node can be farther than the closest point of its basin by up to h²/4d, so seeds
        // are taken within that slack of the nearest node as well
        let thr = (dmin + margin + self.slack / dmin.max(1e-300)).powi(2);
        // (node distance², θ, φ, node index; the poles are usize::MAX − 0/1)
        let mut seeds: Vec<(f64, f64, f64, usize)> = Vec::new();
        let d2 = &self.d2;
        for j in 0..nlat {
            let row = &d2[j * nlon..(j + 1) * nlon];
            for k in 0..nlon {
                let v = row[k];
                if v > thr {
                    continue;
                }
                let north = if j == 0 { pole_d2[0] } else { d2[(j - 1) * nlon + k] };
                let south = if j + 1 == nlat { pole_d2[1] } else { d2[(j + 1) * nlon + k] };
                if v <= row[(k + 1) % nlon] && v <= row[(k + nlon - 1) % nlon] && v <= north && v <= south {
                    seeds.push((v, self.s.grid.theta(k), self.s.grid.phi(j), j * nlon + k));
                }
            }
        }
        for (pole, &v) in pole_d2.iter().enumerate() {
            let row = if pole == 0 { &d2[..nlon] } else { &d2[(nlat - 1) * nlon..] };
            if v <= thr && row.iter().all(|&w| v <= w) {
                seeds.push((v, 0.0, if pole == 0 { 0.0 } else { std::f64::consts::PI }, usize::MAX - pole));
            }
        }
        if seeds.is_empty() {
            // a flat plateau of equal distances: the nearest node
            let (i, v) = d2.iter().enumerate().fold((0, f64::INFINITY), |a, (i, &v)| if v < a.1 { (i, v) } else { a });
            seeds.push((v, self.s.grid.theta(i % nlon), self.s.grid.phi(i / nlon), i));
        }
        seeds.sort_by(|a, b| a.0.total_cmp(&b.0));
        seeds.truncate(MAX_TOUCH);
        let scale = dmin.max(1e-300);
        let mut out: Vec<Touch> = Vec::with_capacity(seeds.len());
        let mut warm = Vec::with_capacity(seeds.len());
        for (_, th, ph, node) in seeds {
            let start = self.warm.iter().find(|w| w.0 == node).map_or(Start::Angles(th, ph), |w| Start::Foot(w.1));
            let (dist, foot) = refine_closest(&mut self.pe, self.c, p, start);
            warm.push((node, foot));
            let point = foot.point();
            if !out.iter().any(|t| dist2(t.point, point) <= (1e-9 * scale).powi(2)) {
                out.push(Touch { point, dist });
            }
        }
        self.warm = warm;
        out.sort_by(|a, b| a.dist.total_cmp(&b.dist));
        out
    }

    /// Proximal bundle ascent from `p0` (see the module notes): to a step below `tol`, or to a
    /// step below `10⁻³·d` when `tol` is `None`. Returns the centre, `d` and the touch point.
    fn ascend(&mut self, p0: [f64; 3], tol: Option<f64>) -> ([f64; 3], f64, [f64; 3]) {
        let mut p = p0;
        let mut t = self.touches(p, 0.0);
        let mut d = t[0].dist;
        let mut rho = 0.02 * d;
        t = self.touches(p, 4.0 * rho);
        for _ in 0..500 {
            let stop = tol.unwrap_or(1e-3 * d);
            let (s, pred) = bundle_step(&t, p, d, rho);
            if norm(s) < stop || !(pred > 0.0) {
                if rho < stop {
                    break;
                }
                rho *= 0.25;
                t.retain(|x| x.dist <= d + 4.0 * rho);
                continue;
            }
            let q = [p[0] + s[0], p[1] + s[1], p[2] + s[2]];
            let tq = self.touches(q, 8.0 * rho);
            let dq = tq[0].dist;
            let gain = dq - d;
            if gain > 0.25 * pred {
                p = q;
                d = dq;
                if gain > 0.75 * pred {
                    rho *= 2.0;
                }
                rho = rho.min(0.5 * d);
                t = tq;
                t.retain(|x| x.dist <= d + 4.0 * rho);
            } else {
                // a null step: the touch points found at q join the model at p (what the model
                // lacked made the step fail), then the proximity parameter shrinks
                for x in tq {
                    if !t.iter().any(|y| dist2(y.point, x.point) <= (1e-9 * d).powi(2)) {
                        t.push(Touch { point: x.point, dist: norm(sub(p, x.point)) });
                    }
                }
                t.retain(|x| x.dist <= d + 4.0 * rho);
                t.sort_by(|a, b| a.dist.total_cmp(&b.dist));
                rho *= 0.25;
            }
        }
        (p, d, t[0].point)
    }
}

/// The step `s = ρ·Σλ_k g_k` maximising `min_k(e_k − d + g_k·s) − |s|²/2ρ`, and the model's gain
/// `min_k(e_k − d + g_k·s)`, from the dual over the simplex solved by accelerated projected
/// gradient (step `1/(ρ·‖G‖²)`, `‖G‖² ≤ Σ|g_k|² = k`).
fn bundle_step(t: &[Touch], p: [f64; 3], d: f64, rho: f64) -> ([f64; 3], f64) {
    let k = t.len();
    let g: Vec<[f64; 3]> = t.iter().map(|x| sub(p, x.point).map(|v| v / x.dist)).collect();
    let h: Vec<f64> = t.iter().map(|x| x.dist - d).collect();
    let model = |s: [f64; 3]| (0..k).map(|i| h[i] + dot(g[i], s)).fold(f64::INFINITY, f64::min);
    if k == 1 {
        let s = g[0].map(|v| rho * v);
        return (s, model(s));
    }
    let w_of = |l: &[f64]| {
        let mut w = [0.0; 3];
        for i in 0..k {
            for a in 0..3 {
                w[a] += l[i] * g[i][a];
            }
        }
        w
    };
    let step = 1.0 / (rho * k as f64);
    let mut lam = vec![0.0; k];
    lam[0] = 1.0;
    let mut y = lam.clone();
    let mut tk = 1.0f64;
    let mut next = vec![0.0; k];
    for _ in 0..300 {
        let w = w_of(&y);
        for i in 0..k {
            next[i] = y[i] - step * (h[i] + rho * dot(g[i], w));
        }
        project_simplex(&mut next);
        let tn = 0.5 * (1.0 + (1.0 + 4.0 * tk * tk).sqrt());
        let mut moved = 0.0f64;
        for i in 0..k {
            moved = moved.max((next[i] - lam[i]).abs());
            y[i] = next[i] + (tk - 1.0) / tn * (next[i] - lam[i]);
        }
        lam.copy_from_slice(&next);
        tk = tn;
        if moved < 1e-12 {
            break;
        }
    }
    let s = w_of(&lam).map(|v| rho * v);
    (s, model(s))
}

/// Euclidean projection onto the probability simplex (sort-based; Held, Wolfe & Crowder 1974).
fn project_simplex(v: &mut [f64]) {
    // a stack copy for the usual bundle sizes (no allocation in the dual's inner loop)
    let mut buf = [0.0f64; 32];
    let mut heap = Vec::new();
    let u: &mut [f64] = if v.len() <= buf.len() {
        buf[..v.len()].copy_from_slice(v);
        &mut buf[..v.len()]
    } else {
        heap.extend_from_slice(v);
        &mut heap
    };
    u.sort_unstable_by(|a, b| b.total_cmp(a));
    let (mut cum, mut theta) = (0.0, 0.0);
    for (i, &ui) in u.iter().enumerate() {
        cum += ui;
        let t = (cum - 1.0) / (i + 1) as f64;
        if ui - t > 0.0 {
            theta = t;
        }
    }
    for x in v.iter_mut() {
        *x = (*x - theta).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::descriptors::sh_integrals::SurfaceGrid;
    use crate::sh::analytic::Shape;

    #[test]
    fn simplex_projection() {
        let mut v = vec![0.5, 0.5, 0.5];
        project_simplex(&mut v);
        assert!(v.iter().all(|x| (x - 1.0 / 3.0).abs() < 1e-15));
        let mut v = vec![2.0, -1.0, 0.0];
        project_simplex(&mut v);
        assert_eq!(v, vec![1.0, 0.0, 0.0]);
        let mut v = vec![0.6, 0.3, -0.2];
        project_simplex(&mut v);
        assert!((v[0] - 0.65).abs() < 1e-15 && (v[1] - 0.35).abs() < 1e-15 && v[2] == 0.0, "{v:?}");
    }

    #[test]
    fn bumpy_grain_radius_is_the_distance_at_the_centre() {
        // a bumpy grain (dimples between bumps, several near-equal touch points): the radius must
        // be the true distance from the centre to the series — never above the brute-force
        // distance to a dense sample (an upper bound of the true one), and within that sample's
        // resolution below it (nlat 400: spacing ≤ 0.009, gap error ≤ 0.0045²/2d ≈ 1.2e-5)
        let c = crate::descriptors::sh_integrals::tests::bumpy_grain();
        let s = ShSurface::new(&c, SurfaceGrid::for_lmax(12, 3.0).unwrap()).unwrap();
        let ins = inscribed_sphere_sh(&c, &s, s.mass_properties().centroid, 1e-9).unwrap();
        let dense = ShSurface::new(&c, SurfaceGrid { lmax: 12, nlat: 400, nlon: 799 }).unwrap();
        let brute = dense.curv.iter().map(|v| dist2(v.point, ins.center)).fold(f64::INFINITY, f64::min).sqrt();
        assert!(ins.radius <= brute + 1e-12, "radius {} exceeds the distance {brute}", ins.radius);
        assert!(ins.radius > brute - 2e-5, "radius {} vs distance {brute}", ins.radius);
        assert!((norm(sub(ins.touch, ins.center)) - ins.radius).abs() < 1e-12);
        // a local maximum: no probe 1e-3 away in any of 26 directions is farther from the sample
        for dx in [-1.0, 0.0, 1.0] {
            for dy in [-1.0, 0.0, 1.0] {
                for dz in [-1.0f64, 0.0, 1.0] {
                    let n = (dx * dx + dy * dy + dz * dz).sqrt();
                    if n == 0.0 {
                        continue;
                    }
                    let q = [0, 1, 2].map(|a| ins.center[a] + 1e-3 * [dx, dy, dz][a] / n);
                    let dq = dense.curv.iter().map(|v| dist2(v.point, q)).fold(f64::INFINITY, f64::min).sqrt();
                    assert!(dq < brute + 1e-6, "probe {q:?} is farther: {dq} > {brute}");
                }
            }
        }
    }

    #[test]
    fn off_centre_start_in_an_ellipsoid_climbs_to_the_centre() {
        // triaxial ellipsoid 1 × 1.5 × 2: the largest inscribed sphere is the unit sphere at the
        // centre, touching at (±1, 0, 0) (the curvature radii there, 2.25 and 4, exceed 1); the
        // distance falls off the centre in every direction, so a far start must climb back
        let c = Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 }.coefficients(30, 4.0).unwrap();
        let s = ShSurface::new(&c, SurfaceGrid::for_lmax(30, 4.0).unwrap()).unwrap();
        let ins = inscribed_sphere_sh(&c, &s, [0.3, -0.6, 0.9], 1e-10).unwrap();
        assert!((ins.radius - 1.0).abs() < 1e-6, "radius {}", ins.radius);
        assert!(norm(ins.center) < 1e-3, "centre {:?}", ins.center);
        assert!((ins.touch[0].abs() - 1.0).abs() < 1e-5, "touch {:?}", ins.touch);
    }
}
