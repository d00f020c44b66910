//! Writes a DEM setup ([`crate::dem::Setup`]) as the input files of one DEM code, every file
//! atomically: the one function behind `shgrain export-dem` and `shg_dem_export*`.
//!
//! Layout of the output folder by format: LIGGGHTS `in.liggghts` + `templates/*.txt`; LAMMPS
//! `in.lammps` + `templates/*.mol`; YADE `yade_run.py`; PFC `pfc_run.p3dat`; MercuryDPM
//! `templates/*.clump` + `mercury_assembly.txt`. `.anm` files given are copied (checked by
//! reading them) into `templates/` for SH-capable codes.

use crate::dem::{self, Format, Setup};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use std::io::Write;
use std::path::{Path, PathBuf};

type Put<'a> = dyn FnMut(&str, &dyn Fn(&mut dyn Write) -> Result<()>) -> Result<()> + 'a;

/// Writes `s` for `format` into `dir` (created if needed), plus the `.anm` files `anm`;
/// returns the number of files written.
///
/// # Errors
/// [`Error::Io`] naming the file; as [`crate::io::anm::read_anm`] for the `.anm` files.
pub fn write_dem(dir: &Path, format: Format, s: &Setup, anm: &[PathBuf]) -> Result<usize> {
    std::fs::create_dir_all(dir.join("templates")).map_err(|e| Error::io(dir, e))?;
    let mut n = 0;
    let mut put = |rel: &str, f: &dyn Fn(&mut dyn Write) -> Result<()>| -> Result<()> {
        write_atomic(&dir.join(rel), |w| f(w))?;
        n += 1;
        Ok(())
    };
    write_format(format, s, &mut put)?;
    for p in anm {
        let c = crate::io::anm::read_anm(p)?;
        let name = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        crate::io::anm::write_anm(&dir.join("templates").join(name), &c)?;
        n += 1;
    }
    Ok(n)
}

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

/// `shgrain export-dem`: reads the clump folder written by `shgrain clump` (every `*.txt`
/// a template, every `*.anm` copied), draws the setup and writes `format`'s files into
/// `out_dir`; returns the number of files written.
///
/// # Errors
/// As [`crate::io::clump::read_templates`], [`crate::dem::setup`] and [`write_dem`].
pub fn export_folder(clumps: &Path, format: Format, o: &crate::dem::SetupOptions, out_dir: &Path) -> Result<usize> {
    let (templates, anm) = crate::io::clump::read_templates(clumps)?;
    let s = crate::dem::setup(templates, o)?;
    write_dem(out_dir, format, &s, &anm)
}
