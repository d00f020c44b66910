//! `shgrain demo`: the main job on built-in grains, with no input files.
//!
//! Analytic grains (sphere, ellipsoid, superquadric box, smooth cube, a bumpy grain) are
//! meshed with about 80k triangles and written as STL; each file is read back, triaged,
//! fitted at lmax 20 and reconstructed; a summary compares volumes and energy spectra with the
//! analytic truth.

use super::common::{ensure_dir, fail};
use crate::fit::{FitOptions, Fitter};
use crate::io::coeffs::{write_coeff_table, CoeffTable};
use crate::io::mesh::{read_mesh, write_mesh};
use crate::mesh::mass::mass_properties;
use crate::mesh::triage::{outer_shell, TriageRules};
use crate::reconstruct::reconstruct;
use crate::sh::analytic::Shape;
use crate::sh::filter::energy_spectrum;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder for the demo's files.
    #[arg(short, long, default_value = "shgrain-demo")]
    pub output: PathBuf,
    /// Geodesic resolution of the input meshes (20 n^2 triangles; 64 gives 81,920).
    #[arg(long, default_value_t = 64)]
    pub resolution: usize,
}

/// The built-in grains: name and shape.
pub fn demo_shapes() -> Vec<(&'static str, Shape)> {
    vec![
        ("sphere", Shape::Sphere { r: 1.0 }),
        ("ellipsoid", Shape::Ellipsoid { a: 1.0, b: 1.5, c: 2.0 }),
        ("box", Shape::Superquadric { a: 1.0, re: 0.7, rf: 0.8, e1: 0.4, e2: 0.4 }),
        ("smooth-cube", Shape::SmoothCube { eps: 0.5 }),
        ("diamond", Shape::Superquadric { a: 1.0, re: 0.8, rf: 0.9, e1: 1.5, e2: 1.5 }),
    ]
}

/// Runs `shgrain demo`.
pub fn run(a: DemoArgs) -> i32 {
    match demo(&a) {
        Ok(()) => 0,
        Err(e) => fail("demo", e),
    }
}

fn demo(a: &DemoArgs) -> crate::Result<()> {
    let dir = ensure_dir(&a.output)?;
    let meshes = ensure_dir(&dir.join("meshes"))?;
    let recon = ensure_dir(&dir.join("reconstructed"))?;
    let fitter = Fitter::new(FitOptions::default())?;
    let mut table: Option<CoeffTable> = None;
    println!("shgrain demo: analytic grains -> STL -> triage -> SH (lmax 20) -> mesh; files in {}", dir.display());
    println!("{:<12} {:>9} {:>12} {:>12} {:>12} {:>11} {:>10} {:>9}", "grain", "triangles", "V exact", "dV mesh", "dV recon", "E(20)/E(0)", "max dE(l)", "non-star");
    for (name, shape) in demo_shapes() {
        // a mesh file, as a scanner would give it, posed away from the origin
        let mut m = shape.mesh(a.resolution)?;
        m.transform(&[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [3.0, -2.0, 1.0]);
        let path = meshes.join(format!("{name}.stl"));
        write_mesh(&path, &m)?;
        let read = read_mesh(&path)?;
        let (shell, _) = outer_shell(&read, &TriageRules::default())?;
        let fit = fitter.fit(&shell)?;
        let r = reconstruct(&fit.coeffs, 40)?;
        write_mesh(&recon.join(format!("{name}.stl")), &fit.frame.unapply(&r))?;
        let exact = shape.coefficients(20, 4.0)?;
        let (ef, ee) = (energy_spectrum(&fit.coeffs.values), energy_spectrum(&exact.values));
        let de = ef.iter().zip(&ee).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / ee[0];
        let v = shape.volume();
        println!(
            "{:<12} {:>9} {:>12.6} {:>12.2e} {:>12.2e} {:>11.2e} {:>10.2e} {:>8.2}%",
            name,
            shell.n_triangles(),
            v,
            mass_properties(&shell).volume / v - 1.0,
            mass_properties(&r).volume / v - 1.0,
            ef[20] / ef[0],
            de,
            100.0 * fit.multi_fraction
        );
        let t = table.get_or_insert_with(|| CoeffTable::new(fit.coeffs.conventions.clone()));
        t.push(name.to_string(), &fit.coeffs)?;
    }
    if let Some(t) = &table {
        write_coeff_table(&dir.join("coeffs.csv"), t)?;
    }
    println!("dV: relative volume error against the exact shape; max dE(l): largest error of the energy spectrum (rotation-invariant) relative to E(0)");
    println!("wrote {}/meshes/*.stl, {}/reconstructed/*.stl, {}/coeffs.csv (+ .json sidecar)", dir.display(), dir.display(), dir.display());
    Ok(())
}
