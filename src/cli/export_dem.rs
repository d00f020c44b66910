//! `shgrain export-dem`: DEM templates and a ready-to-run settling script from a clumps folder.

use crate::dem::{self, SetupOptions};
use crate::error::{Error, Result};
use clap::Args;
use std::path::PathBuf;

/// `--format`: the names of [`dem::Format`] (liggghts, yade, lammps, pfc, mercurydpm).
fn format_parser() -> impl clap::builder::TypedValueParser<Value = dem::Format> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(dem::Format::ALL.map(dem::Format::name))
        .map(|s| dem::Format::ALL.into_iter().find(|f| f.name() == s).unwrap_or(dem::Format::Liggghts))
}

/// Arguments of `shgrain export-dem`.
#[derive(Args, Debug)]
pub struct ExportDemArgs {
    /// Target DEM code: liggghts (`in.liggghts` + `templates/*.txt`), yade (`yade_run.py`),
    /// lammps (`in.lammps` + `templates/*.mol`), pfc (`pfc_run.p3dat`, not verified by a run),
    /// mercurydpm (`templates/*.clump` + `mercury_assembly.txt`, not verified by a run).
    #[arg(long, value_parser = format_parser())]
    pub format: dem::Format,
    /// Folder written by `shgrain clump` (`*.txt` clumps, optional `*.anm`).
    pub clumps: PathBuf,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Grain density (kg/m³).
    #[arg(long, default_value_t = 2650.0)]
    pub density: f64,
    /// Number of grains in the assembly (default: one per clump).
    #[arg(long)]
    pub assembly: Option<usize>,
    /// Box size X Y Z (m); default: a box that holds the insertion lattice.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"])]
    pub r#box: Option<Vec<f64>>,
    /// Seed of the assembly draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Time steps of the run.
    #[arg(long, default_value_t = 20000)]
    pub steps: usize,
    /// Young's modulus of the contacts (Pa).
    #[arg(long, default_value_t = 5e7)]
    pub young: f64,
    /// Let the DEM code compute mass and inertia itself (for verification; default: ours,
    /// given explicitly wherever the format allows).
    #[arg(long)]
    pub dem_computes_mass: bool,
}

/// Runs `shgrain export-dem`; exit code 0, 1 (failure) or 2 (bad arguments).
pub fn run(a: ExportDemArgs) -> i32 {
    match export(&a) {
        Ok(n) => {
            eprintln!("shgrain export-dem: {n} files in {}", a.output.display());
            0
        }
        Err(e) => {
            eprintln!("shgrain export-dem: {e}");
            if matches!(e, Error::Param(_) | Error::Empty(_)) {
                2
            } else {
                1
            }
        }
    }
}

fn export(a: &ExportDemArgs) -> Result<usize> {
    let box_size = a.r#box.as_ref().map(|b| [b[0], b[1], b[2]]);
    let o = SetupOptions {
        density: a.density,
        n: a.assembly,
        box_size,
        seed: a.seed,
        steps: a.steps,
        young: a.young,
        explicit_mass: !a.dem_computes_mass,
        placements: None,
    };
    crate::io::dem::export_folder(&a.clumps, a.format, &o, &a.output)
}
