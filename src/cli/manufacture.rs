//! `shgrain manufacture`: the thesis's manufactured populations (Tables 4.1, 4.2) as a
//! coefficient table, a parameter table (the truth) and optionally meshes.

use super::common::{Finished, Outcome};
use crate::sh::{Conventions, FrameKind};
use crate::stats::manufacture::{manufacture, Family, Population};
use crate::Error;
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `shgrain manufacture`.
#[derive(Args, Debug)]
pub struct ManufactureArgs {
    /// Family (spheroid, prolate, oblate, cube, cylinder, diamond, box); with --mix a
    /// comma-separated list (default: prolate,oblate,spheroid,cube,cylinder).
    #[arg(value_delimiter = ',', value_parser = super::common::choice(Family::ALL.map(Family::name), Family::parse))]
    pub family: Vec<Family>,
    /// Grains per family (≥ 1).
    #[arg(short, default_value_t = 1000, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub n: usize,
    /// Seed of the random draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output coefficient CSV (`name,c0..`); the parameters go to `<stem>.params.csv` and the
    /// conventions to `<csv>.json`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// SH degree.
    #[arg(long, default_value_t = 20)]
    pub lmax: usize,
    /// Grid oversampling of the quadrature of r(θ, φ).
    #[arg(long, default_value_t = 4.0)]
    pub oversampling: f64,
    /// A labelled mixture of several families (n each).
    #[arg(long)]
    pub mix: bool,
    /// Also write each grain's analytic surface as a mesh here.
    #[arg(long)]
    pub meshes: Option<PathBuf>,
    /// Mesh format.
    #[arg(long, value_enum, default_value_t = super::common::MeshOut::Stl)]
    pub format: super::common::MeshOut,
    /// Subdivision of the geodesic sphere the meshes sample r(θ, φ) on (20·n² faces).
    #[arg(long, default_value_t = 24)]
    pub resolution: usize,
}

/// The parameter table's path: `coeffs.csv` → `coeffs.params.csv`.
pub fn params_path(output: &Path) -> PathBuf {
    let stem = output.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    output.with_file_name(format!("{stem}.params.csv"))
}

fn families(a: &ManufactureArgs) -> crate::Result<Vec<Family>> {
    let f = match (a.family.is_empty(), a.mix) {
        (false, _) => a.family.clone(),
        (true, true) => vec![Family::Prolate, Family::Oblate, Family::Spheroid, Family::Cube, Family::Cylinder],
        (true, false) => return Err(Error::Param("a family is required (spheroid, prolate, oblate, cube, cylinder, diamond, box)".into())),
    };
    if f.len() > 1 && !a.mix {
        return Err(Error::Param(format!("{} families given: add --mix for a labelled mixture", f.len())));
    }
    Ok(f)
}

fn write_params(path: &Path, p: &Population) -> crate::Result<()> {
    crate::io::atomic::write_atomic(path, |w| {
        let e = |e: std::io::Error| Error::io(path, e);
        writeln!(w, "name,family,L,A,rE,rF,e1,e2").map_err(e)?;
        for (n, q) in p.names.iter().zip(&p.params) {
            writeln!(
                w,
                "{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
                crate::io::csv_text::field(n),
                q.family.name(),
                q.l,
                q.a,
                q.re,
                q.rf,
                q.e1,
                q.e2
            )
            .map_err(e)?;
        }
        Ok(())
    })
}

fn write_meshes(dir: &Path, a: &ManufactureArgs, p: &Population) -> crate::Result<()> {
    let ext = a.format.extension();
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let sphere = crate::mesh::sphere::geodesic_sphere(a.resolution);
    for (n, q) in p.names.iter().zip(&p.params) {
        // the analytic surface sampled at the sphere's directions (not the SH series)
        let s = q.shape();
        let mut m = sphere.clone();
        for v in m.positions.iter_mut() {
            let r = s.radius(v[1].atan2(v[0]), v[2].clamp(-1.0, 1.0).acos());
            *v = [r * v[0], r * v[1], r * v[2]];
        }
        crate::io::mesh::write_mesh(&dir.join(format!("{n}.{ext}")), &m)?;
    }
    Ok(())
}

fn go(a: &ManufactureArgs) -> crate::Result<usize> {
    let f = families(a)?;
    let p = manufacture(&f, a.n, a.seed, a.lmax, a.oversampling)?;
    let mut t = crate::io::coeffs::CoeffTable::new(Conventions::new(a.lmax, FrameKind::Principal));
    t.names = p.names.clone();
    t.values = (0..p.coeffs.nrows()).map(|j| p.coeffs.row(j).iter().copied().collect()).collect();
    crate::io::coeffs::write_coeff_table(&a.output, &t)?;
    write_params(&params_path(&a.output), &p)?;
    if let Some(d) = &a.meshes {
        write_meshes(d, a, &p)?;
    }
    Ok(p.names.len())
}

/// Runs `shgrain manufacture`; returns the exit code (0 ok, 2 bad arguments or failure).
pub fn run(a: ManufactureArgs) -> Outcome {
    let n = go(&a)?;
    eprintln!("shgrain manufacture: {n} grains -> {} (+ {})", a.output.display(), params_path(&a.output).display());
    Ok(Finished::AllOk)
}
