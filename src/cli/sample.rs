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
    /// Particle-size distribution to draw the sizes from: a CSV of `size,passing` (sieve
    /// size → fraction or percent passing, sizes in the data's length unit; docs/gen.md).
    /// Size = equivalent-sphere diameter.
    #[arg(long, conflicts_with = "psd_lognormal")]
    pub psd: Option<PathBuf>,
    /// A log-normal gradation instead: `D50,SIGMA` (median size and the standard deviation of
    /// ln d).
    #[arg(long, value_name = "D50,SIGMA")]
    pub psd_lognormal: Option<String>,
    /// What the gradation's fractions count: `mass` (sieve analyses) or `number`.
    #[arg(long, default_value = "mass")]
    pub psd_basis: String,
}

/// The gradation asked for, if any.
fn gradation(a: &SampleArgs) -> Result<Option<crate::psd::Gradation>> {
    let basis = match a.psd_basis.as_str() {
        "mass" => crate::psd::Basis::Mass,
        "number" => crate::psd::Basis::Number,
        s => return Err(Error::Param(format!("--psd-basis {s:?}: expected mass or number"))),
    };
    if let Some(p) = &a.psd {
        return crate::io::psd::read_psd(p, basis).map(Some);
    }
    if let Some(spec) = &a.psd_lognormal {
        let v: Vec<f64> = spec
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| Error::Param(format!("--psd-lognormal {spec:?}: expected two numbers D50,SIGMA (e.g. 2.5,0.4)")))?;
        if v.len() != 2 {
            return Err(Error::Param(format!("--psd-lognormal {spec:?}: expected two numbers D50,SIGMA")));
        }
        return crate::psd::Gradation::lognormal(v[0], v[1], basis).map(Some);
    }
    Ok(None)
}

fn go(a: &SampleArgs) -> Result<(usize, usize, usize)> {
    let model = read_model(&a.model)?;
    let grad = gradation(a)?;
    let drawn = model.sample_checked(0, a.n, a.seed, grad.as_ref())?;
    let rejected = drawn.rejected;
    let rows = drawn.rows;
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
    Ok((a.n, failures, rejected))
}

/// Runs `shgrain sample`; returns the exit code (1 on error or when a mesh could not be written).
pub fn run(a: SampleArgs) -> i32 {
    match go(&a) {
        Ok((n, f, rej)) => {
            let rate = 100.0 * rej as f64 / (n + rej) as f64;
            eprintln!(
                "shgrain sample: {n} virtual grains -> {} ({rej} draw(s) with r ≤ 0 somewhere refused and redrawn: {rate:.3} % of draws)",
                a.output.display()
            );
            if f > 0 {
                eprintln!("shgrain sample: {f} mesh(es) could not be written");
                return 1;
            }
            0
        }
        Err(e) => {
            eprintln!("shgrain sample: {e}");
            1
        }
    }
}
