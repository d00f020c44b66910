//! `shgrain clump`: sphere clumps of grains (meshes or SH coefficients) with a quality table.

use super::common::Outcome;
use crate::cli::batch::{check_unique, csv_output, folder_output, BatchFlags, Run};
use crate::clump::{clump_mesh, Clump, ClumpOptions, Method, Target};
use crate::error::Result;
use crate::sh::Coeffs;
use crate::Error;
use crate::Mesh;
use clap::{Args, ValueEnum};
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
#[derive(Args, Debug, Clone)]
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
    /// Sharding and resuming.
    #[command(flatten)]
    pub batch: BatchFlags,
}

/// One grain to clump.
struct Grain {
    name: String,
    source: Source,
}

/// Where a grain comes from.
enum Source {
    /// Row `i` of a coefficient table.
    Row(std::sync::Arc<crate::io::coeffs::CoeffTable>, usize),
    /// A mesh file.
    MeshFile(PathBuf),
}

impl Grain {
    /// The input, for messages.
    fn input(&self) -> String {
        match &self.source {
            Source::Row(t, i) => format!("row {:?}", t.names[*i]),
            Source::MeshFile(p) => p.display().to_string(),
        }
    }
}

/// Runs `shgrain clump`; exit code 0, 1 (some grains failed) or 2 (bad arguments).
pub fn run(a: ClumpArgs) -> Outcome {
    let target = match (a.spheres, a.max_volume_error, a.max_surface_error) {
        (Some(n), None, None) => Target::Spheres(n),
        (None, Some(e), None) => Target::MaxVolumeError(e),
        (None, None, Some(e)) => Target::MaxSurfaceError(e),
        _ => return Err(Error::Param("give exactly one of --spheres N, --max-volume-error E, --max-surface-error E".into())),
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
    crate::clump::generate::check_options(&opts)?;
    let (grains, mut failed) = load_inputs(&a.inputs);
    check_unique(grains.iter().map(|g| (g.name.clone(), g.input())))?;
    std::fs::create_dir_all(&a.output).map_err(|e| Error::io(&a.output, e))?;
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.batch = BatchFlags::default();
    let run = Run::start("clump", &format!("{v:?}"), &a.output, &a.batch, grains.len(), &[&a.output])?;
    // one unit sphere for every reconstructed row, made by the first (its error, if any, is
    // each row's)
    let rec = std::sync::OnceLock::new();
    // per grain: its mesh, the clump, its files (each written atomically), its quality line
    let out = run.batch(
        &grains,
        |g| g.name.clone(),
        |g| {
            let (mesh, coeffs, units) = match &g.source {
                Source::Row(t, i) => {
                    let rec = rec.get_or_init(|| crate::reconstruct::Reconstructor::new(a.resolution)).as_ref().map_err(Clone::clone)?;
                    let mesh = rec.reconstruct(&t.coeffs(*i))?;
                    (mesh, Some(t.coeffs(*i)), t.conventions.units)
                }
                Source::MeshFile(p) => (read_mesh_input(p)?, None, None),
            };
            let c = clump_mesh(&mesh, &opts)?;
            let files = write_clump(&a.output, &g.name, &c, coeffs.as_ref(), a.input_frame, a.units.or(units))?;
            let mut parts = vec![crate::io::clump::quality_row(&g.name, &c.quality)];
            parts.extend(files);
            Ok(parts)
        },
    );
    failed.extend(out.failed.iter().cloned());
    let mut files = Vec::new();
    let qp = a.output.join("quality.csv");
    let mut outputs = Vec::new();
    run.for_each_done(|_, p| {
        files.extend(p[1..].iter().cloned());
        Ok(())
    })?;
    if !out.ok.is_empty() {
        let d = crate::cli::batch::write_csv(&qp, &format!("{}\n", crate::io::clump::QUALITY_HEADER), |w| {
            run.for_each_done(|_, p| w.write_all(p[0].as_bytes()).map_err(|e| Error::io(&qp, e)))
        })?;
        outputs.push(csv_output("quality", "csv", &qp, d));
    }
    outputs.push(folder_output("output", &a.output, files));
    run.finish(outputs)?;
    let total = out.ok.len() + failed.len();
    let o = crate::cli::batch::BatchOutcome { ok: out.ok, failed };
    if o.failed.is_empty() {
        eprintln!("shgrain clump: {total} clumps in {}", a.output.display());
    }
    Ok(o.report("clump"))
}

/// Writes a grain's clump file, its mass-properties record `<grain>.json` (and its
/// coefficients as `.anm`); returns the file names.
fn write_clump(
    dir: &Path,
    name: &str,
    c: &Clump,
    coeffs: Option<&Coeffs>,
    input_frame: bool,
    units: Option<crate::sh::LengthUnit>,
) -> Result<Vec<String>> {
    let spheres = if input_frame { c.spheres_in_input_frame() } else { c.spheres.clone() };
    let mut files = vec![format!("{name}.txt"), format!("{name}.json")];
    crate::io::clump::write_clump_file(&dir.join(&files[0]), &spheres)?;
    // the principal-frame spheres are the clump's own: their union is `c.props`
    let rec = if input_frame {
        crate::io::clump::MassRecord::new(name, &spheres, units, "input")?
    } else {
        crate::io::clump::MassRecord::from_union(name, &spheres, &c.props, units, "principal")
    };
    crate::io::clump::write_mass_record(&dir.join(&files[1]), &rec)?;
    if let Some(k) = coeffs {
        files.push(format!("{name}.anm"));
        crate::io::anm::write_anm(&dir.join(&files[2]), k)?;
    }
    Ok(files)
}

/// Grain name from a file or table name: the stem, with characters other than letters,
/// digits, `-`, `_`, `.` replaced by `_`.
fn grain_name(s: &str) -> String {
    let stem = Path::new(s).file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_else(|| s.to_string());
    stem.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect()
}

/// The grains of the inputs, in order: the rows of the coefficient input, then the mesh files
/// (meshes are read, and coefficient rows reconstructed, inside the batch); a coefficient input
/// that cannot be read is one failure.
fn load_inputs(inputs: &[PathBuf]) -> (Vec<Grain>, Vec<(String, String)>) {
    let mut grains = Vec::new();
    let mut failed = Vec::new();
    let is_coeff = |p: &PathBuf| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) || super::common::is_anm_path(p);
    let (coeff, meshes): (Vec<PathBuf>, Vec<PathBuf>) = inputs.iter().cloned().partition(is_coeff);
    if !coeff.is_empty() {
        match crate::io::coeffs::read_coeff_inputs(&coeff) {
            Ok(t) => {
                let t = std::sync::Arc::new(t);
                for i in 0..t.len() {
                    grains.push(Grain { name: grain_name(&t.names[i]), source: Source::Row(t.clone(), i) });
                }
            }
            Err(e) => failed.push((coeff.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" "), e.to_string())),
        }
    }
    for p in meshes {
        grains.push(Grain { name: grain_name(&p.to_string_lossy()), source: Source::MeshFile(p) });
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
