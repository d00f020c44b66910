//! Clumps and DEM exports: analytic unions, manufactured grains, the shared stones, real
//! LIGGGHTS / YADE / LAMMPS runs, bad input.

use crate::common::{shared_data, shgrain_bin};
use shgrain::clump::union::{union_properties, UnionOptions};
use shgrain::clump::{clump_mesh, ClumpOptions, Method, Sphere, Target};
use shgrain::sh::analytic::Shape;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Gauss–Legendre nodes/weights on [a, b] (4 points: exact for the quartic integrands here).
fn gl4(a: f64, b: f64) -> Vec<(f64, f64)> {
    let (x, w) = shgrain::sh::grid::gauss_legendre(4);
    x.iter().zip(&w).map(|(x, w)| (0.5 * (a + b) + 0.5 * (b - a) * x, 0.5 * (b - a) * w)).collect()
}

/// Exact volume and inertia (about the centre, axis and transverse) of three equal balls of
/// radius r centred at −d, 0, d on the z axis (d < 2r... here 2d ≥ 2r, no triple overlap):
/// a solid of revolution with radius profile ρ(z) = max_k √(r² − (z − z_k)²); on each piece
/// ρ² is a quadratic in z, so V = ∫πρ², I_axis = ∫πρ⁴/2, I_trans = ∫(πρ⁴/4 + πρ²z²) are
/// integrated exactly by 4-point Gauss–Legendre per piece (breaks at z = ±d/2).
fn row_of_three_exact(r: f64, d: f64) -> (f64, f64, f64) {
    let pieces = [(-d - r, -d / 2.0, -d), (-d / 2.0, d / 2.0, 0.0), (d / 2.0, d + r, d)];
    let (mut v, mut ia, mut it) = (0.0, 0.0, 0.0);
    for (a, b, zc) in pieces {
        for (z, w) in gl4(a, b) {
            let rho2 = r * r - (z - zc) * (z - zc);
            v += w * std::f64::consts::PI * rho2;
            ia += w * std::f64::consts::PI * rho2 * rho2 / 2.0;
            it += w * std::f64::consts::PI * (rho2 * rho2 / 4.0 + rho2 * z * z);
        }
    }
    (v, ia, it)
}

#[test]
fn three_equal_spheres_in_a_row_match_the_exact_union() {
    for (r, d) in [(1.0, 1.2), (0.4, 0.5), (2.0, 3.9)] {
        let (v, ia, it) = row_of_three_exact(r, d);
        // the row along an oblique axis, off the origin
        let u = [2.0f64 / 3.0, -1.0 / 3.0, 2.0 / 3.0];
        let o = [0.3, 1.1, -0.7];
        let s: Vec<Sphere> = [-d, 0.0, d].iter().map(|t| Sphere { c: [o[0] + t * u[0], o[1] + t * u[1], o[2] + t * u[2]], r }).collect();
        let p = union_properties(&s, &UnionOptions::default()).unwrap();
        assert!((p.volume / v - 1.0).abs() < 1e-10, "r {r} d {d}: V {} vs exact {v}", p.volume);
        // inertia along u and across it
        let iu: f64 = (0..3).map(|a| (0..3).map(|b| u[a] * p.inertia[a][b] * u[b]).sum::<f64>()).sum();
        let tr = p.inertia[0][0] + p.inertia[1][1] + p.inertia[2][2];
        assert!((iu / ia - 1.0).abs() < 1e-10, "axial {iu} vs {ia}");
        assert!(((tr - iu) / 2.0 / it - 1.0).abs() < 1e-10, "transverse {} vs {it}", (tr - iu) / 2.0);
        for a in 0..3 {
            assert!((p.centroid[a] - o[a]).abs() < 1e-9 * r);
        }
        assert!(p.error_estimate <= 1e-9, "{}", p.error_estimate);
        // never the sum of the sphere volumes: the two lenses are missing
        let lens = std::f64::consts::PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
        let sum = 3.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        assert!((sum - p.volume - 2.0 * lens).abs() < 1e-4 * v, "lens volumes {} vs {}", sum - p.volume, 2.0 * lens);
    }
}

/// Manufactured grains: analytic shapes → SH coefficients → reconstructed closed meshes.
fn manufactured() -> Vec<(String, shgrain::Mesh, Shape)> {
    let shapes = [
        ("sphere", Shape::Sphere { r: 1.0 }),
        ("ellipsoid", Shape::Ellipsoid { a: 0.6, b: 0.9, c: 1.5 }),
        ("superquadric", Shape::Superquadric { a: 1.0, re: 1.3, rf: 1.2, e1: 0.6, e2: 0.8 }),
        ("smoothcube", Shape::SmoothCube { eps: 0.5 }),
    ];
    shapes
        .iter()
        .map(|(n, s)| {
            let c = s.coefficients(16, 4.0).unwrap();
            (n.to_string(), shgrain::reconstruct::reconstruct(&c, 16).unwrap(), *s)
        })
        .collect()
}

#[test]
fn manufactured_grains_meet_the_volume_target() {
    // the coverage method (with its adjusting step) is the error-target method; the strictly
    // inscribed edt method does not reach 2% on the superquadric within 1000 spheres at 48 voxels
    for method in [Method::Coverage] {
        for (name, m, _) in manufactured() {
            let o = ClumpOptions { method, target: Target::MaxVolumeError(0.02), ..Default::default() };
            let c = clump_mesh(&m, &o).unwrap_or_else(|e| panic!("{name} {method:?}: {e}"));
            let q = c.quality;
            assert!(q.volume_error.abs() <= 0.02, "{name} {method:?}: volume error {}", q.volume_error);
            assert!(q.volume_error_bound <= 1e-4, "{name}: union volume bound {}", q.volume_error_bound);
            // independent check of the reported volume: the union recomputed from the written spheres
            let u = union_properties(&c.spheres, &UnionOptions::default()).unwrap();
            assert!((u.volume / q.volume - 1.0).abs() < 1e-6);
            assert!(u.centroid.iter().all(|v| v.abs() < 1e-9), "centre of mass not at the origin: {:?}", u.centroid);
        }
    }
}

