//! DEM input files for clumps of spheres: templates, and a ready-to-run script that drops an
//! assembly of grains into a box under gravity.
//!
//! The computations (principal axes of each template, the assembly, time steps) are pure;
//! the writers in the submodules only format them into an `impl Write`. Formats:
//! [`liggghts`] (`in.liggghts` + sphere files, verified by running LIGGGHTS 3.8.0),
//! [`lammps`] (`in.lammps` + molecule files, LAMMPS 29 Sep 2021), [`yade`] (`yade_run.py`,
//! YADE 2023.02a), and the unverified [`pfc`] and [`mercurydpm`] writers.
//!
//! Conventions: SI units are assumed in the scripts (lengths in metres, `density` in kg/m³,
//! gravity 9.81 m/s² along −z). The box is `[0, X] × [0, Y] × [0, Z]` with walls on all six
//! faces. Every template is written in its own principal frame (centre of mass at the origin,
//! inertia diagonal, moments `I1 ≥ I2 ≥ I3` about x, y, z), so no format meets an
//! off-diagonal inertia term.

pub mod lammps;
pub mod liggghts;
pub mod mercurydpm;
pub mod pfc;
pub mod yade;

use crate::clump::union::{union_properties, UnionOptions};
use crate::clump::Sphere;
use crate::error::{Error, Result};
use crate::mesh::mass::norm;
use nalgebra::{Matrix3, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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
        Ok((t, u.centroid, r))
    }

    /// Smallest sphere radius.
    pub fn r_min(&self) -> f64 {
        self.spheres.iter().map(|s| s.r).fold(f64::INFINITY, f64::min)
    }

    /// Per-sphere masses that sum to the template mass `ρ V` (shares ∝ r³); for formats that
    /// need atom masses (LAMMPS).
    pub fn sphere_masses(&self, density: f64) -> Vec<f64> {
        let s3: f64 = self.spheres.iter().map(|s| s.r.powi(3)).sum();
        self.spheres.iter().map(|s| density * self.volume * s.r.powi(3) / s3).collect()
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

/// The parameters and grains of a settling run.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// Templates (principal frames).
    pub templates: Vec<Template>,
    /// Density (kg/m³).
    pub density: f64,
    /// Box size `[X, Y, Z]` (m).
    pub box_size: [f64; 3],
    /// The grains: templates drawn uniformly from the population (so the population's
    /// sizes), random orientations, positions on a loose lattice in the box.
    pub grains: Vec<Placed>,
    /// Seed of the draw (also passed to the DEM codes' own random insertion).
    pub seed: u64,
    /// Number of time steps to run.
    pub steps: usize,
    /// Young's modulus of the contact law (Pa).
    pub young: f64,
    /// Time step (s): 0.15 × the Rayleigh time of the smallest sphere.
    pub dt: f64,
    /// Give mass and inertia explicitly (true, the default) or let the DEM code compute them
    /// (for verification).
    pub explicit_mass: bool,
}

/// How many grains of each template the assembly holds.
impl Setup {
    /// Counts per template.
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.templates.len()];
        for g in &self.grains {
            c[g.template] += 1;
        }
        c
    }
}

/// Options of [`setup`].
#[derive(Debug, Clone, PartialEq)]
pub struct SetupOptions {
    /// Density (kg/m³), default 2650.
    pub density: f64,
    /// Number of grains (default: one per template).
    pub n: Option<usize>,
    /// Box size (default: a box that holds the lattice of grains).
    pub box_size: Option<[f64; 3]>,
    /// Seed (default 0).
    pub seed: u64,
    /// Time steps (default 20000).
    pub steps: usize,
    /// Young's modulus (default 5e7 Pa).
    pub young: f64,
    /// Explicit mass and inertia (default true).
    pub explicit_mass: bool,
    /// The grains as already placed (an assembly built elsewhere, e.g. in Blender) instead of
    /// the lattice draw; `n` must then be `None` or their number, and `box_size` is needed.
    /// Codes that insert grains themselves (LIGGGHTS, LAMMPS) take only the number of grains
    /// of each template from them.
    pub placements: Option<Vec<Placed>>,
}

impl Default for SetupOptions {
    fn default() -> Self {
        SetupOptions { density: 2650.0, n: None, box_size: None, seed: 0, steps: 20000, young: 5e7, explicit_mass: true, placements: None }
    }
}

