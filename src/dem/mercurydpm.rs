//! MercuryDPM clump data in the layout of its MClump tool, **not verified by a run** (no
//! Debian package): for every template a folder `<name>/` holding `clump/clump.txt` (one
//! `x,y,z,r` line per sphere), `inertia/mass.txt` (the mass at unit density, i.e. the volume,
//! m³), `inertia/toi.txt` (the tensor of inertia at unit density, three comma-separated rows,
//! m⁵) and `inertia/pd.txt` (the principal directions, three comma-separated rows: the
//! identity, since the template is in its principal frame), all in SI units. MercuryDPM's
//! loaders multiply mass and tensor by the material density. Releases since 2023 read the same
//! files as `Clump/Clump.txt`, `Inertia/Mass.txt`, `Inertia/TOI.txt`, `Inertia/PD.txt`, so
//! both spellings are written. Beside them: `mercury_assembly.txt` (one `template x y z qw qx
//! qy qz` line per grain, after a `# box X Y Z` line and a `# density` line) and a small driver
//! `ShgrainSettle.cpp` for MercuryDPM's `ClumpParticle`, reading both.

use super::{werr, Setup, Template};
use crate::error::Result;
use std::io::Write;

/// The files of one template: `(relative path, contents)`, both spellings.
pub fn template_files(t: &Template) -> Vec<(String, String)> {
    let dir = super::liggghts::sanitize(&t.name);
    let mut clump = String::new();
    for q in &t.spheres {
        clump += &format!("{:.12e},{:.12e},{:.12e},{:.12e}\n", q.c[0], q.c[1], q.c[2], q.r);
    }
    let mass = format!("{:.12e}\n", t.volume);
    let i = t.moments;
    let toi = format!("{:.12e},0,0\n0,{:.12e},0\n0,0,{:.12e}\n", i[0], i[1], i[2]);
    let pd = "1,0,0\n0,1,0\n0,0,1\n".to_string();
    let mut out = Vec::new();
    for (c, cl, inr, m, to, p) in [
        ("clump", "clump.txt", "inertia", "mass.txt", "toi.txt", "pd.txt"),
        ("Clump", "Clump.txt", "Inertia", "Mass.txt", "TOI.txt", "PD.txt"),
    ] {
        out.push((format!("{dir}/{c}/{cl}"), clump.clone()));
        out.push((format!("{dir}/{inr}/{m}"), mass.clone()));
        out.push((format!("{dir}/{inr}/{to}"), toi.clone()));
        out.push((format!("{dir}/{inr}/{p}"), pd.clone()));
    }
    out
}

/// `mercury_assembly.txt`.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_assembly(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("mercury_assembly.txt");
    let mut o = format!(
        "# box {:e} {:e} {:e}\n# density {}\n# template x y z qw qx qy qz\n",
        s.box_size[0], s.box_size[1], s.box_size[2], s.density
    );
    o += "# templates:";
    for t in &s.templates {
        o += &format!(" {}", super::liggghts::sanitize(&t.name));
    }
    o += "\n";
    for g in &s.grains {
        let q = g.quaternion;
        o += &format!(
            "{} {:.12e} {:.12e} {:.12e} {:.15} {:.15} {:.15} {:.15}\n",
            g.template, g.position[0], g.position[1], g.position[2], q[0], q[1], q[2], q[3]
        );
    }
    w.write_all(o.as_bytes()).map_err(&e)
}

/// `ShgrainSettle.cpp`: a MercuryDPM driver (build it inside MercuryDPM's `Drivers/` tree)
/// that reads `mercury_assembly.txt` and the template folders, inserts every grain as a
/// `ClumpParticle` with our mass and inertia, and runs under gravity until the kinetic energy
/// falls below the settling fraction of its peak, printing the same `SHGRAIN-` lines as the
/// other scripts.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_driver(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("ShgrainSettle.cpp");
    let c = &s.contact;
    let mut o = String::from("// shgrain export-dem: MercuryDPM settling driver (not verified by a MercuryDPM build)\n");
    o += &format!(
        "static const double DENSITY = {}, YOUNG = {:e}, RESTITUTION = {}, FRICTION = {}, ROLLING = {}, DT = {:e}, KE_FRACTION = {:e};\n",
        s.density, c.young, c.restitution, c.friction, c.rolling_friction, s.dt, s.ke_fraction
    );
    o += &format!("static const long MAX_STEPS = {}, EVERY = {};\n", s.max_steps, s.check_every);
    o += &format!("static const double R_MIN = {:e}, MEAN_MASS = {:e};\n", s.r_min(), s.mean_grain_mass());
    o += r##"#include "Mercury3D.h"
#include "Particles/ClumpParticle.h"
#include "Species/LinearViscoelasticFrictionSpecies.h"
#include "Walls/InfiniteWall.h"
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

struct Tpl { std::vector<Vec3D> c; std::vector<double> r; double volume = 0; double toi[9] = {0}; };

