//! `shgrain reconstruct`: coefficients → one mesh file per grain.

use super::batch::{report_failures, run_batch};
use super::common::{ensure_dir, fail, file_stem};
use crate::io::coeffs::read_coeff_inputs;
use crate::io::mesh::write_mesh;
use crate::reconstruct::reconstruct;
use crate::sh::filter::lanczos;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain reconstruct`.
#[derive(Args, Debug)]
pub struct ReconstructArgs {
    /// A coefficient CSV or any number of `.anm` files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Mesh format: stl, obj, ply or glb.
    #[arg(long, default_value = "stl")]
    pub format: String,
    /// Geodesic resolution n: the mesh has 20 n^2 triangles.
    #[arg(long, default_value_t = 40)]
    pub resolution: usize,
    /// Apply the Lanczos sigma filter from this degree before meshing.
    #[arg(long)]
    pub lanczos: Option<usize>,
}

/// Runs `shgrain reconstruct`.
pub fn run(a: ReconstructArgs) -> i32 {
    if !["stl", "obj", "ply", "glb"].contains(&a.format.as_str()) {
        return fail("reconstruct", format!("unknown format {:?} (stl, obj, ply, glb)", a.format));
    }
    let table = match read_coeff_inputs(&a.inputs) {
        Ok(t) => t,
        Err(e) => return fail("reconstruct", e),
    };
    let dir = match ensure_dir(&a.output) {
        Ok(d) => d,
        Err(e) => return fail("reconstruct", e),
    };
    let idx: Vec<usize> = (0..table.len()).collect();
    let out = run_batch(
        &idx,
        |&i| table.names[i].clone(),
        |&i| {
            let mut c = table.coeffs(i);
            if let Some(l0) = a.lanczos {
                c = lanczos(&c, l0)?;
            }
            let m = reconstruct(&c, a.resolution)?;
            let p = dir.join(format!("{}.{}", file_stem(&table.names[i]), a.format));
            write_mesh(&p, &m)?;
            Ok(p)
        },
    );
    eprintln!("reconstruct: {} of {} grains written to {}", out.ok.len(), table.len(), dir.display());
    report_failures("reconstruct", &out)
}
