//! Greedy clump generation on a voxelised grain (see the [module docs](super)).

use super::cover::{BallColumns, Coverage};
use super::edt::squared_edt;
use super::quality::{assess, Quality};
use super::solid::{surface_samples, voxelize, VoxelGrid};
use super::union::{union_properties, UnionOptions, UnionProperties};
use super::Sphere;
use crate::error::{Error, Result};
use crate::mesh::distance::{LocalSurface, SurfaceDistance};
use crate::mesh::mass::{dist2, mass_properties, norm, sub};
use crate::mesh::topology::check_closed;
use crate::Mesh;

/// How the next sphere's centre is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The deepest point of the not-yet-covered region (CLUMP's Euclidean idea).
    Edt,
    /// The candidate whose inscribed sphere covers the most uncovered volume.
    Coverage,
}

/// When to stop adding spheres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// At most this many spheres (fewer only when the voxelised interior is covered sooner).
    Spheres(usize),
    /// Until `|V_clump − V_grain| / V_grain ≤ E` (accurate union volume).
    MaxVolumeError(f64),
    /// Until the mean surface deviation `/ R_eq ≤ E`.
    MaxSurfaceError(f64),
}

/// Options of [`clump_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClumpOptions {
    /// Centre selection rule.
    pub method: Method,
    /// Stop rule.
    pub target: Target,
    /// No sphere smaller than this (length units; 0 = none).
    pub min_radius: f64,
    /// All spheres of one radius (the largest that meets the target, or that covers the
    /// most volume for a sphere count; never below `min_radius`).
    pub equal_radius: bool,
    /// Voxels along the grain's longest side (default 48).
    pub voxels: usize,
    /// Largest number of spheres an error target may use (default 1000).
    pub max_spheres: usize,
}

impl Default for ClumpOptions {
    fn default() -> Self {
        ClumpOptions {
            method: Method::Coverage,
            target: Target::Spheres(20),
            min_radius: 0.0,
            equal_radius: false,
            voxels: 48,
            max_spheres: 1000,
        }
    }
}

/// A clump in the grain's principal frame with its centre of mass at the origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Clump {
    /// The spheres (principal frame of the grain, shifted so the clump's centre of mass is
    /// the origin).
    pub spheres: Vec<Sphere>,
    /// Mass properties of the union (density 1), centroid at the origin.
    pub props: UnionProperties,
    /// The quality row (measured before the shift, against the grain).
    pub quality: Quality,
    /// The rotation from world to the principal frame (rows = axes) and the grain centroid.
    pub frame: ([[f64; 3]; 3], [f64; 3]),
    /// The clump's centre of mass in the grain's principal frame (subtracted from the spheres).
    pub shift: [f64; 3],
}

impl Clump {
    /// The spheres in the input mesh's coordinates: `Rᵀ·(c + shift) + centroid`.
    pub fn spheres_in_input_frame(&self) -> Vec<Sphere> {
        let (r, g) = self.frame;
        self.spheres
            .iter()
            .map(|s| {
                let q = [s.c[0] + self.shift[0], s.c[1] + self.shift[1], s.c[2] + self.shift[2]];
                let c = [0, 1, 2].map(|i| g[i] + r[0][i] * q[0] + r[1][i] * q[1] + r[2][i] * q[2]);
                Sphere { c, r: s.r }
            })
            .collect()
    }
}

/// Checks the options that do not depend on the grain.
///
/// # Errors
/// [`Error::Param`] for `Spheres(0)`, a non-positive or non-finite error target, or a
/// negative or non-finite `min_radius`.
pub fn check_options(opts: &ClumpOptions) -> Result<()> {
    match opts.target {
        Target::Spheres(0) => return Err(Error::Param("--spheres N: N = 0; a clump needs at least one sphere".into())),
        Target::MaxVolumeError(e) | Target::MaxSurfaceError(e) if !(e.is_finite() && e > 0.0) => {
            return Err(Error::Param(format!("error target {e} must be positive and finite")))
        }
        _ => {}
    }
    if !(opts.min_radius.is_finite() && opts.min_radius >= 0.0) {
        return Err(Error::Param(format!("--min-radius {} must be ≥ 0 and finite", opts.min_radius)));
    }
    if opts.voxels < 8 || opts.voxels > 1024 {
        return Err(Error::Param(format!("--voxels {} must be in 8..=1024", opts.voxels)));
    }
    crate::limits::check(&crate::limits::Request::Voxels { per_axis: opts.voxels })?;
    Ok(())
}

/// Builds a clump of a closed, outward-oriented grain mesh (an inside-out closed mesh is
/// flipped first).
///
/// # Errors
/// * [`Error::Mesh`]: the mesh is not closed or has no volume;
/// * [`Error::Param`]: `Spheres(0)`, a non-positive or non-finite error target or radius,
///   a grain thinner than `min_radius` (its largest inscribed sphere is smaller), or a
///   target that cannot be met (with the best value reached and the sphere count).
pub fn clump_mesh(mesh: &Mesh, opts: &ClumpOptions) -> Result<Clump> {
    check_options(opts)?;
    check_closed(mesh)?;
    let mut m = mesh.clone();
    let v0 = mass_properties(&m).volume;
    if !(v0.abs() > 0.0) || !v0.is_finite() {
        return Err(Error::Mesh(format!("mesh encloses no volume ({v0})")));
    }
    if v0 < 0.0 {
        m.flip();
    }
    let frame = crate::frame::principal_frame(&m)?;
    let (centroid, rot) = (frame.centroid, frame.rotation);
    let m = frame.apply(&m);
    let gp = mass_properties(&m);
    let grid = voxelize(&m, opts.voxels)?;
    let sd = SurfaceDistance::new(&m);
    let (samples, weights) = surface_samples(&m);
    let req = (3.0 * gp.volume / (4.0 * std::f64::consts::PI)).cbrt();
    let mut g = Greedy::new(&grid, &sd, &samples, &weights, gp.volume, req, opts)?;
    let spheres = g.run()?;
    let union = union_properties(&spheres, &UnionOptions::default())?;
    let quality = assess(&spheres, &union, gp.volume, gp.centroid, &gp.inertia, &samples, &weights);
    let c = union.centroid;
    let shifted: Vec<Sphere> = spheres.iter().map(|s| Sphere { c: sub(s.c, c), r: s.r }).collect();
    let props = UnionProperties { centroid: [0.0; 3], ..union };
    Ok(Clump { spheres: shifted, props, quality, frame: (rot, centroid), shift: c })
}

