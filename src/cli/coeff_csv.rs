//! Coefficient tables for the statistics commands: CSV `name,c0..c{d-1}` plus the sidecar
//! `<csv>.json` holding the [`Conventions`]. A stop-gap with the layout of
//! `shgrain::io::coeffs` until that module is on main; then these two functions become calls.

use crate::error::{Error, Result};
use crate::sh::Conventions;
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};

/// The sidecar path `<csv>.json`.
pub fn sidecar(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Writes the table and its sidecar atomically (`{:e}` shortest round-trip floats).
pub fn write(path: &Path, names: &[String], c: &DMatrix<f64>, conv: &Conventions) -> Result<()> {
    crate::io::atomic::write_atomic(path, |w| {
        let e = |e: std::io::Error| Error::io(path, e);
        let header: Vec<String> = std::iter::once("name".to_string()).chain((0..c.ncols()).map(|i| format!("c{i}"))).collect();
        writeln!(w, "{}", header.join(",")).map_err(e)?;
        for (j, n) in names.iter().enumerate() {
            let mut line = n.clone();
            for i in 0..c.ncols() {
                line.push(',');
                line.push_str(&format!("{:e}", c[(j, i)]));
            }
            writeln!(w, "{line}").map_err(e)?;
        }
        Ok(())
    })?;
    let sc = sidecar(path);
    let json = serde_json::to_string_pretty(conv).map_err(|e| Error::Parse(format!("{}: {e}", sc.display())))?;
    crate::io::atomic::write_atomic(&sc, |w| w.write_all(json.as_bytes()).map_err(|e| Error::io(&sc, e)))
}

/// Reads a table: names, coefficients (rows = grains) and the sidecar's conventions when the
/// sidecar exists (otherwise the library's conventions for the lmax of the column count).
///
/// # Errors
/// [`Error::Io`], [`Error::Parse`] (line and column of a bad number, a ragged row, a column
/// count that is not a square), [`Error::Empty`] for a file without grains,
/// [`Error::Mismatch`] when the sidecar's lmax disagrees with the columns.
pub fn read(path: &Path) -> Result<(Vec<String>, DMatrix<f64>, Conventions)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| Error::Empty(format!("{}: empty file (no header, no grains)", path.display())))?;
    let ncol = header.split(',').count() - 1;
    let lmax = crate::sh::lmax_of_len(ncol).ok_or_else(|| {
        Error::Parse(format!("{}: {ncol} coefficient columns is not (lmax+1)² for any lmax", path.display()))
    })?;
    let mut names = Vec::new();
    let mut vals = Vec::new();
    for (ln, l) in lines {
        let mut it = l.split(',');
        names.push(it.next().unwrap_or("").trim().to_string());
        let row: Vec<&str> = it.collect();
        if row.len() != ncol {
            return Err(Error::Parse(format!("{}: line {}: {} coefficients, the header has {ncol}", path.display(), ln + 1, row.len())));
        }
        for (i, s) in row.iter().enumerate() {
            let v: f64 = s.trim().parse().map_err(|_| Error::Parse(format!("{}: line {}, c{i}: {s:?} is not a number", path.display(), ln + 1)))?;
            if !v.is_finite() {
                return Err(Error::Numeric(format!("{}: line {}, c{i} = {v} is not finite", path.display(), ln + 1)));
            }
            vals.push(v);
        }
    }
    if names.is_empty() {
        return Err(Error::Empty(format!("{}: no grains (only a header)", path.display())));
    }
    let sc = sidecar(path);
    let conv = if sc.exists() {
        let s = std::fs::read_to_string(&sc).map_err(|e| Error::io(&sc, e))?;
        let c: Conventions = serde_json::from_str(&s).map_err(|e| Error::Parse(format!("{}: {e}", sc.display())))?;
        c.check_supported()?;
        if c.lmax != lmax {
            return Err(Error::Mismatch(format!("{}: lmax {} but {} has {ncol} columns (lmax {lmax})", sc.display(), c.lmax, path.display())));
        }
        c
    } else {
        Conventions::new(lmax, crate::sh::FrameKind::Principal)
    };
    Ok((names.clone(), DMatrix::from_row_slice(names.len(), ncol, &vals), conv))
}
