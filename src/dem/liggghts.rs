//! LIGGGHTS 3.8 input: one `x y z r` sphere file per template and `in.liggghts`.
//!
//! Each template of the mix is a `fix particletemplate/multisphere` whose spheres have their
//! own atom type (template `j` of the mix: type `j + 1`, so the grains of each template can be
//! counted), with `mass`/`inertia_tensor` (`xx xy xz yy yz zz`, diagonal here) and
//! `use_density` when [`Setup::explicit_mass`](super::Setup::explicit_mass) is set; otherwise
//! LIGGGHTS computes them by Monte Carlo with `ntry 1000000` (printed to its log file only).
//! Every grain goes in at its lattice site of [`Setup::grains`] by its own `fix insert/pack`
//! (one particle in a small block around the site, random orientation, overlap checked) from
//! a `particledistribution/discrete/numberbased` with the intended number fractions, so all N
//! are inserted at the first step (one `insert/pack` into the whole box could not place them
//! all in the default container). Contacts: Hertz–Mindlin (`model hertz tangential history`) with Young's modulus,
//! Poisson's ratio, restitution and friction from [`super::Contact`], and the `cdt` rolling
//! model when the rolling resistance is positive. The run settles by [`super::settle`].
//! LIGGGHTS needs prime seeds > 10000: [`prime_seed`].

use super::settle::{self, Family};
use super::{werr, Setup, Template, GRAVITY};
use crate::error::Result;
use std::io::Write;

/// The sphere file of a template: one `x y z r` line per sphere.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_template(w: &mut dyn Write, t: &Template) -> Result<()> {
    let e = werr("LIGGGHTS template");
    for s in &t.spheres {
        writeln!(w, "{:.12e} {:.12e} {:.12e} {:.12e}", s.c[0], s.c[1], s.c[2], s.r).map_err(&e)?;
    }
    Ok(())
}

/// The smallest prime ≥ 10007 + `k`·1009 + `seed` mod 1e6 (distinct per `k`).
pub fn prime_seed(seed: u64, k: u64) -> u64 {
    let mut n = 10007 + k * 1009 + seed % 1_000_000;
    loop {
        if (2..).take_while(|d| d * d <= n).all(|d| !n.is_multiple_of(d)) {
            return n;
        }
        n += 1;
    }
}

/// File name of template `i`'s sphere file (relative to the script).
pub fn template_file(i: usize, t: &Template) -> String {
    format!("templates/{i:04}_{}.txt", sanitize(&t.name))
}

