//! `shgrain bench-read`: the reading floor of `fit`, for benchmarks — read (and weld) every
//! file in parallel exactly as `fit` does, and do nothing else.

use super::batch::run_batch;
use super::common::Outcome;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain bench-read`.
#[derive(Args, Debug)]
pub struct BenchReadArgs {
    /// Mesh files.
    #[arg(required = true)]
    pub meshes: Vec<PathBuf>,
    /// Only read the bytes and decode the STL triangles (no welding).
    #[arg(long)]
    pub decode_only: bool,
}

/// Runs `shgrain bench-read`; prints the number of triangles read.
pub fn run(a: BenchReadArgs) -> Outcome {
    let out = run_batch(
        &a.meshes,
        |p| p.display().to_string(),
        |p| {
            if a.decode_only {
                let bytes = std::fs::read(p).map_err(|e| crate::Error::io(p, e))?;
                Ok(crate::io::stl::read_stl_soup(&bytes)?.len())
            } else {
                Ok(crate::io::mesh::read_mesh(p)?.n_triangles())
            }
        },
    );
    println!("{} triangles", out.ok.iter().map(|(_, n)| n).sum::<usize>());
    Ok(out.report("bench-read"))
}
