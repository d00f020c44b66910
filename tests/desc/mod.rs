//! Descriptors (issue 3): analytic shapes, MeshLab/scipy oracles, NIST fdot57, stones,
//! invariance and bad input.

use crate::common::{shared_data, shgrain_bin};
use shgrain::descriptors::curvature_sh::{ellipsoid_curvature, power_surface_principal};
use shgrain::descriptors::roundness::roundness;
use shgrain::descriptors::sh_integrals::{ShSurface, SurfaceGrid};
use shgrain::descriptors::{describe_mesh, describe_sh, Descriptors, ShOptions};
use shgrain::mesh::sphere::geodesic_sphere;
use shgrain::mesh::Mesh;
use shgrain::sh::analytic::Shape;
use shgrain::sh::grid::GaussLegendreGrid;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// `Γ(x)` by the Lanczos approximation (g = 7, 9 terms; ~1e-15 relative for x > 0).
fn gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.5203681218851,
        -1259.1392167224028,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507343278686905,
        -0.13857109526572012,
        9.984_369_578_019_572e-6,
        1.5056327351493116e-7,
    ];
    if x < 0.5 {
        return PI / ((PI * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    (2.0 * PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}
fn beta(x: f64, y: f64) -> f64 {
    gamma(x) * gamma(y) / gamma(x + y)
}

/// Smooth cube |x|^{2/ε}+|y|^{2/ε}+|z|^{2/ε} ≤ 1 (thesis eq. 3.28, derived again from the
/// Dirichlet integral ∫ x^{a−1}y^{b−1}z^{c−1} over the positive octant of Σ x_i^q ≤ 1, q = 2/ε:
/// Γ(a/q)Γ(b/q)Γ(c/q) / (q³ Γ(1 + (a+b+c)/q))):
/// V = 2ε²/3 · B(ε/2, ε) B(ε/2, ε/2) = 2ε² B(ε/2, ε+1) B(ε/2, ε/2+1),
/// Ixx = 2∫x² dV = ε² B(3ε/2, ε/2) B(ε/2, 2ε+1).
fn smooth_cube_exact(eps: f64) -> (f64, f64) {
    let v = 2.0 * eps * eps * beta(eps / 2.0, eps + 1.0) * beta(eps / 2.0, eps / 2.0 + 1.0);
    let ixx = eps * eps * beta(1.5 * eps, eps / 2.0) * beta(eps / 2.0, 2.0 * eps + 1.0);
    (v, ixx)
}

#[test]
fn smooth_cube_beta_formulas_are_right() {
    // ε = 1 is the unit ball; the Beta volume agrees with the core's superquadric formula
    let (v, i) = smooth_cube_exact(1.0);
    assert!(rel(v, 4.0 * PI / 3.0) < 1e-13 && rel(i, 8.0 * PI / 15.0) < 1e-13, "{v} {i}");
    for eps in [0.25, 0.5, 0.8] {
        let (v, _) = smooth_cube_exact(eps);
        assert!(rel(v, Shape::SmoothCube { eps }.volume()) < 1e-12, "{eps}");
    }
    // ε → 0 is the cube [−1,1]³: V → 8, Ixx → 8·(4+4)/12 = 16/3
    let (v, i) = smooth_cube_exact(0.01);
    assert!((v - 8.0).abs() < 0.1 && (i - 16.0 / 3.0).abs() < 0.1, "{v} {i}");
}

/// Revolution ellipsoid a = b = 1, c = 2 (thesis eq. 3.24).
#[test]
fn revolution_ellipsoid_sh_descriptors() {
    let (a, c) = (1.0f64, 2.0f64);
    let e = (1.0 - (a / c).powi(2)).sqrt();
    let s_exact = 2.0 * PI * a * a * (1.0 + c / a * e.asin() / e);
    let v_exact = 4.0 * PI / 3.0 * a * a * c;
    let i_exact = [v_exact * (a * a + c * c) / 5.0, v_exact * (a * a + c * c) / 5.0, v_exact * 2.0 * a * a / 5.0];
    // ⟨H⟩ of the analytic surface by a fine product rule over the (θ, φ) parametrisation
    // x = (a sinφ cosθ, a sinφ sinθ, c cosφ): dA = a sinφ √(c² sin²φ + a² cos²φ) dφ dθ
    let g = GaussLegendreGrid::new(400, 3).unwrap();
    let (mut ih, mut s_q) = (0.0, 0.0);
    for j in 0..g.nlat {
        let (sp, cp) = (g.sin_phi[j], g.cos_phi[j]);
        let da = a * (c * c * sp * sp + a * a * cp * cp).sqrt(); // per dΩ = sinφ dφ dθ
        let (h, _) = ellipsoid_curvature(a, a, c, [a * sp, 0.0, c * cp]);
        ih += g.lat_weights[j] * 2.0 * PI * h * da;
        s_q += g.lat_weights[j] * 2.0 * PI * da;
    }
    assert!(rel(s_q, s_exact) < 1e-13, "reference quadrature {s_q} vs {s_exact}");
    let h_exact = ih / s_exact;
    let k_exact = 4.0 * PI / s_exact;
    let shape = Shape::Ellipsoid { a, b: a, c };
    let mut errs = Vec::new();
    for lmax in [4, 8, 12, 16, 20] {
        let co = shape.coefficients(lmax, 4.0).unwrap();
        let d = describe_sh(&co, &ShOptions::default()).unwrap();
        errs.push((lmax, rel(d.volume, v_exact), rel(d.area, s_exact), rel(d.mean_h, h_exact), rel(d.mean_k, k_exact), d));
    }
    for w in errs.windows(2) {
        assert!(w[1].1 < w[0].1 && w[1].2 < w[0].2, "V and S errors fall: {} {}", w[0].0, w[1].0);
        assert!(
            w[1].3 < w[0].3 && w[1].4 < w[0].4,
            "<H>, <K> errors fall: lmax {} -> {}: {:e} {:e} -> {:e} {:e}",
            w[0].0,
            w[1].0,
            w[0].3,
            w[0].4,
            w[1].3,
            w[1].4
        );
    }
    let (_, ev, es, eh, ek, d) = &errs[4];
    eprintln!("ellipsoid lmax 20: V {ev:.2e} S {es:.2e} <H> {eh:.2e} <K> {ek:.2e}");
    assert!(*ev <= 1e-9 && *es <= 1e-7, "V {ev:e} S {es:e}");
    for k in 0..3 {
        assert!(rel(d.moments[k], i_exact[k]) <= 1e-9, "I{} {} vs {}", k + 1, d.moments[k], i_exact[k]);
    }
    assert!(*eh < 1e-5 && *ek < 1e-5, "<H> {eh:e} <K> {ek:e}");
    assert!((d.gauss_bonnet - 1.0).abs() < 1e-6);
    for (x, y) in d.semi_axes.iter().zip([a, a, c]) {
        assert!(rel(*x, y) < 1e-9);
    }
    assert!(rel(d.ei, 0.5) < 1e-9 && rel(d.fi, 1.0) < 1e-9);
    assert!(d.centroid.iter().all(|x| x.abs() < 1e-12));
    // the ellipsoid is convex: convexity is 1 up to the discretisation of the hull
    assert!((d.convexity - 1.0).abs() < 1e-4, "{}", d.convexity);
    // inscribed sphere: radius a, centre at the origin
    assert!(rel(d.inscribed_radius, a) < 1e-5, "{}", d.inscribed_radius);
}

#[test]
fn sphere_is_one_everywhere() {
    let r = 1.7;
    let co = Shape::Sphere { r }.coefficients(12, 2.0).unwrap();
    let d = describe_sh(&co, &ShOptions::default()).unwrap();
    for (what, v) in
        [("sphericity", d.sphericity), ("convexity", d.convexity), ("roundness", d.roundness), ("gauss_bonnet", d.gauss_bonnet)]
    {
        assert!((v - 1.0).abs() < 1e-9, "{what} = {v}");
    }
    assert!(rel(d.inscribed_radius, r) < 1e-9, "inscribed {}", d.inscribed_radius);
    assert!(rel(d.mean_h, 1.0 / r) < 1e-12 && rel(d.mean_k, 1.0 / (r * r)) < 1e-12);
    // a geodesic sphere is a convex polyhedron: convexity 1, Gauss–Bonnet exact
    let mut m = geodesic_sphere(12);
    m.transform(&[[r, 0.0, 0.0], [0.0, r, 0.0], [0.0, 0.0, r]], [0.3, -2.0, 1.0]);
    let dm = describe_mesh(&m).unwrap();
    assert!((dm.convexity - 1.0).abs() < 1e-9 && (dm.gauss_bonnet - 1.0).abs() < 1e-12, "{} {}", dm.convexity, dm.gauss_bonnet);
    assert!(rel(dm.inscribed_radius, r) < 5e-3 && dm.inscribed_radius < r, "{}", dm.inscribed_radius);
    assert!((dm.roundness - 1.0).abs() < 0.05, "mesh roundness {}", dm.roundness);
}

#[test]
fn smooth_cube_volume_and_inertia_converge_to_the_beta_values() {
    let eps = 0.25;
    let (v, ixx) = smooth_cube_exact(eps);
    let shape = Shape::SmoothCube { eps };
    let mut last = (f64::INFINITY, f64::INFINITY);
    for lmax in [8, 16, 24, 32, 40] {
        let co = shape.coefficients(lmax, 4.0).unwrap();
        let s = ShSurface::new(&co, SurfaceGrid::for_lmax(lmax, 4.0).unwrap()).unwrap();
        let mp = s.mass_properties();
        let e = (rel(mp.volume, v), rel(mp.inertia[0][0], ixx));
        eprintln!("smooth cube eps 0.25 lmax {lmax}: V {:.3e} Ixx {:.3e}", e.0, e.1);
        assert!(e.0 < last.0 && e.1 < last.1, "errors must fall with lmax");
        let asym = rel(mp.inertia[1][1], mp.inertia[0][0]).max(rel(mp.inertia[2][2], mp.inertia[0][0]));
        assert!(asym < 1e-6, "cubic symmetry of the fitted series: {asym:e}");
        last = e;
    }
    assert!(last.0 < 2e-3 && last.1 < 5e-3, "{last:?}");
}

/// Roundness of the analytic smooth cube: curvature from the implicit formulas, area element
/// `r² dΩ / (u·n)`, κ_is = 1 (the unit ball is the largest inscribed sphere for ε ≤ 1).
fn smooth_cube_roundness_analytic(eps: f64) -> f64 {
    let q = 2.0 / eps;
    let g = GaussLegendreGrid::new(300, 599).unwrap();
    let shape = Shape::SmoothCube { eps };
    let (mut k2, mut w) = (Vec::new(), Vec::new());
    for j in 0..g.nlat {
        for k in 0..g.nlon {
            let u = g.direction(j, k);
            let r = shape.radius(g.theta(k), g.phi(j));
            let p = u.map(|x| r * x);
            let (_, kappa2) = power_surface_principal(q, p);
            let gr: Vec<f64> = p.iter().map(|&x| x.abs().powf(q - 1.0) * x.signum()).collect();
            let gn = (gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]).sqrt();
            let un = (u[0] * gr[0] + u[1] * gr[1] + u[2] * gr[2]) / gn;
            k2.push(kappa2);
            w.push(g.weight(j) * r * r / un);
        }
    }
    roundness(&k2, &w, 1.0)
}

#[test]
fn smooth_cube_roundness_starts_at_one_and_falls() {
    let mut last = (f64::INFINITY, f64::INFINITY);
    for eps in [1.0, 0.8, 0.6, 0.45, 0.35] {
        let ra = smooth_cube_roundness_analytic(eps);
        let d = describe_sh(&Shape::SmoothCube { eps }.coefficients(25, 4.0).unwrap(), &ShOptions::default()).unwrap();
        eprintln!("smooth cube eps {eps}: roundness analytic {ra:.4}, SH(25) {:.4}, inscribed {:.6}", d.roundness, d.inscribed_radius);
        if eps == 1.0 {
            assert!((ra - 1.0).abs() < 1e-9 && (d.roundness - 1.0).abs() < 1e-9, "{ra} {}", d.roundness);
        }
        assert!(ra < last.0 || eps == 1.0 && ra <= last.0, "analytic roundness falls with eps");
        assert!(d.roundness < last.1, "SH roundness falls with eps");
        last = (ra, d.roundness);
    }
}

// ---------------------------------------------------------------- meshes and oracles

/// A closed superquadric mesh: the geodesic sphere's vertices pushed to r(θ, φ).
fn superquadric_mesh(seed: u64) -> Mesh {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let s = Shape::Superquadric {
        a: rng.gen_range(0.5..2.0),
        re: rng.gen_range(0.5..1.0),
        rf: rng.gen_range(0.5..1.0),
        e1: rng.gen_range(0.4..1.5),
        e2: rng.gen_range(0.4..1.5),
    };
    let mut m = s.mesh(14).unwrap();
    let rot = rotation(rng.gen_range(0.0..6.0), rng.gen_range(0.0..6.0), rng.gen_range(0.0..6.0));
    m.transform(&rot, [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)]);
    m
}

fn rotation(ax: f64, ay: f64, az: f64) -> [[f64; 3]; 3] {
    let (sx, cx) = ax.sin_cos();
    let (sy, cy) = ay.sin_cos();
    let (sz, cz) = az.sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    mul(&rz, &mul(&ry, &rx))
}
fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn stone_shells() -> Vec<(String, Mesh)> {
    let Some(dir) = shared_data("stones") else { return Vec::new() };
    (1..=5)
        .map(|i| {
            let m = shgrain::io::mesh::read_mesh(&dir.join(format!("stone-{i}.stl"))).unwrap();
            let (s, _) = shgrain::mesh::triage::outer_shell(&m, &Default::default()).unwrap();
            (format!("stone-{i}"), s)
        })
        .collect()
}

fn oracle_python() -> Option<PathBuf> {
    let root = std::env::var("SHGRAIN_VENVS").unwrap_or_else(|_| "/opt/shgrain-venvs".into());
    let py = PathBuf::from(root).join("oracle/bin/python");
    if py.exists() {
        Some(py)
    } else {
        crate::common::skip(format_args!("{} is absent (run .ci/install-oracle.sh)", py.display()));
        None
    }
}

fn oracle(py: &Path, mesh: &Mesh, dir: &Path, name: &str) -> serde_json::Value {
    let p = dir.join(format!("{name}.ply"));
    shgrain::io::mesh::write_mesh(&p, mesh).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/desc/oracle_measures.py");
    let out = std::process::Command::new(py).arg(script).arg(&p).output().unwrap();
    assert!(out.status.success(), "oracle failed on {name}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn mesh_descriptors_match_meshlab_and_scipy() {
    let Some(py) = oracle_python() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let mut cases: Vec<(String, Mesh)> = Vec::new();
    for (n, s, t) in [(3, 1.0, [0.0; 3]), (10, 2.5, [1.0, -2.0, 3.0])] {
        let mut m = geodesic_sphere(n);
        m.transform(&[[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]], t);
        cases.push((format!("icosphere-{n}"), m));
    }
    for seed in 0..3 {
        cases.push((format!("superquadric-{seed}"), superquadric_mesh(seed)));
    }
    // the stones lie ~4 m from the origin and are 0.1 m across: MeshLab accumulates moments
    // about the origin and loses ~(4/0.1)² in precision there, so they are compared after a
    // translation (by a round number) to near the origin
    for (n, mut m) in stone_shells() {
        let c = shgrain::mesh::mass::mass_properties(&m).centroid.map(|x| (x * 100.0).round() / 100.0);
        m.transform(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], c.map(|x| -x));
        cases.push((n, m));
    }
    for (name, m) in &cases {
        let o = oracle(&py, m, tmp.path(), name);
        let d = describe_mesh(m).unwrap();
        let f = |k: &str| o[k].as_f64().unwrap();
        let v3 = |k: &str| -> Vec<f64> { o[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
        assert!(rel(d.volume, f("volume")) < 1e-9, "{name} volume {} vs {}", d.volume, f("volume"));
        assert!(rel(d.area, f("area")) < 1e-7, "{name} area {} vs {}", d.area, f("area"));
        let size = d.semi_axes[2];
        for (a, b) in d.centroid.iter().zip(v3("com")) {
            assert!((a - b).abs() < 1e-9 * size, "{name} centroid {a} vs {b}");
        }
        let it: Vec<Vec<f64>> =
            o["inertia"].as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect();
        let scale = d.moments[0];
        for i in 0..3 {
            for j in 0..3 {
                assert!((d.inertia[i][j] - it[i][j]).abs() < 1e-9 * scale, "{name} I[{i}][{j}] {} vs {}", d.inertia[i][j], it[i][j]);
            }
        }
        let am = v3("axis_momenta");
        for k in 0..3 {
            assert!((d.moments[k] - am[2 - k]).abs() < 1e-9 * scale, "{name} moment {k}: {} vs {}", d.moments[k], am[2 - k]);
        }
        // principal axes (rows of pca, ascending) up to sign, where the moments are distinct
        let pca: Vec<Vec<f64>> =
            o["pca"].as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect();
        for k in 0..3 {
            let gap = (0..3).filter(|&l| l != k).map(|l| (d.moments[k] - d.moments[l]).abs()).fold(f64::INFINITY, f64::min);
            if gap > 1e-3 * scale {
                let dotp: f64 = (0..3).map(|c| d.axes[k][c] * pca[2 - k][c]).sum();
                assert!((dotp.abs() - 1.0).abs() < 1e-7, "{name} axis {k}: |cos| = {}", dotp.abs());
            }
        }
        assert!(rel(d.hull_volume, f("hull_meshlab")) < 1e-9, "{name} hull {} vs MeshLab {}", d.hull_volume, f("hull_meshlab"));
        assert!(rel(d.hull_volume, f("hull_scipy")) < 1e-9, "{name} hull {} vs scipy {}", d.hull_volume, f("hull_scipy"));
        eprintln!("{name}: V, S, COM, I, hull agree with MeshLab/scipy");
    }
}

fn scalar_descriptors(d: &Descriptors) -> Vec<(&'static str, f64)> {
    vec![
        ("volume", d.volume),
        ("area", d.area),
        ("I1", d.moments[0]),
        ("I2", d.moments[1]),
        ("I3", d.moments[2]),
        ("a", d.semi_axes[0]),
        ("b", d.semi_axes[1]),
        ("c", d.semi_axes[2]),
        ("EI", d.ei),
        ("FI", d.fi),
        ("sphericity", d.sphericity),
        ("convexity", d.convexity),
        ("inscribed_radius", d.inscribed_radius),
        ("roundness", d.roundness),
        ("mean_H", d.mean_h),
        ("mean_K", d.mean_k),
        ("gauss_bonnet", d.gauss_bonnet),
    ]
}

#[test]
fn descriptors_are_invariant_under_rigid_motion_and_scale() {
    for seed in [11, 12] {
        let m = superquadric_mesh(seed);
        let d0 = describe_mesh(&m).unwrap();
        let mut moved = m.clone();
        let r = rotation(0.7, -1.3, 2.1);
        let t = [3.0, -1.0, 7.5];
        moved.transform(&r, t);
        let d1 = describe_mesh(&moved).unwrap();
        for ((n, a), (_, b)) in scalar_descriptors(&d0).iter().zip(scalar_descriptors(&d1)) {
            assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-300), "seed {seed}: {n} {a} vs {b} after a rigid motion");
        }
        let c1: Vec<f64> = (0..3).map(|i| (0..3).map(|k| r[i][k] * d0.centroid[k]).sum::<f64>() + t[i]).collect();
        for i in 0..3 {
            assert!((c1[i] - d1.centroid[i]).abs() < 1e-9 * d0.semi_axes[2]);
        }
        let s = 2.5;
        let mut scaled = m.clone();
        scaled.transform(&[[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]], [0.0; 3]);
        let d2 = describe_mesh(&scaled).unwrap();
        let power = |n: &str| match n {
            "volume" => 3,
            "area" => 2,
            "I1" | "I2" | "I3" => 5,
            "a" | "b" | "c" | "inscribed_radius" => 1,
            "mean_H" => -1,
            "mean_K" => -2,
            _ => 0,
        };
        for ((n, a), (_, b)) in scalar_descriptors(&d0).iter().zip(scalar_descriptors(&d2)) {
            let e = a * s.powi(power(n));
            assert!((e - b).abs() <= 1e-9 * e.abs(), "seed {seed}: {n} {b} vs {e} after scaling by {s}");
        }
    }
    // SH form: scaling the coefficients scales the surface
    let co = Shape::Superquadric { a: 1.0, re: 0.8, rf: 0.7, e1: 0.9, e2: 1.1 }.coefficients(12, 4.0).unwrap();
    let d0 = describe_sh(&co, &ShOptions::default()).unwrap();
    let mut c2 = co.clone();
    // a dyadic factor keeps every grid node and simplex step exact, so the inscribed-sphere
    // search takes the same path (roundness jumps when a node enters the corner set)
    c2.values.iter_mut().for_each(|v| *v *= 2.0);
    let d2 = describe_sh(&c2, &ShOptions::default()).unwrap();
    for ((n, a), (_, b)) in scalar_descriptors(&d0).iter().zip(scalar_descriptors(&d2)) {
        if ["EI", "FI", "sphericity", "convexity", "roundness", "gauss_bonnet"].contains(n) {
            assert!((a - b).abs() <= 1e-9 * a.abs(), "SH {n}: {a} vs {b} after scaling");
        }
    }
}

#[test]
fn bad_input_is_refused_with_a_reason() {
    // open: one triangle removed
    let mut open = geodesic_sphere(4);
    open.triangles.pop();
    let e = describe_mesh(&open).unwrap_err().to_string();
    assert!(e.contains("edge") && e.contains("closed"), "{e}");
    // inside-out
    let mut inv = geodesic_sphere(4);
    inv.flip();
    let e = describe_mesh(&inv).unwrap_err().to_string();
    assert!(e.contains("inside-out"), "{e}");
    // zero volume: a closed two-sided triangle
    let flat = Mesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2], [0, 2, 1]]).unwrap();
    let e = describe_mesh(&flat).unwrap_err().to_string();
    assert!(e.contains("no volume"), "{e}");
    // self-intersecting: a vertex pushed through the far side (closed, outward, positive volume)
    let mut si = geodesic_sphere(8);
    let top = (0..si.positions.len()).max_by(|&a, &b| si.positions[a][2].total_cmp(&si.positions[b][2])).unwrap();
    si.positions[top] = [0.01, 0.02, -1.5];
    assert!(shgrain::mesh::mass::mass_properties(&si).volume > 0.0);
    let e = describe_mesh(&si).unwrap_err().to_string();
    assert!(e.contains("self-intersecting") && e.contains("faces "), "{e}");
    // SH form with r < 0 somewhere
    let mut c = Shape::Sphere { r: 1.0 }.coefficients(4, 2.0).unwrap();
    c.values[2] = 5.0;
    let e = describe_sh(&c, &ShOptions::default()).unwrap_err().to_string();
    assert!(e.contains("star-shaped"), "{e}");
}

