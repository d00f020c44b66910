//! Writes a DEM setup ([`crate::dem::Setup`]) as the input files of one DEM code, every file
//! atomically: the one function behind `shgrain export-dem` and `shg_dem_export*`.
//!
//! Layout of the output folder by format: LIGGGHTS `in.liggghts` + `templates/*.txt`; LAMMPS
//! `in.lammps` + `templates/*.mol`; YADE `yade_run.py`; PFC `pfc_run.p3dat`; MercuryDPM
//! `templates/<name>/{clump,inertia}/…` (MClump layout, both spellings) +
//! `mercury_assembly.txt` + `ShgrainSettle.cpp`. `.anm` files given are copied (checked by
//! reading them) into `templates/` for SH-capable codes. A graded setup also gets
//! `size_classes.csv`.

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
        let p = dir.join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
        write_atomic(&p, |w| f(w))?;
        n += 1;
        Ok(())
    };
    write_format(format, s, &mut put)?;
    if !s.classes.is_empty() {
        put("size_classes.csv", &|w| write_size_classes(w, s))?;
    }
    for p in anm {
        let c = crate::io::anm::read_anm(p)?;
        let name = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        crate::io::anm::write_anm(&dir.join("templates").join(name), &c)?;
        n += 1;
    }
    Ok(n)
}

/// `size_classes.csv` of a graded setup: one row per size class (metres), the templates of
/// class `c` being `c·T … c·T + T − 1`.
fn write_size_classes(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let per = s.templates.len() / s.classes.len().max(1);
    let mut o =
        String::from("# equal-number size classes of the gradation (equivalent-sphere diameters, m); d = (mean d^3 of the class)^(1/3)\n");
    o += "class,lo,hi,d,number_fraction,first_template,last_template\n";
    for (c, k) in s.classes.iter().enumerate() {
        o += &format!("{c},{:.9e},{:.9e},{:.9e},{:.9},{},{}\n", k.lo, k.hi, k.d, k.fraction, c * per, (c + 1) * per - 1);
    }
    w.write_all(o.as_bytes()).map_err(|e| Error::Io(format!("writing size_classes.csv: {e}")))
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
            let types = dem::lammps::atom_types(s);
            for (i, t) in s.templates.iter().enumerate() {
                put(&dem::lammps::template_file(i, t), &|w| dem::lammps::write_template(w, t, s.density, types[i]))?;
            }
            put("in.lammps", &|w| dem::lammps::write_script(w, s))
        }
        Format::Yade => put("yade_run.py", &|w| dem::yade::write_script(w, s)),
        Format::Pfc => put("pfc_run.p3dat", &|w| dem::pfc::write_script(w, s)),
        Format::Mercurydpm => {
            for t in &s.templates {
                for (rel, text) in dem::mercurydpm::template_files(t) {
                    put(&format!("templates/{rel}"), &|w| {
                        w.write_all(text.as_bytes()).map_err(|e| Error::Io(format!("writing {rel}: {e}")))
                    })?;
                }
            }
            put("templates/mercury_assembly.txt", &|w| dem::mercurydpm::write_assembly(w, s))?;
            put("ShgrainSettle.cpp", &|w| dem::mercurydpm::write_driver(w, s))
        }
    }
}

/// `shgrain export-dem`: reads the clump folder written by `shgrain clump` (every `*.txt`
/// a template, every `*.anm` copied, the length unit from its mass files unless `o.units`
/// names one), draws the setup and writes `format`'s files into `out_dir`; returns the
/// setup (with its warnings) and the number of files written.
///
/// # Errors
/// As [`crate::io::clump::read_templates`], [`crate::io::clump::read_units`],
/// [`crate::dem::setup`] and [`write_dem`].
pub fn export_folder(clumps: &Path, format: Format, o: &crate::dem::SetupOptions, out_dir: &Path) -> Result<(Setup, usize)> {
    let (templates, anm) = crate::io::clump::read_templates(clumps)?;
    let recorded = crate::io::clump::read_units(clumps)?;
    let mut o = o.clone();
    let mut note = None;
    match (o.units, recorded) {
        (None, r) => o.units = r,
        (Some(u), Some(r)) if u != r => {
            note = Some(format!("--units {} overrides the unit {} recorded in {}", u.name(), r.name(), clumps.display()))
        }
        _ => {}
    }
    let mut s = crate::dem::setup(templates, &o)?;
    if let Some(n) = note {
        s.warnings.insert(0, n);
    }
    let n = write_dem(out_dir, format, &s, &anm)?;
    Ok((s, n))
}