#[test]
fn quality_improves_monotonically_with_sphere_count() {
    for (name, m, _) in manufactured().into_iter().skip(1) {
        let mut last: Option<shgrain::clump::Quality> = None;
        for n in [2, 5, 10, 20, 40] {
            let c = clump_mesh(&m, &ClumpOptions { target: Target::Spheres(n), ..Default::default() }).unwrap();
            let q = c.quality;
            if let Some(p) = last {
                // the union only grows (the runs are prefixes of one greedy sequence); once the
                // adjusted radii overshoot, |volume error| may rise again, so the union volume
                // and the surface deviation are the monotone measures
                assert!(q.volume > p.volume, "{name} N={n}: union volume {} !> {}", q.volume, p.volume);
                assert!(q.surface_mean < p.surface_mean, "{name} N={n}: surface mean {} !< {}", q.surface_mean, p.surface_mean);
            }
            last = Some(q);
        }
    }
}

/// Runs the binary; returns (exit code, stderr).
fn shgrain(args: &[&str]) -> (i32, String) {
    let o = Command::new(shgrain_bin()).args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn stones_meet_the_volume_target() {
    let Some(dir) = shared_data("stones") else { return };
    let out = tempfile::tempdir().unwrap();
    let mut args: Vec<String> = vec!["clump".into()];
    args.extend((1..=5).map(|i| dir.join(format!("stone-{i}.stl")).display().to_string()));
    args.extend(["-o", out.path().to_str().unwrap(), "--max-volume-error", "0.02", "--voxels", "40"].map(String::from));
    let (code, err) = shgrain(&args.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let rows = read_quality(&out.path().join("quality.csv"));
    assert_eq!(rows.len(), 5);
    for (name, cols) in rows {
        let ve: f64 = cols[4].parse().unwrap();
        assert!(ve.abs() <= 0.02, "{name}: volume error {ve}");
    }
}

fn read_quality(p: &Path) -> Vec<(String, Vec<String>)> {
    let t = std::fs::read_to_string(p).unwrap();
    let mut lines = t.lines();
    assert_eq!(lines.next().unwrap(), "name,n_spheres,r_min,r_max,volume,volume_error,com_offset,inertia_error,surface_mean,surface_max");
    lines
        .map(|l| {
            let mut f = l.split(',').map(String::from);
            (f.next().unwrap(), f.collect())
        })
        .collect()
}

#[test]
fn a_single_sphere_gives_one_sphere_of_the_same_radius() {
    let d = tempfile::tempdir().unwrap();
    let c = Shape::Sphere { r: 0.01 }.coefficients(4, 4.0).unwrap();
    let p = d.path().join("ball.anm");
    shgrain::io::anm::write_anm(&p, &c).unwrap();
    let out = d.path().join("c");
    let (code, err) = shgrain(&["clump", p.to_str().unwrap(), "-o", out.to_str().unwrap(), "--spheres", "1"]);
    assert_eq!(code, 0, "{err}");
    let s = std::fs::read_to_string(out.join("ball.txt")).unwrap();
    let v: Vec<f64> = s.split_whitespace().map(|x| x.parse().unwrap()).collect();
    assert_eq!(v.len(), 4, "{s}");
    assert!(v[..3].iter().all(|x| x.abs() < 1e-12), "{s}");
    // the clump command reconstructs an icosphere of 8000 faces inscribed in the ball: the
    // sphere must be that polyhedron's inradius (exact distance from its centre to the faces)
    let m = shgrain::reconstruct::reconstruct(&c, 20).unwrap();
    let inr = shgrain::mesh::distance::SurfaceDistance::new(&m).distance([0.0; 3]);
    // (the centre is found by a compass search on the exact distance: 2e-4 relative)
    assert!((v[3] / inr - 1.0).abs() < 2e-4, "radius {} vs the mesh inradius {inr}", v[3]);
    assert!((inr / 0.01 - 1.0).abs() < 2e-3);
    assert!(out.join("ball.anm").exists(), "SH input: the .anm is kept beside the clump");
}

/// Writes a mesh as binary STL.
fn write_stl(p: &Path, m: &shgrain::Mesh) {
    let tris: Vec<stl_io::Triangle> = (0..m.triangles.len())
        .map(|f| {
            let c = m.corners(f);
            stl_io::Triangle {
                normal: stl_io::Normal::new([0.0; 3]),
                vertices: c.map(|v| stl_io::Vertex::new([v[0] as f32, v[1] as f32, v[2] as f32])),
            }
        })
        .collect();
    let mut f = std::fs::File::create(p).unwrap();
    stl_io::write_stl(&mut f, tris.iter()).unwrap();
}

#[test]
fn bad_input_gives_clear_errors_and_no_files() {
    let d = tempfile::tempdir().unwrap();
    let mut open = shgrain::mesh::sphere::geodesic_sphere(6);
    open.triangles.truncate(open.triangles.len() - 3);
    let open_p = d.path().join("open.stl");
    write_stl(&open_p, &open);
    let mut thin = shgrain::mesh::sphere::geodesic_sphere(8);
    thin.transform(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.05]], [0.0; 3]);
    let thin_p = d.path().join("thin.stl");
    write_stl(&thin_p, &thin);
    let ball_p = d.path().join("ball.stl");
    write_stl(&ball_p, &shgrain::mesh::sphere::geodesic_sphere(8));
    let out = d.path().join("out");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["clump", open_p.to_str().unwrap(), "-o", o, "--spheres", "5"], "outer shell is open"),
        (vec!["clump", thin_p.to_str().unwrap(), "-o", o, "--spheres", "5", "--min-radius", "0.2"], "thinner than --min-radius"),
        (vec!["clump", ball_p.to_str().unwrap(), "-o", o, "--max-volume-error", "1e-7", "--max-spheres", "5"], "impossible target"),
        (vec!["clump", ball_p.to_str().unwrap(), "-o", o, "--spheres", "0"], "N = 0"),
    ];
    for (args, msg) in cases {
        let (code, err) = shgrain(&args);
        assert_ne!(code, 0, "{args:?} succeeded");
        assert!(err.contains(msg), "{args:?}: expected {msg:?} in {err}");
        assert!(!out.exists() || std::fs::read_dir(&out).unwrap().count() == 0, "{args:?} left files in {}", out.display());
    }
}

// ------------------------------------------------------------------ real DEM runs

/// `program` on PATH, or None with a SKIPPED line.
pub(crate) fn program(names: &[&str]) -> Option<String> {
    for n in names {
        if Command::new("sh").args(["-c", &format!("command -v {n}")]).output().map(|o| o.status.success()).unwrap_or(false) {
            return Some(n.to_string());
        }
    }
    crate::common::skip(format_args!("none of {names:?} is installed (.ci/install-clump.sh installs it)"));
    None
}

