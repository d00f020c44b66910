//! `shgrain export-dem`: DEM templates and a ready-to-run settling script from a clumps folder.

use super::common::{Finished, Outcome};
use crate::dem::{self, SetupOptions};
use crate::error::Result;
use clap::Args;
use std::path::PathBuf;

/// `--units`: m, mm, um.
pub(crate) fn units_parser() -> impl clap::builder::TypedValueParser<Value = dem::LengthUnit> {
    super::common::choice(dem::LengthUnit::ALL.map(dem::LengthUnit::name), dem::LengthUnit::parse)
}

/// Arguments of `shgrain export-dem`.
#[derive(Args, Debug)]
pub struct ExportDemArgs {
    /// Target DEM code: liggghts (`in.liggghts` + `templates/*.txt`), yade (`yade_run.py`),
    /// lammps (`in.lammps` + `templates/*.mol`), pfc (`pfc_run.p3dat`, not verified by a run),
    /// mercurydpm (`templates/<name>/…` in MClump's layout + `ShgrainSettle.cpp`, not verified by a run).
    #[arg(long, value_parser = super::common::choice(dem::Format::ALL.map(dem::Format::name), dem::Format::parse))]
    pub format: dem::Format,
    /// Folder written by `shgrain clump` (`*.txt` clumps, `*.json` mass files, optional `*.anm`).
    pub clumps: PathBuf,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Length unit of the clump files (and of --box); default: the unit recorded by
    /// `shgrain clump` in the folder, else metres with a warning. Scripts are in SI units.
    #[arg(long, value_parser = units_parser())]
    pub units: Option<dem::LengthUnit>,
    /// Grain density (kg/m³).
    #[arg(long, default_value_t = 2650.0)]
    pub density: f64,
    /// Number of grains in the assembly (default: one per clump).
    #[arg(long)]
    pub assembly: Option<usize>,
    /// Box size X Y Z, in the clumps' unit; default: sized for the grains by --solid-fraction.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], conflicts_with = "solid_fraction")]
    pub r#box: Option<Vec<f64>>,
    /// Size the container for the N grains at this solid fraction: a square base as wide as
    /// the bed is high, and room for a multi-layer insertion lattice above.
    #[arg(long)]
    pub solid_fraction: Option<f64>,
    /// Seed of the assembly draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Step cap of the settling run (it stops earlier once settled; an error if not settled).
    #[arg(long, default_value_t = 2_000_000)]
    pub steps: usize,
    /// Settled when the kinetic energy is below this fraction of its peak.
    #[arg(long, default_value_t = 1e-3)]
    pub settle_ke: f64,
    /// Young's modulus of the contacts (Pa).
    #[arg(long, default_value_t = 5e7)]
    pub young: f64,
    /// Poisson's ratio.
    #[arg(long, default_value_t = 0.3)]
    pub poisson: f64,
    /// Coulomb friction coefficient (grain–grain and grain–wall).
    #[arg(long, default_value_t = 0.5)]
    pub friction: f64,
    /// Normal coefficient of restitution.
    #[arg(long, default_value_t = 0.5)]
    pub restitution: f64,
    /// Rolling resistance coefficient μ_r in each code's own definition (rolling torque ≤
    /// μ_r·R·F_n; LIGGGHTS `cdt`, LAMMPS `rolling sds`, YADE Mindlin moments, PFC, MercuryDPM;
    /// docs/clump.md says each code's R; 0 = none).
    #[arg(long, default_value_t = 0.0)]
    pub rolling_friction: f64,
    /// A gradation for the inserted grains (sizes in the clumps' length unit, converted with
    /// --units like the clumps): every template is scaled into --psd-classes size classes of
    /// equal number, shape and size drawn independently (docs/clump.md).
    #[command(flatten)]
    pub psd: super::psd_args::PsdArgs,
    /// Number of size classes of the gradation (equal number fractions; 1–64).
    #[arg(long, default_value_t = crate::dem::grading::DEFAULT_CLASSES)]
    pub psd_classes: usize,
    /// Let the DEM code compute mass and inertia itself (for verification; default: ours,
    /// given explicitly wherever the format allows).
    #[arg(long)]
    pub dem_computes_mass: bool,
}

/// Runs `shgrain export-dem`; exit code 0, 1 (failure) or 2 (bad arguments).
pub fn run(a: ExportDemArgs) -> Outcome {
    let (s, n) = export(&a)?;
    for w in &s.warnings {
        eprintln!("shgrain export-dem: warning: {w}");
    }
    let [x, y, z] = s.box_size;
    if !s.classes.is_empty() {
        let d: Vec<String> = s.classes.iter().map(|c| format!("{:.4e}", c.d)).collect();
        eprintln!("shgrain export-dem: {} size classes of equal number, sizes {} m (size_classes.csv)", s.classes.len(), d.join(" "));
    }
    eprintln!(
        "shgrain export-dem: {n} files in {} ({} grains, box {x:.4} × {y:.4} × {z:.4} m, time step {:.3e} s)",
        a.output.display(),
        s.grains.len(),
        s.dt
    );
    Ok(Finished::AllOk)
}

fn export(a: &ExportDemArgs) -> Result<(dem::Setup, usize)> {
    let box_size = a.r#box.as_ref().map(|b| [b[0], b[1], b[2]]);
    let o = SetupOptions {
        density: a.density,
        n: a.assembly,
        box_size,
        solid_fraction: a.solid_fraction,
        seed: a.seed,
        steps: a.steps,
        ke_fraction: a.settle_ke,
        contact: dem::Contact {
            young: a.young,
            poisson: a.poisson,
            friction: a.friction,
            restitution: a.restitution,
            rolling_friction: a.rolling_friction,
        },
        explicit_mass: !a.dem_computes_mass,
        placements: None,
        units: a.units,
        fractions: None,
        gradation: a.psd.gradation()?,
        size_classes: a.psd_classes,
    };
    crate::io::dem::export_folder(&a.clumps, a.format, &o, &a.output)
}
