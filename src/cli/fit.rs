//! `shgrain fit`: meshes → coefficient CSV (+ sidecar) and an optional frames table.

use super::batch::{report_failures, run_batch};
use super::common::{fail, grain_name};
use crate::fit::{Fit, FitOptions, Fitter, Quadrature};
use crate::io::coeffs::{write_coeff_table, CoeffTable};
use crate::io::mesh::read_mesh;
use crate::mesh::triage::{outer_shell, TriageReport, TriageRules};
use crate::sh::quadrature::ElementLayout;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain fit`.
#[derive(Args, Debug)]
pub struct FitArgs {
    /// Mesh files (STL, OBJ, PLY, glTF/GLB).
    #[arg(required = true)]
    pub meshes: Vec<PathBuf>,
    /// Output coefficient CSV (a sidecar `<file>.json` with the conventions is written beside it).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Highest SH degree.
    #[arg(long, default_value_t = 20)]
    pub lmax: usize,
    /// Apply the Lanczos sigma filter from this degree (thesis eq. 2.24).
    #[arg(long)]
    pub lanczos: Option<usize>,
    /// Per-grain frames table (centroid, rotation, inertias, semi-axes, star-shape fractions, triage).
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// Quadrature: `gl` (Gauss-Legendre x FFT, exact for band-limited r), or the thesis's element
    /// meshes `uniform`, `semi-uniform`, `igloo` (eq. 2.23).
    #[arg(long, default_value = "gl")]
    pub quadrature: String,
    /// Oversampling of the Gauss-Legendre grid (nlat = ceil(os*(lmax+1)), nlon = 2 nlat - 1).
    #[arg(long, default_value_t = 2.0)]
    pub oversampling: f64,
    /// Number of elements for the element quadratures.
    #[arg(long, default_value_t = 5000)]
    pub elements: usize,
    /// Gauss points per element and direction for the element quadratures.
    #[arg(long, default_value_t = 3)]
    pub ng: usize,
}

impl FitArgs {
    /// The library options these arguments ask for.
    ///
    /// # Errors
    /// [`crate::Error::Param`] for an unknown quadrature or invalid values.
    pub fn options(&self) -> crate::Result<FitOptions> {
        let quadrature = match self.quadrature.as_str() {
            "gl" | "gauss-legendre" => Quadrature::GaussLegendre { oversampling: self.oversampling },
            other => Quadrature::Elements { layout: other.parse::<ElementLayout>()?, n_elements: self.elements, ng: self.ng },
        };
        let o = FitOptions { lmax: self.lmax, quadrature, lanczos: self.lanczos };
        o.validate()?;
        Ok(o)
    }
}

/// Reads, triages and fits one mesh file.
///
/// # Errors
/// Whatever reading, triage (a defective mesh) or fitting reports.
pub fn fit_file(fitter: &Fitter, path: &std::path::Path) -> crate::Result<(Fit, TriageReport)> {
    let mesh = read_mesh(path)?;
    let (shell, rep) = outer_shell(&mesh, &TriageRules::default())?;
    drop(mesh);
    Ok((fitter.fit(&shell)?, rep))
}

/// Runs `shgrain fit`.
pub fn run(a: FitArgs) -> i32 {
    let opts = match a.options() {
        Ok(o) => o,
        Err(e) => return fail("fit", e),
    };
    let fitter = match Fitter::new(opts) {
        Ok(f) => f,
        Err(e) => return fail("fit", e),
    };
    let out = run_batch(&a.meshes, |p| p.display().to_string(), |p| fit_file(&fitter, p));
    if out.ok.is_empty() {
        report_failures("fit", &out);
        return fail("fit", "no mesh could be fitted; nothing written");
    }
    let conventions = out.ok[0].1 .0.coeffs.conventions.clone();
    let mut table = CoeffTable::new(conventions);
    for (p, (fit, _)) in &out.ok {
        if let Err(e) = table.push(grain_name(std::path::Path::new(p)), &fit.coeffs) {
            return fail("fit", e);
        }
    }
    if let Err(e) = write_coeff_table(&a.output, &table) {
        return fail("fit", e);
    }
    if let Some(fp) = &a.frames {
        let mut s = String::from(
            "name,cx,cy,cz,r00,r01,r02,r10,r11,r12,r20,r21,r22,I1,I2,I3,volume,a,b,c,multi_crossing_fraction,miss_fraction,n_rays,shell_faces,set_aside,triage\n",
        );
        for (p, (fit, rep)) in &out.ok {
            let f = &fit.frame;
            let r = &f.rotation;
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\",\"{}\"\n",
                grain_name(std::path::Path::new(p)),
                f.centroid[0],
                f.centroid[1],
                f.centroid[2],
                r[0][0],
                r[0][1],
                r[0][2],
                r[1][0],
                r[1][1],
                r[1][2],
                r[2][0],
                r[2][1],
                r[2][2],
                f.moments[0],
                f.moments[1],
                f.moments[2],
                f.volume,
                f.semi_axes[0],
                f.semi_axes[1],
                f.semi_axes[2],
                fit.multi_fraction,
                fit.miss_fraction,
                fit.n_rays,
                rep.shell.len(),
                rep.set_aside_summary().replace('"', "'"),
                rep.reason.replace('"', "'")
            ));
        }
        if let Err(e) = crate::io::atomic::write_atomic(fp, |w| w.write_all(s.as_bytes()).map_err(|e| crate::Error::io(fp, e))) {
            return fail("fit", e);
        }
    }
    for (p, (fit, rep)) in &out.ok {
        let note = if rep.set_aside.is_empty() { String::new() } else { format!("; set aside {}", rep.set_aside_summary()) };
        eprintln!(
            "{}: fitted (lmax {}, {} rays, {:.2}% not star-shaped){}",
            grain_name(std::path::Path::new(p)),
            fit.coeffs.lmax(),
            fit.n_rays,
            100.0 * fit.multi_fraction,
            note
        );
    }
    eprintln!("fit: {} of {} meshes written to {}", out.ok.len(), a.meshes.len(), a.output.display());
    report_failures("fit", &out)
}