/// Five manufactured grains of about 1 cm as .anm, clumped with 6 spheres, exported with an
/// assembly of 20 grains; returns (temp dir, export dir, our templates).
fn dem_case(format: &str, extra: &[&str]) -> (tempfile::TempDir, PathBuf, Vec<shgrain::dem::Template>) {
    let d = tempfile::tempdir().unwrap();
    let shapes = [
        Shape::Ellipsoid { a: 0.004, b: 0.006, c: 0.009 },
        Shape::Superquadric { a: 0.006, re: 1.3, rf: 1.2, e1: 0.6, e2: 0.8 },
        Shape::SmoothCube { eps: 0.6 },
        Shape::Ellipsoid { a: 0.005, b: 0.005, c: 0.008 },
        Shape::Superquadric { a: 0.007, re: 1.1, rf: 1.5, e1: 0.8, e2: 0.5 },
    ];
    let mut anm = Vec::new();
    for (i, s) in shapes.iter().enumerate() {
        let mut c = s.coefficients(12, 4.0).unwrap();
        if matches!(s, Shape::SmoothCube { .. }) {
            c.values.iter_mut().for_each(|v| *v *= 0.006);
        }
        let p = d.path().join(format!("grain{i}.anm"));
        shgrain::io::anm::write_anm(&p, &c).unwrap();
        anm.push(p.display().to_string());
    }
    let cl = d.path().join("clumps");
    let mut args: Vec<&str> = vec!["clump"];
    args.extend(anm.iter().map(|s| s.as_str()));
    args.extend(["-o", cl.to_str().unwrap(), "--spheres", "6", "--voxels", "32", "--units", "m"]);
    let (code, err) = shgrain(&args);
    assert_eq!(code, 0, "{err}");
    let ex = d.path().join(format!("dem-{format}"));
    let mut args =
        vec!["export-dem", "--format", format, cl.to_str().unwrap(), "-o", ex.to_str().unwrap(), "--assembly", "20", "--seed", "5"];
    args.extend(extra);
    let (code, err) = shgrain(&args);
    assert_eq!(code, 0, "{err}");
    let (t, _) = shgrain::io::clump::read_templates(&cl).unwrap();
    (d, ex, t)
}

pub(crate) fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

pub(crate) fn sorted3(mut v: [f64; 3]) -> [f64; 3] {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

pub(crate) fn run_in(dir: &Path, prog: &str, args: &[&str]) -> String {
    let o = Command::new(prog).args(args).current_dir(dir).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{prog} failed:\n{text}");
    assert!(text.contains("SHGRAIN-RUN-COMPLETE"), "{prog} did not finish:\n{text}");
    text
}

/// `Finished calculating properties of template` blocks of a LIGGGHTS log, in order:
/// (mass, principal moments).
fn liggghts_templates(log: &str) -> Vec<(f64, [f64; 3])> {
    let mut out = Vec::new();
    let lines: Vec<&str> = log.lines().collect();
    for (i, l) in lines.iter().enumerate() {
        if l.contains("Finished calculating properties of template") {
            let m: f64 = lines[i + 1].split("mass =").nth(1).unwrap().split(',').next().unwrap().trim().parse().unwrap();
            let pm = lines[i + 4].split(':').nth(1).unwrap();
            let v: Vec<f64> = pm.split(',').map(|x| x.trim().parse().unwrap()).collect();
            out.push((m, [v[0], v[1], v[2]]));
        }
    }
    out
}

fn check_liggghts_box(ex: &Path, box_size: [f64; 3], n: usize) {
    let dump = std::fs::read_to_string(ex.join("final.dump")).unwrap();
    let frames: Vec<&str> = dump.split("ITEM: TIMESTEP").filter(|f| !f.trim().is_empty()).collect();
    let last = frames.last().unwrap();
    let atoms: Vec<Vec<f64>> = last
        .split("ITEM: ATOMS")
        .nth(1)
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(atoms.len() >= n * 2, "only {} spheres in the final frame", atoms.len());
    for a in &atoms {
        for k in 0..3 {
            assert!(a[2 + k] > 0.0 && a[2 + k] < box_size[k], "sphere {a:?} outside the box {box_size:?}");
        }
    }
}

fn box_of(script: &str, key: &str) -> [f64; 3] {
    let l = script.lines().find(|l| l.starts_with(key)).unwrap();
    let v: Vec<f64> = l.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    [v[1], v[3], v[5]]
}

#[test]
fn liggghts_runs_and_reads_our_mass_and_inertia() {
    let Some(prog) = program(&["liggghts"]) else { return };
    for explicit in [true, false] {
        let extra: &[&str] = if explicit { &[] } else { &["--dem-computes-mass"] };
        let (_d, ex, t) = dem_case("liggghts", extra);
        check_liggghts_run(&prog, &ex, &t, 20, explicit);
    }
}

/// Runs LIGGGHTS on the export in `ex` (templates `t`, `n` grains) and checks that it computed
/// our mass and principal inertias of every template it inserted (to 0.5 %) and kept every
/// sphere inside the box.
pub(crate) fn check_liggghts_run(prog: &str, ex: &Path, t: &[shgrain::dem::Template], n: usize, explicit: bool) -> String {
    let text = run_in(ex, prog, &["-in", "in.liggghts", "-log", "log.liggghts"]);
    let log = std::fs::read_to_string(ex.join("log.liggghts")).unwrap();
    let script = std::fs::read_to_string(ex.join("in.liggghts")).unwrap();
    let used: Vec<usize> =
        script.lines().filter_map(|l| l.strip_prefix("fix pts")).map(|l| l.split_whitespace().next().unwrap().parse().unwrap()).collect();
    let blocks = liggghts_templates(&log);
    assert_eq!(blocks.len(), used.len());
    for (&k, (m, mom)) in used.iter().zip(&blocks) {
        let ours_m = 2650.0 * t[k].volume;
        let ours_i = sorted3(t[k].moments.map(|v| v * 2650.0));
        let theirs = sorted3(*mom);
        assert!(rel(*m, ours_m) < 5e-3, "template {k} (explicit {explicit}): LIGGGHTS mass {m} vs ours {ours_m}");
        for a in 0..3 {
            assert!(rel(theirs[a], ours_i[a]) < 5e-3, "template {k} (explicit {explicit}): inertia {theirs:?} vs ours {ours_i:?}");
        }
    }
    check_liggghts_box(ex, box_of(&script, "region domain block"), n);
    check_settled("LIGGGHTS", &text, n, box_of(&script, "region domain block"));
    text
}

#[test]
fn lammps_runs_and_reads_our_mass_and_inertia() {
    let Some(prog) = program(&["lmp", "lmp_serial", "lammps"]) else { return };
    let (_d, ex, t) = dem_case("lammps", &[]);
    check_lammps_run(&prog, &ex, &t, 20);
}

/// Runs LAMMPS on the export in `ex` (templates `t`, in SI units, `n` grains): no warning about
/// gravity on overlapping particles, no ghost-cutoff error, every grain deposited, settled,
/// and every body's mass and principal inertias those of its template (known by its atom
/// type, not guessed from the mass) to 1e-9 and 1e-6; returns LAMMPS's output.
pub(crate) fn check_lammps_run(prog: &str, ex: &Path, t: &[shgrain::dem::Template], n: usize) -> String {
    let text = run_in(ex, prog, &["-in", "in.lammps", "-log", "log.lammps"]);
    for bad in ["Gravity may not be correctly applied", "deposition was unsuccessful", "ghost cutoff"] {
        assert!(!text.contains(bad), "LAMMPS says {bad:?}");
    }
    let script = std::fs::read_to_string(ex.join("in.lammps")).unwrap();
    let bx = box_of(&script, "region domain block");
    let files: Vec<&str> = script.lines().find(|l| l.starts_with("molecule grains")).unwrap().split_whitespace().skip(2).collect();
    // atom type j + 1 = the j-th molecule file = template index in its name
    let template_of_type: Vec<usize> = files.iter().map(|f| f["templates/".len().."templates/".len() + 4].parse().unwrap()).collect();
    let atoms = std::fs::read_to_string(ex.join("final_atoms.dump")).unwrap();
    let mut type_of_mol = std::collections::HashMap::new();
    for l in atoms.lines().skip(9) {
        let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        type_of_mol.insert(v[1] as i64, v[2] as usize);
    }
    let local = std::fs::read_to_string(ex.join("rigid_final.local")).unwrap();
    let rows: Vec<Vec<f64>> = local.lines().skip(9).map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), n, "LAMMPS holds {} bodies, not {n}", rows.len());
    for r in &rows {
        // id, mol, mass, inertia x y z, x y z
        let k = template_of_type[type_of_mol[&(r[1] as i64)] - 1];
        let (m, mom) = (r[2], sorted3([r[3], r[4], r[5]]));
        assert!(rel(m, 2650.0 * t[k].volume) < 1e-9, "body {}: LAMMPS mass {m} vs template {k}'s {}", r[0], 2650.0 * t[k].volume);
        let ours = sorted3(t[k].moments.map(|v| v * 2650.0));
        for a in 0..3 {
            assert!(rel(mom[a], ours[a]) < 1e-6, "LAMMPS inertia {mom:?} vs ours {ours:?}");
            assert!(r[6 + a] > 0.0 && r[6 + a] < bx[a], "body at {:?} outside the box {bx:?}", &r[6..9]);
        }
    }
    check_settled("LAMMPS", &text, n, bx);
    text
}