/// Draws the assembly: `n` grains, template `k` of grain `i` uniform from a ChaCha8 stream
/// seeded by `(seed, i)`, uniform random orientation (Shoemake's quaternion), centres on a
/// cubic lattice of pitch `1.05 ×` the largest bounding diameter, filled from the bottom.
///
/// # Errors
/// [`Error::Empty`] for no templates or `n = 0`; [`Error::Param`] for a bad density or box,
/// or a box too small for the lattice (says how many fit).
pub fn setup(templates: Vec<Template>, o: &SetupOptions) -> Result<Setup> {
    if templates.is_empty() {
        return Err(Error::Empty("no clump templates".into()));
    }
    let n = o.n.unwrap_or(o.placements.as_ref().map_or(templates.len(), |p| p.len()));
    if n == 0 {
        return Err(Error::Empty("--assembly N: N = 0 grains".into()));
    }
    crate::limits::check(&crate::limits::Request::Assembly { grains: n })?;
    if !(o.density.is_finite() && o.density > 0.0) {
        return Err(Error::Param(format!("--density {} must be positive", o.density)));
    }
    if let Some(p) = &o.placements {
        let grains = check_placements(&templates, p, n, o.box_size)?;
        return Ok(finish(templates, o, o.box_size.unwrap_or_default(), grains));
    }
    let pitch = 1.05 * 2.0 * templates.iter().map(|t| t.bound).fold(0.0, f64::max);
    let box_size = match o.box_size {
        Some(b) => {
            if !b.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(Error::Param(format!("--box {b:?} must be three positive lengths")));
            }
            b
        }
        None => {
            let side = (n as f64).sqrt().ceil().max(1.0);
            let layers = (n as f64 / (side * side)).ceil();
            [side * pitch, side * pitch, (layers * pitch * 2.0).max(pitch * 2.0)]
        }
    };
    let per = [0, 1, 2].map(|k| (box_size[k] / pitch).floor() as usize);
    let fit = per[0] * per[1] * per[2];
    if fit < n {
        return Err(Error::Param(format!(
            "box {box_size:?} holds only {fit} grains on the insertion lattice (pitch {pitch:.4} = 1.05 × the largest grain diameter); {n} asked"
        )));
    }
    let off = [0, 1, 2].map(|k| 0.5 * (box_size[k] - per[k] as f64 * pitch) + 0.5 * pitch);
    let mut grains = Vec::with_capacity(n);
    for i in 0..n {
        let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
        rng.set_stream(i as u64 + 1);
        let template = rng.gen_range(0..templates.len());
        let (u1, u2, u3): (f64, f64, f64) = (rng.gen(), rng.gen(), rng.gen());
        let tau = 2.0 * std::f64::consts::PI;
        let q = [
            (1.0 - u1).sqrt() * (tau * u2).sin(),
            (1.0 - u1).sqrt() * (tau * u2).cos(),
            u1.sqrt() * (tau * u3).sin(),
            u1.sqrt() * (tau * u3).cos(),
        ];
        let (ix, iy, iz) = (i % per[0], (i / per[0]) % per[1], i / (per[0] * per[1]));
        let position = [off[0] + ix as f64 * pitch, off[1] + iy as f64 * pitch, off[2] + iz as f64 * pitch];
        grains.push(Placed { template, position, quaternion: [q[3], q[0], q[1], q[2]] });
    }
    Ok(finish(templates, o, box_size, grains))
}

/// Checks given placements: as many as asked, known templates, finite positions inside the
/// box, unit quaternions (normalised here).
fn check_placements(templates: &[Template], p: &[Placed], n: usize, box_size: Option<[f64; 3]>) -> Result<Vec<Placed>> {
    let b = box_size.ok_or_else(|| Error::Param("placed grains need the box size".into()))?;
    if !b.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(Error::Param(format!("box {b:?} must be three positive lengths")));
    }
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

/// The time step and the rest of a [`Setup`] once the grains stand.
fn finish(templates: Vec<Template>, o: &SetupOptions, box_size: [f64; 3], grains: Vec<Placed>) -> Setup {
    let r_min = templates.iter().map(|t| t.r_min()).fold(f64::INFINITY, f64::min);
    let nu: f64 = 0.3;
    let g_mod = o.young / (2.0 * (1.0 + nu));
    let rayleigh = std::f64::consts::PI * r_min * (o.density / g_mod).sqrt() / (0.1631 * nu + 0.8766);
    Setup {
        templates,
        density: o.density,
        box_size,
        grains,
        seed: o.seed,
        steps: o.steps,
        young: o.young,
        dt: 0.15 * rayleigh,
        explicit_mass: o.explicit_mass,
    }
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
        let m: f64 = t.sphere_masses(2.0).iter().sum();
        assert!((m - 2.0 * t.volume).abs() < 1e-12);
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
