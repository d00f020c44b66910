//! `shgrain fit`: meshes → coefficient CSV (+ sidecar) and an optional frames table.

use super::batch::{check_unique, csv_output, BatchFlags, Run, ShardOutput};
use super::common::{grain_name, Outcome};
use crate::fit::{Fit, FitOptions, Fitter, RaySampling};
use crate::io::coeffs::{coeff_row, write_coeff_csv};
use crate::io::mesh::read_mesh;
use crate::mesh::triage::{outer_shell, TriageReport, TriageRules};
use crate::sh::elements::ElementLayout;
use crate::sh::Conventions;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain fit`.
#[derive(Args, Debug, Clone)]
pub struct FitArgs {
    /// Mesh files (STL, OBJ, PLY, glTF/GLB).
    #[arg(required = true)]
    pub meshes: Vec<PathBuf>,
    /// Output coefficient CSV (a sidecar `<file>.json` with the conventions is written beside it).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Highest SH degree.
    #[arg(long, default_value_t = 20)]
    pub lmax: usize,
    /// Apply the Lanczos sigma filter from this degree (thesis eq. 2.24).
    #[arg(long)]
    pub lanczos: Option<usize>,
    /// Per-grain frames table (centroid, rotation, inertias, semi-axes, star-shape fractions, triage).
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// Quadrature: `gl` (Gauss-Legendre x FFT, exact for band-limited r), or the thesis's element
    /// meshes `uniform`, `semi-uniform`, `igloo` (eq. 2.23).
    #[arg(long, value_enum, default_value_t = QuadratureArg::Gl)]
    pub quadrature: QuadratureArg,
    /// Oversampling of the Gauss-Legendre grid (nlat = ceil(os*(lmax+1)), nlon = 2 nlat - 1).
    #[arg(long, default_value_t = 2.0)]
    pub oversampling: f64,
    /// Number of elements for the element quadratures.
    #[arg(long, default_value_t = 5000)]
    pub elements: usize,
    /// Gauss points per element and direction for the element quadratures.
    #[arg(long, default_value_t = 3)]
    pub ng: usize,
    /// Sharding and resuming.
    #[command(flatten)]
    pub batch: BatchFlags,
}

/// `--quadrature`: gl (alias gauss-legendre), uniform, semi-uniform (alias semiuniform),
/// igloo; clap refuses any other word (exit 2).
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum QuadratureArg {
    /// Gauss-Legendre × FFT.
    #[value(alias = "gauss-legendre")]
    Gl,
    /// Uniform element mesh.
    Uniform,
    /// Semi-uniform element mesh.
    #[value(alias = "semiuniform")]
    SemiUniform,
    /// Igloo element mesh.
    Igloo,
}

impl QuadratureArg {
    /// The option's word (`gl`, `uniform`, `semi-uniform`, `igloo`).
    pub fn name(self) -> &'static str {
        match self {
            QuadratureArg::Gl => "gl",
            QuadratureArg::Uniform => "uniform",
            QuadratureArg::SemiUniform => "semi-uniform",
            QuadratureArg::Igloo => "igloo",
        }
    }
}

/// Shown as the option's word (`"gl"`), as the option's former `String` was: the argument view
/// that run fingerprints digest keeps its bytes.
impl std::fmt::Debug for QuadratureArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.name())
    }
}

impl FitArgs {
    /// The library options these arguments ask for.
    ///
    /// # Errors
    /// [`crate::Error::Param`] for an unknown quadrature or invalid values.
    pub fn options(&self) -> crate::Result<FitOptions> {
        let layout = match self.quadrature {
            QuadratureArg::Gl => None,
            QuadratureArg::Uniform => Some(ElementLayout::Uniform),
            QuadratureArg::SemiUniform => Some(ElementLayout::SemiUniform),
            QuadratureArg::Igloo => Some(ElementLayout::Igloo),
        };
        let quadrature = match layout {
            None => RaySampling::GaussLegendre { oversampling: self.oversampling },
            Some(layout) => RaySampling::Elements { layout, n_elements: self.elements, ng: self.ng },
        };
        let o = FitOptions { lmax: self.lmax, sampling: quadrature, lanczos: self.lanczos };
        o.validate()?;
        Ok(o)
    }
}

/// Reads, triages and fits one mesh file.
///
/// # Errors
/// Whatever reading, triage (a defective mesh) or fitting reports.
pub fn fit_file(fitter: &Fitter, path: &std::path::Path) -> crate::Result<(Fit, TriageReport)> {
    let mesh = read_mesh(path)?;
    let (shell, rep) = outer_shell(&mesh, &TriageRules::default())?;
    drop(mesh);
    Ok((fitter.fit(&shell)?, rep))
}

/// The journaled lines of one fitted grain: coefficient row, frames row, report line and the
/// conventions (JSON).
fn fit_parts(name: &str, fit: &Fit, rep: &TriageReport) -> Result<Vec<String>, crate::Error> {
    let set_aside = rep.set_aside_summary();
    let summary = crate::io::frames::FitSummary {
        multi_fraction: fit.multi_fraction,
        miss_fraction: fit.miss_fraction,
        n_rays: fit.n_rays,
        shell_faces: rep.shell.len(),
        set_aside: &set_aside,
        triage: &rep.reason,
    };
    let frames = crate::io::frames::row(name, &fit.frame, &summary);
    let note = if rep.set_aside.is_empty() { String::new() } else { format!("; set aside {set_aside}") };
    let report = format!(
        "{name}: fitted (lmax {}, {} rays, {:.2}% not star-shaped){note}",
        fit.coeffs.lmax(),
        fit.n_rays,
        100.0 * fit.multi_fraction
    );
    let conv = serde_json::to_string(&fit.coeffs.conventions).map_err(|e| crate::Error::Parse(e.to_string()))?;
    Ok(vec![coeff_row(name, &fit.coeffs.values), frames, report, conv])
}

/// What `fingerprint` sees of the arguments: everything but the output paths and the batch flags.
fn view(a: &FitArgs) -> String {
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.frames = v.frames.map(|_| PathBuf::new());
    v.batch = BatchFlags::default();
    format!("{v:?}")
}

/// Runs `shgrain fit`.
pub fn run(a: FitArgs) -> Outcome {
    let fitter = Fitter::new(a.options()?)?;
    check_unique(a.meshes.iter().map(|p| (grain_name(p), p.display().to_string())))?;
    let run = Run::start("fit", &view(&a), &a.output, &a.batch, a.meshes.len(), &[])?;
    let out = run.batch(
        &a.meshes,
        |p| p.display().to_string(),
        |p| {
            let (fit, rep) = fit_file(&fitter, p)?;
            fit_parts(&grain_name(p), &fit, &rep)
        },
    );
    let Some(outputs) = write_outputs(&a, &run)? else {
        let _ = out.report("fit");
        return Err(crate::Error::Empty("no mesh could be fitted; nothing written".into()));
    };
    eprintln!("shgrain fit: {} of {} meshes written to {}", out.ok.len(), run.range().len(), a.output.display());
    run.finish(outputs)?;
    Ok(out.report("fit"))
}

/// Writes the coefficient CSV (+ sidecar) and the frames table from the journal; `None` when
/// an unsharded run has nothing to write.
fn write_outputs(a: &FitArgs, run: &Run) -> crate::Result<Option<Vec<ShardOutput>>> {
    let mut conventions: Option<Conventions> = None;
    run.for_each_done(|_, p| {
        eprintln!("{}", p[2]);
        if conventions.is_none() {
            conventions = Some(serde_json::from_str(&p[3]).map_err(|e| crate::Error::Parse(e.to_string()))?);
        }
        Ok(())
    })?;
    let conventions = match conventions {
        Some(c) => c,
        // a shard with no fitted mesh still writes its (empty) part for `shgrain merge`
        None if run.is_sharded() => {
            let mut c = crate::sh::Coeffs::zeros(a.lmax, crate::sh::FrameKind::Principal);
            if let Some(l0) = a.lanczos {
                c = crate::sh::filter::lanczos(&c, l0)?;
            }
            c.conventions
        }
        None => return Ok(None),
    };
    let run_fp = run.fingerprint().to_string();
    let digest = write_coeff_csv(&a.output, &conventions, Some(&run_fp), |w| {
        let mut n = 0;
        run.for_each_done(|_, p| {
            n += 1;
            w.write_all(p[0].as_bytes()).map_err(|e| crate::Error::io(&a.output, e))
        })?;
        Ok(n)
    })?;
    let mut outputs = vec![csv_output("output", "coeff-csv", &a.output, digest)];
    if let Some(fp) = &a.frames {
        let d = super::batch::write_csv(fp, crate::io::frames::HEADER, |w| {
            run.for_each_done(|_, p| w.write_all(p[1].as_bytes()).map_err(|e| crate::Error::io(fp, e)))
        })?;
        outputs.push(csv_output("frames", "csv", fp, d));
    }
    Ok(Some(outputs))
}
