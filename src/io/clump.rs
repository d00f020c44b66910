//! Clump files: CLUMP's `x y z r` text (one sphere per line) and the `quality.csv` table of
//! `shgrain clump`.
//!
//! A clump file holds one sphere per line as four whitespace- (or comma-) separated numbers
//! `x y z r` in the length unit of the grain; `#` starts a comment line. `shgrain clump`
//! writes them in the grain's principal frame with the clump's centre of mass at the origin
//! (or, when asked, in the input mesh's coordinates). Beside each, `<grain>.json`
//! ([`MassRecord`]) gives the clump's mass properties and length unit.

use crate::clump::union::{union_properties, UnionOptions, UnionProperties};
use crate::clump::{Quality, Sphere};
use crate::dem::Template;
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::sh::LengthUnit;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` tag of a clump's mass-properties file.
pub const MASS_FORMAT: &str = "shgrain-clump-mass";

/// Mass properties of one clump (`<grain>.json` beside `<grain>.txt`), for users who bring
/// their own DEM code. Every length is in `units` and in the frame of the clump file
/// (`frame`: `principal`, the default of `shgrain clump`, or `input` with `--input-frame`).
/// Moments are per unit density (multiply by the density for kg·m²-type units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MassRecord {
    /// Always [`MASS_FORMAT`].
    pub format: String,
    /// Version of this layout (1).
    pub version: u32,
    /// Grain name (the clump file's stem).
    pub name: String,
    /// Length unit of the coordinates (None: unknown).
    pub units: Option<LengthUnit>,
    /// Frame of the clump file: `principal` or `input`.
    pub frame: String,
    /// Number of spheres.
    pub n_spheres: usize,
    /// Union volume (units³).
    pub volume: f64,
    /// Centre of mass of the union (uniform density), in the file's frame.
    pub centre_of_mass: [f64; 3],
    /// Principal moments of inertia per unit density (units⁵), descending.
    pub principal_moments: [f64; 3],
    /// Principal axes as rows (unit vectors in the file's frame, right-handed), in the order
    /// of `principal_moments`.
    pub principal_axes: [[f64; 3]; 3],
    /// The inertia tensor about the centre of mass per unit density, in the file's frame.
    pub inertia_tensor: [[f64; 3]; 3],
}

impl MassRecord {
    /// The mass properties of the spheres of clump `name` (as written to its file, in
    /// `frame`), by [`Template::with_pose`].
    ///
    /// # Errors
    /// As [`Template::with_pose`].
    pub fn new(name: &str, spheres: &[Sphere], units: Option<LengthUnit>, frame: &str) -> Result<MassRecord> {
        let u = union_properties(spheres, &UnionOptions::default())?;
        Ok(MassRecord::from_union(name, spheres, &u, units, frame))
    }

    /// [`MassRecord::new`] given the union's mass properties `u` of `spheres` (a clump's own
    /// [`crate::clump::Clump::props`] for its principal-frame spheres: the union of the
    /// spheres as written is the same up to the rounding of the shift, ~1e-16 relative, far
    /// below the union's own quadrature bound).
    pub fn from_union(name: &str, spheres: &[Sphere], u: &UnionProperties, units: Option<LengthUnit>, frame: &str) -> MassRecord {
        let (t, com, axes) = Template::with_union(name, spheres, u);
        let inertia = [0, 1, 2].map(|a| [0, 1, 2].map(|b| (0..3).map(|k| axes[k][a] * t.moments[k] * axes[k][b]).sum::<f64>()));
        MassRecord {
            format: MASS_FORMAT.into(),
            version: 1,
            name: name.into(),
            units,
            frame: frame.into(),
            n_spheres: spheres.len(),
            volume: t.volume,
            centre_of_mass: com,
            principal_moments: t.moments,
            principal_axes: axes,
            inertia_tensor: inertia,
        }
    }
}

/// Writes a [`MassRecord`] as pretty JSON, atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_mass_record(p: &Path, r: &MassRecord) -> Result<()> {
    write_atomic(p, |w| {
        serde_json::to_writer_pretty(&mut *w, r).map_err(|e| Error::Io(format!("{}: {e}", p.display())))?;
        writeln!(w).map_err(|e| Error::io(p, e))
    })
}

/// The length unit recorded in a clump folder's mass files (`*.json` with the
/// [`MASS_FORMAT`] tag): None when there are none or none records a unit.
///
/// # Errors
/// [`Error::Parse`] for a mass file that does not parse; [`Error::Mismatch`] when two files
/// record different units (both named).
pub fn read_units(dir: &Path) -> Result<Option<LengthUnit>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut files: Vec<PathBuf> =
        rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|e| e == "json")).collect();
    files.sort();
    let mut found: Option<(LengthUnit, PathBuf)> = None;
    for p in files {
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::Parse(format!("{}: {e}", p.display())))?;
        if v.get("format").and_then(|f| f.as_str()) != Some(MASS_FORMAT) {
            continue;
        }
        let r: MassRecord = serde_json::from_value(v).map_err(|e| Error::Parse(format!("{}: {e}", p.display())))?;
        if let Some(u) = r.units {
            match &found {
                Some((v, q)) if *v != u => {
                    return Err(Error::Mismatch(format!(
                        "{} records units {:?} but {} records {:?}: one clump folder, one unit",
                        q.display(),
                        v.name(),
                        p.display(),
                        u.name()
                    )))
                }
                Some(_) => {}
                None => found = Some((u, p)),
            }
        }
    }
    Ok(found.map(|(u, _)| u))
}

/// The header of `quality.csv` (the columns of [`Quality`], in order, after `name`).
pub const QUALITY_HEADER: &str = "name,n_spheres,r_min,r_max,volume,volume_error,com_offset,inertia_error,surface_mean,surface_max";

/// Writes spheres as a clump file (`%.12e` numbers), atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_clump_file(p: &Path, spheres: &[Sphere]) -> Result<()> {
    write_atomic(p, |w| {
        for s in spheres {
            writeln!(w, "{:.12e} {:.12e} {:.12e} {:.12e}", s.c[0], s.c[1], s.c[2], s.r).map_err(|e| Error::io(p, e))?;
        }
        Ok(())
    })
}

/// One line of `quality.csv` (with its `\n`), as [`write_quality_csv`] writes it.
pub fn quality_row(n: &str, q: &Quality) -> String {
    format!(
        "{},{},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
        crate::io::csv_text::field(n),
        q.n_spheres,
        q.r_min,
        q.r_max,
        q.volume,
        q.volume_error,
        q.com_offset,
        q.inertia_error,
        q.surface_mean,
        q.surface_max
    )
}

/// Writes the quality rows of named clumps as `quality.csv` ([`QUALITY_HEADER`]), atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_quality_csv(p: &Path, rows: &[(String, Quality)]) -> Result<()> {
    write_atomic(p, |w| {
        let e = |e: std::io::Error| Error::io(p, e);
        writeln!(w, "{QUALITY_HEADER}").map_err(e)?;
        for (n, q) in rows {
            w.write_all(quality_row(n, q).as_bytes()).map_err(e)?;
        }
        Ok(())
    })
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
        let v: Vec<f64> = l
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::Parse(format!("{}:{}: {e}", p.display(), i + 1)))?;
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

/// Reads every clump of a folder (`*.txt`, sorted by name) into templates named by file
/// stem, and lists the folder's `.anm` files (sorted).
///
/// # Errors
/// [`Error::Empty`] when there is no clump file; as [`read_clump`] and [`Template::new`].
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clump_file_round_trips_and_bad_lines_are_named() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("g.txt");
        let s = vec![Sphere { c: [0.1, -0.2, 1.0 / 3.0], r: 0.5 }, Sphere { c: [1e-3, 2.0, 3.0], r: 0.25 }];
        write_clump_file(&p, &s).unwrap();
        let back = read_clump(&p).unwrap();
        for (a, b) in s.iter().zip(&back) {
            for k in 0..3 {
                assert!((a.c[k] - b.c[k]).abs() <= 1e-12 * a.c[k].abs().max(1e-3));
            }
            assert!((a.r - b.r).abs() <= 1e-12 * a.r);
        }
        std::fs::write(&p, "0 0 0 1\n1 2 3\n").unwrap();
        let e = read_clump(&p).unwrap_err().to_string();
        assert!(e.contains("g.txt:2"), "{e}");
        std::fs::write(&p, "# nothing\n").unwrap();
        assert!(matches!(read_clump(&p), Err(Error::Empty(_))));
    }

    #[test]
    fn mass_records_give_the_union_and_the_folder_unit() {
        let d = tempfile::tempdir().unwrap();
        // two equal balls on the x axis, off the origin: centre halfway, axis x has the
        // smallest moment (listed last), volumes and moments from the union
        let s = vec![Sphere { c: [1.0, 2.0, 3.0], r: 0.5 }, Sphere { c: [1.6, 2.0, 3.0], r: 0.5 }];
        let r = MassRecord::new("g", &s, Some(LengthUnit::Mm), "input").unwrap();
        let u = crate::clump::union::union_properties(&s, &Default::default()).unwrap();
        assert!((r.volume / u.volume - 1.0).abs() < 1e-12);
        for a in 0..3 {
            assert!((r.centre_of_mass[a] - [1.3, 2.0, 3.0][a]).abs() < 1e-12);
            for b in 0..3 {
                assert!((r.inertia_tensor[a][b] - u.inertia[a][b]).abs() < 1e-12 * u.inertia[0][0].abs().max(u.inertia[1][1]));
            }
        }
        assert!((r.principal_axes[2][0].abs() - 1.0).abs() < 1e-12, "{:?}", r.principal_axes);
        write_mass_record(&d.path().join("g.json"), &r).unwrap();
        assert_eq!(read_units(d.path()).unwrap(), Some(LengthUnit::Mm));
        let other = MassRecord { units: Some(LengthUnit::M), name: "h".into(), ..r };
        write_mass_record(&d.path().join("h.json"), &other).unwrap();
        let e = read_units(d.path()).unwrap_err().to_string();
        assert!(e.contains("g.json") && e.contains("h.json"), "{e}");
    }
}
