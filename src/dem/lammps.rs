//! LAMMPS (29 Sep 2021) input: one molecule file per template and `in.lammps`.
//!
//! Molecule headers carry `mass`, `com` (0 0 0) and `inertia` in the principal frame
//! (zero off-diagonals, which sidesteps the header's undocumented `xx yy zz yz xz xy` order);
//! the per-atom masses sum to the header mass. `fix rigid/small … mol grains reinit no`
//! keeps the header values, and `fix deposit … mol grains molfrac … rigid` inserts the
//! grains one at a time in the upper half of the box with random orientations (only bodies
//! added by deposit take the header values; `create_atoms` bodies are summed from atoms).
//! Written at the end: `rigid_final.local` (`compute rigid/local`: id mol mass inertiax
//! inertiay inertiaz x y z) and `final_atoms.dump`.

use super::{werr, Setup, Template};
use crate::error::Result;
use std::io::Write;

/// File name of template `i`'s molecule file.
pub fn template_file(i: usize, t: &Template) -> String {
    format!("templates/{i:04}_{}.mol", super::liggghts::sanitize(&t.name))
}

/// A molecule file of template `t` at `density`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_template(w: &mut dyn Write, t: &Template, density: f64) -> Result<()> {
    let e = werr("LAMMPS molecule file");
    let m = density * t.volume;
    let i = t.moments.map(|v| v * density);
    let masses = t.sphere_masses(density);
    let mut o = format!("# shgrain clump {} ({} spheres), principal frame, SI units\n\n", t.name, t.spheres.len());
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
        o += &format!("{} 1\n", k + 1);
    }
    o += "\nDiameters\n\n";
    for (k, s) in t.spheres.iter().enumerate() {
        o += &format!("{} {:.12e}\n", k + 1, 2.0 * s.r);
    }
    o += "\nMasses\n\n";
    for (k, mk) in masses.iter().enumerate() {
        o += &format!("{} {mk:.12e}\n", k + 1);
    }
    w.write_all(o.as_bytes()).map_err(&e)
}

/// `in.lammps`: box with six granular walls, Hookean contacts, gravity −z, deposit of the
/// assembly during the first half of the run, settling in the second.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("in.lammps");
    let [bx, by, bz] = s.box_size;
    let counts = s.counts();
    let used: Vec<usize> = (0..s.templates.len()).filter(|&k| counts[k] > 0).collect();
    let n = s.grains.len();
    let bmax = used.iter().map(|&k| s.templates[k].bound).fold(0.0, f64::max);
    let rmax = used.iter().flat_map(|&k| s.templates[k].spheres.iter().map(|q| q.r)).fold(0.0, f64::max);
    let rmin = used.iter().map(|&k| s.templates[k].r_min()).fold(f64::INFINITY, f64::min);
    // linear contact: kn from E·r_mean, time step from the lightest sphere's oscillation
    let rmean = 0.5 * (rmin + rmax);
    let kn = s.young * rmean;
    let mmin = used.iter().flat_map(|&k| s.templates[k].sphere_masses(s.density)).fold(f64::INFINITY, f64::min);
    let mmed = used.iter().map(|&k| s.density * s.templates[k].volume).fold(0.0, f64::max);
    let dt = std::f64::consts::PI * (mmin / kn).sqrt() / 30.0;
    let gamma = 0.5 * (kn / mmed).sqrt();
    let every = (s.steps / (2 * n)).max(1);
    let mut o = String::new();
    o += &format!("# shgrain export-dem: {n} grains from {} clump templates, settling under gravity\n", used.len());
    o += "# run: lmp -in in.lammps\n";
    o += "units si\natom_style hybrid sphere bond\natom_modify map array\nboundary f f f\nnewton off\ncomm_modify vel yes\n";
    o += &format!("region domain block 0 {bx} 0 {by} 0 {bz} units box\ncreate_box 1 domain\n");
    o += "molecule grains";
    for &k in &used {
        o += &format!(" {}", template_file(k, &s.templates[k]));
    }
    o += "\n";
    o += &format!("neighbor {} bin\nneigh_modify exclude molecule/intra all\n", 0.5 * rmin);
    let pair = format!("{kn:.6e} NULL {gamma:.6e} NULL 0.5 1");
    o += &format!("pair_style gran/hooke/history {pair}\npair_coeff * *\n");
    o += "fix rig all rigid/small molecule mol grains reinit no\n";
    let m = 1.02 * bmax;
    o += &format!("region ins block {m} {} {m} {} {} {} units box\n", bx - m, by - m, (0.5 * bz).max(m), bz - m);
    let mut cum = 0.0;
    let mut fr = String::new();
    for (j, &k) in used.iter().enumerate() {
        cum += counts[k] as f64 / n as f64;
        let v = if j + 1 == used.len() { 1.0 } else { cum };
        fr += &format!(" {v:.12}");
    }
    o += &format!(
        "fix dep all deposit {n} 0 {every} {} region ins mol grains molfrac{fr} rigid rig near {} attempt 1000 units box\n",
        s.seed % 900_000_000 + 12345,
        2.0 * rmax
    );
    o += "fix grav all gravity 9.81 vector 0 0 -1\n";
    for (id, plane, lo, hi) in [("wz", "zplane", 0.0, bz), ("wx", "xplane", 0.0, bx), ("wy", "yplane", 0.0, by)] {
        o += &format!("fix {id} all wall/gran hooke/history {pair} {plane} {lo} {hi}\n");
    }
    o += "compute rl all rigid/local rig id mol mass inertiax inertiay inertiaz x y z\n";
    o += "thermo_style custom step atoms\nthermo 1000\nthermo_modify lost error\n";
    o += &format!("timestep {dt:e}\nrun {}\n", s.steps);
    o += "dump dr all local 1 rigid_final.local c_rl[1] c_rl[2] c_rl[3] c_rl[4] c_rl[5] c_rl[6] c_rl[7] c_rl[8] c_rl[9]\n";
    o += "dump_modify dr format float %.12g\nrun 0\nundump dr\n";
    o += "write_dump all custom final_atoms.dump id mol x y z radius\n";
    o += "print \"SHGRAIN-RUN-COMPLETE\"\n";
    w.write_all(o.as_bytes()).map_err(&e)
}
