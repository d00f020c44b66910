//! Itasca PFC 3D (6.x/7.x) input, **not verified by a run** (PFC is commercial): a
//! `pfc_run.p3dat` with one `clump template create` per template (pebbles `radius (x,y,z)`,
//! volume and principal inertia per unit density given explicitly), and `clump replicate`
//! of each grain at its place and orientation, gravity and six walls.

use super::{quat_axis_angle, werr, Setup};
use crate::error::Result;
use std::io::Write;

/// `pfc_run.p3dat`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("pfc_run.p3dat");
    let [bx, by, bz] = s.box_size;
    let mut o = String::from("; shgrain export-dem: PFC 3D clump templates and assembly (syntax not verified by a PFC run)\n");
    o += &format!("model new\nmodel domain extent 0 {bx} 0 {by} 0 {bz}\nmodel large-strain on\n");
    for (k, t) in s.templates.iter().enumerate() {
        o += &format!("clump template create name 't{k}' pebbles {}", t.spheres.len());
        for q in &t.spheres {
            o += &format!(" {:.9e} ({:.9e},{:.9e},{:.9e})", q.r, q.c[0], q.c[1], q.c[2]);
        }
        o += &format!(
            " volume {:.9e} inertia ({:.9e},{:.9e},{:.9e},0,0,0)  ; {}\n",
            t.volume, t.moments[0], t.moments[1], t.moments[2], t.name
        );
    }
    for (i, g) in s.grains.iter().enumerate() {
        let (ang, ax) = quat_axis_angle(g.quaternion);
        o += &format!(
            "clump replicate name 't{}' position ({:.9e},{:.9e},{:.9e}) axis ({:.9},{:.9},{:.9}) angle {:.9} id {}\n",
            g.template,
            g.position[0],
            g.position[1],
            g.position[2],
            ax[0],
            ax[1],
            ax[2],
            ang,
            i + 1
        );
    }
    o += &format!("clump attribute density {}\n", s.density);
    o += &format!("wall generate box 0 {bx} 0 {by} 0 {bz}\n");
    o += &format!("contact cmat default model linear property kn {:e} dp_nratio 0.2 fric 0.5\n", s.young * s.templates[0].r_min());
    o += "model gravity 0 0 -9.81\nmodel mechanical timestep auto\n";
    o += &format!("model cycle {}\nmodel save 'settled'\n", s.steps);
    w.write_all(o.as_bytes()).map_err(&e)
}
