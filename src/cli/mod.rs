//! The `shgrain` command line. One module per command; each has a clap `Args` struct and a
//! `run` function returning the process exit code. Only this layer prints.

use clap::{Parser, Subcommand};

pub mod batch;
pub mod clump;
pub mod export_dem;
pub mod quadrature;

/// Spherical-harmonics models of grains: mesh in, SH out, statistics, virtual grains, DEM.
#[derive(Parser, Debug)]
#[command(name = "shgrain", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The thesis's quadrature study (Figs 2.11-2.13): errors of ||Y||^2 on element meshes.
    Quadrature(quadrature::QuadratureArgs),
    /// Sphere clumps of grains (meshes or SH coefficients), with a quality table.
    Clump(clump::ClumpArgs),
    /// DEM templates and a ready-to-run settling script (LIGGGHTS, YADE, LAMMPS, PFC, MercuryDPM).
    ExportDem(export_dem::ExportDemArgs),
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match cli.command {
        Command::Quadrature(a) => quadrature::run(a),
        Command::Clump(a) => clump::run(a),
        Command::ExportDem(a) => export_dem::run(a),
    }
}