pub(crate) fn sanitize(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

/// `value` repeated `n` times, space-separated.
fn rep(value: f64, n: usize) -> String {
    vec![format!("{value:e}"); n].join(" ")
}

/// `in.liggghts`: box with six walls, Hertz contacts, gravity −z, the templates, insertion
/// of the assembly, the settling run, a final dump `final.dump` (id type x y z radius).
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("in.liggghts");
    let [bx, by, bz] = s.box_size;
    let used = s.used();
    let k = used.len();
    let n: usize = s.grains.len();
    let bmax = s.bound_max();
    let c = &s.contact;
    let rolling = c.rolling_friction > 0.0;
    let model = if rolling { "model hertz tangential history rolling_friction cdt" } else { "model hertz tangential history" };
    let mut o = String::new();
    o += &format!("# shgrain export-dem: {n} grains from {k} clump templates, settling under gravity (SI units)\n");
    o += "# run: liggghts -in in.liggghts\n";
    o += "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\nunits si\n";
    o += &format!("region domain block 0 {bx:e} 0 {by:e} 0 {bz:e} units box\ncreate_box {k} domain\n");
    o += &format!("neighbor {:e} bin\nneigh_modify delay 0\n", 0.5 * s.r_min());
    o += &format!("fix m1 all property/global youngsModulus peratomtype {}\n", rep(c.young, k));
    o += &format!("fix m2 all property/global poissonsRatio peratomtype {}\n", rep(c.poisson, k));
    o += &format!("fix m3 all property/global coefficientRestitution peratomtypepair {k} {}\n", rep(c.restitution, k * k));
    o += &format!("fix m4 all property/global coefficientFriction peratomtypepair {k} {}\n", rep(c.friction, k * k));
    if rolling {
        o += &format!("fix m5 all property/global coefficientRollingFriction peratomtypepair {k} {}\n", rep(c.rolling_friction, k * k));
    }
    o += &format!("pair_style gran {model}\npair_coeff * *\n");
    o += &format!("timestep {:e}\n", s.dt);
    o += &format!("fix gravi all gravity {GRAVITY} vector 0.0 0.0 -1.0\n");
    for (id, plane, v) in [
        ("wz0", "zplane", 0.0),
        ("wz1", "zplane", bz),
        ("wx0", "xplane", 0.0),
        ("wx1", "xplane", bx),
        ("wy0", "yplane", 0.0),
        ("wy1", "yplane", by),
    ] {
        o += &format!("fix {id} all wall/gran {model} primitive type 1 {plane} {v:e}\n");
    }
    for (j, &t_k) in used.iter().enumerate() {
        let t = &s.templates[t_k];
        o += &format!("# template {t_k}: {} ({} spheres, number fraction {:.6})\n", t.name, t.spheres.len(), s.fractions[t_k]);
        o += &format!(
            "fix pts{t_k} all particletemplate/multisphere {} atom_type {} density constant {} nspheres {} ntry 1000000 spheres file {} scale 1.0 type {}",
            prime_seed(s.seed, 2 * j as u64 + 3),
            j + 1,
            s.density,
            t.spheres.len(),
            template_file(t_k, t),
            j + 1
        );
        if s.explicit_mass {
            let m = s.density * t.volume;
            let i = t.moments.map(|v| v * s.density);
            o += &format!(" mass {m:.12e} inertia_tensor {:.12e} 0 0 {:.12e} 0 {:.12e} use_density", i[0], i[1], i[2]);
        }
        o += "\n";
    }
    o += &format!("fix pdd all particledistribution/discrete/numberbased {} {k}", prime_seed(s.seed, 1));
    for &t_k in &used {
        o += &format!(" pts{t_k} {:.12}", s.fractions[t_k]);
    }
    o += "\n";
    // one insertion per lattice site of the draw: every grain goes in at the first step, its
    // template drawn by LIGGGHTS from the intended fractions, its orientation random (the
    // regions are small: LIGGGHTS' default volume_limit 1e-8 m³ refuses them for mm grains)
    let a = 0.02 * bmax;
    for (i, g) in s.grains.iter().enumerate() {
        let p = g.position;
        o += &format!(
            "region shg_s{i} block {:e} {:e} {:e} {:e} {:e} {:e} units box volume_limit 1e-30\n",
            p[0] - a,
            p[0] + a,
            p[1] - a,
            p[1] + a,
            p[2] - a,
            p[2] + a
        );
        o += &format!(
            "fix shg_i{i} all insert/pack seed {} distributiontemplate pdd insert_every once overlapcheck yes orientation random all_in no region shg_s{i} particles_in_region 1 ntry_mc 1000\n",
            prime_seed(s.seed, 2 * k as u64 + 5 + i as u64)
        );
    }
    o += "fix integr all multisphere\n";
    let fam = Family {
        ke_computes: "compute shg_ket all ke/multisphere\ncompute shg_ker all erotate/multisphere\n",
        ke_names: &["shg_ket", "shg_ker"],
        stop: "shgrain_stop_on_error",
    };
    let spheres: Vec<usize> = used.iter().map(|&t| s.templates[t].spheres.len()).collect();
    let volumes: Vec<f64> = used.iter().map(|&t| s.templates[t].volume).collect();
    o += &settle::prelude(&fam, &spheres, &volumes);
    let dumps = "dump dfin all custom 1 final.dump id type x y z radius\nrun 0 post no\nundump dfin\n";
    o += &settle::run_and_report(&fam, s, n, s.dt, s.check_every, dumps);
    w.write_all(o.as_bytes()).map_err(&e)
}