// ---------------------------------------------------------------- shared data

#[test]
fn fdot57_volume_area_and_gauss_bonnet_match_nist() {
    let Some(dir) = shared_data("fdot57") else { return };
    let text = std::fs::read_to_string(dir.join("FDOT-57-geom.dat")).unwrap();
    let mut bad = Vec::new();
    let mut bad_gb = Vec::new();
    let (mut gb_near_one, mut gb_near_nist) = (0, 0);
    let mut n = 0;
    for l in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = l.split_whitespace().collect();
        let num = |i: usize| f[i].parse::<f64>().unwrap();
        let (name, v, s, nnn, gb) = (f[0], num(7), num(8), num(12) as usize, num(13));
        let c = shgrain::io::anm::read_anm(&dir.join(name)).unwrap().truncated(nnn);
        let surf = ShSurface::new(&c, SurfaceGrid::for_lmax(nnn, 12.0).unwrap()).unwrap();
        let vol = surf.mass_properties().volume;
        let area = surf.area();
        let ik: f64 = surf.curv.iter().zip(&surf.area_weight).map(|(k, w)| k.k * w).sum::<f64>() / (4.0 * PI);
        // Gauss–Bonnet: exactly 1 for a closed genus-0 surface; NIST's column is its own
        // quadrature of the same integral
        if (ik - 1.0).abs() < 1e-2 {
            gb_near_one += 1;
        }
        if (ik - gb).abs() < 5e-2 {
            gb_near_nist += 1;
        }
        if (ik - gb).abs() >= 1e-2 {
            bad_gb.push(format!("{name} (ours {ik:.5}, NIST {gb:.5})"));
        }
        if rel(vol, v) > 1e-4 || rel(area, s) > 1e-4 {
            bad.push(format!("{name} (V {:.1e}, S {:.1e})", rel(vol, v), rel(area, s)));
        }
        n += 1;
    }
    assert_eq!(n, 95);
    eprintln!("fdot57: {} of 95 grains outside 1e-4 in V or S: {bad:?}", bad.len());
    assert!(bad.len() <= 5, "{bad:?}");
    eprintln!("fdot57: {} of 95 Gauss–Bonnet values differ from NIST's by ≥ 1e-2: {bad_gb:?}", bad_gb.len());
    // NIST's column scatters by up to ±5% around the exact value 1 (Gauss–Bonnet for a
    // regular radial surface): it is a coarse quadrature, not a reference to 1e-2. Ours, on the
    // grid of oversampling 12, is within 1e-2 of 1 for 93 grains; the rest have sharp ridges
    // (huge |K| on a few nodes: H-00001, L-00002) that even this grid under-resolves.
    eprintln!("fdot57: Gauss–Bonnet within 1e-2 of 1: {gb_near_one}/95; within 5e-2 of NIST: {gb_near_nist}/95");
    assert!(gb_near_one >= 93 && gb_near_nist >= 90, "{gb_near_one} {gb_near_nist}");
}

