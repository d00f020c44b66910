//! DEM input files for clumps of spheres: templates, and a ready-to-run script that drops an
//! assembly of grains into a box under gravity and runs it until it has settled.
//!
//! The computations (principal axes of each template, unit conversion, the assembly, the
//! container, time steps, contact parameters) are pure; the writers in the submodules only
//! format them into an `impl Write`. Formats: [`liggghts`] (`in.liggghts` + sphere files,
//! verified by running LIGGGHTS 3.8.0), [`lammps`] (`in.lammps` + molecule files, LAMMPS
//! 7 Jan 2022), [`yade`] (`yade_run.py`, YADE 2023.02a), and the unverified [`pfc`] and
//! [`mercurydpm`] writers. [`settle`] is the settling loop the LIGGGHTS and LAMMPS scripts share.
//!
//! Conventions: the scripts are in SI units (lengths in metres, `density` in kg/m³, gravity
//! 9.81 m/s² along −z). Clump coordinates come in their own length unit
//! ([`SetupOptions::units`]; unknown = metres, with a warning) and every length the caller
//! gives (box, placements) is in that same unit; [`setup`] converts them all to metres. The box
//! is `[0, X] × [0, Y] × [0, Z]` with walls on all six faces. Every template is written in its
//! own principal frame (centre of mass at the origin, inertia diagonal, moments
//! `I1 ≥ I2 ≥ I3` about x, y, z), so no format meets an off-diagonal inertia term.

pub mod grading;
pub mod lammps;
pub mod liggghts;
pub mod mercurydpm;
pub mod pfc;
pub mod settle;
pub mod yade;

use crate::clump::union::{union_properties, UnionOptions, UnionProperties};
use crate::clump::Sphere;
use crate::error::{Error, Result};
use crate::mesh::mass::norm;
pub use crate::sh::LengthUnit;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Standard gravity (m/s²) of every script, along −z.
pub const GRAVITY: f64 = 9.81;

/// A DEM code to write for (see [`crate::io::dem::write_dem`] for the files of each).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// LIGGGHTS 3.x (verified by running 3.8.0).
    Liggghts,
    /// YADE (verified by running 2023.02a).
    Yade,
    /// LAMMPS (verified by running 29 Sep 2021).
    Lammps,
    /// Itasca PFC 3D (not verified by a run).
    Pfc,
    /// MercuryDPM (not verified by a run).
    Mercurydpm,
}

impl Format {
    /// Every format, in the order of their C ABI codes.
    pub const ALL: [Format; 5] = [Format::Liggghts, Format::Yade, Format::Lammps, Format::Pfc, Format::Mercurydpm];

    /// Lower-case name (`liggghts`, `yade`, `lammps`, `pfc`, `mercurydpm`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Liggghts => "liggghts",
            Format::Yade => "yade",
            Format::Lammps => "lammps",
            Format::Pfc => "pfc",
            Format::Mercurydpm => "mercurydpm",
        }
    }

    /// The format named `s` (its [`Format::name`], as `--format` takes it).
    ///
    /// # Errors
    /// [`Error::Param`] listing the names of [`Format::ALL`].
    pub fn parse(s: &str) -> Result<Format> {
        Format::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
            Error::Param(format!("unknown DEM format {s:?}: expected one of {}", names.join(", ")))
        })
    }
}

/// A clump template in its principal frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// Name (the clump file's stem); used for file names and comments.
    pub name: String,
    /// Spheres in the principal frame, centre of mass at the origin.
    pub spheres: Vec<Sphere>,
    /// Union volume (length³).
    pub volume: f64,
    /// Principal moments of the union per unit density, about x, y, z (descending).
    pub moments: [f64; 3],
    /// Radius of the bounding sphere about the origin.
    pub bound: f64,
}

impl Template {
    /// Builds a template from spheres in any frame: the union's mass properties
    /// ([`union_properties`]), then a rotation onto its principal axes (descending moments,
    /// right-handed) and a shift of its centre of mass to the origin.
    ///
    /// # Errors
    /// As [`union_properties`].
    pub fn new(name: &str, spheres: &[Sphere]) -> Result<Template> {
        Ok(Template::with_pose(name, spheres)?.0)
    }

    /// [`Template::new`] and the pose it takes the spheres' frame to: the union's centre of
    /// mass `centroid` and the rotation `rotation` (rows = the template's body axes) in the
    /// spheres' frame, so that a template point `b` lies at `centroid + rotationᵀ·b`.
    ///
    /// # Errors
    /// As [`union_properties`].
    pub fn with_pose(name: &str, spheres: &[Sphere]) -> Result<(Template, [f64; 3], [[f64; 3]; 3])> {
        let u = union_properties(spheres, &UnionOptions::default())?;
        Ok(Template::with_union(name, spheres, &u))
    }

