//! YADE (2023.02a) input: a self-contained `yade_run.py`.
//!
//! Every grain is built at its place and orientation with `O.bodies.appendClumped(spheres,
//! discretization=40)` (YADE's own grid estimate of the union; its default, 0, sums the
//! member spheres and overestimates the mass, +26% on a three-sphere chain). YADE then turns
//! the clump's local frame onto its principal axes; when
//! [`Setup::explicit_mass`](super::Setup::explicit_mass) is set the script overwrites
//! `state.mass` with ours and `state.inertia` with our principal moments expressed in YADE's
//! local frame (`Rᵀ Q diag(I) Qᵀ R`, R from `state.ori`, Q our orientation; the largest
//! off-diagonal left over is printed). Contacts: Hertz–Mindlin
//! (`Ip2_FrictMat_FrictMat_MindlinPhys` with the restitution as `en` and `es`,
//! `Law2_ScGeom_MindlinPhys_Mindlin`), `FrictMat` with Young's modulus, Poisson's ratio and
//! the friction angle `atan μ`; no numerical damping. A rolling resistance μ_r turns on the
//! law's moments (`includeMoment`): bending stiffness `krot = kt·r̄²` with `kt = 2/7·E·r̄`
//! (r̄ [`Setup::mean_sphere_radius`](super::Setup::mean_sphere_radius); Iwashita and Oda's
//! rule, as the LAMMPS export), plastic limit `eta·R_mean·F_n` with `eta = μ_r` and R_mean
//! the mean radius of the two spheres (YADE's definition), no twisting stiffness. The time step is
//! [`Setup::dt`](super::Setup::dt). The run goes in chunks of
//! [`Setup::check_every`](super::Setup::check_every) steps until the clumps' kinetic energy
//! (translational + rotational, from their own mass and inertia) falls below
//! [`Setup::ke_fraction`](super::Setup::ke_fraction) of its peak, printing the same
//! `SHGRAIN-KE`, `SHGRAIN-SETTLED`, `SHGRAIN-BED`, `SHGRAIN-COUNT` and `SHGRAIN-ERROR` lines as
//! [`super::settle`]; a sphere outside the box ends the run with an error. Written:
//! `yade_computed.txt` (YADE's own mass and inertia per grain, before any override) and
//! `yade_result.txt` (per grain after the run: template, mass, inertia, position). The script
//! ends with `os._exit` because YADE keeps its localhost ports (TCP prompt, XML-RPC) open even
//! with `-n`.

use super::{quat_matrix, werr, Setup, GRAVITY};
use crate::error::Result;
use std::io::Write;

/// `yade_run.py`; run with `yade -n -x yade_run.py`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("yade_run.py");
    let mut o = constants_and_walls(s);
    o += &templates_table(s);
    o += &grains_table(s);
    o += &contact_constants(s);
    o += BUILD_CLUMPS;
    o += ENGINES;
    o += HELPERS;
    o += SETTLE_LOOP;
    w.write_all(o.as_bytes()).map_err(&e)
}

/// The script's header, run constants, material and the six walls of the box.
fn constants_and_walls(s: &Setup) -> String {
    let [bx, by, bz] = s.box_size;
    let c = &s.contact;
    let mut o = String::new();
    o += &format!(
        "# shgrain export-dem: {} grains from {} clump templates, settling under gravity (SI units)\n",
        s.grains.len(),
        s.used().len()
    );
    o += "# run: yade -n -x yade_run.py   (headless; exits by itself)\n";
    o += "import math, os, sys\nfrom yade import utils\n";
    o += &format!(
        "EXPLICIT = {}\nMAX_STEPS = {}\nEVERY = {}\nKE_FRACTION = {:e}\nDT = {:e}\nBOX = ({bx:e}, {by:e}, {bz:e})\n",
        if s.explicit_mass { "True" } else { "False" },
        s.chunks() * s.check_every,
        s.check_every,
        s.ke_fraction,
        s.dt
    );
    o += &format!(
        "O.materials.append(FrictMat(young={:e}, poisson={}, frictionAngle=math.atan({}), density={:e}))\n",
        c.young, c.poisson, c.friction, s.density
    );
    o += "for ax, lo, hi in ((0, 0.0, BOX[0]), (1, 0.0, BOX[1]), (2, 0.0, BOX[2])):\n";
    o += "    O.bodies.append(utils.wall(lo, axis=ax, sense=1))\n    O.bodies.append(utils.wall(hi, axis=ax, sense=-1))\n";
    o
}

