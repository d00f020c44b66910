//! `shgrain export-dem`: DEM templates and a ready-to-run settling script from a clumps folder.

use crate::clump::Sphere;
use crate::dem::{self, Setup, SetupOptions, Template};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use clap::{Args, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};

/// DEM code.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// LIGGGHTS 3.x: `in.liggghts` + `templates/*.txt`.
    Liggghts,
    /// YADE: `yade_run.py`.
    Yade,
    /// LAMMPS: `in.lammps` + `templates/*.mol`.
    Lammps,
    /// Itasca PFC 3D: `pfc_run.p3dat` (not verified by a run).
    Pfc,
    /// MercuryDPM: `templates/*.clump` + `mercury_assembly.txt` (not verified by a run).
    Mercurydpm,
}

/// Arguments of `shgrain export-dem`.
#[derive(Args, Debug)]
pub struct ExportDemArgs {
    /// Target DEM code.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Folder written by `shgrain clump` (`*.txt` clumps, optional `*.anm`).
    pub clumps: PathBuf,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Grain density (kg/m³).
    #[arg(long, default_value_t = 2650.0)]
    pub density: f64,
    /// Number of grains in the assembly (default: one per clump).
    #[arg(long)]
    pub assembly: Option<usize>,
    /// Box size X Y Z (m); default: a box that holds the insertion lattice.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"])]
    pub r#box: Option<Vec<f64>>,
    /// Seed of the assembly draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Time steps of the run.
    #[arg(long, default_value_t = 20000)]
    pub steps: usize,
    /// Young's modulus of the contacts (Pa).
    #[arg(long, default_value_t = 5e7)]
    pub young: f64,
    /// Let the DEM code compute mass and inertia itself (for verification; default: ours,
    /// given explicitly wherever the format allows).
    #[arg(long)]
    pub dem_computes_mass: bool,
}

/// Runs `shgrain export-dem`; exit code 0, 1 (failure) or 2 (bad arguments).
pub fn run(a: ExportDemArgs) -> i32 {
    match export(&a) {
        Ok(n) => {
            eprintln!("shgrain export-dem: {n} files in {}", a.output.display());
            0
        }
        Err(e) => {
            eprintln!("shgrain export-dem: {e}");
            if matches!(e, Error::Param(_) | Error::Empty(_)) {
                2
            } else {
                1
            }
        }
    }
}

/// Reads a clump file: `x y z r` per line (`#` comments and blank lines skipped).
///
/// # Errors
/// [`Error::Parse`] naming the file and line; [`Error::Empty`] for a file with no sphere.
pub fn read_clump(p: &Path) -> Result<Vec<Sphere>> {
    let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = l.split(|c: char| c.is_whitespace() || c == ',').filter(|s| !s.is_empty()).map(|s| s.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|e| Error::Parse(format!("{}:{}: {e}", p.display(), i + 1)))?;
        if v.len() != 4 || !(v[3] > 0.0) || !v.iter().all(|x| x.is_finite()) {
            return Err(Error::Parse(format!("{}:{}: expected `x y z r` with r > 0, got {l:?}", p.display(), i + 1)));
        }
        out.push(Sphere { c: [v[0], v[1], v[2]], r: v[3] });
    }
    if out.is_empty() {
        return Err(Error::Empty(format!("{}: no spheres", p.display())));
    }
    Ok(out)
}

/// Reads every clump of a folder (sorted by name) into templates.
///
/// # Errors
/// [`Error::Empty`] when there is none; as [`read_clump`] and [`Template::new`].
pub fn read_templates(dir: &Path) -> Result<(Vec<Template>, Vec<PathBuf>)> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut txt = Vec::new();
    let mut anm = Vec::new();
    for e in rd {
        let p = e.map_err(|e| Error::io(dir, e))?.path();
        match p.extension().and_then(|e| e.to_str()) {
            Some("txt") => txt.push(p),
            Some("anm") => anm.push(p),
            _ => {}
        }
    }
    txt.sort();
    anm.sort();
    if txt.is_empty() {
        return Err(Error::Empty(format!("{}: no clump files (*.txt)", dir.display())));
    }
    let mut t = Vec::with_capacity(txt.len());
    for p in &txt {
        let name = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        t.push(Template::new(&name, &read_clump(p)?)?);
    }
    Ok((t, anm))
}

fn export(a: &ExportDemArgs) -> Result<usize> {
    let (templates, anm) = read_templates(&a.clumps)?;
    let box_size = match &a.r#box {
        Some(b) => Some([b[0], b[1], b[2]]),
        None => None,
    };
    let s = dem::setup(
        templates,
        &SetupOptions {
            density: a.density,
            n: a.assembly,
            box_size,
            seed: a.seed,
            steps: a.steps,
            young: a.young,
            explicit_mass: !a.dem_computes_mass,
        },
    )?;
    let dir = &a.output;
    std::fs::create_dir_all(dir.join("templates")).map_err(|e| Error::io(dir, e))?;
    let mut n = 0;
    let mut put = |rel: &str, f: &dyn Fn(&mut dyn Write) -> Result<()>| -> Result<()> {
        write_atomic(&dir.join(rel), |w| f(w))?;
        n += 1;
        Ok(())
    };
    write_format(a.format, &s, &mut put)?;
    for p in &anm {
        let c = crate::io::anm::read_anm(p)?;
        let name = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        crate::io::anm::write_anm(&dir.join("templates").join(name), &c)?;
        n += 1;
    }
    Ok(n)
}

type Put<'a> = dyn FnMut(&str, &dyn Fn(&mut dyn Write) -> Result<()>) -> Result<()> + 'a;

fn write_format(f: Format, s: &Setup, put: &mut Put) -> Result<()> {
    match f {
        Format::Liggghts => {
            for (i, t) in s.templates.iter().enumerate() {
                put(&dem::liggghts::template_file(i, t), &|w| dem::liggghts::write_template(w, t))?;
            }
            put("in.liggghts", &|w| dem::liggghts::write_script(w, s))
        }
        Format::Lammps => {
            for (i, t) in s.templates.iter().enumerate() {
                put(&dem::lammps::template_file(i, t), &|w| dem::lammps::write_template(w, t, s.density))?;
            }
            put("in.lammps", &|w| dem::lammps::write_script(w, s))
        }
        Format::Yade => put("yade_run.py", &|w| dem::yade::write_script(w, s)),
        Format::Pfc => put("pfc_run.p3dat", &|w| dem::pfc::write_script(w, s)),
        Format::Mercurydpm => {
            for (i, t) in s.templates.iter().enumerate() {
                let rel = format!("templates/{i:04}_{}.clump", t.name);
                put(&rel, &|w| dem::mercurydpm::write_template(w, t, s.density))?;
            }
            put("mercury_assembly.txt", &|w| dem::mercurydpm::write_assembly(w, s))
        }
    }
}