#[test]
#[allow(clippy::excessive_precision)] // reference values as recorded (17 significant digits + 1)
fn stone_hulls_are_qhulls() {
    // Qhull 2020.2 (the qhull crate 0.4.1, option Qt: the hull shgrain used until 2026-12-17)
    // on the outer shells' vertices, printed with 17 digits: volume (m³), area (m²), triangles
    let qhull = [
        (3.57197689743425260e-4, 2.88374944451657879e-2, 1046),
        (7.73930900057759157e-4, 4.75222655583451559e-2, 1540),
        (5.68879187730105115e-4, 3.57974561160154456e-2, 1834),
        (4.08906908252584149e-4, 2.89968188684600787e-2, 1556),
        (7.14892985043780551e-4, 4.55022434264387640e-2, 1854),
    ];
    let stones = stone_shells();
    for ((name, m), (v, s, nt)) in stones.iter().zip(qhull) {
        let h = shgrain::descriptors::hull::convex_hull(&m.positions).unwrap();
        assert!(rel(h.volume, v) < 1e-13, "{name}: hull volume {} vs Qhull {v}", h.volume);
        assert!(rel(h.area, s) < 1e-13, "{name}: hull area {} vs Qhull {s}", h.area);
        assert_eq!(h.triangles.len(), nt, "{name}");
    }
}