static std::vector<double> readCsv(const std::string& path) {
    std::ifstream f(path); std::vector<double> v; std::string line;
    while (std::getline(f, line)) { std::stringstream ss(line); std::string x; while (std::getline(ss, x, ',')) v.push_back(std::stod(x)); }
    return v;
}

class ShgrainSettle : public Mercury3D {
public:
    std::vector<Tpl> tpl; std::vector<std::string> names;
    struct G { int k; Vec3D p; double q[4]; }; std::vector<G> grains; Vec3D box; double peak = 0;
    void load() {
        std::ifstream a("mercury_assembly.txt"); std::string line;
        while (std::getline(a, line)) {
            std::stringstream ss(line);
            if (line.rfind("# box", 0) == 0) { std::string h, b; ss >> h >> b >> box.X >> box.Y >> box.Z; }
            else if (line.rfind("# templates:", 0) == 0) { std::string h, t, n; ss >> h >> t; while (ss >> n) names.push_back(n); }
            else if (!line.empty() && line[0] != '#') { G g; ss >> g.k >> g.p.X >> g.p.Y >> g.p.Z >> g.q[0] >> g.q[1] >> g.q[2] >> g.q[3]; grains.push_back(g); }
        }
        for (auto& n : names) {
            Tpl t; auto c = readCsv(n + "/clump/clump.txt");
            for (size_t i = 0; i + 3 < c.size(); i += 4) { t.c.push_back(Vec3D(c[i], c[i + 1], c[i + 2])); t.r.push_back(c[i + 3]); }
            t.volume = readCsv(n + "/inertia/mass.txt").at(0);
            auto toi = readCsv(n + "/inertia/toi.txt"); for (int i = 0; i < 9; i++) t.toi[i] = toi.at(i);
            tpl.push_back(t);
        }
    }
    void setupInitialConditions() override {
        load();
        setMin(Vec3D(0, 0, 0)); setMax(box); setGravity(Vec3D(0, 0, -9.81)); setTimeStep(DT);
        auto sp = speciesHandler.copyAndAddObject(LinearViscoelasticFrictionSpecies());
        sp->setDensity(DENSITY);
        sp->setCollisionTimeAndRestitutionCoefficient(50 * DT, RESTITUTION, MEAN_MASS);
        sp->setSlidingFrictionCoefficient(FRICTION); sp->setSlidingStiffness(sp->getStiffness() * 2.0 / 7.0);
        if (ROLLING > 0) { sp->setRollingFrictionCoefficient(ROLLING); sp->setRollingStiffness(sp->getStiffness() * 2.0 / 5.0); }
        InfiniteWall w; w.setSpecies(sp);
        for (int a = 0; a < 3; a++) {
            Vec3D n(0, 0, 0); n.setComponent(a, -1); w.set(n, Vec3D(0, 0, 0)); wallHandler.copyAndAddObject(w);
            n.setComponent(a, 1); Vec3D p(0, 0, 0); p.setComponent(a, box.getComponent(a)); w.set(n, p); wallHandler.copyAndAddObject(w);
        }
        for (auto& g : grains) {
            const Tpl& t = tpl[g.k];
            ClumpParticle p; p.setSpecies(sp); p.setClump();
            for (size_t i = 0; i < t.r.size(); i++) p.addPebble(t.c[i], t.r[i]);
            double w = g.q[0], x = g.q[1], y = g.q[2], z = g.q[3];
            // principal directions = the columns of the body->world rotation, as rows
            p.setPrincipalDirections(Matrix3D(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y),
                                              2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x),
                                              2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)));
            p.setInitInertia(MatrixSymmetric3D(t.toi[0] * DENSITY, 0, 0, t.toi[4] * DENSITY, 0, t.toi[8] * DENSITY));
            p.setClumpMass(t.volume * DENSITY);
            p.setPosition(g.p);
            particleHandler.copyAndAddObject(p);
        }
        setTimeMax(MAX_STEPS * DT);
        setSaveCount(EVERY);
    }
    void actionsAfterTimeStep() override {
        if (getNumberOfTimeSteps() % EVERY != 0) return;
        double ke = getKineticEnergy() + getRotationalEnergy();
        std::cout << "SHGRAIN-KE step=" << getNumberOfTimeSteps() << " ke=" << ke << std::endl;
        if (ke > peak) peak = ke;
        if (ke < KE_FRACTION * peak) {
            std::cout << "SHGRAIN-SETTLED settled=1 step=" << getNumberOfTimeSteps() << " time=" << getTime() << " ke=" << ke << " peak=" << peak << std::endl;
            setTimeMax(getTime());
        }
    }
};

int main() {
    ShgrainSettle s; s.setName("shgrain_settle"); s.solve();
    std::cout << "SHGRAIN-RUN-COMPLETE" << std::endl;
    return 0;
}
"##;
    w.write_all(o.as_bytes()).map_err(&e)
}