    /// [`Template::with_pose`] given the union's mass properties `u` (e.g. a clump's own,
    /// [`crate::clump::Clump::props`], for its spheres in the principal frame).
    pub fn with_union(name: &str, spheres: &[Sphere], u: &UnionProperties) -> (Template, [f64; 3], [[f64; 3]; 3]) {
        let e = SymmetricEigen::new(Matrix3::from_fn(|a, b| u.inertia[a][b]));
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| e.eigenvalues[b].partial_cmp(&e.eigenvalues[a]).unwrap_or(std::cmp::Ordering::Equal));
        // Axis signs do not depend on the eigen-solver: each of the first two axes points so
        // that its largest component is positive, and the third completes a right-handed
        // frame (so nearly equal inputs give nearly equal templates).
        let mut r = [[0.0; 3]; 3];
        for (row, &k) in idx.iter().enumerate().take(2) {
            let v = e.eigenvectors.column(k);
            let big = (0..3).max_by(|&a, &b| v[a].abs().partial_cmp(&v[b].abs()).unwrap_or(std::cmp::Ordering::Equal)).unwrap_or(0);
            let s = if v[big] < 0.0 { -1.0 } else { 1.0 };
            r[row] = [s * v[0], s * v[1], s * v[2]];
        }
        let (x, y) = (r[0], r[1]);
        r[2] = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
        let local: Vec<Sphere> = spheres
            .iter()
            .map(|s| {
                let d = [s.c[0] - u.centroid[0], s.c[1] - u.centroid[1], s.c[2] - u.centroid[2]];
                Sphere { c: mat_vec(&r, d), r: s.r }
            })
            .collect();
        let bound = local.iter().map(|s| norm(s.c) + s.r).fold(0.0, f64::max);
        let t = Template {
            name: name.to_string(),
            spheres: local,
            volume: u.volume,
            moments: [e.eigenvalues[idx[0]], e.eigenvalues[idx[1]], e.eigenvalues[idx[2]]],
            bound,
        };
        (t, u.centroid, r)
    }

    /// Smallest sphere radius.
    pub fn r_min(&self) -> f64 {
        self.spheres.iter().map(|s| s.r).fold(f64::INFINITY, f64::min)
    }

    /// The template with every length multiplied by `f` (volume by f³, moments by f⁵).
    pub fn scaled(&self, f: f64) -> Template {
        Template {
            name: self.name.clone(),
            spheres: self.spheres.iter().map(|s| Sphere { c: s.c.map(|v| v * f), r: s.r * f }).collect(),
            volume: self.volume * f.powi(3),
            moments: self.moments.map(|v| v * f.powi(5)),
            bound: self.bound * f,
        }
    }

    /// Per-sphere masses for formats that need atom masses (LAMMPS): positive, summing to the
    /// template mass `ρ V`, with their mass centre at the template's centre of mass (the
    /// origin) wherever positive masses can put it there, so that gravity applied atom by atom
    /// gives the body's weight at its centre of mass and no torque. They are the r³ shares `wᵢ`
    /// tilted as little as possible in the sense of relative entropy: `mᵢ ∝ wᵢ exp(λ·cᵢ)`, with
    /// λ found by Newton's method on the convex function `log Σ wᵢ exp(λ·cᵢ)` (its gradient is
    /// the mass centre). Returns the masses and the distance left between their mass centre
    /// and the origin, relative to the bounding radius: ≤ 1e-12 when the centre of mass lies
    /// inside the convex hull of the sphere centres; otherwise (a bent chain whose largest ball
    /// sticks out, say) no positive masses reach it and the masses are the closest found.
    pub fn atom_masses(&self, density: f64) -> (Vec<f64>, f64) {
        let scale = self.bound.max(f64::MIN_POSITIVE);
        let c: Vec<Vector3<f64>> = self.spheres.iter().map(|s| Vector3::from(s.c) / scale).collect();
        let w: Vec<f64> = self.spheres.iter().map(|s| (s.r / scale).powi(3)).collect();
        let shares = |lam: &Vector3<f64>| -> Vec<f64> {
            let e: Vec<f64> = c.iter().map(|ci| lam.dot(ci)).collect();
            let emax = e.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let p: Vec<f64> = w.iter().zip(&e).map(|(wi, ei)| wi * (ei - emax).exp()).collect();
            let t: f64 = p.iter().sum();
            p.into_iter().map(|v| v / t).collect()
        };
        let centre = |p: &[f64]| -> Vector3<f64> { p.iter().zip(&c).map(|(pi, ci)| ci * *pi).sum() };
        let mut lam = Vector3::zeros();
        let mut p = shares(&lam);
        for _ in 0..200 {
            let g = centre(&p);
            if g.norm() <= 1e-14 {
                break;
            }
            let mut h = Matrix3::zeros();
            for (pi, ci) in p.iter().zip(&c) {
                h += ci * ci.transpose() * *pi;
            }
            h -= g * g.transpose();
            // pseudo-inverse: directions without spread (collinear or coplanar centres) have no
            // gradient either, up to rounding
            let e = SymmetricEigen::new(h);
            let top = e.eigenvalues.iter().cloned().fold(0.0, f64::max);
            let mut step = Vector3::zeros();
            for k in 0..3 {
                if e.eigenvalues[k] > 1e-12 * top {
                    let v = e.eigenvectors.column(k);
                    step -= v * (v.dot(&g) / e.eigenvalues[k]);
                }
            }
            // backtracking on |gradient| keeps far starts stable
            let mut t = 1.0;
            let mut improved = false;
            while t >= 1e-6 {
                let cand = lam + step * t;
                let pc = shares(&cand);
                if centre(&pc).norm() < g.norm() {
                    lam = cand;
                    p = pc;
                    improved = true;
                    break;
                }
                t *= 0.5;
            }
            if !improved {
                break;
            }
        }
        let off = centre(&p).norm();
        let m = density * self.volume;
        (p.into_iter().map(|v| v * m).collect(), off)
    }
}

/// One grain of an assembly: which template, where, how turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placed {
    /// Template index.
    pub template: usize,
    /// Position of the centre of mass.
    pub position: [f64; 3],
    /// Orientation as a unit quaternion `(w, x, y, z)` (body → world).
    pub quaternion: [f64; 4],
}

/// The contact law's material parameters, the same for every format (each writer states how
/// it maps them onto its own contact model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Young's modulus (Pa), default 5e7.
    pub young: f64,
    /// Poisson's ratio, default 0.3.
    pub poisson: f64,
    /// Coulomb friction coefficient μ (grain–grain and grain–wall), default 0.5.
    pub friction: f64,
    /// Normal coefficient of restitution, default 0.5.
    pub restitution: f64,
    /// Rolling resistance coefficient μ_r (dimensionless, rolling torque ≤ μ_r·R·F_n with each
    /// code's own lever arm R: LIGGGHTS `cdt` and LAMMPS `rolling sds` the effective radius,
    /// YADE the two spheres' mean radius), default 0 (none).
    pub rolling_friction: f64,
}

impl Default for Contact {
    fn default() -> Self {
        Contact { young: 5e7, poisson: 0.3, friction: 0.5, restitution: 0.5, rolling_friction: 0.0 }
    }
}

impl Contact {
    /// Checks the ranges: `E > 0`, `0 ≤ ν < 0.5`, `μ ≥ 0`, `0 < e ≤ 1`, `μ_r ≥ 0`.
    ///
    /// # Errors
    /// [`Error::Param`] naming the option.
    pub fn check(&self) -> Result<()> {
        let bad = |what: &str, v: f64, range: &str| Err(Error::Param(format!("{what} {v} must be {range}")));
        if !(self.young.is_finite() && self.young > 0.0) {
            return bad("--young", self.young, "positive");
        }
        if !(self.poisson >= 0.0 && self.poisson < 0.5) {
            return bad("--poisson", self.poisson, "in [0, 0.5)");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("--friction", self.friction, "≥ 0");
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return bad("--restitution", self.restitution, "in (0, 1]");
        }
        if !(self.rolling_friction.is_finite() && self.rolling_friction >= 0.0) {
            return bad("--rolling-friction", self.rolling_friction, "≥ 0");
        }
        Ok(())
    }

    /// The damping ratio β of a linear spring–dashpot that gives restitution `e`:
    /// `β = −ln e / √(π² + ln² e)` (0 for e = 1).
    pub fn damping_ratio(&self) -> f64 {
        let l = self.restitution.ln();
        -l / (std::f64::consts::PI * std::f64::consts::PI + l * l).sqrt()
    }
}