/// State of one greedy run.
struct Greedy<'a> {
    grid: &'a VoxelGrid,
    sd: &'a SurfaceDistance<'a>,
    samples: &'a [[f64; 3]],
    weights: &'a [f64],
    volume: f64,
    req: f64,
    opts: ClumpOptions,
    /// Depth of each inside voxel centre (voxel EDT, length units, −h/2 for the surface
    /// lying between voxel centres).
    depth: Vec<f64>,
    n_inside: usize,
    /// Largest exact inscribed radius found.
    r_big: f64,
    /// Candidate centres of the coverage method: ridge voxels of the depth field (a local
    /// maximum along at least one axis, deeper than at least one of its two neighbours on it:
    /// a voxel of a plateau along every axis, such as a box's flat-faced slabs, is none).
    candidates: Vec<usize>,
    /// Squared EDT (voxel units) to the nearest outside voxel: the edt method's field before
    /// any sphere.
    sq_outside: Vec<f64>,
    /// Whether the coverage method keeps dominated candidates out of its heap (always, but in
    /// the test that compares the picks with and without).
    prune: bool,
}

/// Result of one greedy pass.
struct Pass {
    spheres: Vec<Sphere>,
    uncovered_fraction: f64,
    met: bool,
    best: f64,
}

impl<'a> Greedy<'a> {
    fn new(
        grid: &'a VoxelGrid,
        sd: &'a SurfaceDistance<'a>,
        samples: &'a [[f64; 3]],
        weights: &'a [f64],
        volume: f64,
        req: f64,
        opts: &ClumpOptions,
    ) -> Result<Self> {
        let outside: Vec<bool> = grid.inside.iter().map(|&b| !b).collect();
        let sq = squared_edt(&outside, grid.dims);
        let h = grid.h;
        let depth: Vec<f64> = sq.iter().zip(&grid.inside).map(|(&d, &ins)| if ins { (d.sqrt() - 0.5) * h } else { 0.0 }).collect();
        let n_inside = grid.inside.iter().filter(|&&b| b).count();
        if n_inside == 0 {
            return Err(Error::Mesh(format!(
                "no voxel centre lies inside the grain at {} voxels along its longest side (grain too thin)",
                opts.voxels
            )));
        }
        // exact largest inscribed radius near the deepest voxels
        let mut order: Vec<usize> = (0..depth.len()).filter(|&i| grid.inside[i]).collect();
        // the 16 deepest (the lower index among equal depths), in no particular order
        if order.len() > 16 {
            order.select_nth_unstable_by(15, |&a, &b| depth[b].partial_cmp(&depth[a]).unwrap_or(std::cmp::Ordering::Equal).then(a.cmp(&b)));
            order.truncate(16);
        }
        // (the nearest outside voxel centre, depth + h/2 away, is beyond the surface)
        let r_big = order.iter().map(|&i| sd.distance_below(grid.center(i), depth[i] + h)).fold(0.0, f64::max);
        if r_big < opts.min_radius {
            return Err(Error::Param(format!(
                "grain is thinner than --min-radius {}: its largest inscribed sphere has radius {:.6}",
                opts.min_radius, r_big
            )));
        }
        let [nx, ny, nz] = grid.dims;
        // a local maximum along the axis, deeper than at least one of its two neighbours (a
        // plateau along the axis, both neighbours as deep, is no ridge on it); off the grid
        // counts as depth 0
        let ridge = |d: f64, lo: f64, hi: f64| d >= lo && d >= hi && (d > lo || d > hi);
        let at = |id: usize, ok: bool| if ok { depth[id] } else { 0.0 };
        let mut candidates = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    let id = (i * ny + j) * nz + k;
                    if !grid.inside[id] {
                        continue;
                    }
                    let d = depth[id];
                    let (sx, sy) = (ny * nz, nz);
                    if ridge(d, at(id.wrapping_sub(sx), i > 0), at(id + sx, i + 1 < nx))
                        || ridge(d, at(id.wrapping_sub(sy), j > 0), at(id + sy, j + 1 < ny))
                        || ridge(d, at(id.wrapping_sub(1), k > 0), at(id + 1, k + 1 < nz))
                    {
                        candidates.push(id);
                    }
                }
            }
        }
        Ok(Greedy { grid, sd, samples, weights, volume, req, opts: *opts, depth, n_inside, r_big, candidates, sq_outside: sq, prune: true })
    }

    fn run(&mut self) -> Result<Vec<Sphere>> {
        if !self.opts.equal_radius {
            let p = self.pass(None)?;
            return self.finish(p);
        }
        // equal radius: scan radii from the largest inscribed one downwards
        let floor = self.opts.min_radius.max(1.5 * self.grid.h).min(self.r_big);
        let mut radii: Vec<f64> = [1.0, 0.85, 0.7, 0.6, 0.5, 0.42, 0.35, 0.3, 0.25, 0.2, 0.16, 0.13, 0.1]
            .iter()
            .map(|f| f * self.r_big)
            .filter(|&r| r >= floor)
            .collect();
        if radii.last().is_none_or(|&r| r > floor) {
            radii.push(floor);
        }
        let mut best: Option<Pass> = None;
        for &r in &radii {
            let p = self.pass(Some(r))?;
            match self.opts.target {
                Target::Spheres(_) => {
                    if best.as_ref().is_none_or(|b| p.uncovered_fraction < b.uncovered_fraction) {
                        best = Some(p);
                    }
                }
                _ => {
                    if p.met {
                        return Ok(p.spheres);
                    }
                    if best.as_ref().is_none_or(|b| p.best < b.best) {
                        best = Some(p);
                    }
                }
            }
        }
        match best {
            Some(p) => self.finish(p),
            None => Err(Error::Param("no equal radius fits the grain".into())),
        }
    }

    fn finish(&self, p: Pass) -> Result<Vec<Sphere>> {
        if p.spheres.is_empty() {
            return Err(Error::Param(format!("no sphere of radius ≥ {} fits inside the grain", self.opts.min_radius)));
        }
        match self.opts.target {
            Target::Spheres(_) => Ok(p.spheres),
            Target::MaxVolumeError(e) | Target::MaxSurfaceError(e) if !p.met => {
                let what = if matches!(self.opts.target, Target::MaxVolumeError(_)) { "--max-volume-error" } else { "--max-surface-error" };
                Err(Error::Param(format!(
                    "impossible target {what} {e}: the best reached is {:.5} with {} spheres (min radius {}, at most {} spheres, {} voxels)",
                    p.best,
                    p.spheres.len(),
                    self.opts.min_radius,
                    self.opts.max_spheres,
                    self.opts.voxels
                )))
            }
            _ => Ok(p.spheres),
        }
    }

    /// Moves a centre by at most one voxel to where the inscribed sphere is largest
    /// (compass search on the exact distance, steps h/2 down to h/256); returns the centre
    /// and its exact distance to the surface. Equal-radius clumps keep the voxel centre.
    fn refine(&self, ci: usize, keep: bool) -> ([f64; 3], f64) {
        let c0 = self.grid.center(ci);
        if keep {
            return (c0, self.sd.distance_below(c0, self.depth[ci] + self.grid.h));
        }
        let h = self.grid.h;
        // every probe stays within h of c0 per axis, so within √3·h: the local triangle set
        // gives the exact distance at each of them; the nearest outside voxel centre, at
        // depth + h/2, is beyond the surface, so depth + h bounds the distance from c0
        let (local, d0) = LocalSurface::new(self.sd, c0, 3f64.sqrt() * h, Some(self.depth[ci] + h));
        let (mut c, mut d) = (c0, d0);
        let mut step = 0.5 * h;
        while step > h / 256.0 {
            let mut moved = false;
            for k in 0..3 {
                for s in [-1.0, 1.0] {
                    let mut q = c;
                    q[k] += s * step;
                    if (q[k] - c0[k]).abs() > h {
                        continue;
                    }
                    if let Some(dq) = local.distance_if_above(q, d) {
                        c = q;
                        d = dq;
                        moved = true;
                    }
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        (c, d)
    }

    /// The adjusting step: grows an inscribed radius `r0` in eighths of a voxel, up to one
    /// voxel, while each added shell holds more uncovered inside voxels than outside voxels
    /// not yet covered (so the symmetric difference between clump and grain shrinks). On a
    /// smooth convex surface no shell passes and the sphere stays inscribed; on rough scans
    /// it bridges dents smaller than a voxel, as voxel-EDT tools do implicitly.
    fn grow(&self, c: [f64; 3], r0: f64, uncovered: &[bool], out_cov: &[bool]) -> f64 {
        let grid = self.grid;
        let h = grid.h;
        let [nx, ny, nz] = grid.dims;
        let rmax = r0 + h;
        let mut gain = [0i64; 9];
        let lo = [0, 1, 2].map(|k| (((c[k] - rmax - grid.origin[k]) / h).floor().max(0.0)) as usize);
        let hi = [0, 1, 2].map(|k| (((c[k] + rmax - grid.origin[k]) / h).ceil().max(0.0)) as usize);
        for i in lo[0]..=hi[0].min(nx - 1) {
            for j in lo[1]..=hi[1].min(ny - 1) {
                let Some((ka, kb)) = column_span(grid, c, [i, j], rmax, 1, [lo[2], hi[2].min(nz - 1)]) else { continue };
                // the voxels well inside the inscribed ball are skipped below anyway
                let (sa, sb) = column_span(grid, c, [i, j], r0, -2, [ka, kb]).unwrap_or((1, 0));
                for kk in (ka..=kb).filter(|k| !(sa..=sb).contains(k)) {
                    let id = (i * ny + j) * nz + kk;
                    let d = norm(sub(grid.center_ijk([i, j, kk]), c));
                    if d <= r0 || d > rmax {
                        continue;
                    }
                    let step = (((d - r0) / (h / 8.0)).ceil() as usize).clamp(1, 8);
                    if uncovered[id] {
                        gain[step] += 1;
                    } else if !grid.inside[id] && !out_cov[id] {
                        gain[step] -= 1;
                    }
                }
            }
        }
        let mut k = 0;
        while k < 8 && gain[k + 1] > 0 {
            k += 1;
        }
        r0 + k as f64 * h / 8.0
    }

    /// One greedy pass; `fixed` = the one radius of an equal-radius clump.
    ///
    /// Each step picks a centre ([`LazyGains::pop_best`] or [`Greedy::best_uncovered`]),
    /// refines it and takes its exact inscribed radius (grown by [`Greedy::grow`] for the
    /// coverage method), covers the sphere's voxels ([`Greedy::cover_sphere`]) and checks the
    /// stop rule ([`StopRule::after_sphere`]).
    fn pass(&self, fixed: Option<f64>) -> Result<Pass> {
        let cap = match self.opts.target {
            Target::Spheres(n) => n,
            _ => self.opts.max_spheres,
        };
        let rmin = fixed.unwrap_or(self.opts.min_radius);
        let n = self.grid.inside.len();
        let mut rejected = vec![false; n];
        // outside voxels already inside some sphere (each counted once as a loss)
        let mut out_cov = vec![false; n];
        let mut spheres: Vec<Sphere> = Vec::new();
        let mut stop = StopRule { dev: vec![f64::INFINITY; self.samples.len()], best: f64::INFINITY, met: false, next_check: 1 };
        let mut cov = Coverage::new(self.grid);
        // edt method: squared EDT of the uncovered region (to the nearest covered or outside
        // voxel), updated after each sphere
        let mut eu: Vec<f64> = if self.opts.method == Method::Edt { self.sq_outside.clone() } else { Vec::new() };
        let mut lazy = if self.opts.method == Method::Coverage { Some(LazyGains::new(self, fixed, rmin, &cov)?) } else { None };
        let mut newly: Vec<usize> = Vec::new();
        while spheres.len() < cap {
            if cov.n_covered >= self.n_inside {
                break;
            }
            let pick = match lazy.as_mut() {
                Some(lazy) => lazy.pop_best(self, fixed, &spheres, &rejected, &cov).or_else(|| {
                    // candidates exhausted: fall back to the deepest uncovered voxel
                    self.best_uncovered(&self.depth, &cov, &rejected, rmin)
                }),
                None => self.best_uncovered(&eu, &cov, &rejected, rmin),
            };
            let Some(ci) = pick else { break };
            let (c, exact) = self.refine(ci, fixed.is_some());
            let r = match fixed {
                Some(rf) if exact + 1e-12 * rf < rf => None,
                Some(rf) => Some(rf),
                None if exact < rmin || exact <= 0.0 => None,
                None if self.opts.method == Method::Coverage => Some(self.grow(c, exact, &cov.uncovered, &out_cov)),
                None => Some(exact),
            };
            let Some(r) = r else {
                rejected[ci] = true;
                continue;
            };
            let s = Sphere { c, r };
            spheres.push(s);
            self.cover_sphere(s, ci, &mut cov, &mut out_cov, &mut newly);
            if self.opts.method == Method::Edt {
                lower_edt(&mut eu, self.grid.dims, &newly);
            }
            newly.clear();
            if stop.after_sphere(self, &spheres, &cov)? {
                break;
            }
        }
        let uncovered_fraction = 1.0 - cov.n_covered as f64 / self.n_inside as f64;
        Ok(Pass { spheres, uncovered_fraction, met: stop.met, best: stop.best })
    }

    /// The uncovered, not rejected voxel deep enough for `rmin` with the largest `field`
    /// value (the lower voxel index among equal ones).
    fn best_uncovered(&self, field: &[f64], cov: &Coverage, rejected: &[bool], rmin: f64) -> Option<usize> {
        let h = self.grid.h;
        (0..field.len())
            .filter(|&i| cov.uncovered[i] && !rejected[i] && self.depth[i] + 0.9 * h >= rmin)
            .max_by(|&a, &b| field[a].partial_cmp(&field[b]).unwrap_or(std::cmp::Ordering::Equal).then(b.cmp(&a)))
    }

    /// Covers the voxels of sphere `s` (and its centre voxel `ci`, so that progress is
    /// certain): the inside ones in `cov` (listed in `newly`), the outside ones in `out_cov`.
    fn cover_sphere(&self, s: Sphere, ci: usize, cov: &mut Coverage, out_cov: &mut [bool], newly: &mut Vec<usize>) {
        let grid = self.grid;
        let (h, [nx, ny, nz]) = (grid.h, grid.dims);
        let (c, r) = (s.c, s.r);
        let lo = [0, 1, 2].map(|k| (((c[k] - r - grid.origin[k]) / h).floor().max(0.0)) as usize);
        let hi = [0, 1, 2].map(|k| (((c[k] + r - grid.origin[k]) / h).ceil().max(0.0)) as usize);
        for i in lo[0]..=hi[0].min(nx - 1) {
            for j in lo[1]..=hi[1].min(ny - 1) {
                let Some((ka, kb)) = column_span(grid, c, [i, j], r, 1, [lo[2], hi[2].min(nz - 1)]) else { continue };
                // the voxels of the inner span are inside the ball without their distance
                let (sa, sb) = column_span(grid, c, [i, j], r, -2, [ka, kb]).unwrap_or((1, 0));
                for kk in ka..=kb {
                    let id = (i * ny + j) * nz + kk;
                    if (sa..=sb).contains(&kk) || norm(sub(grid.center_ijk([i, j, kk]), c)) <= r {
                        if cov.cover(id) {
                            newly.push(id);
                        } else if !grid.inside[id] {
                            out_cov[id] = true;
                        }
                    }
                }
            }
        }
        if cov.cover(ci) {
            newly.push(ci);
        }
        cov.refresh();
    }
}

/// The voxels `k` (within `range`) of column `(i, j)` whose centres lie about within `r`
/// of `c`: the span of the exact ball, widened by `pad` voxels at each end (`pad = 1`: it
/// holds every voxel within `r` with a voxel to spare) or narrowed (`pad = −2`: every voxel
/// in it is nearer than `r` by far more than rounding), `None` when empty.
fn column_span(grid: &VoxelGrid, c: [f64; 3], [i, j]: [usize; 2], r: f64, pad: i64, range: [usize; 2]) -> Option<(usize, usize)> {
    let p = grid.center_ijk([i, j, 0]);
    let rem = r * r - (p[0] - c[0]).powi(2) - (p[1] - c[1]).powi(2);
    if rem < -1e-9 * r * r || (pad < 0 && rem <= 0.0) {
        return None;
    }
    let kc = (c[2] - grid.origin[2]) / grid.h;
    let half = rem.max(0.0).sqrt() / grid.h;
    let a = ((kc - half).floor() as i64 - pad).max(range[0] as i64);
    let b = ((kc + half).ceil() as i64 + pad).min(range[1] as i64);
    (a <= b).then_some((a as usize, b as usize))
}

/// The lazy greedy of the coverage method: a max-heap of gain upper bounds over the
/// candidate centres; gains only shrink as coverage grows (submodular), so a re-evaluated top
/// whose key still beats the next bound is the true best.
///
/// The pick is canonical: the candidate of the largest key — gain, then depth (squared voxel
/// EDT), then the lower voxel index — whatever the order of the counts before it.
///
/// Dominance: a candidate whose ball (as a set of voxels) lies inside the ball of a deeper
/// neighbouring candidate, its dominator, never has a larger gain than that one, and its key
/// is smaller at an equal gain, so it cannot be picked while its dominator is in the heap. It
/// enters the heap only when its dominator leaves it: taken (or rejected) as the pick, or
/// dropped with no gain left (then the candidates it dominates have none either, and leave
/// with it). The picks are those of the same greedy over every candidate (tested), from a
/// heap of a few thousand roots instead of every ridge voxel: plateaus of the depth field (a
/// box's flat faces) make a third to a half of the inside voxels ridge voxels, and nearly all
/// of them are dominated by the neighbour one voxel deeper.
struct LazyGains {
    /// Entries packed `gain << 32 | rank` (see `rank`): the key order above, every key
    /// distinct (so the pop order does not depend on how the heap was built).
    heap: MaxHeap,
    /// Per candidate voxel: its place in the order of depth (squared voxel EDT), then the
    /// lower voxel index (a larger rank is deeper, or as deep with a lower index); `by_rank`
    /// is the inverse.
    rank: Vec<u32>,
    by_rank: Vec<u32>,
    /// The ball columns of each radius in use (candidates share few distinct depths), in
    /// increasing radius.
    balls: Vec<BallColumns>,
    /// Per candidate voxel: the index of its ball in `balls`.
    ball_of: Vec<u32>,
    /// Per candidate voxel: how many spheres there were when its heap entry was counted.
    /// Its count can only have changed if a sphere placed since then covered a voxel of its
    /// ball (newly covered voxels lie within max(r, √3·h) of that sphere's centre), so an
    /// entry with no such sphere still holds its exact count and needs no recount (the same
    /// choice as recounting it: a popped top whose key beats the next bound is taken).
    counted_at: Vec<u32>,
    /// Per candidate voxel: the first candidate it dominates (`u32::MAX`: none), and the next
    /// one with the same dominator (a list per dominator).
    first_dominated: Vec<u32>,
    next_dominated: Vec<u32>,
}

/// The 26 neighbours of a voxel, the six axis ones first: where a ball is held by a
/// neighbour's it is mostly by an axis neighbour's (the depth rises by a voxel along the
/// nearest face's normal); the other 20 are tried only when none of those holds it.
const NEIGHBOURS: [[i64; 3]; 26] = {
    let mut o = [[0i64; 3]; 26];
    let mut n = 6;
    let mut k = 0;
    while k < 3 {
        o[2 * k][k] = -1;
        o[2 * k + 1][k] = 1;
        k += 1;
    }
    let mut v = 0;
    while v < 27 {
        let d = [v / 9 - 1, (v / 3) % 3 - 1, v % 3 - 1];
        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 1 {
            o[n] = [d[0] as i64, d[1] as i64, d[2] as i64];
            n += 1;
        }
        v += 1;
    }
    o
};

impl LazyGains {
    fn key(&self, gain: usize, c: usize) -> u64 {
        ((gain as u64) << 32) | u64::from(self.rank[c])
    }

    /// Every candidate deep enough for `rmin`, with its gain on `cov` (nothing covered yet);
    /// only those no other candidate dominates are in the heap.
    ///
    /// # Performance
    /// A candidate's ball at its own depth (`fixed = None`) holds only inside voxels but for
    /// its rim, so its first count reads the rim ([`BallColumns::inside_count`], a few dozen
    /// voxels) instead of every column (the same number). Dominance is looked up per
    /// neighbour: for each ball and offset, the smallest ball that contains it shifted by the
    /// offset ([`BallColumns::contains_shifted`], found once by bisection: balls grow with
    /// the radius).
    fn new(g: &Greedy, fixed: Option<f64>, rmin: f64, cov: &Coverage) -> Result<Self> {
        let (grid, h) = (g.grid, g.grid.h);
        if grid.inside.len() >= u32::MAX as usize {
            return Err(Error::Param(format!("{} voxels: at most 2³² − 1 are supported", grid.inside.len())));
        }
        let used: Vec<usize> = g.candidates.iter().copied().filter(|&c| g.depth[c] + 0.9 * h >= rmin).collect();
        // a candidate's radius is its depth + h/2, a function of its squared EDT `sq` (or the
        // one fixed radius): one ball per `sq` in use, in increasing radius
        let sq_of = |c: usize| if fixed.is_some() { 0 } else { g.sq_outside[c] as usize };
        let mut ball_at = vec![u32::MAX; used.iter().map(|&c| sq_of(c) + 1).max().unwrap_or(0)];
        for &c in &used {
            ball_at[sq_of(c)] = 0;
        }
        let mut balls = Vec::new();
        for (sq, b) in ball_at.iter_mut().enumerate().filter(|(_, b)| **b == 0) {
            let r = fixed.unwrap_or(((sq as f64).sqrt() - 0.5) * h + 0.5 * h);
            *b = balls.len() as u32;
            balls.push(BallColumns::new(r / h, grid.dims));
        }
        let n = grid.inside.len();
        let mut ball_of = vec![u32::MAX; n];
        for &c in &used {
            ball_of[c] = ball_at[sq_of(c)];
        }
        // ranks by a counting sort on the depth; within a depth, filled by decreasing index
        let mut start = vec![0u32; used.iter().map(|&c| g.sq_outside[c] as usize + 2).max().unwrap_or(1)];
        for &c in &used {
            start[g.sq_outside[c] as usize + 1] += 1;
        }
        for k in 1..start.len() {
            start[k] += start[k - 1];
        }
        let (mut rank, mut by_rank) = (vec![u32::MAX; n], vec![0u32; used.len()]);
        for &c in used.iter().rev() {
            let slot = &mut start[g.sq_outside[c] as usize];
            by_rank[*slot as usize] = c as u32;
            rank[c] = *slot;
            *slot += 1;
        }
        let mut lazy = LazyGains {
            heap: MaxHeap::default(),
            rank,
            by_rank,
            balls,
            ball_of,
            counted_at: vec![0; n],
            first_dominated: vec![u32::MAX; n],
            next_dominated: vec![u32::MAX; n],
        };
        // per (ball a, offset): the smallest ball known to contain a shifted, and the largest
        // known not to (balls grow with the radius, so each answer settles a range)
        let nb = lazy.balls.len();
        let slots = if fixed.is_none() { nb * NEIGHBOURS.len() } else { 0 };
        let (mut known_in, mut known_out) = (vec![u32::MAX; slots], vec![0u32; slots]);
        let [nx, ny, nz] = grid.dims;
        let (sny, snz) = (ny as isize, nz as isize);
        let flat: Vec<isize> = NEIGHBOURS.iter().map(|o| (o[0] as isize * sny + o[1] as isize) * snz + o[2] as isize).collect();
        let mut keys = Vec::with_capacity(used.len());
        for &c in &used {
            let a = lazy.ball_of[c] as usize;
            let mut dominator: Option<usize> = None;
            let (i, j, k) = (c / (ny * nz), (c / nz) % ny, c % nz);
            // (inside voxels lie off the grid's border: voxelize pads every side)
            if g.prune && fixed.is_none() && i > 0 && j > 0 && k > 0 && i + 1 < nx && j + 1 < ny && k + 1 < nz {
                for oi in 0..NEIGHBOURS.len() {
                    if oi == 6 && dominator.is_some() {
                        break;
                    }
                    let d = (c as isize + flat[oi]) as usize;
                    let b = lazy.ball_of[d];
                    // only a larger ball (a deeper candidate) can hold it
                    if b == u32::MAX || b as usize <= a {
                        continue;
                    }
                    let slot = a * NEIGHBOURS.len() + oi;
                    let holds = if b >= known_in[slot] {
                        true
                    } else if b <= known_out[slot] {
                        false
                    } else if lazy.balls[b as usize].contains_shifted(&lazy.balls[a], NEIGHBOURS[oi]) {
                        known_in[slot] = b;
                        true
                    } else {
                        known_out[slot] = b;
                        false
                    };
                    if holds && dominator.is_none_or(|p| lazy.rank[d] > lazy.rank[p]) {
                        dominator = Some(d);
                    }
                }
            }
            match dominator {
                Some(p) => {
                    lazy.next_dominated[c] = lazy.first_dominated[p];
                    lazy.first_dominated[p] = c as u32;
                }
                None => {
                    let fresh = if fixed.is_none() { lazy.balls[a].inside_count(&grid.inside, c, g.sq_outside[c]) } else { None };
                    keys.push(lazy.key(fresh.unwrap_or_else(|| cov.count_columns(c, &lazy.balls[a])), c));
                }
            }
        }
        lazy.heap = MaxHeap::from_keys(keys);
        Ok(lazy)
    }

    /// Puts the candidates that `c` dominates into the heap (`c` has left it), with their
    /// first counts (upper bounds of their gains) where the rim gives them, else their
    /// counts on `cov` now.
    fn release(&mut self, g: &Greedy, c: usize, n_spheres: usize, cov: &Coverage) {
        let mut d = self.first_dominated[c];
        while d != u32::MAX {
            let dc = d as usize;
            let ball = &self.balls[self.ball_of[dc] as usize];
            let gain = match ball.inside_count(&g.grid.inside, dc, g.sq_outside[dc]) {
                Some(n) => n,
                None => {
                    self.counted_at[dc] = n_spheres as u32;
                    cov.count_columns(dc, ball)
                }
            };
            let key = self.key(gain, dc);
            self.heap.push(key);
            d = self.next_dominated[dc];
        }
    }

    /// The candidate of the largest key on `cov`, taken off the heap; `None` when no candidate
    /// has a gain left.
    fn pop_best(&mut self, g: &Greedy, fixed: Option<f64>, spheres: &[Sphere], rejected: &[bool], cov: &Coverage) -> Option<usize> {
        let h = g.grid.h;
        while let Some(top) = self.heap.peek() {
            let (bound, c) = ((top >> 32) as usize, self.by_rank[(top as u32) as usize] as usize);
            if rejected[c] {
                self.heap.pop();
                continue;
            }
            let r = fixed.unwrap_or(g.depth[c] + 0.5 * h);
            let p = g.grid.center(c);
            let reach = r + 3f64.sqrt() * h + 1e-9 * h;
            let since = &spheres[self.counted_at[c] as usize..];
            let stale = since.iter().any(|s| dist2(s.c, p) <= (reach + s.r).powi(2));
            // a ball inside a sphere placed since (every voxel of it within `r` of `p`, and so
            // within the sphere's radius, by a relative margin far above rounding) has no
            // gain left: no count needed
            let buried = stale && since.iter().any(|s| (dist2(s.c, p).sqrt() + r) * (1.0 + 1e-9) <= s.r);
            let gain = if buried {
                0
            } else if stale {
                cov.count_columns(c, &self.balls[self.ball_of[c] as usize])
            } else {
                bound
            };
            self.counted_at[c] = spheres.len() as u32;
            if gain == 0 {
                // the candidates it dominates have no gain either: they leave with it
                self.heap.pop();
                continue;
            }
            // the same key with the new gain: taken if it beats every other key, else it
            // goes back in its place
            let key = ((gain as u64) << 32) | (top & u64::from(u32::MAX));
            if self.heap.second().is_none_or(|next| key > next) {
                self.heap.pop();
                self.release(g, c, spheres.len(), cov);
                return Some(c);
            }
            self.heap.replace_top(key);
        }
        None
    }
}

/// A binary max-heap of distinct keys that can lower its top in place: a recounted top sinks
/// only to its new level instead of leaving and re-entering (its gain mostly falls a little).
/// With distinct keys every max-heap pops the same sequence, so the picks do not depend on it.
#[derive(Default)]
struct MaxHeap(Vec<u64>);

impl MaxHeap {
    /// A heap of `keys` (bottom-up heapify).
    fn from_keys(keys: Vec<u64>) -> Self {
        let mut h = MaxHeap(keys);
        for i in (0..h.0.len() / 2).rev() {
            h.sink(i);
        }
        h
    }

    #[cfg(test)]
    fn len(&self) -> usize {
        self.0.len()
    }

    /// The largest key.
    fn peek(&self) -> Option<u64> {
        self.0.first().copied()
    }

    /// The largest key but the top (the larger of the top's children).
    fn second(&self) -> Option<u64> {
        match self.0.len() {
            0 | 1 => None,
            2 => Some(self.0[1]),
            _ => Some(self.0[1].max(self.0[2])),
        }
    }

    fn push(&mut self, key: u64) {
        self.0.push(key);
        let mut i = self.0.len() - 1;
        while i > 0 {
            let up = (i - 1) / 2;
            if self.0[up] >= key {
                break;
            }
            self.0[i] = self.0[up];
            i = up;
        }
        self.0[i] = key;
    }

    /// Removes the largest key.
    fn pop(&mut self) -> Option<u64> {
        let last = self.0.pop()?;
        if self.0.is_empty() {
            return Some(last);
        }
        let top = std::mem::replace(&mut self.0[0], last);
        self.sink(0);
        Some(top)
    }

    /// Replaces the largest key by `key`, not larger.
    fn replace_top(&mut self, key: u64) {
        self.0[0] = key;
        self.sink(0);
    }

    /// Moves the key at `i` down to its place.
    fn sink(&mut self, mut i: usize) {
        let n = self.0.len();
        let key = self.0[i];
        loop {
            let l = 2 * i + 1;
            if l >= n {
                break;
            }
            let c = if l + 1 < n && self.0[l + 1] > self.0[l] { l + 1 } else { l };
            if self.0[c] <= key {
                break;
            }
            self.0[i] = self.0[c];
            i = c;
        }
        self.0[i] = key;
    }
}

/// The stop rules' running state in a pass.
struct StopRule {
    /// Per surface sample, its distance outside the clump so far (surface-error target only).
    dev: Vec<f64>,
    /// The best value of the target's measure reached so far.
    best: f64,
    /// Whether the target is met.
    met: bool,
    /// Sphere count at which the union volume is next computed (volume target).
    next_check: usize,
}

impl StopRule {
    /// Updates the state after the last sphere of `spheres` was placed; `true` when the
    /// target is met (the pass stops).
    fn after_sphere(&mut self, g: &Greedy, spheres: &[Sphere], cov: &Coverage) -> Result<bool> {
        let Some(&Sphere { c, r }) = spheres.last() else { return Ok(false) };
        match g.opts.target {
            Target::Spheres(_) => {}
            Target::MaxVolumeError(e) => {
                let proxy = 1.0 - cov.n_covered as f64 / g.n_inside as f64;
                // the voxel proxy ignores protrusion: check the union volume after every
                // sphere once the proxy is near the target, so that a clump that starts to
                // overshoot is caught in passing
                if spheres.len() >= self.next_check {
                    self.next_check = spheres.len() + 1;
                    let u = union_properties(spheres, &UnionOptions::default())?;
                    let err = ((u.volume - g.volume) / g.volume).abs();
                    self.best = self.best.min(err);
                    if err <= e {
                        self.met = true;
                    }
                } else {
                    self.best = self.best.min(proxy);
                }
            }
            Target::MaxSurfaceError(e) => {
                for (d, p) in self.dev.iter_mut().zip(g.samples) {
                    *d = d.min((norm(sub(*p, c)) - r).max(0.0));
                }
                let (mut sw, mut swd) = (0.0, 0.0);
                for (d, w) in self.dev.iter().zip(g.weights) {
                    sw += w;
                    swd += w * d;
                }
                // the clamped running value is a lower bound: confirm with the exact one
                let mut mean = swd / sw / g.req;
                if mean <= e {
                    mean = super::quality::surface_deviation_given(g.samples, g.weights, spheres, Some(&self.dev)).0 / g.req;
                }
                self.best = self.best.min(mean);
                if mean <= e {
                    self.met = true;
                }
            }
        }
        Ok(self.met)
    }
}

/// Lowers the squared EDT `eu` (voxel units, flat index as [`VoxelGrid`]) after the voxels
/// `new` became features: `eu ← min(eu, EDT of new)`, exact and equal to recomputing it.
///
/// # Performance
/// A voxel can only get nearer to a new feature than its old value `eu ≤ max eu = R²` if it
/// lies within `R` of one, so the transform runs on the box of the new features grown by `R`.
fn lower_edt(eu: &mut [f64], dims: [usize; 3], new: &[usize]) {
    if new.is_empty() {
        return;
    }
    let [_, ny, nz] = dims;
    let ijk = |id: usize| [id / (ny * nz), (id / nz) % ny, id % nz];
    let rmax = eu.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max).sqrt().ceil() as usize;
    let mut lo = [usize::MAX; 3];
    let mut hi = [0usize; 3];
    for &id in new {
        let p = ijk(id);
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let lo = [0, 1, 2].map(|k| lo[k].saturating_sub(rmax));
    let hi = [0, 1, 2].map(|k| (hi[k] + rmax).min(dims[k] - 1));
    let sub = [0, 1, 2].map(|k| hi[k] - lo[k] + 1);
    let at = |p: [usize; 3]| ((p[0] - lo[0]) * sub[1] + (p[1] - lo[1])) * sub[2] + (p[2] - lo[2]);
    let mut feat = vec![false; sub[0] * sub[1] * sub[2]];
    for &id in new {
        feat[at(ijk(id))] = true;
    }
    let d = squared_edt(&feat, sub);
    for i in lo[0]..=hi[0] {
        for j in lo[1]..=hi[1] {
            let row = (i * ny + j) * nz;
            let srow = at([i, j, lo[2]]);
            for k in lo[2]..=hi[2] {
                let v = &mut eu[row + k];
                *v = v.min(d[srow + k - lo[2]]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;

    #[test]
    fn one_sphere_gives_one_sphere_of_the_same_radius() {
        let mut m = geodesic_sphere(24);
        m.transform(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.3, -1.0, 2.0]);
        for method in [Method::Edt, Method::Coverage] {
            let c = clump_mesh(&m, &ClumpOptions { method, target: Target::Spheres(1), ..Default::default() }).unwrap();
            assert_eq!(c.spheres.len(), 1);
            // the inscribed radius of the icosphere is within cos(half edge angle) of 1
            assert!((c.spheres[0].r - 1.0).abs() < 2e-3, "{:?}", c.spheres[0]);
            assert!(norm(c.spheres[0].c) < 1e-12);
        }
    }

    /// A greedy run's state on `m` (as [`clump_mesh`] builds it) handed to `f`.
    fn with_greedy<T>(m: &Mesh, opts: &ClumpOptions, f: impl FnOnce(&mut Greedy) -> T) -> T {
        let frame = crate::frame::principal_frame(m).unwrap();
        let m = frame.apply(m);
        let gp = mass_properties(&m);
        let grid = voxelize(&m, opts.voxels).unwrap();
        let sd = SurfaceDistance::new(&m);
        let (samples, weights) = surface_samples(&m);
        let mut g = Greedy::new(&grid, &sd, &samples, &weights, gp.volume, 1.0, opts).unwrap();
        f(&mut g)
    }

    #[test]
    fn dominated_candidates_wait_and_the_picks_are_those_of_every_candidate() {
        // a box with every inside voxel a candidate (the ridge test leaves no plateau voxel,
        // so its own candidates are none dominated; with all of them most are, by the
        // neighbour one voxel deeper), an ellipsoid, and an equal-radius clump (one ball
        // size: no candidate can dominate)
        let cases = [
            (crate::testing::cuboid(2.0, 1.3, 0.9), ClumpOptions { voxels: 32, ..Default::default() }, true),
            (crate::testing::ellipsoid(1.0, 0.7, 0.5, 12), ClumpOptions { voxels: 32, ..Default::default() }, false),
            (
                crate::testing::cuboid(2.0, 1.3, 0.9),
                ClumpOptions { voxels: 24, equal_radius: true, target: Target::Spheres(8), ..Default::default() },
                false,
            ),
        ];
        for (k, (m, opts, flat)) in cases.iter().enumerate() {
            let (pruned, all, roots, used) = with_greedy(m, opts, |g| {
                if *flat {
                    g.candidates = (0..g.grid.inside.len()).filter(|&i| g.grid.inside[i]).collect();
                }
                let fixed = opts.equal_radius.then_some(0.6 * g.r_big);
                let cov = Coverage::new(g.grid);
                let lazy = LazyGains::new(g, fixed, 0.0, &cov).unwrap();
                // every candidate out of the heap is dominated: its ball lies in its dominator's
                let mut n_dominated = 0;
                for p in 0..g.grid.inside.len() {
                    let mut d = lazy.first_dominated[p];
                    while d != u32::MAX {
                        let (dp, pp) = (g.grid.center(d as usize), g.grid.center(p));
                        let o = [0, 1, 2].map(|i| ((pp[i] - dp[i]) / g.grid.h).round() as i64);
                        let (bd, bp) = (&lazy.balls[lazy.ball_of[d as usize] as usize], &lazy.balls[lazy.ball_of[p] as usize]);
                        assert!(bp.contains_shifted(bd, o) && g.sq_outside[p] > g.sq_outside[d as usize]);
                        n_dominated += 1;
                        d = lazy.next_dominated[d as usize];
                    }
                }
                let roots = lazy.heap.len();
                assert_eq!(roots + n_dominated, g.candidates.len(), "case {k}");
                let pruned = g.pass(fixed).unwrap().spheres;
                g.prune = false;
                let all = g.pass(fixed).unwrap().spheres;
                (pruned, all, roots, g.candidates.len())
            });
            assert_eq!(pruned, all, "case {k}: the pruned heap picked other spheres");
            assert!(!pruned.is_empty());
            if *flat {
                assert!(roots * 3 < used, "case {k}: {roots} of {used} candidates in the heap");
            } else if opts.equal_radius {
                assert_eq!(roots, used, "case {k}: one radius, yet a candidate was dominated");
            }
        }
    }

    #[test]
    fn lowered_edt_equals_the_recomputed_one() {
        let dims = [11, 9, 13];
        let n = dims[0] * dims[1] * dims[2];
        let mut feat: Vec<bool> = (0..n).map(|i| (i * 7919 + 13) % 97 == 0).collect();
        let mut eu = squared_edt(&feat, dims);
        for step in 0..4 {
            let new: Vec<usize> = (0..n).filter(|&i| !feat[i] && (i * 31 + step * 17) % 53 == 0).collect();
            for &i in &new {
                feat[i] = true;
            }
            lower_edt(&mut eu, dims, &new);
            assert_eq!(eu, squared_edt(&feat, dims), "step {step}");
        }
    }

    #[test]
    fn n_zero_and_bad_targets_are_errors() {
        let m = geodesic_sphere(4);
        for t in [Target::Spheres(0), Target::MaxVolumeError(0.0), Target::MaxSurfaceError(f64::NAN)] {
            let e = clump_mesh(&m, &ClumpOptions { target: t, ..Default::default() }).unwrap_err();
            assert!(matches!(e, Error::Param(_)), "{e}");
        }
        let e = clump_mesh(&m, &ClumpOptions { min_radius: 2.0, ..Default::default() }).unwrap_err();
        assert!(e.to_string().contains("thinner"), "{e}");
    }
}
