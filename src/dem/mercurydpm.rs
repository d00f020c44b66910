//! MercuryDPM clump data, **not verified by a run** (no Debian package): for every template a
//! `<name>.clump` text file — the sphere count, one `x y z r` line per sphere, then the mass,
//! the centre of mass and the full inertia tensor (row-major) at the given density, in the
//! principal frame — and `mercury_assembly.txt` with one `template x y z qw qx qy qz` line
//! per grain, for a driver built on MercuryDPM's `ClumpParticle`.

use super::{werr, Setup, Template};
use crate::error::Result;
use std::io::Write;

/// A `.clump` file of template `t` at `density`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_template(w: &mut dyn Write, t: &Template, density: f64) -> Result<()> {
    let e = werr("MercuryDPM clump");
    let mut o = format!("{}\n", t.spheres.len());
    for q in &t.spheres {
        o += &format!("{:.12e} {:.12e} {:.12e} {:.12e}\n", q.c[0], q.c[1], q.c[2], q.r);
    }
    let i = t.moments.map(|v| v * density);
    o += &format!("{:.12e}\n0 0 0\n{:.12e} 0 0 0 {:.12e} 0 0 0 {:.12e}\n", density * t.volume, i[0], i[1], i[2]);
    w.write_all(o.as_bytes()).map_err(&e)
}

/// `mercury_assembly.txt`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_assembly(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("mercury_assembly.txt");
    let mut o = format!("# box {} {} {}; template x y z qw qx qy qz\n", s.box_size[0], s.box_size[1], s.box_size[2]);
    for g in &s.grains {
        let q = g.quaternion;
        o += &format!(
            "{} {:.12e} {:.12e} {:.12e} {:.15} {:.15} {:.15} {:.15}\n",
            g.template, g.position[0], g.position[1], g.position[2], q[0], q[1], q[2], q[3]
        );
    }
    w.write_all(o.as_bytes()).map_err(&e)
}