/// The parameters and grains of a settling run, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// Templates (principal frames), lengths in metres.
    pub templates: Vec<Template>,
    /// The intended number fraction of each template (sums to 1): the mix that codes which
    /// insert grains themselves (LIGGGHTS, LAMMPS) draw from, and that [`Setup::grains`] hold
    /// by apportionment.
    pub fractions: Vec<f64>,
    /// Density (kg/m³).
    pub density: f64,
    /// Box size `[X, Y, Z]` (m).
    pub box_size: [f64; 3],
    /// The grains: `round(N·fraction)` of each template (largest remainders), in a seeded
    /// random order, random orientations, positions on a loose lattice filled from the bottom.
    pub grains: Vec<Placed>,
    /// Seed of the draw (also passed to the DEM codes' own random insertion).
    pub seed: u64,
    /// Step cap of the settling run.
    pub max_steps: usize,
    /// Settled when the kinetic energy falls below this fraction of its peak.
    pub ke_fraction: f64,
    /// Steps between two kinetic-energy checks (`SHGRAIN-KE` lines).
    pub check_every: usize,
    /// Contact parameters.
    pub contact: Contact,
    /// Time step (s) for the Hertz codes: 0.15 × the Rayleigh time of the smallest sphere.
    pub dt: f64,
    /// Give mass and inertia explicitly (true, the default) or let the DEM code compute them
    /// (for verification).
    pub explicit_mass: bool,
    /// The length unit the clumps came in (None: unknown, taken as metres).
    pub units: Option<LengthUnit>,
    /// The size classes of a graded assembly ([`SetupOptions::gradation`]), sizes in metres;
    /// empty when the templates keep their own sizes. Template `c·T + t` is clump `t` in class `c`.
    pub classes: Vec<grading::SizeClass>,
    /// Things the user should know (unknown unit, implausible sizes); the CLI prints them.
    pub warnings: Vec<String>,
}

impl Setup {
    /// Counts of grains per template in [`Setup::grains`].
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.templates.len()];
        for g in &self.grains {
            c[g.template] += 1;
        }
        c
    }

    /// Indices of the templates in the mix (fraction > 0), in order.
    pub fn used(&self) -> Vec<usize> {
        (0..self.templates.len()).filter(|&k| self.fractions[k] > 0.0).collect()
    }

    /// Largest bounding radius among the templates in the mix.
    pub fn bound_max(&self) -> f64 {
        self.used().iter().map(|&k| self.templates[k].bound).fold(0.0, f64::max)
    }

    /// Smallest sphere radius among the templates in the mix.
    pub fn r_min(&self) -> f64 {
        self.used().iter().map(|&k| self.templates[k].r_min()).fold(f64::INFINITY, f64::min)
    }

    /// Largest sphere radius among the templates in the mix.
    pub fn r_max(&self) -> f64 {
        self.used().iter().flat_map(|&k| self.templates[k].spheres.iter().map(|s| s.r)).fold(0.0, f64::max)
    }

    /// The number-mean sphere radius of the mix (over every sphere of every template,
    /// templates weighted by their fractions): the length behind the linear contact
    /// stiffness `kn = E·r̄` of the Hookean codes (LAMMPS, PFC).
    pub fn mean_sphere_radius(&self) -> f64 {
        let (mut sr, mut sn) = (0.0, 0.0);
        for &k in &self.used() {
            let t = &self.templates[k];
            sr += self.fractions[k] * t.spheres.iter().map(|q| q.r).sum::<f64>();
            sn += self.fractions[k] * t.spheres.len() as f64;
        }
        sr / sn
    }

    /// The number-mean grain mass of the mix (kg).
    pub fn mean_grain_mass(&self) -> f64 {
        self.used().iter().map(|&k| self.fractions[k] * self.density * self.templates[k].volume).sum()
    }

    /// Number of check intervals that make the step cap.
    pub fn chunks(&self) -> usize {
        self.max_steps.div_ceil(self.check_every).max(1)
    }
}

/// Solid fraction used to size the default container when none is asked (a loose random
/// packing of irregular grains against walls).
pub const DEFAULT_SOLID_FRACTION: f64 = 0.5;

/// Options of [`setup`].
#[derive(Debug, Clone, PartialEq)]
pub struct SetupOptions {
    /// Density (kg/m³), default 2650.
    pub density: f64,
    /// Number of grains (default: one per template).
    pub n: Option<usize>,
    /// Box size, in the clumps' length unit (default: sized from the solid fraction).
    pub box_size: Option<[f64; 3]>,
    /// Sizes the container for the N grains: a square base, as wide as the bed it would hold
    /// at this solid fraction is high (but at least two lattice pitches), and twice the
    /// height of the insertion lattice (default [`DEFAULT_SOLID_FRACTION`]; not with `box_size`).
    pub solid_fraction: Option<f64>,
    /// Seed (default 0).
    pub seed: u64,
    /// Step cap of the settling run (default 2,000,000).
    pub steps: usize,
    /// Settling criterion: kinetic energy below this fraction of its peak (default 1e-3).
    pub ke_fraction: f64,
    /// Contact parameters.
    pub contact: Contact,
    /// Explicit mass and inertia (default true).
    pub explicit_mass: bool,
    /// The grains as already placed (an assembly built elsewhere, e.g. in Blender) instead of
    /// the lattice draw; `n` must then be `None` or their number, and `box_size` is needed.
    /// Codes that insert grains themselves (LIGGGHTS, LAMMPS) take only the number of grains
    /// of each template from them. Positions in the clumps' length unit.
    pub placements: Option<Vec<Placed>>,
    /// Length unit of the clump coordinates (and of `box_size`, `placements`); None: unknown,
    /// taken as metres with a warning.
    pub units: Option<LengthUnit>,
    /// Intended number fraction of each template (normalised here); None: equal fractions.
    pub fractions: Option<Vec<f64>>,
    /// A gradation (sizes in the clumps' length unit) the inserted grains follow: every
    /// template is scaled into `size_classes` equal-number size classes ([`grading`]).
    /// None: the templates keep their own sizes.
    pub gradation: Option<crate::psd::Gradation>,
    /// Number of size classes of `gradation` (default [`grading::DEFAULT_CLASSES`]).
    pub size_classes: usize,
}

