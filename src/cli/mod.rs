//! The `shgrain` command line. One module per command; each has a clap `Args` struct and a
//! `run` function returning a [`common::Outcome`], which [`common::exit`] (in `dispatch`, the
//! one exit path) turns into the process exit code. Only this layer prints.

use clap::{Parser, Subcommand};

pub mod analyze;
pub mod batch;
pub mod bench_read;
pub mod clump;
pub mod common;
pub mod compare;
pub mod convergence;
pub mod convert;
pub mod demo;
pub mod describe;
pub mod export_dem;
pub mod fit;
pub mod manufacture;
pub mod merge;
pub mod model;
pub mod psd_args;
pub mod quadrature;
pub mod reconstruct;
pub mod sample;
pub mod spectrum;
pub mod triage;
pub mod validate;

/// Spherical-harmonics models of grains: mesh in, SH out, statistics, virtual grains, DEM.
#[derive(Parser, Debug)]
#[command(name = "shgrain", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Memory limit of one request, in GB (10⁹ bytes): larger degrees, grids, grain counts,
    /// voxel grids or assemblies are refused before anything is allocated (default 8.59 = 8 GiB;
    /// see docs/reliability.md).
    #[arg(long, global = true, value_name = "GB")]
    max_memory: Option<f64>,
    /// Work limit of one request, in elementary operations (about 10⁹ per second and core;
    /// default 1e13).
    #[arg(long, global = true, value_name = "OPS")]
    max_work: Option<f64>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The main job on built-in analytic grains: mesh, triage, fit, reconstruct, summarise.
    Demo(demo::DemoArgs),
    /// Meshes -> SH coefficients (CSV + conventions sidecar), with an optional frames table.
    Fit(fit::FitArgs),
    /// Coefficients (CSV or .anm) -> one mesh per grain.
    Reconstruct(reconstruct::ReconstructArgs),
    /// Energy per degree E(l) of each grain (table and SVG plot).
    Spectrum(spectrum::SpectrumArgs),
    /// .anm files <-> coefficient CSV.
    Convert(convert::ConvertArgs),
    /// Benchmark floor: read (and weld) mesh files as `fit` does, nothing else.
    #[command(hide = true)]
    BenchRead(bench_read::BenchReadArgs),
    /// The thesis's quadrature study (Figs 2.11-2.13): errors of ||Y||^2 on element meshes.
    Quadrature(quadrature::QuadratureArgs),
    /// Mesh triage: topology counts, orientation, set-aside parts, usable/defective (thesis Table 2.1).
    Triage(triage::TriageArgs),
    /// Manufactured grain populations of thesis Tables 4.1-4.2 (coefficients + true parameters).
    Manufacture(manufacture::ManufactureArgs),
    /// Generative models of a population (gaussian, nataf, kde, mkde): `model fit`.
    Model(model::ModelArgs),
    /// Draw virtual grains from a model file.
    Sample(sample::SampleArgs),
    /// Compare virtual with real grains (descriptors, MMD, copy check, coverage, manifold).
    Compare(compare::CompareArgs),
    /// Held-out validation of a model: split, fit, sample, descriptors against the real floor.
    Validate(validate::ValidateArgs),
    /// Population statistics: PCA, clustering (Nc 1..8), normality and independence tests.
    Analyze(analyze::AnalyzeArgs),
    /// Shape descriptors (thesis ch. 3) of meshes or SH forms, one CSV row per grain.
    Describe(describe::DescribeArgs),
    /// Relative errors of SH descriptors against the mesh or an analytic shape as lmax grows.
    Convergence(convergence::ConvergenceArgs),
    /// Sphere clumps of grains (meshes or SH coefficients), with a quality table.
    Clump(clump::ClumpArgs),
    /// Join the outputs of the shards of one `--shard I/N` run into the unsharded run's bytes.
    Merge(merge::MergeArgs),
    /// DEM templates and a ready-to-run settling script (LIGGGHTS, YADE, LAMMPS, PFC, MercuryDPM).
    ExportDem(export_dem::ExportDemArgs),
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    dispatch(Cli::parse())
}

/// Runs one command given as words (without the program name), exactly as the command line
/// would: `run_words(&["analyze", "c.csv", "-o", "out"])`. Used by `demo` to chain commands.
pub fn run_words(words: &[String]) -> i32 {
    let argv = std::iter::once("shgrain".to_string()).chain(words.iter().cloned());
    match Cli::try_parse_from(argv) {
        Ok(cli) => dispatch(cli),
        Err(e) => {
            eprintln!("shgrain: {e}");
            2
        }
    }
}

/// Applies `--max-memory` / `--max-work` (process-wide, [`crate::limits::set_limits`]).
fn apply_limits(cli: &Cli) -> crate::Result<()> {
    let mut l = crate::limits::limits();
    if let Some(gb) = cli.max_memory {
        if !(gb.is_finite() && gb > 0.0) {
            return Err(crate::Error::Param(format!("--max-memory {gb} must be a positive number of GB")));
        }
        l.max_bytes = (gb * 1e9).min(u64::MAX as f64) as u64;
    }
    if let Some(w) = cli.max_work {
        l.max_work = w;
    }
    crate::limits::set_limits(l).map_err(|e| crate::Error::Param(format!("--max-work / --max-memory: {e}")))
}

impl Command {
    /// The command's name as the user typed it (the prefix of its messages).
    fn name(&self) -> &'static str {
        match self {
            Command::Demo(_) => "demo",
            Command::Fit(_) => "fit",
            Command::Reconstruct(_) => "reconstruct",
            Command::Spectrum(_) => "spectrum",
            Command::Convert(_) => "convert",
            Command::BenchRead(_) => "bench-read",
            Command::Quadrature(_) => "quadrature",
            Command::Triage(_) => "triage",
            Command::Manufacture(_) => "manufacture",
            Command::Model(_) => "model fit",
            Command::Sample(_) => "sample",
            Command::Compare(_) => "compare",
            Command::Validate(_) => "validate",
            Command::Analyze(_) => "analyze",
            Command::Describe(_) => "describe",
            Command::Convergence(_) => "convergence",
            Command::Clump(_) => "clump",
            Command::ExportDem(_) => "export-dem",
            Command::Merge(_) => "merge",
        }
    }
}

/// Runs the parsed command line through the one exit path ([`common::exit`]).
fn dispatch(cli: Cli) -> i32 {
    let name = cli.command.name();
    let outcome = apply_limits(&cli).and_then(|()| match cli.command {
        Command::Demo(a) => demo::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Reconstruct(a) => reconstruct::run(a),
        Command::Spectrum(a) => spectrum::run(a),
        Command::Convert(a) => convert::run(a),
        Command::BenchRead(a) => bench_read::run(a),
        Command::Quadrature(a) => quadrature::run(a),
        Command::Triage(a) => triage::run(a),
        Command::Manufacture(a) => manufacture::run(a),
        Command::Model(a) => model::run(a),
        Command::Sample(a) => sample::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Describe(a) => describe::run(a),
        Command::Convergence(a) => convergence::run(a),
        Command::Clump(a) => clump::run(a),
        Command::ExportDem(a) => export_dem::run(a),
        Command::Merge(a) => merge::run(a),
    });
    common::exit(name, outcome)
}
