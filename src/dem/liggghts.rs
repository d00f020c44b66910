//! LIGGGHTS 3.8 input: one `x y z r` sphere file per template and `in.liggghts`.
//!
//! Each template is a `fix particletemplate/multisphere` with `mass`/`inertia_tensor`
//! (`xx xy xz yy yz zz`, diagonal here) and `use_density` when
//! [`Setup::explicit_mass`](super::Setup::explicit_mass) is set; otherwise LIGGGHTS computes
//! them by Monte Carlo with `ntry 1000000` (printed to its log file only). The grains go in
//! with `fix insert/pack` (random positions and orientations, overlap checked) from a
//! `particledistribution/discrete` whose weights are the mass fractions of the drawn counts
//! (LIGGGHTS weighs by mass). LIGGGHTS needs prime seeds > 10000: [`prime_seed`].

use super::{werr, Setup, Template};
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
        if (2..).take_while(|d| d * d <= n).all(|d| n % d != 0) {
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

/// `in.liggghts`: box with six walls, Hertz contacts, gravity −z, the templates, insertion
/// of the assembly, `steps` steps, a final dump `final.dump` (id type x y z radius).
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("in.liggghts");
    let [bx, by, bz] = s.box_size;
    let counts = s.counts();
    let used: Vec<usize> = (0..s.templates.len()).filter(|&k| counts[k] > 0).collect();
    let n: usize = s.grains.len();
    let bmax = used.iter().map(|&k| s.templates[k].bound).fold(0.0, f64::max);
    let mut o = String::new();
    o += &format!("# shgrain export-dem: {n} grains from {} clump templates, settling under gravity\n", used.len());
    o += "# run: liggghts -in in.liggghts\n";
    o += "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\nunits si\n";
    o += &format!("region domain block 0 {bx} 0 {by} 0 {bz} units box\ncreate_box 1 domain\n");
    o += &format!("neighbor {} bin\nneigh_modify delay 0\n", 0.5 * s.templates.iter().map(|t| t.r_min()).fold(f64::INFINITY, f64::min));
    o += &format!("fix m1 all property/global youngsModulus peratomtype {:e}\n", s.young);
    o += "fix m2 all property/global poissonsRatio peratomtype 0.3\n";
    o += "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5\n";
    o += "fix m4 all property/global coefficientFriction peratomtypepair 1 0.5\n";
    o += "pair_style gran model hertz tangential history\npair_coeff * *\n";
    o += &format!("timestep {:e}\n", s.dt);
    o += "fix gravi all gravity 9.81 vector 0.0 0.0 -1.0\n";
    for (id, plane, v) in [
        ("wz0", "zplane", 0.0),
        ("wz1", "zplane", bz),
        ("wx0", "xplane", 0.0),
        ("wx1", "xplane", bx),
        ("wy0", "yplane", 0.0),
        ("wy1", "yplane", by),
    ] {
        o += &format!("fix {id} all wall/gran model hertz tangential history primitive type 1 {plane} {v}\n");
    }
    let total_mass: f64 = used.iter().map(|&k| counts[k] as f64 * s.templates[k].volume).sum();
    for (j, &k) in used.iter().enumerate() {
        let t = &s.templates[k];
        o += &format!("# template {k}: {} ({} spheres, {} grains)\n", t.name, t.spheres.len(), counts[k]);
        o += &format!(
            "fix pts{k} all particletemplate/multisphere {} atom_type 1 density constant {} nspheres {} ntry 1000000 spheres file {} scale 1.0 type {}",
            prime_seed(s.seed, 2 * j as u64 + 3),
            s.density,
            t.spheres.len(),
            template_file(k, t),
            j + 1
        );
        if s.explicit_mass {
            let m = s.density * t.volume;
            let i = t.moments.map(|v| v * s.density);
            o += &format!(" mass {m:.12e} inertia_tensor {:.12e} 0 0 {:.12e} 0 {:.12e} use_density", i[0], i[1], i[2]);
        }
        o += "\n";
    }
    o += &format!("fix pdd all particledistribution/discrete {} {}", prime_seed(s.seed, 1), used.len());
    for &k in &used {
        o += &format!(" pts{k} {:.12}", counts[k] as f64 * s.templates[k].volume / total_mass);
    }
    o += "\n";
    let m = 1.02 * bmax;
    o += &format!("region ins block {m} {} {m} {} {m} {} units box\n", bx - m, by - m, bz - m);
    o += &format!(
        "fix ins all insert/pack seed {} distributiontemplate pdd insert_every once overlapcheck yes orientation random all_in yes region ins ntry_mc 100000 particles_in_region {n}\n",
        prime_seed(s.seed, 2)
    );
    o += "fix integr all multisphere\n";
    o += "thermo_style custom step atoms ke\nthermo 1000\nthermo_modify lost error\n";
    o += &format!("dump dfin all custom {} final.dump id type x y z radius\n", s.steps);
    o += &format!("run {}\n", s.steps);
    o += "print \"SHGRAIN-RUN-COMPLETE\"\n";
    w.write_all(o.as_bytes()).map_err(&e)
}