#[test]
fn yade_runs_and_reads_our_mass_and_inertia() {
    let Some(prog) = program(&["yade"]) else { return };
    let (_d, ex, t) = dem_case("yade", &[]);
    check_yade_run(&prog, &ex, &t, 20);
}

/// Runs YADE on `yade_run.py` in `ex` (templates `t`, `n` grains) and checks YADE's own mass
/// and inertia of every grain against ours (0.5 %), that our explicit values held through the
/// run and that every grain ended inside the box; returns the rows of `yade_result.txt`.
pub(crate) fn check_yade_run(prog: &str, ex: &Path, t: &[shgrain::dem::Template], n: usize) -> (Vec<Vec<f64>>, String) {
    let text = run_in(ex, prog, &["-n", "-x", "yade_run.py"]);
    let script = std::fs::read_to_string(ex.join("yade_run.py")).unwrap();
    let bl = script.lines().find(|l| l.starts_with("BOX = (")).unwrap();
    let bx: Vec<f64> = bl.trim_start_matches("BOX = (").trim_end_matches(')').split(',').map(|x| x.trim().parse().unwrap()).collect();
    let parse = |f: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(ex.join(f))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let computed = parse("yade_computed.txt");
    let result = parse("yade_result.txt");
    assert_eq!(computed.len(), n);
    assert_eq!(result.len(), n);
    for (c, r) in computed.iter().zip(&result) {
        let k = c[1] as usize;
        let ours_m = 2650.0 * t[k].volume;
        let ours_i = sorted3(t[k].moments.map(|v| v * 2650.0));
        // YADE's own grid estimate of the union (discretization 40) against ours
        assert!(rel(c[2], ours_m) < 5e-3, "YADE computed mass {} vs ours {ours_m}", c[2]);
        let yi = sorted3([c[3], c[4], c[5]]);
        for a in 0..3 {
            assert!(rel(yi[a], ours_i[a]) < 5e-3, "YADE computed inertia {yi:?} vs ours {ours_i:?}");
        }
        // after the run: our explicit values held, grain inside the box
        assert!(rel(r[2], ours_m) < 1e-9);
        let ri = sorted3([r[3], r[4], r[5]]);
        for a in 0..3 {
            assert!(rel(ri[a], ours_i[a]) < 5e-3, "YADE state inertia {ri:?} vs ours {ours_i:?}");
            assert!(r[6 + a] > 0.0 && r[6 + a] < bx[a], "grain at {:?} outside the box {bx:?}", &r[6..9]);
        }
    }
    check_settled("YADE", &text, n, [bx[0], bx[1], bx[2]]);
    (result, text)
}

/// The `SHGRAIN-` lines of a settling run.
#[derive(Debug, Default)]
pub(crate) struct Report {
    /// `(step, kinetic energy)` after every check interval.
    pub ke: Vec<(u64, f64)>,
    /// `SHGRAIN-SETTLED`: settled flag, step, simulated time (s).
    pub settled: bool,
    pub step: u64,
    pub time: f64,
    /// `SHGRAIN-BED`: height (m), solid fraction, grains.
    pub height: f64,
    pub solid_fraction: f64,
    pub grains: usize,
    /// `SHGRAIN-COUNT`: grains per template index.
    pub counts: std::collections::BTreeMap<usize, usize>,
}

/// `key=value` of a line.
fn field(l: &str, key: &str) -> f64 {
    l.split_whitespace().find_map(|w| w.strip_prefix(&format!("{key}="))).unwrap_or_else(|| panic!("no {key}= in {l:?}")).parse().unwrap()
}

