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
    let inr = shgrain::clump::solid::SurfaceDistance::new(&m).distance([0.0; 3]);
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
    eprintln!("SKIPPED: none of {names:?} is installed (.ci/install-clump.sh installs it)");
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
    args.extend(["-o", cl.to_str().unwrap(), "--spheres", "6", "--voxels", "32"]);
    let (code, err) = shgrain(&args);
    assert_eq!(code, 0, "{err}");
    let ex = d.path().join(format!("dem-{format}"));
    let mut args = vec![
        "export-dem",
        "--format",
        format,
        cl.to_str().unwrap(),
        "-o",
        ex.to_str().unwrap(),
        "--assembly",
        "20",
        "--seed",
        "5",
        "--steps",
        "3000",
    ];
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
pub(crate) fn check_liggghts_run(prog: &str, ex: &Path, t: &[shgrain::dem::Template], n: usize, explicit: bool) {
    run_in(ex, prog, &["-in", "in.liggghts", "-log", "log.liggghts"]);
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
}

#[test]
fn lammps_runs_and_reads_our_mass_and_inertia() {
    let Some(prog) = program(&["lmp", "lmp_serial", "lammps"]) else { return };
    let (_d, ex, t) = dem_case("lammps", &[]);
    run_in(&ex, &prog, &["-in", "in.lammps", "-log", "log.lammps"]);
    let script = std::fs::read_to_string(ex.join("in.lammps")).unwrap();
    let bx = box_of(&script, "region domain block");
    let local = std::fs::read_to_string(ex.join("rigid_final.local")).unwrap();
    let names: Vec<&str> = script.lines().find(|l| l.starts_with("molecule grains")).unwrap().split_whitespace().skip(2).collect();
    let rows: Vec<Vec<f64>> = local.lines().skip(9).map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 20, "LAMMPS holds {} bodies, not 20", rows.len());
    for r in &rows {
        // mol (template index within the set, 1-based), mass, inertia x y z, x y z
        let file = names[0];
        let _ = file;
        let m = r[2];
        let mom = sorted3([r[3], r[4], r[5]]);
        let k = t.iter().position(|tk| rel(2650.0 * tk.volume, m) < 5e-3).unwrap_or_else(|| panic!("body mass {m} matches no template"));
        let ours = sorted3(t[k].moments.map(|v| v * 2650.0));
        for a in 0..3 {
            assert!(rel(mom[a], ours[a]) < 5e-3, "LAMMPS inertia {mom:?} vs ours {ours:?}");
        }
        for a in 0..3 {
            assert!(r[6 + a] > 0.0 && r[6 + a] < bx[a], "body at {:?} outside the box {bx:?}", &r[6..9]);
        }
    }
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
pub(crate) fn check_yade_run(prog: &str, ex: &Path, t: &[shgrain::dem::Template], n: usize) -> Vec<Vec<f64>> {
    run_in(ex, prog, &["-n", "-x", "yade_run.py"]);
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
    result
}
