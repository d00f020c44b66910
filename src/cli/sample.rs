//! `shgrain sample`: draw virtual grains from a model file.

use super::batch::{csv_output, folder_output, BatchFlags, Run};
use super::common::{Finished, Outcome};
use crate::io::coeffs::{coeff_header, coeff_rows, install_coeff_csv};
use crate::io::model::read_model;
use crate::sh::Coeffs;
use crate::{Error, Result};
use clap::Args;
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `shgrain sample`.
#[derive(Args, Debug, Clone)]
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
    /// The gradation the sizes are drawn from (none: the model's own sizes).
    #[command(flatten)]
    pub psd: super::psd_args::PsdArgs,
    /// Sharding (of the grain indices) and resuming.
    #[command(flatten)]
    pub batch: BatchFlags,
}

/// Grains sampled (and journaled) as one unit of work: their CSV lines go to the journal data
/// in grain order ([`super::batch::Run::batch_streamed`]), which becomes the output CSV.
const GRAINS_PER_BLOCK: usize = 256;

fn go(a: &SampleArgs) -> Result<(usize, usize, usize)> {
    let model = read_model(&a.model)?;
    let grad = a.psd.gradation()?;
    if let Some(g) = &grad {
        // refuse before any work (the sampler checks again)
        g.check_within(model.sizes.min, model.sizes.max, "the sizes the model was fitted on")?;
    }
    if a.n == 0 {
        return Err(Error::Empty("number of virtual grains N = 0: nothing to sample".into()));
    }
    crate::limits::check(&crate::limits::Request::Sample { n: a.n, coeffs: model.n_coeffs() })?;
    let names = crate::generate::virtual_names(a.n);
    if let Some(dir) = &a.meshes {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.meshes = v.meshes.map(|_| PathBuf::new());
    v.batch = BatchFlags::default();
    let dirs: Vec<&std::path::Path> = a.meshes.iter().map(|d| d.as_path()).collect();
    let mut run = Run::start("sample", &format!("{v:?}"), &a.output, &a.batch, a.n, &dirs)?;
    // this shard's grain indices, in blocks (each one journal entry)
    let grains = run.range();
    let blocks: Vec<std::ops::Range<usize>> =
        grains.clone().step_by(GRAINS_PER_BLOCK).map(|s| s..(s + GRAINS_PER_BLOCK).min(grains.end)).collect();
    run.regroup(blocks.len());
    let sampler = model.sampler()?;
    let header = coeff_header(model.conventions.lmax);
    let streamed = run.batch_streamed(
        &blocks,
        |b| format!("grains {}..{}", b.start, b.end),
        header.as_bytes(),
        |b| {
            let drawn = sampler.sample_checked(b.start, b.len(), a.seed, grad.as_ref())?;
            let rows = drawn.rows;
            let text = coeff_rows(&names[b.clone()], &rows);
            let (mut failures, mut files) = (String::new(), String::new());
            if let Some(dir) = &a.meshes {
                let res: Vec<Result<()>> = rows
                    .par_iter()
                    .zip(&names[b.clone()])
                    .map(|(v, n)| {
                        let c = Coeffs::new(v.clone(), model.conventions.clone())?;
                        let mesh = crate::reconstruct::reconstruct(&c, a.resolution)?;
                        crate::io::mesh::write_mesh(&dir.join(format!("{n}.stl")), &mesh)
                    })
                    .collect();
                for (r, n) in res.iter().zip(&names[b.clone()]) {
                    match r {
                        Ok(()) => files.push_str(&format!("{n}.stl\n")),
                        Err(e) => failures.push_str(&format!("{n}: no mesh: {e}\n")),
                    }
                }
            }
            Ok((text, vec![failures, files, format!("{}\n", drawn.rejected)]))
        },
    )?;
    if let Some((n, e)) = streamed.outcome.failed.first() {
        return Err(Error::Numeric(format!("{n}: {e}")));
    }
    let mut failures = 0;
    let mut rejected = 0;
    let mut files = Vec::new();
    run.for_each_done(|_, p| {
        rejected += p.get(2).and_then(|r| r.trim().parse::<usize>().ok()).unwrap_or(0);
        for l in p[0].lines() {
            eprintln!("shgrain sample: {l}");
            failures += 1;
        }
        files.extend(p[1].lines().map(str::to_string));
        Ok(())
    })?;
    let fp = run.fingerprint().to_string();
    install_coeff_csv(&streamed.data, &a.output, &model.conventions, Some(&fp), grains.len(), &streamed.digest)?;
    let digest = streamed.digest;
    let mut outputs = vec![csv_output("output", "coeff-csv", &a.output, digest)];
    if let Some(dir) = &a.meshes {
        outputs.push(folder_output("meshes", dir, files));
    }
    run.finish(outputs)?;
    Ok((grains.len(), failures, rejected))
}

/// Runs `shgrain sample`; some failed when a mesh could not be written.
pub fn run(a: SampleArgs) -> Outcome {
    let (n, f, rej) = go(&a)?;
    let rate = 100.0 * rej as f64 / (n + rej).max(1) as f64;
    eprintln!(
        "shgrain sample: {n} virtual grains -> {} ({rej} draw(s) with r ≤ 0 somewhere refused and redrawn: {rate:.3} % of draws)",
        a.output.display()
    );
    if f > 0 {
        eprintln!("shgrain sample: {f} mesh(es) could not be written");
        return Ok(Finished::SomeFailed);
    }
    Ok(Finished::AllOk)
}
