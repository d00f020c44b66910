//! `shgrain clump`: sphere clumps of grains (meshes or SH coefficients) with a quality table.

use crate::cli::batch::{report_failures, run_batch};
use crate::clump::{clump_mesh, Clump, ClumpOptions, Method, Target};
use crate::error::Result;
use crate::sh::Coeffs;
use crate::Mesh;
use clap::{Args, ValueEnum};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Centre selection rule (see `shgrain::clump`).
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum MethodArg {
    /// Deepest point of the not-yet-covered region (CLUMP's Euclidean idea).
    Edt,
    /// Greedy set cover: the inscribed sphere that covers most uncovered volume.
    Coverage,
}

/// Arguments of `shgrain clump`.
#[derive(Args, Debug)]
pub struct ClumpArgs {
    /// Closed meshes (.stl), or SH coefficients (one .csv with its .json sidecar, or .anm files).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder: `<grain>.txt` (x y z r per sphere) and `quality.csv`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// At most N spheres per clump.
    #[arg(long, group = "target")]
    pub spheres: Option<usize>,
    /// Add spheres until |V_clump − V_grain|/V_grain ≤ E.
    #[arg(long, group = "target")]
    pub max_volume_error: Option<f64>,
    /// Add spheres until the mean surface deviation / R_eq ≤ E.
    #[arg(long, group = "target")]
    pub max_surface_error: Option<f64>,
    /// Centre selection rule.
    #[arg(long, value_enum, default_value = "coverage")]
    pub method: MethodArg,
    /// Smallest sphere radius (length units of the input).
    #[arg(long, default_value_t = 0.0)]
    pub min_radius: f64,
    /// All spheres of one radius.
    #[arg(long)]
    pub equal_radius: bool,
    /// Voxels along each grain's longest side.
    #[arg(long, default_value_t = 48)]
    pub voxels: usize,
    /// Most spheres an error target may use.
    #[arg(long, default_value_t = 1000)]
    pub max_spheres: usize,
    /// Write the spheres in the input's own coordinates instead of the principal frame with the
    /// clump's centre of mass at the origin (for overlays and third-party scoring).
    #[arg(long)]
    pub input_frame: bool,
    /// Geodesic resolution n (20·n² triangles) of meshes reconstructed from SH coefficients.
    #[arg(long, default_value_t = 20)]
    pub resolution: usize,
    /// Length unit of the inputs (m, mm, um), recorded in each clump's `<grain>.json` for
    /// `export-dem`; default: the unit in a coefficient sidecar, else unknown.
    #[arg(long, value_parser = crate::cli::export_dem::units_parser())]
    pub units: Option<crate::sh::LengthUnit>,
}

/// One grain to clump.
struct Grain {
    name: String,
    mesh: Mesh,
    coeffs: Option<Coeffs>,
    units: Option<crate::sh::LengthUnit>,
}

/// Runs `shgrain clump`; exit code 0, 1 (some grains failed) or 2 (bad arguments).
pub fn run(a: ClumpArgs) -> i32 {
    let target = match (a.spheres, a.max_volume_error, a.max_surface_error) {
        (Some(n), None, None) => Target::Spheres(n),
        (None, Some(e), None) => Target::MaxVolumeError(e),
        (None, None, Some(e)) => Target::MaxSurfaceError(e),
        _ => {
            eprintln!("shgrain clump: give exactly one of --spheres N, --max-volume-error E, --max-surface-error E");
            return 2;
        }
    };
    let opts = ClumpOptions {
        method: match a.method {
            MethodArg::Edt => Method::Edt,
            MethodArg::Coverage => Method::Coverage,
        },
        target,
        min_radius: a.min_radius,
        equal_radius: a.equal_radius,
        voxels: a.voxels,
        max_spheres: a.max_spheres,
    };
    // fail fast on option errors that do not depend on the grain
    if let Err(e) = crate::clump::generate::check_options(&opts) {
        eprintln!("shgrain clump: {e}");
        return 2;
    }
    let (grains, mut failed) = load_inputs(&a.inputs, a.resolution);
    let out = run_batch(&grains, |g| g.name.clone(), |g| clump_mesh(&g.mesh, &opts));
    failed.extend(out.failed.iter().cloned());
    let mut written = Vec::new();
    if !out.ok.is_empty() {
        if let Err(e) = std::fs::create_dir_all(&a.output) {
            eprintln!("shgrain clump: {}: {e}", a.output.display());
            return 1;
        }
    }
    // files written in parallel (each atomically: the fsyncs overlap), outcomes in input order
    let mut by_name: std::collections::HashMap<&str, &Grain> = std::collections::HashMap::new();
    for g in &grains {
        by_name.entry(g.name.as_str()).or_insert(g);
    }
    let results: Vec<Result<()>> = out
        .ok
        .par_iter()
        .map(|(name, c)| {
            let g = by_name.get(name.as_str());
            let units = a.units.or(g.and_then(|g| g.units));
            write_clump(&a.output, name, c, g.and_then(|g| g.coeffs.as_ref()), a.input_frame, units)
        })
        .collect();
    for ((name, c), r) in out.ok.iter().zip(results) {
        match r {
            Ok(()) => written.push((name.clone(), c.quality)),
            Err(e) => failed.push((name.clone(), e.to_string())),
        }
    }
    if !written.is_empty() {
        if let Err(e) = crate::io::clump::write_quality_csv(&a.output.join("quality.csv"), &written) {
            eprintln!("shgrain clump: {e}");
            return 1;
        }
    }
    let total = grains.len() + failed.len() - out.failed.len();
    let o = crate::cli::batch::BatchOutcome { ok: written, failed };
    if o.failed.is_empty() {
        eprintln!("shgrain clump: {total} clumps in {}", a.output.display());
    }
    report_failures("shgrain clump", &o)
}

