//! `shgrain reconstruct`: coefficients → one mesh file per grain.

use super::batch::{check_unique, folder_output, BatchFlags, Run};
use super::common::{ensure_dir, file_stem, Outcome};
use crate::io::coeffs::read_coeff_inputs;
use crate::io::mesh::write_mesh;
use crate::reconstruct::reconstruct;
use crate::sh::filter::lanczos;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain reconstruct`.
#[derive(Args, Debug, Clone)]
pub struct ReconstructArgs {
    /// A coefficient CSV or any number of `.anm` files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Mesh format.
    #[arg(long, value_enum, default_value_t = super::common::MeshOut::Stl)]
    pub format: super::common::MeshOut,
    /// Geodesic resolution n: the mesh has 20 n^2 triangles.
    #[arg(long, default_value_t = 40)]
    pub resolution: usize,
    /// Apply the Lanczos sigma filter from this degree before meshing.
    #[arg(long)]
    pub lanczos: Option<usize>,
    /// Sharding and resuming.
    #[command(flatten)]
    pub batch: BatchFlags,
}

/// Runs `shgrain reconstruct`.
pub fn run(a: ReconstructArgs) -> Outcome {
    let table = read_coeff_inputs(&a.inputs)?;
    let dir = ensure_dir(&a.output)?;
    let files: Vec<String> = table.names.iter().map(|n| format!("{}.{}", file_stem(n), a.format.extension())).collect();
    check_unique(files.iter().cloned().zip(table.names.iter().map(|n| format!("grain {n:?}"))))?;
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.batch = BatchFlags::default();
    let run = Run::start("reconstruct", &format!("{v:?}"), &a.output, &a.batch, table.len(), &[&dir])?;
    let idx: Vec<usize> = (0..table.len()).collect();
    let out = run.batch(
        &idx,
        |&i| table.names[i].clone(),
        |&i| {
            let mut c = table.coeffs(i);
            if let Some(l0) = a.lanczos {
                c = lanczos(&c, l0)?;
            }
            let m = reconstruct(&c, a.resolution)?;
            write_mesh(&dir.join(&files[i]), &m)?;
            Ok(vec![files[i].clone()])
        },
    );
    let mut written = Vec::new();
    run.for_each_done(|_, p| {
        written.push(p[0].clone());
        Ok(())
    })?;
    run.finish(vec![folder_output("output", &dir, written)])?;
    eprintln!("shgrain reconstruct: {} of {} grains written to {}", out.ok.len(), out.ok.len() + out.failed.len(), dir.display());
    Ok(out.report("reconstruct"))
}
