//! LAMMPS (7 Jan 2022, Debian's `lammps`) input: one molecule file per template and `in.lammps`.
//!
//! Molecule headers carry `mass`, `com` (0 0 0) and `inertia` in the principal frame (zero
//! off-diagonals, which sidesteps the header's `xx yy zz xy xz yz` order); the per-atom
//! masses ([`Template::atom_masses`]) sum to the header mass and have their mass centre at the
//! body's centre of mass (exactly wherever positive masses can reach it; the residual is in
//! the file's first line — gravity acts on the header's centre of mass anyway). Each template's atoms have their own type (template
//! `j` of the mix: type `j + 1`), so grains are counted per template. `fix rigid/small …
//! mol grains reinit no gravity grav` keeps the header values and applies gravity to each
//! body's centre of mass (the `fix gravity` itself acts on an empty group, so gravity is not
//! applied twice and LAMMPS has no reason to warn about overlapping particles). The ghost
//! cutoff (`comm_modify cutoff`) is the largest clump extent plus the neighbour skin. Every
//! grain is inserted at its lattice site of [`Setup::grains`] by its own `fix deposit` (seed
//! [`super::spread_seed`]: successive seeds of LAMMPS' Park–Miller generator drew the
//! templates in step; one
//! molecule, random orientation, template drawn by `molfrac` with the intended number
//! fractions, one probability per template), so all N go in at the first step; the run
//! settles by [`super::settle`]. Contacts: Hookean `gran/hooke/history` with `kn = E·r̄`
//! ([`Setup::mean_sphere_radius`]), damping `γn = 2β√(kn/m̄/2)` for the restitution's damping
//! ratio β ([`super::Contact::damping_ratio`]) at the mean grain mass m̄, friction μ; the time
//! step is `π√(m_s/kn)/30` for the smallest sphere's own mass `m_s = ρ·4/3·π·r_min³`. A
//! rolling resistance switches to `pair_style granular` with the same contact and `rolling
//! sds` (torque ≤ μ_r·R_eff·F_n).
//! Written at the end: `rigid_final.local` (`compute rigid/local`: id mol mass inertiax
//! inertiay inertiaz x y z) and `final_atoms.dump` (id mol type x y z radius).

use super::settle::{self, Family};
use super::{werr, Setup, Template, GRAVITY};
use crate::error::Result;
use std::io::Write;

/// File name of template `i`'s molecule file.
pub fn template_file(i: usize, t: &Template) -> String {
    format!("templates/{i:04}_{}.mol", super::liggghts::sanitize(&t.name))
}

/// A molecule file of template `t` at `density`, its atoms of type `atom_type`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_template(w: &mut dyn Write, t: &Template, density: f64, atom_type: usize) -> Result<()> {
    let e = werr("LAMMPS molecule file");
    let m = density * t.volume;
    let i = t.moments.map(|v| v * density);
    let (masses, off) = t.atom_masses(density);
    let mut o = format!(
        "# shgrain clump {} ({} spheres), principal frame, SI units; atom mass centre {off:.1e} x the bounding radius from the body's\n\n",
        t.name,
        t.spheres.len()
    );
    o += &format!(
        "{} atoms\n{m:.12e} mass\n0 0 0 com\n{:.12e} {:.12e} {:.12e} 0 0 0 inertia\n\nCoords\n\n",
        t.spheres.len(),
        i[0],
        i[1],
        i[2]
    );
    for (k, s) in t.spheres.iter().enumerate() {
        o += &format!("{} {:.12e} {:.12e} {:.12e}\n", k + 1, s.c[0], s.c[1], s.c[2]);
    }
    o += "\nTypes\n\n";
    for k in 0..t.spheres.len() {
        o += &format!("{} {atom_type}\n", k + 1);
    }
    o += "\nDiameters\n\n";
    for (k, s) in t.spheres.iter().enumerate() {
        o += &format!("{} {:.12e}\n", k + 1, 2.0 * s.r);
    }
    o += "\nMasses\n\n";
    for (k, mk) in masses.iter().enumerate() {
        o += &format!("{} {mk:.17e}\n", k + 1);
    }
    w.write_all(o.as_bytes()).map_err(&e)
}

/// The atom type of every template in `in.lammps` (`j + 1` for the `j`-th template of the mix;
/// 1 for templates outside it, whose files are written but not loaded).
pub fn atom_types(s: &Setup) -> Vec<usize> {
    let mut t = vec![1; s.templates.len()];
    for (j, &k) in s.used().iter().enumerate() {
        t[k] = j + 1;
    }
    t
}