fn write_clump(
    dir: &Path,
    name: &str,
    c: &Clump,
    coeffs: Option<&Coeffs>,
    input_frame: bool,
    units: Option<crate::sh::LengthUnit>,
) -> Result<()> {
    let spheres = if input_frame { c.spheres_in_input_frame() } else { c.spheres.clone() };
    crate::io::clump::write_clump_file(&dir.join(format!("{name}.txt")), &spheres)?;
    let rec = crate::io::clump::MassRecord::new(name, &spheres, units, if input_frame { "input" } else { "principal" })?;
    crate::io::clump::write_mass_record(&dir.join(format!("{name}.json")), &rec)?;
    if let Some(k) = coeffs {
        crate::io::anm::write_anm(&dir.join(format!("{name}.anm")), k)?;
    }
    Ok(())
}

/// Grain name from a file or table name: the stem, with characters other than letters,
/// digits, `-`, `_`, `.` replaced by `_`.
fn grain_name(s: &str) -> String {
    let stem = Path::new(s).file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_else(|| s.to_string());
    stem.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect()
}

fn load_inputs(inputs: &[PathBuf], resolution: usize) -> (Vec<Grain>, Vec<(String, String)>) {
    let mut grains = Vec::new();
    let mut failed = Vec::new();
    let is_coeff = |p: &PathBuf| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv") || e.eq_ignore_ascii_case("anm"));
    let (coeff, meshes): (Vec<PathBuf>, Vec<PathBuf>) = inputs.iter().cloned().partition(is_coeff);
    if !coeff.is_empty() {
        match crate::io::coeffs::read_coeff_inputs(&coeff) {
            Ok(t) => {
                // reconstructed in parallel, kept in table order
                let meshes: Vec<_> =
                    (0..t.len()).into_par_iter().map(|i| crate::reconstruct::reconstruct(&t.coeffs(i), resolution)).collect();
                for (i, m) in meshes.into_iter().enumerate() {
                    let name = grain_name(&t.names[i]);
                    match m {
                        Ok(mesh) => grains.push(Grain { name, mesh, coeffs: Some(t.coeffs(i)), units: t.conventions.units }),
                        Err(e) => failed.push((name, e.to_string())),
                    }
                }
            }
            Err(e) => failed.push((coeff.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" "), e.to_string())),
        }
    }
    for p in meshes {
        match read_mesh_input(&p) {
            Ok(mesh) => grains.push(Grain { name: grain_name(&p.to_string_lossy()), mesh, coeffs: None, units: None }),
            Err(e) => failed.push((p.display().to_string(), e.to_string())),
        }
    }
    (grains, failed)
}

/// Reads a grain mesh in any supported format and keeps its outer closed shell, exactly as
/// `shgrain fit` does (`io::mesh::read_mesh` + `mesh::triage::outer_shell`).
pub fn read_mesh_input(p: &Path) -> Result<Mesh> {
    let m = crate::io::mesh::read_mesh(p)?;
    let (shell, _) = crate::mesh::triage::outer_shell(&m, &crate::mesh::triage::TriageRules::default())?;
    Ok(shell)
}