pub(crate) fn parse_report(text: &str) -> Report {
    let mut r = Report::default();
    for l in text.lines() {
        // LIGGGHTS and LAMMPS echo the print commands into their logs: only printed lines
        if l.starts_with("SHGRAIN-KE ") {
            r.ke.push((field(l, "step") as u64, field(l, "ke")));
        } else if l.starts_with("SHGRAIN-SETTLED ") {
            r.settled = field(l, "settled") == 1.0;
            r.step = field(l, "step") as u64;
            r.time = field(l, "time");
        } else if l.starts_with("SHGRAIN-BED ") {
            r.height = field(l, "height");
            r.solid_fraction = field(l, "solid_fraction");
            r.grains = field(l, "grains").round() as usize;
        } else if l.starts_with("SHGRAIN-COUNT ") {
            r.counts.insert(field(l, "template") as usize, field(l, "grains").round() as usize);
        }
    }
    r
}

thread_local! {
    /// Set while checking a run in a box the host chose (e.g. Blender's assembly box, far wider
    /// than the bed of a few grains): the solid fraction of the bed is then not a packing figure.
    pub(crate) static HOST_BOX: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// The run settled (its last kinetic energy below 1e-3 of the peak of its `SHGRAIN-KE`
/// lines), holds `n` grains (the counts add up), and its bed lies inside the box with a
/// plausible solid fraction; returns the report.
pub(crate) fn check_settled(code: &str, text: &str, n: usize, box_size: [f64; 3]) -> Report {
    let r = parse_report(text);
    assert!(r.ke.len() >= 3, "{code}: {} SHGRAIN-KE lines", r.ke.len());
    let peak = r.ke.iter().map(|k| k.1).fold(0.0, f64::max);
    let last = r.ke.last().unwrap().1;
    assert!(r.settled && peak > 0.0 && last < 1e-3 * peak, "{code}: kinetic energy {last} J at the end, peak {peak} J");
    assert!(r.ke.windows(2).all(|w| w[1].0 > w[0].0), "{code}: steps go forward");
    assert_eq!(r.grains, n, "{code}: grains in the box");
    assert_eq!(r.counts.values().sum::<usize>(), n, "{code}: counts {:?}", r.counts);
    assert!(r.height > 0.0 && r.height < box_size[2], "{code}: bed height {} in a box {box_size:?}", r.height);
    let lowest = if HOST_BOX.with(|h| h.get()) { 0.0 } else { 0.15 };
    assert!(r.solid_fraction > lowest && r.solid_fraction < 0.74, "{code}: solid fraction {}", r.solid_fraction);
    eprintln!(
        "{code}: settled at step {} ({:.3} s simulated), bed {:.4} m, solid fraction {:.3}, counts {:?}",
        r.step, r.time, r.height, r.solid_fraction, r.counts
    );
    r
}

/// The counts of a code that draws templates itself against the intended equal fractions:
/// Pearson's χ² below its 0.999 quantile (K − 1 degrees of freedom), and every template
/// inserted. (The cumulative `molfrac` of old gave zero grains of all but the last templates.)
fn check_mix(code: &str, counts: &std::collections::BTreeMap<usize, usize>, k: usize, n: usize) {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let e = n as f64 / k as f64;
    let chi2: f64 = (0..k).map(|j| (*counts.get(&j).unwrap_or(&0) as f64 - e).powi(2) / e).sum();
    let limit = ChiSquared::new((k - 1) as f64).unwrap().inverse_cdf(0.999);
    assert!(chi2 < limit, "{code}: counts {counts:?} for {k} templates in equal parts: χ² {chi2:.1} ≥ {limit:.1}");
    assert!((0..k).all(|j| counts.get(&j).copied().unwrap_or(0) > 0), "{code}: a template was never inserted: {counts:?}");
}

/// The five shared stones (metres) and an elongated one (stone 2 stretched 2.2× along its
/// longest bounding-box side), clumped with 10 spheres; returns (temp dir, clump dir).
fn stone_clumps() -> Option<(tempfile::TempDir, PathBuf)> {
    let dir = shared_data("stones")?;
    let d = tempfile::tempdir().unwrap();
    let m = shgrain::cli::clump::read_mesh_input(&dir.join("stone-2.stl")).unwrap();
    let (lo, hi) = m.positions.iter().fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(lo, hi), p| {
        ([0, 1, 2].map(|k| lo[k].min(p[k])), [0, 1, 2].map(|k| hi[k].max(p[k])))
    });
    let ax = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap();
    let mut long = m.clone();
    for p in &mut long.positions {
        p[ax] = 0.5 * (lo[ax] + hi[ax]) + 2.2 * (p[ax] - 0.5 * (lo[ax] + hi[ax]));
    }
    let lp = d.path().join("stone-2-long.stl");
    shgrain::io::mesh::write_mesh(&lp, &long).unwrap();
    let cl = d.path().join("clumps");
    let mut args: Vec<String> = vec!["clump".into()];
    args.extend((1..=5).map(|i| dir.join(format!("stone-{i}.stl")).display().to_string()));
    args.push(lp.display().to_string());
    args.extend(["-o", cl.to_str().unwrap(), "--spheres", "10", "--voxels", "32", "--units", "m"].map(String::from));
    let (code, err) = shgrain(&args.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    Some((d, cl))
}

/// The acceptance run: the default export (only N and the seed given) of 48 clumps of
/// real scans — the five shared stones and an elongated one, 8 of each intended — in
/// LIGGGHTS, YADE and LAMMPS, each run as written to kinetic energy < 1e-3 of its peak, every
/// grain in the box, each template in its intended proportion, mass and inertia read back.
#[test]
fn stones_settle_in_every_code_with_the_intended_mix() {
    let Some((d, cl)) = stone_clumps() else { return };
    let (t, _) = shgrain::io::clump::read_templates(&cl).unwrap();
    assert_eq!(t.len(), 6);
    let long = t.iter().find(|x| x.name == "stone-2-long").unwrap();
    let extent = |a: usize| {
        long.spheres.iter().map(|s| s.c[a] + s.r).fold(f64::NEG_INFINITY, f64::max)
            - long.spheres.iter().map(|s| s.c[a] - s.r).fold(f64::INFINITY, f64::min)
    };
    assert!(extent(2) > 2.0 * extent(0), "the elongated stone is {} long and {} thick", extent(2), extent(0));
    let n = 48;
    let export = |format: &str| -> PathBuf {
        let ex = d.path().join(format);
        let (code, err) = shgrain(&[
            "export-dem",
            "--format",
            format,
            cl.to_str().unwrap(),
            "-o",
            ex.to_str().unwrap(),
            "--assembly",
            "48",
            "--seed",
            "1",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(!err.contains("warning"), "{err}");
        ex
    };
    if let Some(prog) = program(&["liggghts"]) {
        let text = check_liggghts_run(&prog, &export("liggghts"), &t, n, true);
        check_mix("LIGGGHTS", &parse_report(&text).counts, 6, n);
    }
    if let Some(prog) = program(&["lmp", "lmp_serial", "lammps"]) {
        let text = check_lammps_run(&prog, &export("lammps"), &t, n);
        check_mix("LAMMPS", &parse_report(&text).counts, 6, n);
    }
    if let Some(prog) = program(&["yade"]) {
        let (_, text) = check_yade_run(&prog, &export("yade"), &t, n);
        // YADE takes our placements: exactly the apportioned 8 of each
        assert!(parse_report(&text).counts.values().all(|&c| c == 8), "{text}");
    }
}

/// FDOT-57 grains are in millimetres: clumped with `--units mm`, the export is in metres
/// (templates 1e-3 of the clump files, no warning), LIGGGHTS settles them with none lost;
/// without a unit the export warns that it is unknown, and metres claimed for them warn that
/// the grains are tens of metres across.
#[test]
fn millimetre_grains_are_exported_in_metres() {
    let Some(dir) = shared_data("fdot57") else { return };
    let d = tempfile::tempdir().unwrap();
    // the files are `X-anm-NNNNN.dat`: copied as `.anm` (how clump tells SH inputs)
    let inputs: Vec<String> = (1..=3)
        .map(|i| {
            let p = d.path().join(format!("g{i}.anm"));
            std::fs::copy(dir.join(format!("A-anm-{i:05}.dat")), &p).unwrap();
            p.display().to_string()
        })
        .collect();
    let clump = |out: &str, units: Option<&str>| -> PathBuf {
        let cl = d.path().join(out);
        let mut a: Vec<&str> = vec!["clump"];
        a.extend(inputs.iter().map(|s| s.as_str()));
        a.extend(["-o", cl.to_str().unwrap(), "--spheres", "6", "--voxels", "24", "--resolution", "10"]);
        if let Some(u) = units {
            a.extend(["--units", u]);
        }
        let (code, err) = shgrain(&a);
        assert_eq!(code, 0, "{err}");
        cl
    };
    let mm = clump("mm", Some("mm"));
    let rec: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            std::fs::read_dir(&mm).unwrap().map(|e| e.unwrap().path()).find(|p| p.extension().is_some_and(|e| e == "json")).unwrap(),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(rec["units"], "mm");
    let ex = d.path().join("dem-mm");
    let (code, err) = shgrain(&[
        "export-dem",
        "--format",
        "liggghts",
        mm.to_str().unwrap(),
        "-o",
        ex.to_str().unwrap(),
        "--assembly",
        "12",
        "--seed",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
    let (t_mm, _) = shgrain::io::clump::read_templates(&mm).unwrap();
    let first: Vec<f64> = std::fs::read_to_string(ex.join(shgrain::dem::liggghts::template_file(0, &t_mm[0])))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((first[3] / t_mm[0].spheres[0].r - 1e-3).abs() < 1e-12, "radius {} m for {} mm", first[3], t_mm[0].spheres[0].r);
    if let Some(prog) = program(&["liggghts"]) {
        let si: Vec<shgrain::dem::Template> = t_mm.iter().map(|t| t.scaled(1e-3)).collect();
        check_liggghts_run(&prog, &ex, &si, 12, true);
    }
    let unknown = clump("unknown", None);
    let (code, err) = shgrain(&["export-dem", "--format", "yade", unknown.to_str().unwrap(), "-o", d.path().join("u").to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning") && err.contains("unknown"), "{err}");
    assert!(err.contains("outside 1 µm – 1 m"), "mm numbers read as metres: {err}");
    let (code, err) =
        shgrain(&["export-dem", "--format", "yade", mm.to_str().unwrap(), "-o", d.path().join("o").to_str().unwrap(), "--units", "m"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("overrides") && err.contains("outside 1 µm – 1 m"), "{err}");
}

/// Mass properties beside every clump: the union's volume (as in quality.csv), its centre of
/// mass (the origin in the principal frame), descending principal moments, orthonormal axes.
#[test]
fn clump_folders_carry_mass_properties_and_units() {
    let d = tempfile::tempdir().unwrap();
    let c = Shape::Ellipsoid { a: 0.004, b: 0.006, c: 0.009 }.coefficients(10, 4.0).unwrap();
    let p = d.path().join("ell.anm");
    shgrain::io::anm::write_anm(&p, &c).unwrap();
    for (frame, extra) in [("principal", None), ("input", Some("--input-frame"))] {
        let out = d.path().join(frame);
        let mut a = vec!["clump", p.to_str().unwrap(), "-o", out.to_str().unwrap(), "--spheres", "8", "--voxels", "24", "--units", "m"];
        a.extend(extra);
        let (code, err) = shgrain(&a);
        assert_eq!(code, 0, "{err}");
        let r: shgrain::io::clump::MassRecord = serde_json::from_str(&std::fs::read_to_string(out.join("ell.json")).unwrap()).unwrap();
        assert_eq!((r.frame.as_str(), r.units, r.n_spheres), (frame, Some(shgrain::sh::LengthUnit::M), 8));
        let spheres = shgrain::io::clump::read_clump(&out.join("ell.txt")).unwrap();
        let u = union_properties(&spheres, &UnionOptions::default()).unwrap();
        assert!(rel(r.volume, u.volume) < 1e-12);
        let q: f64 = read_quality(&out.join("quality.csv"))[0].1[3].parse().unwrap();
        assert!(rel(r.volume, q) < 1e-8, "json {} vs quality.csv {q}", r.volume);
        let req = (3.0 * u.volume / (4.0 * std::f64::consts::PI)).cbrt();
        for a in 0..3 {
            assert!((r.centre_of_mass[a] - u.centroid[a]).abs() < 1e-12 * req);
            for b in 0..3 {
                let dot: f64 = (0..3).map(|k| r.principal_axes[a][k] * r.principal_axes[b][k]).sum();
                assert!((dot - if a == b { 1.0 } else { 0.0 }).abs() < 1e-12);
                assert!((r.inertia_tensor[a][b] - u.inertia[a][b]).abs() < 1e-9 * u.inertia[0][0]);
            }
        }
        if frame == "principal" {
            assert!(r.centre_of_mass.iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-9 * req, "{:?}", r.centre_of_mass);
        }
        assert!(r.principal_moments[0] >= r.principal_moments[1] && r.principal_moments[1] >= r.principal_moments[2]);
    }
}

/// MercuryDPM's MClump layout and PFC's contact line, checked against the templates: every
/// sphere `x,y,z,r`, the volume as the unit-density mass, the diagonal tensor, identity
/// principal directions (both spellings identical); PFC's `kn = E·r̄` over the whole mix and
/// `ks = kn·2(1−ν)/(2−ν)` (not 0), the friction and the restitution's damping ratio.
#[test]
fn mercurydpm_layout_and_pfc_contacts() {
    let (_d, ex, t) = dem_case("mercurydpm", &[]);
    let parse = |p: &Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(p).unwrap().lines().map(|l| l.split(',').map(|x| x.trim().parse().unwrap()).collect()).collect()
    };
    for tk in &t {
        let base = ex.join("templates").join(&tk.name);
        let cl = parse(&base.join("clump/clump.txt"));
        assert_eq!(cl.len(), tk.spheres.len());
        for (row, s) in cl.iter().zip(&tk.spheres) {
            assert_eq!(row.len(), 4);
            for k in 0..3 {
                assert!((row[k] - s.c[k]).abs() <= 1e-11 * tk.bound);
            }
            assert!(rel(row[3], s.r) < 1e-11);
        }
        assert!(rel(parse(&base.join("inertia/mass.txt"))[0][0], tk.volume) < 1e-11);
        let toi = parse(&base.join("inertia/toi.txt"));
        let pd = parse(&base.join("inertia/pd.txt"));
        for a in 0..3 {
            assert!(rel(toi[a][a], tk.moments[a]) < 1e-11);
            for b in 0..3 {
                assert_eq!(pd[a][b], if a == b { 1.0 } else { 0.0 });
                if a != b {
                    assert_eq!(toi[a][b], 0.0);
                }
            }
        }
        for (lo, up) in [
            ("clump/clump.txt", "Clump/Clump.txt"),
            ("inertia/mass.txt", "Inertia/Mass.txt"),
            ("inertia/toi.txt", "Inertia/TOI.txt"),
            ("inertia/pd.txt", "Inertia/PD.txt"),
        ] {
            assert_eq!(std::fs::read(base.join(lo)).unwrap(), std::fs::read(base.join(up)).unwrap());
        }
    }
    let asm = std::fs::read_to_string(ex.join("templates/mercury_assembly.txt")).unwrap();
    assert_eq!(asm.lines().filter(|l| !l.starts_with('#')).count(), 20);
    assert!(ex.join("ShgrainSettle.cpp").is_file());

    let (_d2, pfc, t) = dem_case("pfc", &["--friction", "0.4", "--restitution", "0.6", "--poisson", "0.25"]);
    let script = std::fs::read_to_string(pfc.join("pfc_run.p3dat")).unwrap();
    let l = script.lines().find(|l| l.starts_with("contact cmat default model linear")).unwrap();
    let w: Vec<&str> = l.split_whitespace().collect();
    let get = |k: &str| -> f64 { w[w.iter().position(|x| *x == k).unwrap() + 1].parse().unwrap() };
    let rbar = t.iter().map(|tk| tk.spheres.iter().map(|s| s.r).sum::<f64>()).sum::<f64>()
        / t.iter().map(|tk| tk.spheres.len() as f64).sum::<f64>();
    assert!(rel(get("kn"), 5e7 * rbar) < 1e-6, "{l}");
    assert!(rel(get("ks"), get("kn") * 2.0 * 0.75 / 1.75) < 1e-6, "{l}");
    assert_eq!(get("fric"), 0.4);
    let beta = get("dp_nratio");
    assert!(((-std::f64::consts::PI * beta / (1.0 - beta * beta).sqrt()).exp() - 0.6).abs() < 1e-5, "{l}");
}

/// Contact options reach the scripts.
#[test]
fn contact_options_reach_the_scripts() {
    let extra = ["--friction", "0.3", "--restitution", "0.7", "--poisson", "0.25", "--rolling-friction", "0.05"];
    let (_d, ex, _) = dem_case("liggghts", &extra);
    let s = std::fs::read_to_string(ex.join("in.liggghts")).unwrap();
    for (key, v) in [
        ("coefficientFriction", "3e-1"),
        ("coefficientRestitution", "7e-1"),
        ("poissonsRatio", "2.5e-1"),
        ("coefficientRollingFriction", "5e-2"),
    ] {
        let l = s.lines().find(|l| l.contains(key)).unwrap_or_else(|| panic!("no {key}"));
        assert!(l.split_whitespace().skip(6).all(|x| x == v || x.parse::<usize>().is_ok()), "{l}");
    }
    assert!(s.contains("rolling_friction cdt"));
}

/// A rolling resistance runs in each code as written: LIGGGHTS `rolling_friction cdt`, LAMMPS
/// `pair_style granular … rolling sds` (walls too), YADE Mindlin with moments; every run
/// settles with every grain in the box and the mass/inertia readback of the default export.
#[test]
fn rolling_resistance_runs_in_every_code() {
    let roll = ["--rolling-friction", "0.1"];
    if let Some(prog) = program(&["liggghts"]) {
        let (_d, ex, t) = dem_case("liggghts", &roll);
        let s = std::fs::read_to_string(ex.join("in.liggghts")).unwrap();
        assert!(s.contains("pair_style gran model hertz tangential history rolling_friction cdt"), "{s}");
        check_liggghts_run(&prog, &ex, &t, 20, true);
    }
    if let Some(prog) = program(&["lmp", "lmp_serial", "lammps"]) {
        let (_d, ex, t) = dem_case("lammps", &roll);
        let s = std::fs::read_to_string(ex.join("in.lammps")).unwrap();
        assert!(s.contains("pair_style granular\n") && s.lines().filter(|l| l.contains("rolling sds")).count() == 4, "{s}");
        check_lammps_run(&prog, &ex, &t, 20);
    }
    if let Some(prog) = program(&["yade"]) {
        let (_d, ex, t) = dem_case("yade", &roll);
        let s = std::fs::read_to_string(ex.join("yade_run.py")).unwrap();
        assert!(s.contains("ROLLING = 1e-1\n") && s.contains("includeMoment=ROLLING > 0"), "{s}");
        check_yade_run(&prog, &ex, &t, 20);
    }
}

/// Sizes of grains (equivalent-sphere diameters) against a gradation: Pearson's χ² over the
/// gradation's own `k` equal-number classes (class of a size = ⌊k·F(d)⌋, F the number CDF)
/// below its 0.999 quantile, and the Kolmogorov–Smirnov distance to F below its 0.999 bound
/// at n (1.949/√n) plus 1/k, the most that k representative sizes can differ from F.
fn check_gradation(code: &str, sizes: &[f64], g: &shgrain::psd::Gradation, k: usize) {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let n = sizes.len();
    let mut counts = vec![0usize; k];
    for &d in sizes {
        counts[((g.number_cdf(d) * k as f64).floor() as usize).min(k - 1)] += 1;
    }
    let e = n as f64 / k as f64;
    let chi2: f64 = counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
    let limit = ChiSquared::new((k - 1) as f64).unwrap().inverse_cdf(0.999);
    assert!(chi2 < limit, "{code}: grains per size class {counts:?}: χ² {chi2:.1} ≥ {limit:.1}");
    let mut u: Vec<f64> = sizes.iter().map(|&d| g.number_cdf(d)).collect();
    u.sort_by(f64::total_cmp);
    let ks = u.iter().enumerate().map(|(i, &f)| (f - i as f64 / n as f64).max((i + 1) as f64 / n as f64 - f)).fold(0.0, f64::max);
    let bound = 1.949 / (n as f64).sqrt() + 1.0 / k as f64;
    assert!(ks < bound, "{code}: KS distance {ks:.3} to the gradation ≥ {bound:.3}");
    eprintln!("{code}: grains per size class {counts:?} (χ² {chi2:.2} < {limit:.1}), KS {ks:.3} < {bound:.3}");
}

/// `export-dem --psd-lognormal`: the 48 grains of the stones (the elongated one included) are
/// their templates scaled into 8 equal-number classes of a log-normal mass gradation
/// (d50 = 7 cm, σ = 0.25); each code settles them, and the settled bed's grain sizes — from
/// each body's mass as LAMMPS and YADE hold it, from LIGGGHTS' per-type grain counts —
/// follow the gradation's number distribution ([`check_gradation`]).
#[test]
fn graded_stones_follow_the_gradation_in_every_code() {
    use shgrain::dem::grading;
    let Some((d, cl)) = stone_clumps() else { return };
    let (t0, _) = shgrain::io::clump::read_templates(&cl).unwrap();
    let g = shgrain::psd::Gradation::lognormal(0.07, 0.25, shgrain::psd::Basis::Mass).unwrap();
    let k = 8;
    let (t, _) = grading::graded(&t0, &[1.0 / 6.0; 6], &grading::size_classes(&g, k).unwrap());
    let n = 48;
    let export = |format: &str| -> PathBuf {
        let ex = d.path().join(format!("graded-{format}"));
        let (code, err) = shgrain(&[
            "export-dem",
            "--format",
            format,
            cl.to_str().unwrap(),
            "-o",
            ex.to_str().unwrap(),
            "--assembly",
            "48",
            "--seed",
            "3",
            "--psd-lognormal",
            "0.07,0.25",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(!err.contains("warning") && err.contains("8 size classes"), "{err}");
        let csv = std::fs::read_to_string(ex.join("size_classes.csv")).unwrap();
        assert_eq!(csv.lines().filter(|l| l.starts_with(|c: char| c.is_ascii_digit())).count(), k, "{csv}");
        ex
    };
    let d_of_mass = |m: f64| (6.0 * m / (2650.0 * std::f64::consts::PI)).cbrt();
    if let Some(prog) = program(&["liggghts"]) {
        let text = check_liggghts_run(&prog, &export("liggghts"), &t, n, true);
        let sizes: Vec<f64> =
            parse_report(&text).counts.iter().flat_map(|(&j, &c)| std::iter::repeat_n(grading::equivalent_diameter(&t[j]), c)).collect();
        check_gradation("LIGGGHTS", &sizes, &g, k);
    }
    if let Some(prog) = program(&["lmp", "lmp_serial", "lammps"]) {
        let ex = export("lammps");
        check_lammps_run(&prog, &ex, &t, n);
        let local = std::fs::read_to_string(ex.join("rigid_final.local")).unwrap();
        let sizes: Vec<f64> = local.lines().skip(9).map(|l| d_of_mass(l.split_whitespace().nth(2).unwrap().parse().unwrap())).collect();
        assert_eq!(sizes.len(), n);
        check_gradation("LAMMPS", &sizes, &g, k);
    }
    if let Some(prog) = program(&["yade"]) {
        let (rows, _) = check_yade_run(&prog, &export("yade"), &t, n);
        let sizes: Vec<f64> = rows.iter().map(|r| d_of_mass(r[2])).collect();
        check_gradation("YADE", &sizes, &g, k);
    }
}

/// The gradation options of export-dem are those of sample: bad values are refused with the
/// option named (exit 2), an unreadable table names its file (exit 1), nothing is written.
#[test]
fn export_dem_refuses_bad_gradations() {
    let d = tempfile::tempdir().unwrap();
    let c = Shape::Ellipsoid { a: 0.004, b: 0.006, c: 0.009 }.coefficients(8, 4.0).unwrap();
    let p = d.path().join("e.anm");
    shgrain::io::anm::write_anm(&p, &c).unwrap();
    let cl = d.path().join("cl");
    let (code, err) =
        shgrain(&["clump", p.to_str().unwrap(), "-o", cl.to_str().unwrap(), "--spheres", "4", "--voxels", "24", "--units", "m"]);
    assert_eq!(code, 0, "{err}");
    let missing = d.path().join("none.csv");
    for (extra, want, exit) in [
        (vec!["--psd-lognormal", "0.01,x"], "--psd-lognormal", 2),
        (vec!["--psd-lognormal", "0.01,0.3", "--psd-basis", "volume"], "--psd-basis", 2),
        (vec!["--psd-lognormal", "0.01,0.3", "--psd-classes", "0"], "--psd-classes", 2),
        (vec!["--psd", missing.to_str().unwrap()], "none.csv", 1),
    ] {
        let out = d.path().join("out");
        let mut a = vec!["export-dem", "--format", "yade", cl.to_str().unwrap(), "-o", out.to_str().unwrap()];
        a.extend(&extra);
        let (code, err) = shgrain(&a);
        assert_eq!(code, exit, "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(!out.join("yade_run.py").exists());
    }
}
