//! Clump files: CLUMP's `x y z r` text (one sphere per line) and the `quality.csv` table of
//! `shgrain clump`.
//!
//! A clump file holds one sphere per line as four whitespace- (or comma-) separated numbers
//! `x y z r` in the length unit of the grain; `#` starts a comment line. `shgrain clump`
//! writes them in the grain's principal frame with the clump's centre of mass at the origin
//! (or, when asked, in the input mesh's coordinates).

use crate::clump::{Quality, Sphere};
use crate::dem::Template;
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use std::path::{Path, PathBuf};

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
        "{n},{},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
        q.n_spheres, q.r_min, q.r_max, q.volume, q.volume_error, q.com_offset, q.inertia_error, q.surface_mean, q.surface_max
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
}