impl Default for SetupOptions {
    fn default() -> Self {
        SetupOptions {
            density: 2650.0,
            n: None,
            box_size: None,
            solid_fraction: None,
            seed: 0,
            steps: 2_000_000,
            ke_fraction: 1e-3,
            contact: Contact::default(),
            explicit_mass: true,
            placements: None,
            units: None,
            fractions: None,
            gradation: None,
            size_classes: grading::DEFAULT_CLASSES,
        }
    }
}

/// Splits `n` into integer counts proportional to `p` (summing to 1) by largest remainders
/// (ties to the lower index).
pub fn apportion(n: usize, p: &[f64]) -> Vec<usize> {
    let exact: Vec<f64> = p.iter().map(|v| v * n as f64).collect();
    let mut c: Vec<usize> = exact.iter().map(|v| v.floor() as usize).collect();
    let mut left = n.saturating_sub(c.iter().sum());
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())).then(a.cmp(&b)));
    for &k in order.iter().cycle() {
        if left == 0 {
            break;
        }
        if p[k] > 0.0 {
            c[k] += 1;
            left -= 1;
        }
    }
    c
}

/// Draws the assembly in SI units: scales the templates into the size classes of
/// [`SetupOptions::gradation`] if one is given ([`grading`], in the data's unit), converts the
/// templates (and the box or placements given) from [`SetupOptions::units`] to metres, warns about grains outside 1 µm – 1 m, gives
/// template k `round(N·p_k)` grains (largest remainders) in an order shuffled by a ChaCha8
/// stream seeded by `seed` (stream 0), a uniform random orientation per grain (Shoemake's
/// quaternion, stream `(seed, i + 1)`), and centres on a cubic lattice of pitch `1.05 ×` the
/// largest bounding diameter, filled from the bottom.
///
/// # Errors
/// [`Error::Empty`] for no templates or `n = 0`; [`Error::Param`] for a bad density, box,
/// fraction, contact parameter, step cap or settling fraction, both a box and a solid
/// fraction, a box too small for the lattice (says how many fit), a bad number of size
/// classes, or a gradation with placed grains.
pub fn setup(templates: Vec<Template>, o: &SetupOptions) -> Result<Setup> {
    if templates.is_empty() {
        return Err(Error::Empty("no clump templates".into()));
    }
    let n = o.n.unwrap_or(o.placements.as_ref().map_or(templates.len(), |p| p.len()));
    if n == 0 {
        return Err(Error::Empty("--assembly N: N = 0 grains".into()));
    }
    crate::limits::check(&crate::limits::Request::Assembly { grains: n })?;
    check_run(o)?;
    let mut warnings = Vec::new();
    let f = match o.units {
        Some(u) => u.metres(),
        None => {
            warnings.push("the clumps' length unit is unknown: taken as metres (give --units m|mm|um, or clump with --units)".to_string());
            1.0
        }
    };
    let fractions = template_fractions(o.fractions.as_deref(), templates.len())?;
    let (templates, fractions, classes) = graded_in_metres(templates, fractions, o, f, &mut warnings)?;
    if o.box_size.is_some() && o.solid_fraction.is_some() {
        return Err(Error::Param("give the box (--box) or a target solid fraction (--solid-fraction), not both".into()));
    }
    if let Some(p) = &o.placements {
        let b = box_in_metres(o.box_size.ok_or_else(|| Error::Param("placed grains need the box size".into()))?, f)?;
        let scaled: Vec<Placed> = p.iter().map(|g| Placed { position: g.position.map(|v| v * f), ..*g }).collect();
        let grains = check_placements(&templates, &scaled, n, b)?;
        return Ok(finish(templates, fractions, o, b, grains, (classes, warnings)));
    }
    let (box_size, grains) = lattice_draw(&templates, &fractions, o, n, f)?;
    Ok(finish(templates, fractions, o, box_size, grains, (classes, warnings)))
}

/// The templates (and their fractions and size classes) after the gradation, if any, in
/// metres (`f` metres per unit of the data); warns about templates outside 1 µm – 1 m.
#[allow(clippy::type_complexity)] // a private helper's three results, named in its doc line
fn graded_in_metres(
    templates: Vec<Template>,
    fractions: Vec<f64>,
    o: &SetupOptions,
    f: f64,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Template>, Vec<f64>, Vec<grading::SizeClass>)> {
    // a gradation scales the templates in the data's unit, before the conversion to metres
    let (templates, fractions, classes) = match &o.gradation {
        None => (templates, fractions, Vec::new()),
        Some(_) if o.placements.is_some() => {
            return Err(Error::Param("placed grains keep their templates' sizes: a gradation (--psd) needs the lattice draw".into()))
        }
        Some(g) => {
            let cl = grading::size_classes(g, o.size_classes)?;
            let (t, p) = grading::graded(&templates, &fractions, &cl);
            (t, p, cl)
        }
    };
    let classes: Vec<grading::SizeClass> =
        classes.iter().map(|c| grading::SizeClass { lo: c.lo * f, hi: c.hi * f, d: c.d * f, ..*c }).collect();
    let templates: Vec<Template> = if f == 1.0 { templates } else { templates.iter().map(|t| t.scaled(f)).collect() };
    for t in &templates {
        let size = 2.0 * t.bound;
        if !(1e-6..=1.0).contains(&size) {
            warnings
                .push(format!("template {}: {size:.3e} m across in SI units, outside 1 µm – 1 m: check the length unit (--units)", t.name));
        }
    }
    Ok((templates, fractions, classes))
}

/// The box `b` given in the data's unit, in metres (`f` metres per unit).
fn box_in_metres(b: [f64; 3], f: f64) -> Result<[f64; 3]> {
    if !b.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(Error::Param(format!("--box {b:?} must be three positive lengths")));
    }
    Ok(b.map(|v| v * f))
}

