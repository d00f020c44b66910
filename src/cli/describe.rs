//! `shgrain describe`: shape descriptors (thesis chapter 3) of meshes and SH forms, one CSV
//! row per grain and representation.

use super::batch::{check_unique, csv_output, BatchFlags, Run};
use super::common::Outcome;
use crate::descriptors::{describe_mesh, describe_sh, Descriptors, ShOptions, COLUMNS};
use crate::error::{Error, Result};
use crate::fit::{fit_mesh, FitOptions};
use crate::io::descriptors::{csv_row, header};
use crate::mesh::triage::{outer_shell, TriageRules};
use crate::sh::Coeffs;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Which representations to describe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReprChoice {
    /// The mesh (for SH input: the series reconstructed as a geodesic mesh).
    Mesh,
    /// The SH form (for mesh input: fitted first, at `--lmax`).
    Sh,
    /// Both, two rows per grain.
    Both,
}

/// Arguments of `shgrain describe`.
#[derive(Args, Debug, Clone)]
pub struct DescribeArgs {
    /// Meshes (STL/OBJ/PLY/GLB), one coefficient CSV, or `.anm` files (`.anm`, or `.dat` as
    /// NIST's shape sets name them).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output CSV.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Representation(s): default `mesh` for meshes, `sh` for coefficients.
    #[arg(long, value_enum)]
    pub repr: Option<ReprChoice>,
    /// Degree: of the fit for mesh input, truncation of SH input (default: 20 for fits, the
    /// input's own degree for coefficients).
    #[arg(long)]
    pub lmax: Option<usize>,
    /// Grid oversampling of the SH area and curvature integrals and of the hull (≥ 1).
    #[arg(long, default_value_t = ShOptions::default().oversampling)]
    pub oversampling: f64,
    /// Geodesic resolution of the mesh reconstructed from SH input for `--repr mesh`
    /// (20·res² triangles).
    #[arg(long, default_value_t = 40)]
    pub resolution: usize,
    /// Sharding and resuming.
    #[command(flatten)]
    pub batch: BatchFlags,
}

/// Refuses descriptors holding a NaN or an infinity (never written as numbers).
fn check_finite(d: &Descriptors) -> Result<()> {
    let v = d.values();
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) => Err(Error::Numeric(format!(
            "{} descriptor `{}` is {} (volume {:e}, area {:e}): the grain's numbers leave the double range or it is degenerate",
            d.repr.as_str(),
            COLUMNS[k].name,
            v[k],
            d.volume,
            d.area
        ))),
    }
}

fn is_mesh(p: &std::path::Path) -> bool {
    crate::io::mesh::MeshFormat::is_mesh_path(p)
}

enum Item {
    MeshFile(PathBuf),
    AnmFile(PathBuf),
    Row(String, Coeffs),
}

/// Descriptors of the SH form `c` (truncated to `lmax` when given) and/or of its
/// reconstruction.
fn describe_coeffs(c: &Coeffs, a: &DescribeArgs, repr: ReprChoice) -> Result<Vec<Descriptors>> {
    let c = match a.lmax {
        Some(l) if l < c.lmax() => c.truncated(l),
        _ => c.clone(),
    };
    let opt = ShOptions { oversampling: a.oversampling };
    let mut out = Vec::new();
    if repr != ReprChoice::Sh {
        out.push(describe_mesh(&crate::reconstruct::reconstruct(&c, a.resolution)?)?);
    }
    if repr != ReprChoice::Mesh {
        out.push(describe_sh(&c, &opt)?);
    }
    Ok(out)
}

fn describe_mesh_file(p: &std::path::Path, a: &DescribeArgs, repr: ReprChoice) -> Result<Vec<Descriptors>> {
    let m = crate::io::mesh::read_mesh(p)?;
    let (shell, _) = outer_shell(&m, &TriageRules::default()).map_err(|e| Error::Mesh(format!("{}: {e}", p.display())))?;
    let mut out = Vec::new();
    if repr != ReprChoice::Sh {
        out.push(describe_mesh(&shell)?);
    }
    if repr != ReprChoice::Mesh {
        let fit = fit_mesh(&shell, &FitOptions { lmax: a.lmax.unwrap_or(20), ..Default::default() })?;
        let mut d = describe_sh(&fit.coeffs, &ShOptions { oversampling: a.oversampling })?;
        // report the SH centroid in the mesh's world coordinates, like the mesh row
        d.to_world(&fit.frame);
        out.push(d);
    }
    Ok(out)
}

/// Runs `shgrain describe`; exit code 0 when every input succeeded, 1 when some failed (the
/// others are still written), 2 for unusable arguments.
pub fn run(a: DescribeArgs) -> Outcome {
    crate::descriptors::sh_integrals::check_oversampling(a.oversampling)?;
    let mut items = Vec::new();
    for p in &a.inputs {
        if is_mesh(p) {
            items.push(Item::MeshFile(p.clone()));
        } else if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
            let t = crate::io::coeffs::read_coeff_table(p)?;
            for i in 0..t.len() {
                items.push(Item::Row(t.names[i].clone(), t.coeffs(i)));
            }
        } else if super::common::is_anm_path(p) {
            items.push(Item::AnmFile(p.clone()));
        } else {
            return Err(Error::Param(format!(
                "{}: unknown input extension {}; expected a mesh (.stl, .obj, .ply, .gltf, .glb), \
                 a coefficient CSV (.csv) or .anm files (.anm, .dat)",
                p.display(),
                p.extension().map_or_else(|| "(none)".to_string(), |e| format!("`.{}`", e.to_string_lossy()))
            )));
        }
    }
    let name = |i: &Item| match i {
        Item::MeshFile(p) | Item::AnmFile(p) => p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        Item::Row(n, _) => n.clone(),
    };
    let inputs = items.iter().map(|i| match i {
        Item::MeshFile(p) | Item::AnmFile(p) => p.display().to_string(),
        Item::Row(n, _) => format!("row {n:?}"),
    });
    check_unique(items.iter().map(name).zip(inputs))?;
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.batch = BatchFlags::default();
    let run = Run::start("describe", &format!("{v:?}"), &a.output, &a.batch, items.len(), &[])?;
    let outcome = run.batch(&items, name, |i| {
        let ds = match i {
            Item::MeshFile(p) => describe_mesh_file(p, &a, a.repr.unwrap_or(ReprChoice::Mesh)),
            Item::AnmFile(p) => describe_coeffs(&crate::io::anm::read_anm(p)?, &a, a.repr.unwrap_or(ReprChoice::Sh)),
            Item::Row(_, c) => describe_coeffs(c, &a, a.repr.unwrap_or(ReprChoice::Sh)),
        }?;
        ds.iter().try_for_each(check_finite)?;
        let n = name(i);
        Ok(vec![ds.iter().map(|d| csv_row(&n, d) + "\n").collect()])
    });
    let p = &a.output;
    let wrote = super::batch::write_csv(p, &format!("{}\n", header()), |w| {
        run.for_each_done(|_, parts| w.write_all(parts[0].as_bytes()).map_err(|e| Error::io(p, e)))
    });
    wrote.and_then(|d| run.finish(vec![csv_output("output", "csv", p, d)]))?;
    Ok(outcome.report("describe"))
}
