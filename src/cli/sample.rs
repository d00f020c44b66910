//! `shgrain sample`: draw virtual grains from a model file.

use crate::io::coeffs::{write_coeff_table, CoeffTable};
use crate::io::model::read_model;
use crate::sh::Coeffs;
use crate::{Error, Result};
use clap::Args;
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `shgrain sample`.
#[derive(Args, Debug)]
pub struct SampleArgs {
    /// Model file written by `shgrain model fit`.
    pub model: PathBuf,
    /// Number of virtual grains.
    #[arg(short, default_value_t = 1000)]
    pub n: usize,
    /// Seed: grain i draws from ChaCha8(seed, stream i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output coefficient CSV (with its `.json` sidecar).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write each virtual grain as an STL mesh in this folder.
    #[arg(long)]
    pub meshes: Option<PathBuf>,
    /// Geodesic-sphere subdivision of the meshes (20·res² faces).
    #[arg(long, default_value_t = 12)]
    pub resolution: usize,
}

fn go(a: &SampleArgs) -> Result<(usize, usize)> {
    let model = read_model(&a.model)?;
    crate::limits::check(&crate::limits::Request::Sample { n: a.n, coeffs: model.n_coeffs() })?;
    let rows = model.sample(a.n, a.seed)?;
    let names = crate::generate::virtual_names(a.n);
    let mut failures = 0;
    if let Some(dir) = &a.meshes {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let res: Vec<Result<()>> = rows
            .par_iter()
            .zip(&names)
            .map(|(v, n)| {
                let c = Coeffs::new(v.clone(), model.conventions.clone())?;
                let mesh = crate::reconstruct::reconstruct(&c, a.resolution)?;
                crate::io::mesh::write_mesh(&dir.join(format!("{n}.stl")), &mesh)
            })
            .collect();
        for (r, n) in res.iter().zip(&names) {
            if let Err(e) = r {
                eprintln!("shgrain sample: {n}: no mesh: {e}");
                failures += 1;
            }
        }
    }
    let t = CoeffTable { names, conventions: model.conventions.clone(), values: rows, sidecar_found: true };
    write_coeff_table(&a.output, &t)?;
    Ok((a.n, failures))
}

/// Runs `shgrain sample`; returns the exit code (1 on error, 2 when some meshes failed).
pub fn run(a: SampleArgs) -> i32 {
    match go(&a) {
        Ok((n, 0)) => {
            eprintln!("shgrain sample: {n} virtual grains -> {}", a.output.display());
            0
        }
        Ok((n, f)) => {
            eprintln!("shgrain sample: {n} virtual grains -> {}; {f} mesh(es) failed (r ≤ 0 somewhere)", a.output.display());
            2
        }
        Err(e) => {
            eprintln!("shgrain sample: {e}");
            1
        }
    }
}