/// The lattice draw of `n` grains (see [`setup`]): the box (given, or sized for the solid
/// fraction) and the grains in their shuffled order at the lattice sites, filled from the
/// bottom.
fn lattice_draw(templates: &[Template], fractions: &[f64], o: &SetupOptions, n: usize, f: f64) -> Result<([f64; 3], Vec<Placed>)> {
    let counts = apportion(n, fractions);
    let order = shuffled_order(&counts, o.seed);
    let bmax = (0..templates.len()).filter(|&k| fractions[k] > 0.0).map(|k| templates[k].bound).fold(0.0, f64::max);
    let pitch = 1.05 * 2.0 * bmax;
    let box_size = match o.box_size {
        Some(b) => box_in_metres(b, f)?,
        None => {
            let phi = o.solid_fraction.unwrap_or(DEFAULT_SOLID_FRACTION);
            if !(phi > 0.0 && phi < 1.0) {
                return Err(Error::Param(format!("--solid-fraction {phi} must be in (0, 1)")));
            }
            let vt: f64 = counts.iter().zip(templates).map(|(&c, t)| c as f64 * t.volume).sum();
            let nx = ((vt / phi).cbrt() / pitch).ceil().max(2.0);
            let side = nx * pitch;
            let layers = (n as f64 / (nx * nx)).ceil();
            let bed = vt / (phi * side * side);
            [side, side, (2.0 * layers * pitch).max(bed + 2.0 * pitch)]
        }
    };
    let per = [0, 1, 2].map(|k| (box_size[k] / pitch).floor() as usize);
    let fit = per[0] * per[1] * per[2];
    if fit < n {
        return Err(Error::Param(format!(
            "box {:?} m holds only {fit} grains on the insertion lattice (pitch {pitch:.4} m = 1.05 × the largest grain diameter); {n} asked",
            box_size
        )));
    }
    let off =
        [0.5 * (box_size[0] - per[0] as f64 * pitch) + 0.5 * pitch, 0.5 * (box_size[1] - per[1] as f64 * pitch) + 0.5 * pitch, 0.5 * pitch];
    let mut grains = Vec::with_capacity(n);
    for (i, &template) in order.iter().enumerate() {
        let (ix, iy, iz) = (i % per[0], (i / per[0]) % per[1], i / (per[0] * per[1]));
        let position = [off[0] + ix as f64 * pitch, off[1] + iy as f64 * pitch, off[2] + iz as f64 * pitch];
        grains.push(Placed { template, position, quaternion: random_orientation(o.seed, i) });
    }
    Ok((box_size, grains))
}

/// The run's physical and numerical options: density, contact parameters, step cap and the
/// settling kinetic-energy fraction.
fn check_run(o: &SetupOptions) -> Result<()> {
    if !(o.density.is_finite() && o.density > 0.0) {
        return Err(Error::Param(format!("--density {} must be positive", o.density)));
    }
    o.contact.check()?;
    if o.steps == 0 {
        return Err(Error::Param("--steps 0: the run needs at least one time step".into()));
    }
    if !(o.ke_fraction > 0.0 && o.ke_fraction < 1.0) {
        return Err(Error::Param(format!("--settle-ke {} must be in (0, 1)", o.ke_fraction)));
    }
    Ok(())
}

/// The templates' number fractions, normalised to sum 1 (equal when none are given).
fn template_fractions(given: Option<&[f64]>, n_templates: usize) -> Result<Vec<f64>> {
    match given {
        None => Ok(vec![1.0 / n_templates as f64; n_templates]),
        Some(p) => {
            if p.len() != n_templates {
                return Err(Error::Mismatch(format!("{} template fractions for {} templates", p.len(), n_templates)));
            }
            let s: f64 = p.iter().sum();
            if !(p.iter().all(|v| v.is_finite() && *v >= 0.0) && s > 0.0) {
                return Err(Error::Param("template fractions must be ≥ 0 with a positive sum".into()));
            }
            Ok(p.iter().map(|v| v / s).collect())
        }
    }
}

/// Template `k` repeated `counts[k]` times, shuffled (Fisher–Yates) by the ChaCha8 stream 0
/// of `seed`.
fn shuffled_order(counts: &[usize], seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = counts.iter().enumerate().flat_map(|(k, &c)| std::iter::repeat_n(k, c)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(0);
    for i in (1..order.len()).rev() {
        let j = rng.gen_range(0..=i);
        order.swap(i, j);
    }
    order
}

/// The uniform random orientation of grain `i` (Shoemake's quaternion from three uniforms of
/// the ChaCha8 stream `i + 1` of `seed`), as `[w, x, y, z]`.
fn random_orientation(seed: u64, i: usize) -> [f64; 4] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(i as u64 + 1);
    let (u1, u2, u3): (f64, f64, f64) = (rng.gen(), rng.gen(), rng.gen());
    let tau = 2.0 * std::f64::consts::PI;
    let q = [
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        u1.sqrt() * (tau * u3).sin(),
        u1.sqrt() * (tau * u3).cos(),
    ];
    [q[3], q[0], q[1], q[2]]
}

/// Checks given placements: as many as asked, known templates, finite positions inside the
/// box, unit quaternions (normalised here).
fn check_placements(templates: &[Template], p: &[Placed], n: usize, b: [f64; 3]) -> Result<Vec<Placed>> {
    if p.len() != n {
        return Err(Error::Mismatch(format!("{} placed grains but N = {n} asked", p.len())));
    }
    p.iter()
        .enumerate()
        .map(|(i, g)| {
            if g.template >= templates.len() {
                return Err(Error::Param(format!("grain {i}: template {} of {} templates", g.template, templates.len())));
            }
            if !(0..3).all(|k| g.position[k].is_finite() && g.position[k] >= 0.0 && g.position[k] <= b[k]) {
                return Err(Error::Param(format!("grain {i}: position {:?} is outside the box [0, {b:?}]", g.position)));
            }
            let qn = g.quaternion.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(qn.is_finite() && (qn - 1.0).abs() < 1e-6) {
                return Err(Error::Param(format!("grain {i}: quaternion {:?} is not a unit quaternion", g.quaternion)));
            }
            Ok(Placed { quaternion: g.quaternion.map(|v| v / qn), ..*g })
        })
        .collect()
}

/// The time step, check interval and the rest of a [`Setup`] once the grains stand.
fn finish(
    templates: Vec<Template>,
    fractions: Vec<f64>,
    o: &SetupOptions,
    box_size: [f64; 3],
    grains: Vec<Placed>,
    (classes, warnings): (Vec<grading::SizeClass>, Vec<String>),
) -> Setup {
    let mut s = Setup {
        templates,
        fractions,
        density: o.density,
        box_size,
        grains,
        seed: o.seed,
        max_steps: o.steps,
        ke_fraction: o.ke_fraction,
        check_every: 1,
        contact: o.contact,
        dt: 0.0,
        explicit_mass: o.explicit_mass,
        units: o.units,
        classes,
        warnings,
    };
    let nu = o.contact.poisson;
    let g_mod = o.contact.young / (2.0 * (1.0 + nu));
    let rayleigh = std::f64::consts::PI * s.r_min() * (o.density / g_mod).sqrt() / (0.1631 * nu + 0.8766);
    s.dt = 0.15 * rayleigh;
    s.check_every = check_interval(box_size[2], s.dt);
    s
}