/// `TEMPLATES`: name, mass, principal moments and spheres of each template, and its volume.
fn templates_table(s: &Setup) -> String {
    let mut o = String::new();
    o += "# templates: name, mass, principal moments (kg, kg m^2), spheres (x y z r) in the principal frame, volume (m^3)\nTEMPLATES = [\n";
    for t in &s.templates {
        let i = t.moments.map(|v| v * s.density);
        o += &format!("  ({:?}, {:.12e}, ({:.12e}, {:.12e}, {:.12e}), [", t.name, s.density * t.volume, i[0], i[1], i[2]);
        for q in &t.spheres {
            o += &format!("({:.12e}, {:.12e}, {:.12e}, {:.12e}), ", q.c[0], q.c[1], q.c[2], q.r);
        }
        o += &format!("], {:.12e}),\n", t.volume);
    }
    o += "]\n";
    o
}

/// `GRAINS`: template, position and body → world rotation of each grain.
fn grains_table(s: &Setup) -> String {
    let mut o = String::new();
    o += "# grains: template, position, rotation matrix body->world (rows)\nGRAINS = [\n";
    for g in &s.grains {
        let r = quat_matrix(g.quaternion);
        o += &format!(
            "  ({}, ({:.12e}, {:.12e}, {:.12e}), (({:.15}, {:.15}, {:.15}), ({:.15}, {:.15}, {:.15}), ({:.15}, {:.15}, {:.15}))),\n",
            g.template,
            g.position[0],
            g.position[1],
            g.position[2],
            r[0][0],
            r[0][1],
            r[0][2],
            r[1][0],
            r[1][1],
            r[1][2],
            r[2][0],
            r[2][1],
            r[2][2]
        );
    }
    o += "]\n";
    o
}

/// Restitution, gravity, the templates in use, and the rolling resistance: Mindlin's moment
/// law, stiffness `kt·r̄²` (`kt = 2/7·E·r̄`), plastic limit `eta·R_mean·F_n`.
fn contact_constants(s: &Setup) -> String {
    let c = &s.contact;
    let mut o = format!("REST = {}\nGRAVITY = {GRAVITY}\nUSED = {:?}\n", c.restitution, s.used());
    let r = s.mean_sphere_radius();
    let krot = if c.rolling_friction > 0.0 { 2.0 / 7.0 * c.young * r * r * r } else { 0.0 };
    o += &format!("ROLLING = {:e}\nKROT = {krot:e}\n", c.rolling_friction);
    o
}

/// Builds every grain as a clump (`discretization=40`), records YADE's own mass and inertia in
/// `yade_computed.txt`, and with `EXPLICIT` overwrites them with ours in YADE's local frame.
const BUILD_CLUMPS: &str = r#"clumps = []
comp = open('yade_computed.txt', 'w')
comp.write('# grain template mass Ix Iy Iz (YADE discretization=40, local principal frame)\n')
worst = 0.0
for gi, (k, pos, Q) in enumerate(GRAINS):
    name, mass, mom, sph, vol = TEMPLATES[k]
    balls = []
    for (x, y, z, r) in sph:
        w = [pos[a] + Q[a][0] * x + Q[a][1] * y + Q[a][2] * z for a in range(3)]
        balls.append(utils.sphere(w, r))
    cid, ids = O.bodies.appendClumped(balls, discretization=40)
    b = O.bodies[cid]
    comp.write('%d %d %.12e %.12e %.12e %.12e\n' % (gi, k, b.state.mass, b.state.inertia[0], b.state.inertia[1], b.state.inertia[2]))
    if EXPLICIT:
        R = b.state.ori.toRotationMatrix()
        # I_world = Q diag(mom) Q^T ; I_local = R^T I_world R
        Iw = [[sum(Q[a][c] * mom[c] * Q[d][c] for c in range(3)) for d in range(3)] for a in range(3)]
        Il = [[sum(R[c, a] * Iw[c][d] * R[d, bb] for c in range(3) for d in range(3)) for bb in range(3)] for a in range(3)]
        tr = Il[0][0] + Il[1][1] + Il[2][2]
        worst = max(worst, max(abs(Il[a][bb]) for a in range(3) for bb in range(3) if a != bb) / tr)
        b.state.mass = mass
        b.state.inertia = Vector3(Il[0][0], Il[1][1], Il[2][2])
    clumps.append((gi, k, cid, ids))