#[test]
fn self_intersection_check_has_no_false_positives_on_stones_and_a_100k_face_sphere() {
    use shgrain::mesh::selfintersect::self_intersections;
    let big = geodesic_sphere(71);
    assert!(big.triangles.len() > 100_000);
    let t = std::time::Instant::now();
    assert!(self_intersections(&big, 1).is_empty());
    eprintln!("self-intersection check, {} faces: {:.3} s", big.triangles.len(), t.elapsed().as_secs_f64());
    for (name, m) in &stone_shells() {
        let t = std::time::Instant::now();
        assert!(self_intersections(m, 1).is_empty(), "{name}: {:?}", self_intersections(m, 1));
        eprintln!("{name}: {} faces clean in {:.3} s", m.triangles.len(), t.elapsed().as_secs_f64());
    }
}

#[test]
fn stones_sh_descriptors_move_toward_the_mesh() {
    let stones = stone_shells();
    let mut worse = Vec::new();
    for (name, m) in &stones {
        let dm = describe_mesh(m).unwrap();
        let mut errs = Vec::new();
        for lmax in [10, 20, 30] {
            let fit = shgrain::fit::fit_mesh(m, &shgrain::fit::FitOptions { lmax, ..Default::default() }).unwrap();
            let d = describe_sh(&fit.coeffs, &ShOptions::default()).unwrap();
            errs.push([
                rel(d.volume, dm.volume),
                rel(d.area, dm.area),
                rel(d.semi_axes[0], dm.semi_axes[0]),
                rel(d.semi_axes[1], dm.semi_axes[1]),
                rel(d.semi_axes[2], dm.semi_axes[2]),
                rel(d.convexity, dm.convexity),
            ]);
        }
        eprintln!("{name}: relative errors (V, S, a, b, c, convexity) at lmax 10/20/30: {errs:?}");
        for (k, what) in ["volume", "area", "a", "b", "c", "convexity"].iter().enumerate() {
            if !(errs[2][k] < errs[0][k] || errs[2][k] < 1e-3) {
                worse.push(format!("{name} {what}: {:.2e} at 10, {:.2e} at 30", errs[0][k], errs[2][k]));
            }
        }
    }
    eprintln!("stones: not closer at lmax 30 than at 10: {worse:?}");
    // stone-1's outer shell has handles (genus 5: ∫K dA = −8π) and overhangs: its SH form is
    // the outermost-crossing radius, which fills the tunnels, so its volume and size settle
    // above the mesh's instead of converging to them
    assert!(worse.iter().all(|w| w.starts_with("stone-1 ")), "{worse:?}");
}

