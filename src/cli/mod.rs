//! The `shgrain` command line. One module per command; each has a clap `Args` struct and a
//! `run` function returning the process exit code. Only this layer prints.

use clap::{Parser, Subcommand};

pub mod batch;
pub mod convergence;
pub mod describe;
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
    /// Shape descriptors (thesis ch. 3) of meshes or SH forms, one CSV row per grain.
    Describe(describe::DescribeArgs),
    /// Relative errors of SH descriptors against the mesh or an analytic shape as lmax grows.
    Convergence(convergence::ConvergenceArgs),
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match cli.command {
        Command::Quadrature(a) => quadrature::run(a),
        Command::Describe(a) => describe::run(a),
        Command::Convergence(a) => convergence::run(a),
    }
}