comp.close()
print('shgrain: largest off-diagonal inertia left in YADE local frames: %.3e of the trace' % worst)
"#;

/// Hertz–Mindlin contacts, no numerical damping, the time step.
const ENGINES: &str = r#"en = MatchMaker(algo='val', val=REST)
es = MatchMaker(algo='val', val=REST)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(en=en, es=es, krot=KROT, eta=ROLLING)],
                    [Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=ROLLING > 0)]),
    NewtonIntegrator(gravity=(0, 0, -GRAVITY), damping=0.0),
]
O.dt = DT

"#;

/// Kinetic energy of the clumps, the grains outside the box, `yade_result.txt`, and the error
/// exit.
const HELPERS: &str = r#"def kinetic():
    ke = 0.0
    for gi, k, cid, ids in clumps:
        st = O.bodies[cid].state
        w = st.ori.conjugate() * st.angVel
        ke += 0.5 * st.mass * st.vel.squaredNorm() + 0.5 * (st.inertia[0] * w[0] ** 2 + st.inertia[1] * w[1] ** 2 + st.inertia[2] * w[2] ** 2)
    return ke

def outside():
    out = []
    for gi, k, cid, ids in clumps:
        for i in ids:
            p, r = O.bodies[i].state.pos, O.bodies[i].shape.radius
            if any(p[a] < -r or p[a] > BOX[a] + r for a in range(3)):
                out.append(gi)
                break
    return out

def write_result():
    with open('yade_result.txt', 'w') as f:
        f.write('# grain template mass Ix Iy Iz x y z\n')
        for gi, k, cid, ids in clumps:
            st = O.bodies[cid].state
            f.write('%d %d %.12e %.12e %.12e %.12e %.12e %.12e %.12e\n' % (gi, k, st.mass, st.inertia[0], st.inertia[1], st.inertia[2], st.pos[0], st.pos[1], st.pos[2]))

def fail(msg):
    write_result()
    print('SHGRAIN-ERROR: ' + msg)
    sys.stdout.flush()
    os._exit(2)

"#;

/// Runs in chunks of `EVERY` steps until the kinetic energy falls below `KE_FRACTION` of its
/// peak; prints the `SHGRAIN-*` lines and exits.
const SETTLE_LOOP: &str = r#"peak, ke, settled = 0.0, 0.0, False
while O.iter < MAX_STEPS:
    O.run(EVERY, True)
    ke = kinetic()
    print('SHGRAIN-KE step=%d ke=%.9e' % (O.iter, ke))
    lost = outside()
    if lost:
        fail('%d of %d grains in the box (grain %d left it)' % (len(clumps) - len(lost), len(clumps), lost[0]))
    peak = max(peak, ke)
    if ke < KE_FRACTION * peak:
        settled = True
        break
write_result()
top = max(O.bodies[i].state.pos[2] + O.bodies[i].shape.radius for gi, k, cid, ids in clumps for i in ids)
vol = sum(TEMPLATES[k][4] for gi, k, cid, ids in clumps)
print('SHGRAIN-SETTLED settled=%d step=%d time=%.9e ke=%.9e peak=%.9e' % (int(settled), O.iter, O.time, ke, peak))
print('SHGRAIN-BED height=%.9e solid_fraction=%.9e grains=%d' % (top, vol / (BOX[0] * BOX[1] * top), len(clumps)))
for k in USED:
    print('SHGRAIN-COUNT template=%d grains=%d' % (k, sum(1 for c in clumps if c[1] == k)))
if not settled:
    fail('not settled within %d steps: kinetic energy %.6e J, peak %.6e J' % (MAX_STEPS, ke, peak))
print('SHGRAIN-RUN-COMPLETE')
sys.stdout.flush()
os._exit(0)
"#;
