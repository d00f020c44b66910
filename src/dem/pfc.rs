//! Itasca PFC 3D (6.x/7.x) input, **not verified by a run** (PFC is commercial): a
//! `pfc_run.p3dat` with one `clump template create` per template (pebbles `radius (x,y,z)`,
//! volume and principal inertia per unit density given explicitly), and `clump replicate`
//! of each grain at its place and orientation, gravity and six walls. Contacts: the linear
//! model with `kn = E·r̄` over the whole mix ([`Setup::mean_sphere_radius`]), the shear
//! stiffness `ks = kn·2(1−ν)/(2−ν)` (the Mindlin ratio: PFC's default `ks` is 0, which makes
//! friction do nothing), `fric μ`, `dp_nratio β` for the restitution
//! ([`super::Contact::damping_ratio`]); with a rolling resistance the `rrlinear` model and its
//! `rr_fric`. The run: `model solve ratio-average 1e-5` (PFC's own equilibrium criterion,
//! the mean unbalanced-force ratio) capped at the step cap.

use super::{quat_axis_angle, werr, Setup, GRAVITY};
use crate::error::Result;
use std::io::Write;

/// The linear contact stiffnesses `(kn, ks)` (N/m) of the PFC export.
pub fn stiffness(s: &Setup) -> (f64, f64) {
    let kn = s.contact.young * s.mean_sphere_radius();
    let nu = s.contact.poisson;
    (kn, kn * 2.0 * (1.0 - nu) / (2.0 - nu))
}

/// `pfc_run.p3dat`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("pfc_run.p3dat");
    let [bx, by, bz] = s.box_size;
    let mut o = String::from("; shgrain export-dem: PFC 3D clump templates and assembly, SI units (syntax not verified by a PFC run)\n");
    o += &format!("model new\nmodel domain extent 0 {bx:e} 0 {by:e} 0 {bz:e}\nmodel large-strain on\n");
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
    o += &format!("wall generate box 0 {bx:e} 0 {by:e} 0 {bz:e}\n");
    let (kn, ks) = stiffness(s);
    let c = &s.contact;
    if c.rolling_friction > 0.0 {
        o += &format!(
            "contact cmat default model rrlinear property kn {kn:e} ks {ks:e} dp_nratio {:.6} fric {} rr_fric {}\n",
            c.damping_ratio(),
            c.friction,
            c.rolling_friction
        );
    } else {
        o += &format!(
            "contact cmat default model linear property kn {kn:e} ks {ks:e} dp_nratio {:.6} fric {}\n",
            c.damping_ratio(),
            c.friction
        );
    }
    o += &format!("model gravity 0 0 -{GRAVITY}\nmodel mechanical timestep auto\n");
    o += &format!("model solve ratio-average 1e-5 cycles {}\nmodel save 'settled'\n", s.max_steps);
    w.write_all(o.as_bytes()).map_err(&e)
}
