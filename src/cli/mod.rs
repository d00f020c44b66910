//! The `shgrain` command line. One module per command; each has a clap `Args` struct and a
//! `run` function returning the process exit code. Only this layer prints.

use clap::{Parser, Subcommand};

pub mod batch;
pub mod compare;
pub mod model;
pub mod sample;
mod coeff_csv;
pub mod manufacture;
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
    /// Manufactured grain populations of thesis Tables 4.1-4.2 (coefficients + true parameters).
    Manufacture(manufacture::ManufactureArgs),
    /// Generative models of a population (gaussian, nataf, kde, mkde): `model fit`.
    Model(model::ModelArgs),
    /// Draw virtual grains from a model file.
    Sample(sample::SampleArgs),
    /// Compare virtual with real grains (descriptors, MMD, copy check, coverage, manifold).
    Compare(compare::CompareArgs),
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match cli.command {
        Command::Quadrature(a) => quadrature::run(a),
        Command::Manufacture(a) => manufacture::run(a),
        Command::Model(a) => model::run(a),
        Command::Sample(a) => sample::run(a),
        Command::Compare(a) => compare::run(a),
    }
}
