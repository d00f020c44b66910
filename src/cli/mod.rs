//! The `shgrain` command line. One module per command; each has a clap `Args` struct and a
//! `run` function returning the process exit code. Only this layer prints.

use clap::{Parser, Subcommand};

pub mod batch;
pub mod common;
pub mod convert;
pub mod demo;
pub mod fit;
pub mod quadrature;
pub mod reconstruct;
pub mod spectrum;

/// Spherical-harmonics models of grains: mesh in, SH out, statistics, virtual grains, DEM.
#[derive(Parser, Debug)]
#[command(name = "shgrain", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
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
    /// The thesis's quadrature study (Figs 2.11-2.13): errors of ||Y||^2 on element meshes.
    Quadrature(quadrature::QuadratureArgs),
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match cli.command {
        Command::Demo(a) => demo::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Reconstruct(a) => reconstruct::run(a),
        Command::Spectrum(a) => spectrum::run(a),
        Command::Convert(a) => convert::run(a),
        Command::Quadrature(a) => quadrature::run(a),
    }
}
