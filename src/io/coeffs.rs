//! Coefficient tables: a plain CSV (`name,c0,…,c{d−1}`, one header row, one row per grain)
//! and a JSON sidecar `<file>.json` holding the [`Conventions`].
//!
//! The CSV stays readable by any CSV reader; numbers are written in Rust's shortest
//! round-trip form, so a table read back is bit-identical. Columns other than `name` and
//! `c0…` are ignored on reading (e.g. generating parameters written beside the coefficients
//! by other commands). A CSV without a sidecar is read with this library's conventions,
//! `frame = input`, unfiltered, and [`CoeffTable::sidecar_found`] is `false` so that the
//! caller can warn.

use crate::error::{Error, Result};
use crate::sh::{lmax_of_len, n_coeffs, Coeffs, Conventions, FrameKind};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Format name written in every sidecar.
pub const SIDECAR_FORMAT: &str = "shgrain-coeffs";
/// Version of the sidecar format; files with a larger number are refused.
pub const SIDECAR_VERSION: u32 = 1;

/// A table of coefficient sets sharing one set of conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct CoeffTable {
    /// Grain names, one per row.
    pub names: Vec<String>,
    /// Conventions of every row.
    pub conventions: Conventions,
    /// Coefficients per grain, each of length `(lmax+1)²`.
    pub values: Vec<Vec<f64>>,
    /// Whether the conventions came from a sidecar (false: assumed).
    pub sidecar_found: bool,
}

#[derive(Serialize, Deserialize)]
struct Sidecar {
    format: String,
    version: u32,
    n_grains: usize,
    conventions: Conventions,
}

impl CoeffTable {
    /// An empty table with `conventions`.
    pub fn new(conventions: Conventions) -> Self {
        CoeffTable { names: Vec::new(), conventions, values: Vec::new(), sidecar_found: true }
    }

    /// Number of grains.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the table has no grains.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Row `i` as [`Coeffs`].
    pub fn coeffs(&self, i: usize) -> Coeffs {
        Coeffs { values: self.values[i].clone(), conventions: self.conventions.clone() }
    }

    /// Appends a grain, checking its conventions against the table's.
    ///
    /// # Errors
    /// [`Error::Mismatch`] when lmax, filter or frame differ.
    pub fn push(&mut self, name: String, c: &Coeffs) -> Result<()> {
        if c.conventions != self.conventions {
            return Err(Error::Mismatch(format!(
                "grain {name}: conventions (lmax {}, filter {:?}, frame {:?}) differ from the table's (lmax {}, filter {:?}, frame {:?})",
                c.conventions.lmax, c.conventions.filter, c.conventions.frame,
                self.conventions.lmax, self.conventions.filter, self.conventions.frame
            )));
        }
        self.names.push(name);
        self.values.push(c.values.clone());
        Ok(())
    }
}

