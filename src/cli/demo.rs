//! `shgrain demo`: the main job on built-in grains, with no input files.
//!
//! Analytic grains (sphere, ellipsoid, superquadric box, smooth cube, a bumpy grain) are
//! meshed with about 80k triangles and written as STL; each file is read back, triaged,
//! fitted at lmax 20 and reconstructed; a summary compares volumes and energy spectra with the
//! analytic truth. Then the population pipeline runs on a built-in manufactured population
//! (200 superquadric boxes, thesis Table 4.2), through the same command functions a user
//! calls: `analyze`, `model fit` for the four models, `sample`, `compare` (manifold distance on
//! the first 10 grains of each set), and finally
//! `clump` and `export-dem` for LIGGGHTS, YADE and LAMMPS on 20 virtual grains. Every output
//! lands in the demo folder; `report.md` there lists them with each step's wall and CPU time.

use super::common::{ensure_dir, process_cpu_seconds, Finished, Outcome};
use crate::fit::{FitOptions, Fitter};
use crate::io::coeffs::{write_coeff_table, CoeffTable};
use crate::io::mesh::{read_mesh, write_mesh};
use crate::mesh::mass::mass_properties;
use crate::mesh::triage::{outer_shell, TriageRules};
use crate::reconstruct::reconstruct;
use crate::sh::analytic::Shape;
use crate::sh::filter::energy_spectrum;
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `shgrain demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder for the demo's files.
    #[arg(short, long, default_value = "shgrain-demo")]
    pub output: PathBuf,
    /// Geodesic resolution of the input meshes (20 n^2 triangles; 64 gives 81,920).
    #[arg(long, default_value_t = 64)]
    pub resolution: usize,
    /// Grains of the manufactured population used by the statistics part.
    #[arg(long, default_value_t = 200)]
    pub population: usize,
    /// Stop after the mesh -> SH -> mesh part (no statistics, models, clumps or DEM files).
    #[arg(long)]
    pub core_only: bool,
}

/// The built-in grains: name and shape.
pub fn demo_shapes() -> Vec<(&'static str, Shape)> {
    vec![
        ("sphere", Shape::Sphere { r: 1.0 }),
        ("ellipsoid", Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 }),
        ("box", Shape::Superquadric { a: 1.0, re: 0.7, rf: 0.8, e1: 0.4, e2: 0.4 }),
        ("smooth-cube", Shape::SmoothCube { eps: 0.5 }),
        ("diamond", Shape::Superquadric { a: 1.0, re: 0.8, rf: 0.9, e1: 1.5, e2: 1.5 }),
    ]
}

/// Runs `shgrain demo`.
pub fn run(a: DemoArgs) -> Outcome {
    demo(&a).map(|()| Finished::AllOk)
}

fn demo(a: &DemoArgs) -> crate::Result<()> {
    let dir = ensure_dir(&a.output)?;
    let meshes = ensure_dir(&dir.join("meshes"))?;
    let recon = ensure_dir(&dir.join("reconstructed"))?;
    let fitter = Fitter::new(FitOptions::default())?;
    let mut table: Option<CoeffTable> = None;
    println!("shgrain demo: analytic grains -> STL -> triage -> SH (lmax 20) -> mesh; files in {}", dir.display());
    println!(
        "{:<12} {:>9} {:>12} {:>12} {:>12} {:>11} {:>10} {:>9}",
        "grain", "triangles", "V exact", "dV mesh", "dV recon", "E(20)/E(0)", "max dE(l)", "non-star"
    );
    let mut log = StepLog::default();
    for (name, shape) in demo_shapes() {
        let clock = log.start();
        // a mesh file, as a scanner would give it, posed away from the origin
        let mut m = shape.mesh(a.resolution)?;
        m.transform(&[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [3.0, -2.0, 1.0]);
        let path = meshes.join(format!("{name}.stl"));
        write_mesh(&path, &m)?;
        let read = read_mesh(&path)?;
        let (shell, _) = outer_shell(&read, &TriageRules::default())?;
        let fit = fitter.fit(&shell)?;
        let r = reconstruct(&fit.coeffs, 40)?;
        write_mesh(&recon.join(format!("{name}.stl")), &fit.frame.unapply(&r))?;
        let exact = shape.coefficients(20, 4.0)?;
        let (ef, ee) = (energy_spectrum(&fit.coeffs.values), energy_spectrum(&exact.values));
        let de = ef.iter().zip(&ee).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / ee[0];
        let v = shape.volume();
        println!(
            "{:<12} {:>9} {:>12.6} {:>12.2e} {:>12.2e} {:>11.2e} {:>10.2e} {:>8.2}%",
            name,
            shell.n_triangles(),
            v,
            mass_properties(&shell).volume / v - 1.0,
            mass_properties(&r).volume / v - 1.0,
            ef[20] / ef[0],
            de,
            100.0 * fit.multi_fraction
        );
        let t = table.get_or_insert_with(|| CoeffTable::new(fit.coeffs.conventions.clone()));
        t.push(name.to_string(), &fit.coeffs)?;
        log.done(
            clock,
            format!("grain {name}"),
            format!("(built in) mesh {} triangles -> STL -> read -> triage -> fit lmax 20 -> reconstruct", shell.n_triangles()),
            true,
        );
    }
    if let Some(t) = &table {
        write_coeff_table(&dir.join("coeffs.csv"), t)?;
    }
    println!("dV: relative volume error against the exact shape; max dE(l): largest error of the energy spectrum (rotation-invariant) relative to E(0)");
    println!("wrote {}/meshes/*.stl, {}/reconstructed/*.stl, {}/coeffs.csv (+ .json sidecar)", dir.display(), dir.display(), dir.display());
    let res = if a.core_only { Ok(()) } else { population_pipeline(&dir, a.population, &mut log) };
    let rp = dir.join("report.md");
    crate::io::atomic::write_text(&rp, log.report(a.core_only).as_bytes())?;
    println!("{}", log.totals());
    if res.is_ok() {
        println!("demo: all steps done; summary in {}", rp.display());
    }
    res
}

/// The demo's steps with their wall and CPU times, for `report.md`.
#[derive(Default)]
struct StepLog {
    /// (step, command, ok, wall s, CPU s)
    rows: Vec<(String, String, bool, f64, Option<f64>)>,
    started: Option<(Instant, Option<f64>)>,
}

impl StepLog {
    /// Starts a step's clocks (and the whole demo's, on the first call).
    fn start(&mut self) -> (Instant, Option<f64>) {
        let now = (Instant::now(), process_cpu_seconds());
        self.started.get_or_insert(now);
        now
    }

    /// Records a finished step and prints its times.
    fn done(&mut self, (t0, c0): (Instant, Option<f64>), step: String, command: String, ok: bool) {
        let wall = t0.elapsed().as_secs_f64();
        let cpu = c0.zip(process_cpu_seconds()).map(|(a, b)| b - a);
        println!("demo: {step}: {wall:.2} s wall, {} CPU", cpu.map_or("n/a".into(), |c| format!("{c:.2} s")));
        self.rows.push((step, command, ok, wall, cpu));
    }

    /// The whole demo's wall and CPU time so far.
    fn totals(&self) -> String {
        let Some((t0, c0)) = self.started else { return String::new() };
        let cpu = c0.zip(process_cpu_seconds()).map_or("n/a".into(), |(a, b)| format!("{:.1} s", b - a));
        format!("demo: total {:.1} s wall, {cpu} CPU", t0.elapsed().as_secs_f64())
    }

    /// `report.md`: every step with its command, status and times, then the outputs.
    fn report(&self, core_only: bool) -> String {
        let mut r = String::from(
            "# shgrain demo report\n\nTimes: wall clock and CPU (user + system, all threads) of each step in this process.\n\n| step | command | status | wall s | CPU s |\n| --- | --- | --- | --- | --- |\n",
        );
        for (step, cmd, ok, wall, cpu) in &self.rows {
            let cpu = cpu.map_or("n/a".into(), |c| format!("{c:.2}"));
            let cmd = if cmd.starts_with("(built in)") { cmd.clone() } else { format!("`shgrain {cmd}`") };
            r.push_str(&format!("| {step} | {cmd} | {} | {wall:.2} | {cpu} |\n", if *ok { "ok" } else { "failed" }));
        }
        let wall: f64 = self.rows.iter().map(|r| r.3).sum();
        let cpu: Option<f64> = self.rows.iter().map(|r| r.4).sum();
        r.push_str(&format!("| **total** | | | **{wall:.1}** | **{}** |\n", cpu.map_or("n/a".into(), |c| format!("{c:.1}"))));
        r.push_str("\nOutputs: `meshes/` (the analytic grains as STL), `reconstructed/` (their lmax-20 reconstructions), `coeffs.csv` (fitted analytic grains)");
        if !core_only {
            r.push_str(", `population/` (manufactured boxes with their true parameters), `analysis/` (PCA, clustering, tests, plots), `models/`, `virtual/`, `compare/<model>/` (distances, histograms, manifold distance), `clumps/` (sphere clumps + quality.csv), `dem/<code>/` (templates and ready-to-run inputs)");
        }
        r.push_str(".\n");
        r
    }
}

/// Grains of each set whose manifold distance `compare` computes in the demo (its default is
/// 200): about 0.7 s CPU per grain on the project's machine, so 10 real + 10 virtual grains per
/// model keep the four comparisons near 55 s CPU of the demo's one minute.
const MANIFOLD_GRAINS: usize = 10;

/// The statistics → models → virtual grains → clumps → DEM part, as a chain of commands.
fn population_pipeline(dir: &Path, n: usize, log: &mut StepLog) -> crate::Result<()> {
    let d = |s: &str| dir.join(s).display().to_string();
    let real = d("population/boxes.csv");
    let n_s = n.to_string();
    let mut steps: Vec<(String, Vec<String>)> = vec![
        ("manufacture".into(), vec!["manufacture", "box", "-n", &n_s, "--seed", "1", "-o", &real].into_iter().map(String::from).collect()),
        ("analyze".into(), vec!["analyze".to_string(), real.clone(), "-o".into(), d("analysis"), "--seed".into(), "1".into()]),
    ];
    for m in ["gaussian", "nataf", "kde", "mkde"] {
        let model = d(&format!("models/{m}.json"));
        let virt = d(&format!("virtual/{m}.csv"));
        steps.push((
            format!("model fit {m}"),
            vec!["model", "fit", &real, "--model", m, "--variance", "0.99", "--seed", "1", "-o", &model]
                .into_iter()
                .map(String::from)
                .collect(),
        ));
        steps.push((
            format!("sample {m}"),
            vec!["sample", &model, "-n", &n_s, "--seed", "2", "-o", &virt].into_iter().map(String::from).collect(),
        ));
        steps.push((
            format!("compare {m}"),
            vec![
                "compare".to_string(),
                real.clone(),
                virt,
                "-o".into(),
                d(&format!("compare/{m}")),
                "--manifold-max".into(),
                MANIFOLD_GRAINS.to_string(),
            ],
        ));
    }
    let dem_grains = d("virtual/for-dem.csv");
    steps.push((
        "sample for DEM".into(),
        vec![
            "sample".to_string(),
            d("models/mkde.json"),
            "-n".into(),
            "20".into(),
            "--seed".into(),
            "3".into(),
            "-o".into(),
            dem_grains.clone(),
        ],
    ));
    steps.push(("clump".into(), vec!["clump".to_string(), dem_grains, "-o".into(), d("clumps"), "--spheres".into(), "12".into()]));
    for f in ["liggghts", "yade", "lammps"] {
        steps.push((
            format!("export-dem {f}"),
            vec![
                "export-dem".to_string(),
                "--format".into(),
                f.into(),
                d("clumps"),
                "-o".into(),
                d(&format!("dem/{f}")),
                "--assembly".into(),
                "20".into(),
                "--seed".into(),
                "4".into(),
            ],
        ));
    }
    for d in ["population", "models", "virtual"] {
        ensure_dir(&dir.join(d))?;
    }
    for (name, words) in &steps {
        println!("demo: shgrain {}", words.join(" "));
        let clock = log.start();
        let rc = super::run_words(words);
        log.done(clock, name.clone(), words.join(" "), rc == 0);
        if rc != 0 {
            return Err(crate::Error::Numeric(format!("demo step `{name}` failed (exit {rc}); see the messages above")));
        }
    }
    Ok(())
}