/// The pair commands and the matching `fix wall/gran` model for normal stiffness `kn` and
/// damping `gamma` (1/s, times the effective mass): `gran/hooke/history kn NULL γn NULL μ 1`
/// (kt = 2/7 kn, γt = γn/2); with a rolling resistance μ_r the same contact in `pair_style
/// granular` (`hooke kn γn tangential linear_history kt 0.5 μ damping mass_velocity`) plus
/// `rolling sds k_roll γ_roll μ_r` with `k_roll = kt` (rolling stiffness kt·R², Iwashita and
/// Oda's rule) and `γ_roll = γn/2 · m̄/2` (the tangential damping at the mean effective mass).
fn contact_model(s: &Setup, kn: f64, gamma: f64) -> (String, String) {
    let mu = s.contact.friction;
    if s.contact.rolling_friction > 0.0 {
        let kt = 2.0 / 7.0 * kn;
        let g_roll = 0.5 * gamma * 0.5 * s.mean_grain_mass();
        let model = format!(
            "hooke {kn:.6e} {gamma:.6e} tangential linear_history {kt:.6e} 0.5 {mu} damping mass_velocity rolling sds {kt:.6e} {g_roll:.6e} {}",
            s.contact.rolling_friction
        );
        (format!("pair_style granular\npair_coeff * * {model}\n"), format!("granular {model}"))
    } else {
        let pair = format!("{kn:.6e} NULL {gamma:.6e} NULL {mu} 1");
        (format!("pair_style gran/hooke/history {pair}\npair_coeff * *\n"), format!("hooke/history {pair}"))
    }
}

/// `in.lammps`: box with six granular walls, Hookean contacts, gravity −z on the bodies'
/// centres of mass, one deposit per grain, the settling run.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("in.lammps");
    let [bx, by, bz] = s.box_size;
    let used = s.used();
    let k = used.len();
    let n = s.grains.len();
    let bmax = s.bound_max();
    let rmax = s.r_max();
    let rmin = s.r_min();
    let kn = s.contact.young * s.mean_sphere_radius();
    let m_small = s.density * 4.0 / 3.0 * std::f64::consts::PI * rmin.powi(3);
    let dt = std::f64::consts::PI * (m_small / kn).sqrt() / 30.0;
    let gamma = 2.0 * s.contact.damping_ratio() * (kn / (0.5 * s.mean_grain_mass())).sqrt();
    let skin = 0.5 * rmin;
    let every = super::check_interval(bz, dt);
    let mut o = String::new();
    o += &format!("# shgrain export-dem: {n} grains from {k} clump templates, settling under gravity (SI units)\n");
    o += "# run: lmp -in in.lammps\n";
    o += "units si\natom_style hybrid sphere bond\natom_modify map array\nboundary f f f\nnewton off\n";
    o += &format!("comm_modify vel yes cutoff {:e}\n", 2.0 * bmax + 2.0 * rmax + 2.0 * skin);
    o += &format!("region domain block 0 {bx:e} 0 {by:e} 0 {bz:e} units box\ncreate_box {k} domain\n");
    o += "molecule grains";
    for &t in &used {
        o += &format!(" {}", template_file(t, &s.templates[t]));
    }
    o += "\n";
    o += &format!("neighbor {skin:e} bin\nneigh_modify exclude molecule/intra all\n");
    let (pair, wall) = contact_model(s, kn, gamma);
    o += &pair;
    o += &format!("group shg_none empty\nfix grav shg_none gravity {GRAVITY} vector 0 0 -1\n");
    o += "fix rig all rigid/small molecule mol grains reinit no gravity grav\n";
    let mut fr = String::new();
    for &t in &used {
        fr += &format!(" {:.15}", s.fractions[t]);
    }
    let a = 0.02 * bmax;
    for (i, g) in s.grains.iter().enumerate() {
        let p = g.position;
        o += &format!(
            "region shg_s{i} block {:e} {:e} {:e} {:e} {:e} {:e} units box\n",
            p[0] - a,
            p[0] + a,
            p[1] - a,
            p[1] + a,
            p[2] - a,
            p[2] + a
        );
        o += &format!(
            "fix shg_d{i} all deposit 1 0 1 {} region shg_s{i} mol grains molfrac{fr} rigid rig attempt 100 units box\n",
            super::spread_seed(s.seed, i as u64)
        );
    }
    for (id, plane, lo, hi) in [("wz", "zplane", 0.0, bz), ("wx", "xplane", 0.0, bx), ("wy", "yplane", 0.0, by)] {
        o += &format!("fix {id} all wall/gran {wall} {plane} {lo:e} {hi:e}\n");
    }
    o += "compute rl all rigid/local rig id mol mass inertiax inertiay inertiaz x y z\n";
    let fam = Family {
        ke_computes: "compute shg_ket all ke/rigid rig\ncompute shg_ker all erotate/rigid rig\n",
        ke_names: &["shg_ket", "shg_ker"],
        stop: "quit 2",
    };
    o += &settle::prelude(&fam, s, &used);
    o += &format!("timestep {dt:e}\n");
    let dumps = "dump dr all local 1 rigid_final.local c_rl[1] c_rl[2] c_rl[3] c_rl[4] c_rl[5] c_rl[6] c_rl[7] c_rl[8] c_rl[9]\n\
                 dump_modify dr format float %.12g\nrun 0 post no\nundump dr\n\
                 write_dump all custom final_atoms.dump id mol type x y z radius\n";
    o += &settle::run_and_report(&fam, s, n, dt, every, dumps);
    w.write_all(o.as_bytes()).map_err(&e)
}