/// The sidecar path of a CSV: `<csv>.json`.
pub fn sidecar_path(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Writes the CSV and its sidecar (each atomically).
///
/// # Errors
/// [`Error::Io`] for file-system failures; [`Error::Mismatch`] for a row of the wrong length.
pub fn write_coeff_table(path: &Path, t: &CoeffTable) -> Result<()> {
    let d = n_coeffs(t.conventions.lmax);
    if let Some(i) = t.values.iter().position(|v| v.len() != d) {
        return Err(Error::Mismatch(format!("row {i} ({}) has {} values, not {d}", t.names[i], t.values[i].len())));
    }
    super::atomic::write_atomic(path, |w| {
        let mut s = String::from("name");
        for i in 0..d {
            s.push_str(&format!(",c{i}"));
        }
        s.push('\n');
        w.write_all(s.as_bytes()).map_err(|e| Error::io(path, e))?;
        for (n, v) in t.names.iter().zip(&t.values) {
            s.clear();
            s.push_str(&csv_field(n));
            for x in v {
                s.push(',');
                s.push_str(&format!("{x}"));
            }
            s.push('\n');
            w.write_all(s.as_bytes()).map_err(|e| Error::io(path, e))?;
        }
        Ok(())
    })?;
    let side = Sidecar { format: SIDECAR_FORMAT.into(), version: SIDECAR_VERSION, n_grains: t.len(), conventions: t.conventions.clone() };
    let json = serde_json::to_string_pretty(&side).map_err(|e| Error::Parse(e.to_string()))?;
    let sp = sidecar_path(path);
    super::atomic::write_atomic(&sp, |w| w.write_all(json.as_bytes()).map_err(|e| Error::io(&sp, e)))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Reads a coefficient CSV and its sidecar.
///
/// # Errors
/// [`Error::Io`], [`Error::Parse`] (naming line and column) for malformed CSV, missing
/// `name`/`c…` columns or non-numbers; [`Error::Numeric`] for NaN/inf; [`Error::Mismatch`]
/// when the sidecar disagrees with the columns or is of a newer version; [`Error::Empty`]
/// when there are no rows.
pub fn read_coeff_table(path: &Path) -> Result<CoeffTable> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| Error::Io(format!("{}: {e}", path.display())))?;
    let headers = rdr.headers().map_err(|e| Error::Parse(format!("{}: {e}", path.display())))?.clone();
    let name_col = headers.iter().position(|h| h == "name").ok_or_else(|| Error::Parse(format!("{}: no `name` column", path.display())))?;
    let mut ccols: Vec<(usize, usize)> = headers
        .iter()
        .enumerate()
        .filter_map(|(j, h)| h.strip_prefix('c').and_then(|r| r.parse::<usize>().ok()).map(|i| (i, j)))
        .collect();
    ccols.sort();
    if ccols.is_empty() || ccols.iter().enumerate().any(|(k, &(i, _))| k != i) {
        return Err(Error::Parse(format!("{}: coefficient columns must be c0, c1, … without gaps", path.display())));
    }
    let lmax = lmax_of_len(ccols.len())
        .ok_or_else(|| Error::Parse(format!("{}: {} coefficient columns is not (lmax+1)^2", path.display(), ccols.len())))?;
    let sp = sidecar_path(path);
    let (conventions, sidecar_found) = if sp.exists() {
        let text = std::fs::read_to_string(&sp).map_err(|e| Error::io(&sp, e))?;
        let side: Sidecar = serde_json::from_str(&text).map_err(|e| Error::Parse(format!("{}: {e}", sp.display())))?;
        if side.format != SIDECAR_FORMAT {
            return Err(Error::Mismatch(format!("{}: format {:?} is not {SIDECAR_FORMAT:?}", sp.display(), side.format)));
        }
        if side.version > SIDECAR_VERSION {
            return Err(Error::Mismatch(format!(
                "{}: sidecar version {} is newer than this shgrain reads ({SIDECAR_VERSION}); upgrade shgrain",
                sp.display(),
                side.version
            )));
        }
        side.conventions.check_supported()?;
        if side.conventions.lmax != lmax {
            return Err(Error::Mismatch(format!("{}: sidecar says lmax {} but the CSV has lmax {lmax}", sp.display(), side.conventions.lmax)));
        }
        (side.conventions, true)
    } else {
        (Conventions::new(lmax, FrameKind::Input), false)
    };
    let mut t = CoeffTable::new(conventions);
    t.sidecar_found = sidecar_found;
    for (r, rec) in rdr.records().enumerate() {
        let line = r + 2;
        let rec = rec.map_err(|e| Error::Parse(format!("{}:{line}: {e}", path.display())))?;
        let name = rec.get(name_col).unwrap_or("").to_string();
        let mut v = Vec::with_capacity(ccols.len());
        for &(i, j) in &ccols {
            let s = rec.get(j).ok_or_else(|| Error::Parse(format!("{}:{line}: missing column c{i}", path.display())))?;
            let x: f64 = s.parse().map_err(|_| Error::Parse(format!("{}:{line}: c{i} = {s:?} is not a number", path.display())))?;
            if !x.is_finite() {
                return Err(Error::Numeric(format!("{}:{line}: c{i} of grain {name} is {x}", path.display())));
            }
            v.push(x);
        }
        t.names.push(name);
        t.values.push(v);
    }
    if t.is_empty() {
        return Err(Error::Empty(format!("{}: no grains in the table", path.display())));
    }
    Ok(t)
}