#[test]
fn describe_command_writes_the_issue_columns_and_lists_failures() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a.ply");
    let mut m = geodesic_sphere(6);
    m.transform(&[[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]], [0.0; 3]);
    shgrain::io::mesh::write_mesh(&a, &m).unwrap();
    let bad = tmp.path().join("bad.stl");
    std::fs::write(&bad, b"not a mesh").unwrap();
    let out = tmp.path().join("d.csv");
    let st = std::process::Command::new(shgrain_bin())
        .args(["describe"])
        .arg(&a)
        .arg(&bad)
        .arg("-o")
        .arg(&out)
        .args(["--repr", "both", "--lmax", "8"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(1), "one input failed");
    assert!(String::from_utf8_lossy(&st.stderr).contains("bad.stl"));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap();
    assert!(head.starts_with(
        "name,repr,volume,area,cx,cy,cz,I1,I2,I3,a,b,c,EI,FI,sphericity,convexity,inscribed_radius,roundness,mean_H,mean_K,gauss_bonnet"
    ));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0][0], rows[0][1], rows[1][1]), ("a.ply", "mesh", "sh"));
    let v: f64 = rows[0][2].parse().unwrap();
    assert!(rel(v, shgrain::mesh::mass::mass_properties(&m).volume) < 1e-15);
    let vs: f64 = rows[1][2].parse().unwrap();
    assert!(rel(vs, v) < 1e-2, "SH fit volume {vs} vs mesh {v}");
}