/// A seed in `[1, 2³¹ − 1)` for the DEM codes' own random stream `k` (LAMMPS' and LIGGGHTS'
/// Park–Miller generators, whose first draws from nearby seeds are nearly equal): the first
/// draw of a ChaCha8 stream `k` keyed by `seed` (a key apart from [`setup`]'s streams).
pub fn spread_seed(seed: u64, k: u64) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_de40_0000_0000);
    rng.set_stream(k);
    rng.gen_range(1..(1u64 << 31) - 1)
}

/// Steps between kinetic-energy checks for a time step `dt`: a 40th of the free-fall time
/// from the box top `√(2Z/g)`, at least 10 steps.
pub fn check_interval(height: f64, dt: f64) -> usize {
    ((2.0 * height / GRAVITY).sqrt() / 40.0 / dt).ceil().max(10.0) as usize
}

/// Rotation matrix (body → world) of a unit quaternion `(w, x, y, z)`.
pub fn quat_matrix(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

/// Angle (degrees) and unit axis of a unit quaternion.
pub fn quat_axis_angle(q: [f64; 4]) -> (f64, [f64; 3]) {
    let [w, x, y, z] = q;
    let s = (x * x + y * y + z * z).sqrt();
    if s < 1e-15 {
        return (0.0, [0.0, 0.0, 1.0]);
    }
    (2.0 * s.atan2(w).to_degrees(), [x / s, y / s, z / s])
}

fn mat_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// Maps a formatting error to [`Error::Io`] naming what was being written.
pub(crate) fn werr(what: &str) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::Io(format!("writing {what}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_names_round_trip_and_a_bad_name_lists_them() {
        for f in Format::ALL {
            assert_eq!(Format::parse(f.name()).unwrap(), f);
        }
        let Err(Error::Param(m)) = Format::parse("Yade") else { panic!("a name in another case is not a format") };
        assert_eq!(m, r#"unknown DEM format "Yade": expected one of liggghts, yade, lammps, pfc, mercurydpm"#);
        assert!(Format::parse("").is_err());
    }

    fn three() -> Vec<Sphere> {
        // a bent chain in a skew frame
        vec![Sphere { c: [0.1, 0.2, 0.3], r: 0.4 }, Sphere { c: [0.5, 0.4, 0.1], r: 0.3 }, Sphere { c: [0.3, 0.9, 0.2], r: 0.35 }]
    }

    #[test]
    fn template_is_in_its_principal_frame() {
        let t = Template::new("t", &three()).unwrap();
        let u = union_properties(&t.spheres, &UnionOptions::default()).unwrap();
        let scale = u.inertia[0][0];
        for a in 0..3 {
            // the union's moments come from a quadrature refined to 1e-4 relative, recomputed
            // here on the rotated spheres: agreement is bounded by that, not by rounding
            assert!(u.centroid[a].abs() < 1e-5, "{:?}", u.centroid);
            assert!((u.inertia[a][a] - t.moments[a]).abs() < 1e-5 * scale);
            for b in 0..3 {
                if a != b {
                    assert!(u.inertia[a][b].abs() < 1e-5 * scale, "{:?}", u.inertia);
                }
            }
        }
        assert!(t.moments[0] >= t.moments[1] && t.moments[1] >= t.moments[2]);
        let m: f64 = t.atom_masses(2.0).0.iter().sum();
        assert!((m - 2.0 * t.volume).abs() < 1e-12);
    }

    /// A bumpy clump: 20 overlapping balls of mixed sizes around a skew centre.
    fn bumpy() -> Vec<Sphere> {
        (0..20)
            .map(|i| {
                let t = i as f64;
                Sphere {
                    c: [0.3 + (1.7 * t).sin(), -0.2 + 0.6 * (2.3 * t).cos(), 0.1 + 0.4 * (0.7 * t).sin()],
                    r: 0.35 + 0.25 * (1.1 * t).cos().abs(),
                }
            })
            .collect()
    }

    #[test]
    fn atom_masses_put_the_mass_centre_exactly_at_the_centre_of_mass() {
        for (name, s) in
            [("chain", three()), ("bumpy", bumpy()), ("pair", vec![Sphere { c: [0.0; 3], r: 1.0 }, Sphere { c: [1.2, 0.0, 0.0], r: 0.6 }])]
        {
            let t = Template::new(name, &s).unwrap();
            let (m, off) = t.atom_masses(2650.0);
            let total: f64 = m.iter().sum();
            assert!((total / (2650.0 * t.volume) - 1.0).abs() < 1e-13, "{name}: total {total}");
            assert!(m.iter().all(|&v| v > 0.0), "{name}: {m:?}");
            let c: [f64; 3] = [0, 1, 2].map(|a| m.iter().zip(&t.spheres).map(|(mi, q)| mi * q.c[a]).sum::<f64>() / total);
            assert!((norm(c) / t.bound - off).abs() < 1e-12, "{name}: the reported offset");
            let s3: f64 = t.spheres.iter().map(|q| q.r.powi(3)).sum();
            let naive: [f64; 3] = [0, 1, 2].map(|a| t.spheres.iter().map(|q| q.r.powi(3) * q.c[a]).sum::<f64>() / s3);
            if name == "chain" {
                // this bent chain's centre of mass lies outside the triangle of its centres:
                // the masses get as close as positive ones can, closer than the r³ shares
                assert!(off > 1e-6 && norm(c) < norm(naive), "{name}: {off} vs r³ shares {}", norm(naive) / t.bound);
            } else {
                // the plain r³ shares are off by a few percent of R on such clumps; these are exact
                assert!(norm(c) < 1e-12 * t.bound, "{name}: mass centre {c:?}");
                assert!(name != "bumpy" || norm(naive) > 1e-3 * t.bound, "the test clump should need the correction: {naive:?}");
            }
        }
    }

    #[test]
    fn apportionment_gives_the_intended_counts() {
        assert_eq!(apportion(48, &[1.0 / 6.0; 6]), vec![8; 6]);
        assert_eq!(apportion(10, &[0.5, 0.3, 0.2]), vec![5, 3, 2]);
        assert_eq!(apportion(7, &[1.0 / 3.0; 3]), vec![3, 2, 2]);
        assert_eq!(apportion(5, &[0.0, 1.0]), vec![0, 5]);
        let t = Template::new("t", &three()).unwrap();
        let o = SetupOptions { n: Some(30), fractions: Some(vec![2.0, 1.0]), units: Some(LengthUnit::Mm), ..Default::default() };
        let s = setup(vec![t.clone(), t.clone()], &o).unwrap();
        assert_eq!(s.counts(), vec![20, 10]);
        assert!((s.fractions[0] - 2.0 / 3.0).abs() < 1e-15);
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        // shuffled, not in template order
        assert!(s.grains.windows(2).any(|w| w[0].template > w[1].template));
    }

    #[test]
    fn units_convert_to_si_and_implausible_sizes_warn() {
        let t = Template::new("t", &three()).unwrap().scaled(0.1);
        let base = SetupOptions { n: Some(4), seed: 3, ..Default::default() };
        let m = setup(vec![t.clone()], &SetupOptions { units: Some(LengthUnit::M), ..base.clone() }).unwrap();
        let mm = setup(vec![t.clone()], &SetupOptions { units: Some(LengthUnit::Mm), ..base.clone() }).unwrap();
        let unknown = setup(vec![t.clone()], &base).unwrap();
        let a = &m.templates[0];
        let b = &mm.templates[0];
        assert!((b.volume / a.volume - 1e-9).abs() < 1e-21);
        assert!((b.moments[0] / a.moments[0] - 1e-15).abs() < 1e-27);
        assert!((b.spheres[1].c[2] / a.spheres[1].c[2] - 1e-3).abs() < 1e-15);
        assert!((mm.box_size[0] / m.box_size[0] - 1e-3).abs() < 1e-12);
        assert!((mm.dt / m.dt - 1e-3).abs() < 1e-12, "the time step scales with the smallest sphere");
        assert!(m.warnings.is_empty() && mm.warnings.is_empty());
        assert!(unknown.warnings[0].contains("unknown"), "{:?}", unknown.warnings);
        // 0.16 length units across: in µm it is below 1 µm, and 2000 times that in m is 314 m
        let um = setup(vec![t.clone()], &SetupOptions { units: Some(LengthUnit::Um), ..base.clone() }).unwrap();
        assert!(um.warnings.iter().any(|w| w.contains("outside 1 µm – 1 m")), "{:?}", um.warnings);
        let big = setup(vec![t.scaled(2000.0)], &SetupOptions { units: Some(LengthUnit::M), ..base }).unwrap();
        assert!(big.warnings.iter().any(|w| w.contains("outside 1 µm – 1 m")), "{:?}", big.warnings);
    }

    #[test]
    fn the_default_container_holds_a_multi_layer_bed() {
        let t = Template::new("t", &three()).unwrap();
        let pitch = 1.05 * 2.0 * t.bound;
        for (n, phi) in [(40usize, None), (200, None), (200, Some(0.3))] {
            let s =
                setup(vec![t.clone()], &SetupOptions { n: Some(n), solid_fraction: phi, units: Some(LengthUnit::M), ..Default::default() })
                    .unwrap();
            let [x, y, z] = s.box_size;
            let per = (x / pitch).round();
            assert!(per >= 2.0 && (x / pitch - per).abs() < 1e-9 && x == y, "base {x} for pitch {pitch}");
            let layers = (n as f64 / (per * per)).ceil();
            assert!(z >= 2.0 * layers * pitch - 1e-12, "{n}: height {z} for {layers} layers");
            let v = n as f64 * t.volume;
            let bed = v / (phi.unwrap_or(DEFAULT_SOLID_FRACTION) * x * y);
            assert!(z >= bed + 2.0 * pitch - 1e-12);
            // the base is as wide as the bed at that solid fraction is high, to a pitch
            assert!(
                x >= (v / phi.unwrap_or(DEFAULT_SOLID_FRACTION)).cbrt() - 1e-12
                    && x < (v / phi.unwrap_or(DEFAULT_SOLID_FRACTION)).cbrt() + pitch
                    || per == 2.0
            );
            for g in &s.grains {
                for k in 0..3 {
                    assert!(g.position[k] - t.bound > 0.0 && g.position[k] + t.bound < s.box_size[k]);
                }
            }
            assert!(s.check_every >= 10 && s.chunks() * s.check_every >= s.max_steps);
        }
        let both = SetupOptions { box_size: Some([1.0; 3]), solid_fraction: Some(0.5), ..Default::default() };
        assert!(setup(vec![t], &both).unwrap_err().to_string().contains("not both"));
    }

    #[test]
    fn a_gradation_scales_the_templates_in_the_data_unit() {
        use crate::psd::{Basis, Gradation};
        let t = Template::new("t", &three()).unwrap();
        // sizes in mm, as the clumps
        let g = Gradation::lognormal(0.5, 0.3, Basis::Number).unwrap();
        let o =
            SetupOptions { n: Some(32), gradation: Some(g.clone()), size_classes: 4, units: Some(LengthUnit::Mm), ..Default::default() };
        let s = setup(vec![t.clone(), t.scaled(2.0)], &o).unwrap();
        assert_eq!((s.templates.len(), s.classes.len()), (8, 4));
        let mm = grading::size_classes(&g, 4).unwrap();
        for (c, k) in s.classes.iter().enumerate() {
            assert!((k.d / (mm[c].d * 1e-3) - 1.0).abs() < 1e-12 && (k.lo / (mm[c].lo * 1e-3) - 1.0).abs() < 1e-12);
            for j in 0..2 {
                let d = grading::equivalent_diameter(&s.templates[2 * c + j]);
                assert!((d / k.d - 1.0).abs() < 1e-12, "class {c} template {j}: {d} m vs {} m", k.d);
            }
        }
        assert_eq!(s.counts(), vec![4; 8]);
        assert!(s.fractions.iter().all(|f| (f - 0.125).abs() < 1e-15));
        let placed = SetupOptions {
            n: None,
            box_size: Some([4.0; 3]),
            placements: Some(vec![Placed { template: 0, position: [2.0; 3], quaternion: [1.0, 0.0, 0.0, 0.0] }]),
            ..o.clone()
        };
        assert!(setup(vec![t.clone()], &placed).unwrap_err().to_string().contains("gradation"));
        assert!(setup(vec![t], &SetupOptions { size_classes: 0, ..o }).unwrap_err().to_string().contains("--psd-classes"));
    }

    #[test]
    fn damping_ratio_gives_the_restitution() {
        for e in [0.1, 0.5, 0.9, 1.0] {
            let c = Contact { restitution: e, ..Default::default() };
            let b = c.damping_ratio();
            // restitution of a linear spring-dashpot with damping ratio β (closed form)
            let back = (-std::f64::consts::PI * b / (1.0 - b * b).sqrt()).exp();
            assert!((back - e).abs() < 1e-14, "e {e}: β {b} gives {back}");
        }
        assert!(Contact { restitution: 0.0, ..Default::default() }.check().is_err());
        assert!(Contact { poisson: 0.5, ..Default::default() }.check().is_err());
    }

    #[test]
    fn lammps_script_has_per_molecule_fractions_ghost_cutoff_and_body_gravity() {
        let ta = Template::new("a", &three()).unwrap();
        let tb = Template::new("b", &bumpy()).unwrap();
        let o = SetupOptions { n: Some(12), fractions: Some(vec![0.25, 0.75]), units: Some(LengthUnit::M), ..Default::default() };
        let s = setup(vec![ta, tb.clone()], &o).unwrap();
        let mut out = Vec::new();
        lammps::write_script(&mut out, &s).unwrap();
        let text = String::from_utf8(out).unwrap();
        let dep: Vec<&str> = text.lines().filter(|l| l.contains(" deposit ")).collect();
        assert_eq!(dep.len(), 12, "one deposit per grain");
        for l in &dep {
            let w: Vec<&str> = l.split_whitespace().collect();
            let i = w.iter().position(|x| *x == "molfrac").unwrap();
            let f: Vec<f64> = w[i + 1..i + 3].iter().map(|x| x.parse().unwrap()).collect();
            assert_eq!(f, vec![0.25, 0.75], "{l}");
        }
        let cut: f64 = text.lines().find(|l| l.starts_with("comm_modify")).unwrap().split_whitespace().last().unwrap().parse().unwrap();
        assert!(cut > 2.0 * tb.bound, "ghost cutoff {cut} vs extent {}", 2.0 * tb.bound);
        assert!(text.contains("group shg_none empty\nfix grav shg_none gravity"));
        assert!(text.contains("rigid/small molecule mol grains reinit no gravity grav"));
        assert!(text.contains("pair_style gran/hooke/history") && !text.contains("rolling"));
        // a rolling resistance: the same Hookean contact in pair granular, plus rolling sds
        let roll = Setup { contact: Contact { rolling_friction: 0.1, ..s.contact }, ..s.clone() };
        let mut out = Vec::new();
        lammps::write_script(&mut out, &roll).unwrap();
        let text = String::from_utf8(out).unwrap();
        let coeff = text.lines().find(|l| l.starts_with("pair_coeff * * hooke")).unwrap();
        let w: Vec<&str> = coeff.split_whitespace().collect();
        let num = |i: usize| -> f64 { w[i].parse().unwrap() };
        let kn = s.contact.young * s.mean_sphere_radius();
        assert!((num(4) / kn - 1.0).abs() < 1e-6 && (num(8) / (2.0 / 7.0 * kn) - 1.0).abs() < 1e-6, "{coeff}");
        assert_eq!((w[9], w[10], w[12], w[13], w[17]), ("0.5", "0.5", "mass_velocity", "rolling", "0.1"), "{coeff}");
        let model = &coeff["pair_coeff * * ".len()..];
        assert_eq!(text.lines().filter(|l| l.contains(&format!("wall/gran granular {model} "))).count(), 3, "{text}");
        let mut out = Vec::new();
        yade::write_script(&mut out, &roll).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("ROLLING = 1e-1\n") && text.contains("includeMoment=ROLLING > 0"), "{text}");
    }

    #[test]
    fn assembly_is_reproducible_and_fits() {
        let t = Template::new("t", &three()).unwrap();
        let o = SetupOptions { n: Some(20), seed: 7, ..Default::default() };
        let a = setup(vec![t.clone(), t.clone()], &o).unwrap();
        let b = setup(vec![t.clone(), t.clone()], &o).unwrap();
        assert_eq!(a.grains, b.grains);
        for g in &a.grains {
            let qn: f64 = g.quaternion.iter().map(|v| v * v).sum();
            assert!((qn - 1.0).abs() < 1e-12);
            for k in 0..3 {
                assert!(g.position[k] - t.bound > 0.0 && g.position[k] + t.bound < a.box_size[k]);
            }
        }
        let small = SetupOptions { box_size: Some([1.0, 1.0, 1.0]), ..o.clone() };
        assert!(setup(vec![t.clone()], &small).unwrap_err().to_string().contains("holds only"));
        assert!(matches!(setup(vec![t], &SetupOptions { n: Some(0), ..o }), Err(Error::Empty(_))));
    }

    #[test]
    fn given_placements_are_kept_and_checked() {
        let t = Template::new("t", &three()).unwrap();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let g = vec![
            Placed { template: 1, position: [2.0, 2.0, 1.0], quaternion: [1.0, 0.0, 0.0, 0.0] },
            Placed { template: 0, position: [2.0, 2.0, 3.0], quaternion: [h, 0.0, 0.0, h] },
        ];
        let o = SetupOptions { box_size: Some([4.0, 4.0, 6.0]), placements: Some(g.clone()), ..Default::default() };
        let s = setup(vec![t.clone(), t.clone()], &o).unwrap();
        assert_eq!(s.grains.len(), 2);
        assert_eq!(s.counts(), vec![1, 1]);
        for (a, b) in s.grains.iter().zip(&g) {
            assert_eq!((a.template, a.position), (b.template, b.position));
            assert!(a.quaternion.iter().zip(&b.quaternion).all(|(x, y)| (x - y).abs() < 1e-15));
        }
        assert_eq!(s.box_size, [4.0, 4.0, 6.0]);
        let mut far = g.clone();
        far[1].position[2] = 7.0;
        let e = setup(vec![t.clone(), t.clone()], &SetupOptions { placements: Some(far), ..o.clone() }).unwrap_err();
        assert!(e.to_string().contains("outside the box"), "{e}");
        let mut skew = g.clone();
        skew[0].quaternion = [1.0, 1.0, 0.0, 0.0];
        assert!(setup(vec![t.clone(), t.clone()], &SetupOptions { placements: Some(skew), ..o.clone() }).is_err());
        assert!(setup(vec![t.clone()], &o).unwrap_err().to_string().contains("template 1 of 1"));
        assert!(matches!(setup(vec![t.clone(), t.clone()], &SetupOptions { n: Some(3), ..o.clone() }), Err(Error::Mismatch(_))));
        assert!(setup(vec![t.clone(), t], &SetupOptions { box_size: None, ..o }).unwrap_err().to_string().contains("box size"));
    }

    #[test]
    fn template_axes_do_not_flip_under_tiny_perturbations() {
        let a = Template::new("a", &three()).unwrap();
        let mut s = three();
        s[0].c[1] += 1e-9;
        s[2].r *= 1.0 + 1e-9;
        let b = Template::new("b", &s).unwrap();
        for (x, y) in a.spheres.iter().zip(&b.spheres) {
            for k in 0..3 {
                assert!((x.c[k] - y.c[k]).abs() < 1e-6, "{:?} vs {:?}", x.c, y.c);
            }
        }
    }
}