/// Reads what a coefficient-consuming command is given: one coefficient CSV, or any number
/// of `.anm` files (one grain each, named by file name; all must share lmax).
///
/// # Errors
/// [`Error::Empty`] for no inputs; [`Error::Mismatch`] for several CSVs, a mix of CSV and
/// `.anm`, or `.anm` files of different lmax; otherwise as the readers.
pub fn read_coeff_inputs(paths: &[PathBuf]) -> Result<CoeffTable> {
    if paths.is_empty() {
        return Err(Error::Empty("no coefficient input given".into()));
    }
    let is_csv = |p: &PathBuf| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if paths.iter().any(is_csv) {
        if paths.len() != 1 {
            return Err(Error::Mismatch("give one coefficient CSV, or any number of .anm files (not both)".into()));
        }
        return read_coeff_table(&paths[0]);
    }
    let mut table: Option<CoeffTable> = None;
    for p in paths {
        let c = super::anm::read_anm(p)?;
        let name = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        match &mut table {
            None => {
                let mut t = CoeffTable::new(c.conventions.clone());
                t.push(name, &c)?;
                table = Some(t);
            }
            Some(t) => {
                if c.lmax() != t.conventions.lmax {
                    return Err(Error::Mismatch(format!(
                        "{} has lmax {} but {} has lmax {}: .anm inputs must share lmax",
                        p.display(),
                        c.lmax(),
                        t.names[0],
                        t.conventions.lmax
                    )));
                }
                t.push(name, &c)?;
            }
        }
    }
    table.ok_or_else(|| Error::Empty("no coefficient input given".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_is_bit_exact() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.csv");
        let mut t = CoeffTable::new(Conventions::new(2, FrameKind::Principal));
        let v: Vec<f64> = (0..9).map(|i| (i as f64 * 0.7391).sin() * 1e-3 + 1.0 / 3.0).collect();
        t.push("a,b".into(), &Coeffs::new(v.clone(), t.conventions.clone()).unwrap()).unwrap();
        t.push("g2".into(), &Coeffs::new(v.iter().map(|x| -x).collect(), t.conventions.clone()).unwrap()).unwrap();
        write_coeff_table(&p, &t).unwrap();
        let back = read_coeff_table(&p).unwrap();
        assert_eq!(back, t);
        // without the sidecar: conventions assumed, flagged
        std::fs::remove_file(sidecar_path(&p)).unwrap();
        let back = read_coeff_table(&p).unwrap();
        assert!(!back.sidecar_found);
        assert_eq!(back.conventions.frame, FrameKind::Input);
    }

    #[test]
    fn bad_tables_are_refused_with_the_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.csv");
        std::fs::write(&p, "name,c0,c1,c2,c3\ng,1,2,x,4\n").unwrap();
        let e = read_coeff_table(&p).unwrap_err().to_string();
        assert!(e.contains(":2:") && e.contains("c2"), "{e}");
        std::fs::write(&p, "name,c0,c1,c2,c3\ng,1,2,NaN,4\n").unwrap();
        assert!(matches!(read_coeff_table(&p), Err(Error::Numeric(_))));
        std::fs::write(&p, "name,c0,c1,c2,c3\n").unwrap();
        assert!(matches!(read_coeff_table(&p), Err(Error::Empty(_))));
        std::fs::write(&p, "name,c0,c1,c2\ng,1,2,3\n").unwrap();
        assert!(read_coeff_table(&p).is_err());
        std::fs::write(&p, "name,c0,c1,c2,c3\ng,1,2,3,4\n").unwrap();
        std::fs::write(sidecar_path(&p), r#"{"format":"shgrain-coeffs","version":99,"n_grains":1,"conventions":{"basis":"real-orthonormal","condon_shortley_phase":false,"index":"i = l*l + l + m","lmax":1,"filter":{"kind":"none"},"frame":"input","angles":""}}"#).unwrap();
        assert!(read_coeff_table(&p).unwrap_err().to_string().contains("newer"));
    }
}