#[test]
fn convergence_command_tables_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("c.csv");
    let svg = tmp.path().join("c.svg");
    let st = std::process::Command::new(shgrain_bin())
        .args(["convergence", "ellipsoid:1,1,2", "--lmax", "4,8,12"])
        .arg("-o")
        .arg(&csv)
        .arg("--plot")
        .arg(&svg)
        .output()
        .unwrap();
    // the plot font is embedded: no system font is needed (tests/ship checks that with fonts hidden)
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> = text.lines().skip(2).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 3);
    // volume error (column 1) falls with lmax and matches the direct computation at lmax 12
    assert!(rows[0][1] > rows[1][1] && rows[1][1] > rows[2][1], "{rows:?}");
    let d = describe_sh(&Shape::Ellipsoid { a: 1.0, b: 1.0, c: 2.0 }.coefficients(12, 4.0).unwrap(), &ShOptions::default()).unwrap();
    assert!(rel(rows[2][1], rel(d.volume, 8.0 * PI / 3.0)) < 1e-2);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // a bad spec is a usage error (exit 2, the CLI's rule: ARCHITECTURE.md "One CLI idiom"), not a panic
    let st = std::process::Command::new(shgrain_bin()).args(["convergence", "cube:1"]).output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("unknown shape"));
}

/// The documented accuracy of the SH inscribed sphere and convexity on random grains (the
/// spectrum of `bench/make_grains.py`: c₀ = √(4π), c_lm ~ N(0, (0.06/l)²), L = 20, seeded), at
/// the default grid. Inscribed radius: never above the distance from its centre to a dense
/// sample of the series (320k points, an upper bound of the true distance) and within the
/// sample's resolution (2e-5) below it. Convexity: within 4e-4 of a dense-grid reference
/// (nlat 252, extrapolated), while the raw grid ratio is more than 1e-3 off. Figures are
/// printed (`-- --nocapture`) for docs/desc.md.
#[test]
fn random_grains_inscribed_radius_and_convexity_are_accurate() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20);
    let l = 20;
    for g in 0..4 {
        let mut c = shgrain::sh::Coeffs::zeros(l, shgrain::sh::FrameKind::Input);
        c.values[0] = (4.0 * PI).sqrt();
        for i in 1..c.values.len() {
            let deg = (i as f64).sqrt().floor();
            c.values[i] = Normal::new(0.0, 0.06 / deg).unwrap().sample(&mut rng);
        }
        let d = describe_sh(&c, &ShOptions::default()).unwrap();
        let dense = ShSurface::new(&c, SurfaceGrid { lmax: l, nlat: 400, nlon: 799 }).unwrap();
        let brute = dense
            .curv
            .iter()
            .map(|v| (0..3).map(|a| (v.point[a] - d.inscribed_center[a]).powi(2)).sum::<f64>())
            .fold(f64::INFINITY, f64::min)
            .sqrt();
        let (reference, _) = ShSurface::new(&c, SurfaceGrid { lmax: l, nlat: 252, nlon: 503 }).unwrap().convexity().unwrap();
        let (_, raw) =
            ShSurface::new(&c, SurfaceGrid::for_lmax(l, ShOptions::default().oversampling).unwrap()).unwrap().convexity().unwrap();
        eprintln!(
            "grain {g}: radius {:.6} − dense distance {:+.1e}; convexity {:.6} − reference {:+.1e} (raw grid ratio {:+.1e})",
            d.inscribed_radius,
            d.inscribed_radius - brute,
            d.convexity,
            d.convexity - reference,
            raw - reference
        );
        assert!(
            d.inscribed_radius <= brute + 1e-12 && d.inscribed_radius > brute - 2e-5,
            "grain {g}: radius {} vs {brute}",
            d.inscribed_radius
        );
        assert!((d.convexity - reference).abs() < 4e-4, "grain {g}: convexity {} vs {reference}", d.convexity);
        assert!((raw - reference).abs() > 1e-3, "grain {g}: raw ratio {raw} vs {reference}");
    }
}
