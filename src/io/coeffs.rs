//! Coefficient tables: a plain CSV (`name,c0,…,c{d−1}`, one header row, one row per grain)
//! and a JSON sidecar `<file>.json` holding the [`Conventions`].
//!
//! The CSV stays readable by any CSV reader; numbers are written as the shortest decimal
//! that parses back to the same `f64` (ryu's form, see [`write_coeff_table`]), so a table
//! read back is bit-identical. Columns other than `name` and
//! `c0…` are ignored on reading (e.g. generating parameters written beside the coefficients
//! by other commands). A CSV without a sidecar is read with this library's conventions,
//! `frame = input`, unfiltered, and [`CoeffTable::sidecar_found`] is `false` so that the
//! caller can warn.

use crate::error::{Error, Result};
use crate::sh::{lmax_of_len, n_coeffs, Coeffs, Conventions, FrameKind};
use rayon::prelude::*;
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
    /// Digest (`sha256:<hex>`) of the CSV written with this sidecar: a reader that finds
    /// another CSV beside it (a pair torn by a kill or a concurrent writer) refuses the pair.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    csv_sha256: Option<String>,
    /// Fingerprint of the batch run that wrote the table (command, inputs, options, version;
    /// not the output paths or the shard): shards of one run share it (`shgrain merge`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    run: Option<String>,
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
                c.conventions.lmax,
                c.conventions.filter,
                c.conventions.frame,
                self.conventions.lmax,
                self.conventions.filter,
                self.conventions.frame
            )));
        }
        self.names.push(name);
        self.values.push(c.values.clone());
        Ok(())
    }

    /// Refuses a table holding a NaN or an infinity (nothing is written with such a number).
    ///
    /// # Errors
    /// [`Error::Numeric`] naming the first grain and coefficient.
    pub fn check_finite(&self) -> Result<()> {
        for (i, row) in self.values.iter().enumerate() {
            if let Some(k) = row.iter().position(|x| !x.is_finite()) {
                let name = self.names.get(i).map_or("?", |s| s.as_str());
                return Err(Error::Numeric(format!(
                    "grain {name} (row {}): coefficient c{k} is {}; the model or input gives numbers out of the f64 range",
                    i + 1,
                    row[k]
                )));
            }
        }
        Ok(())
    }
}

/// The sidecar path of a CSV: `<csv>.json`.
pub fn sidecar_path(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Rows formatted by one parallel task.
const ROWS_PER_TASK: usize = 32;
/// Rows formatted (written) or parsed (read) at once: bounds the memory held
/// (≈ 2048 · d · 22 bytes, 20 MB at lmax 20).
const ROWS_PER_BATCH: usize = 2048;
/// A last batch shorter than this is parsed on the calling thread.
const SEQUENTIAL_ROWS: usize = 64;

/// Writes the CSV and its sidecar as one unit ([`write_coeff_csv`], without a run fingerprint).
///
/// Rows are formatted in parallel, `ROWS_PER_TASK` rows into one byte buffer per task, and
/// the buffers are written in row order, so the bytes do not depend on the thread count.
///
/// # Errors
/// [`Error::Io`] for file-system failures; [`Error::Mismatch`] for a row of the wrong length;
/// [`Error::Numeric`] for a NaN or infinite value (nothing is written).
pub fn write_coeff_table(path: &Path, t: &CoeffTable) -> Result<()> {
    let d = n_coeffs(t.conventions.lmax);
    if t.names.len() != t.values.len() {
        return Err(Error::Mismatch(format!("{} names for {} rows", t.names.len(), t.values.len())));
    }
    if let Some(i) = t.values.iter().position(|v| v.len() != d) {
        return Err(Error::Mismatch(format!("row {i} ({}) has {} values, not {d}", t.names[i], t.values[i].len())));
    }
    t.check_finite().map_err(|e| match e {
        Error::Numeric(m) => Error::Numeric(format!("{}: not written: {m}", path.display())),
        e => e,
    })?;
    write_coeff_csv(path, &t.conventions, None, |w| {
        let io = |e| Error::io(path, e);
        let format_batch = |b: usize| -> Vec<Vec<u8>> {
            let rows = b * ROWS_PER_BATCH..((b + 1) * ROWS_PER_BATCH).min(t.len());
            t.names[rows.clone()]
                .par_chunks(ROWS_PER_TASK)
                .zip(t.values[rows].par_chunks(ROWS_PER_TASK))
                .map(|(n, v)| coeff_rows(n, v))
                .collect()
        };
        // Batch b+1 is formatted on the thread pool while batch b is written here.
        let n_batches = t.len().div_ceil(ROWS_PER_BATCH);
        let mut ready = if n_batches > 0 { format_batch(0) } else { Vec::new() };
        for b in 1..=n_batches {
            let mut next = Vec::new();
            let written = rayon::in_place_scope(|s| {
                if b < n_batches {
                    s.spawn(|_| next = format_batch(b));
                }
                ready.iter().try_for_each(|buf| w.write_all(buf)).map_err(io)
            });
            written?;
            ready = next;
        }
        Ok(t.len())
    })
    .map(|_| ())
}

/// The header line (with its `\n`) of a coefficient CSV of degree `lmax`.
pub fn coeff_header(lmax: usize) -> String {
    let mut header = String::from("name");
    for i in 0..n_coeffs(lmax) {
        header.push_str(&format!(",c{i}"));
    }
    header.push('\n');
    header
}

/// One data line (with its `\n`) of a coefficient CSV, exactly as [`write_coeff_table`] writes it.
pub fn coeff_row(name: &str, values: &[f64]) -> String {
    String::from_utf8(coeff_rows(&[name.to_string()], &[values.to_vec()])).expect("CSV rows are UTF-8")
}

/// Writes a coefficient CSV of `conventions` and its sidecar as one unit
/// ([`super::atomic::write_pair`]: the sidecar records the CSV's digest and is renamed first).
/// `body` writes the data lines (as [`coeff_row`]) after the header and returns their number;
/// `run` is the batch run's fingerprint, recorded in the sidecar. Returns the CSV's digest.
///
/// # Errors
/// [`Error::Io`] for file-system failures; errors of `body` are passed on.
pub fn write_coeff_csv<F>(path: &Path, conventions: &Conventions, run: Option<&str>, body: F) -> Result<String>
where
    F: FnOnce(&mut dyn std::io::Write) -> Result<usize>,
{
    let n_grains = std::cell::Cell::new(0);
    let sp = sidecar_path(path);
    super::atomic::write_pair(
        path,
        &sp,
        |w| {
            w.write_all(coeff_header(conventions.lmax).as_bytes()).map_err(|e| Error::io(path, e))?;
            n_grains.set(body(w)?);
            Ok(())
        },
        |digest, w| write_sidecar(&sp, conventions, n_grains.get(), digest, run, w),
    )
}

/// Installs `data_file` (a complete coefficient CSV, header and `n_grains` rows, fsync'd, in
/// `path`'s folder, with SHA-256 `digest`) as the coefficient CSV `path` with its sidecar, as
/// [`write_coeff_csv`] would have written them ([`super::atomic::install_pair`]: the sidecar is
/// renamed first).
///
/// # Errors
/// [`Error::Io`] for file-system failures.
pub fn install_coeff_csv(
    data_file: &Path,
    path: &Path,
    conventions: &Conventions,
    run: Option<&str>,
    n_grains: usize,
    digest: &str,
) -> Result<()> {
    let sp = sidecar_path(path);
    super::atomic::install_pair(data_file, path, digest, &sp, |digest, w| write_sidecar(&sp, conventions, n_grains, digest, run, w))
}

fn write_sidecar(
    sp: &Path,
    conventions: &Conventions,
    n_grains: usize,
    digest: &str,
    run: Option<&str>,
    w: &mut dyn std::io::Write,
) -> Result<()> {
    let side = Sidecar {
        format: SIDECAR_FORMAT.into(),
        version: SIDECAR_VERSION,
        n_grains,
        conventions: conventions.clone(),
        csv_sha256: Some(digest.to_string()),
        run: run.map(str::to_string),
    };
    let json = serde_json::to_string_pretty(&side).map_err(|e| Error::Parse(e.to_string()))?;
    w.write_all(json.as_bytes()).map_err(|e| Error::io(sp, e))
}

/// What a coefficient sidecar says about the run and the CSV: `(conventions, n_grains, csv
/// digest, run fingerprint)`.
///
/// # Errors
/// [`Error::Io`] / [`Error::Parse`] naming the sidecar.
pub fn read_sidecar_run(csv: &Path) -> Result<(Conventions, usize, Option<String>, Option<String>)> {
    let sp = sidecar_path(csv);
    let text = std::fs::read_to_string(&sp).map_err(|e| Error::io(&sp, e))?;
    let side: Sidecar = serde_json::from_str(&text).map_err(|e| Error::Parse(format!("{}: {e}", sp.display())))?;
    Ok((side.conventions, side.n_grains, side.csv_sha256, side.run))
}

/// The error of a CSV that is not the one its sidecar was written with.
fn torn_pair(csv: &Path, want: &str, got: &str) -> Error {
    Error::Mismatch(format!(
        "{}: this CSV is not the one its sidecar {} was written with (sidecar records {want}, the CSV is {got}): \
         a pair torn by an interrupted or concurrent write; rerun the command that wrote it (or --resume it)",
        csv.display(),
        sidecar_path(csv).display()
    ))
}

/// CSV lines `name,v0,…` of the given rows, each ending in `\n`. Numbers are the shortest
/// decimal that parses back to the same `f64` (ryu, as serde_json writes them): plain
/// decimal for 1e-5 ≤ |x| < 1e16 (`0.25`, `3.0`), exponent form otherwise (`1.5e-7`), which
/// Rust's, Python's and C's parsers all read back bit-exactly.
pub fn coeff_rows(names: &[String], values: &[Vec<f64>]) -> Vec<u8> {
    let width = values.first().map_or(0, |v| v.len());
    let mut out = Vec::with_capacity(names.len() * (16 + 25 * width));
    let mut fmt = ryu::Buffer::new();
    for (n, v) in names.iter().zip(values) {
        out.extend_from_slice(super::csv_text::field(n).as_bytes());
        for &x in v {
            out.push(b',');
            out.extend_from_slice(fmt.format(x).as_bytes());
        }
        out.push(b'\n');
    }
    out
}

/// Reads a coefficient CSV and its sidecar.
///
/// # Errors
/// [`Error::Io`], [`Error::Parse`] (naming line and column) for malformed CSV, missing
/// `name`/`c…` columns or non-numbers; [`Error::Numeric`] for NaN/inf; [`Error::Mismatch`]
/// when the sidecar disagrees with the columns or is of a newer version; [`Error::Empty`]
/// when there are no rows.
pub fn read_coeff_table(path: &Path) -> Result<CoeffTable> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::Headers) // fields are trimmed in `parse_row`, in parallel
        .from_reader(super::atomic::HashingReader::new(std::io::BufReader::with_capacity(1 << 16, file)));
    let headers = rdr.headers().map_err(|e| Error::Parse(format!("{}: {e}", path.display())))?.clone();
    let TableColumns { name: name_col, coeffs: ccols, lmax } = table_columns(&headers, path)?;
    let (conventions, sidecar_found, csv_digest) = match table_sidecar(path, lmax)? {
        Some((side, digest)) => (side, true, digest),
        None => (Conventions::new(lmax, FrameKind::Input), false, None),
    };
    let mut t = CoeffTable::new(conventions);
    t.sidecar_found = sidecar_found;
    read_rows(&mut rdr, &mut t, name_col, &ccols, path)?;
    if let Some(want) = csv_digest {
        let got = rdr.into_inner().digest();
        if got != want {
            return Err(torn_pair(path, &want, &got));
        }
    }
    if t.is_empty() {
        return Err(Error::Empty(format!("{}: no grains in the table", path.display())));
    }
    Ok(t)
}

/// Where a coefficient table's fields are ([`table_columns`]).
struct TableColumns {
    /// The `name` column.
    name: usize,
    /// The columns of `c0, c1, …`, as `(i, column)`, ascending in `i`.
    coeffs: Vec<(usize, usize)>,
    /// The degree the coefficient columns make.
    lmax: usize,
}

/// The columns of the table with `headers` ([`TableColumns`]).
fn table_columns(headers: &csv::StringRecord, path: &Path) -> Result<TableColumns> {
    let name_col = headers.iter().position(|h| h == "name").ok_or_else(|| Error::Parse(format!("{}: no `name` column", path.display())))?;
    let mut ccols: Vec<(usize, usize)> =
        headers.iter().enumerate().filter_map(|(j, h)| h.strip_prefix('c').and_then(|r| r.parse::<usize>().ok()).map(|i| (i, j))).collect();
    ccols.sort();
    if ccols.is_empty() || ccols.iter().enumerate().any(|(k, &(i, _))| k != i) {
        return Err(Error::Parse(format!("{}: coefficient columns must be c0, c1, … without gaps", path.display())));
    }
    let lmax = lmax_of_len(ccols.len())
        .ok_or_else(|| Error::Parse(format!("{}: {} coefficient columns is not (lmax+1)^2", path.display(), ccols.len())))?;
    Ok(TableColumns { name: name_col, coeffs: ccols, lmax })
}

/// The conventions and the CSV digest recorded by the sidecar of `path`, checked against the
/// CSV's degree `lmax`; `None` when there is no sidecar.
fn table_sidecar(path: &Path, lmax: usize) -> Result<Option<(Conventions, Option<String>)>> {
    let sp = sidecar_path(path);
    if !sp.exists() {
        return Ok(None);
    }
    let bytes = std::fs::read(&sp).map_err(|e| Error::io(&sp, e))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        Error::Parse(format!("{}: not a sidecar: byte {} is not UTF-8 text (sidecars are JSON)", sp.display(), e.valid_up_to()))
    })?;
    let side: Sidecar =
        serde_json::from_str(text).map_err(|e| Error::Parse(format!("{}: not a coefficient sidecar: {e}", sp.display())))?;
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
    side.conventions.check_supported().map_err(|e| match e {
        Error::Mismatch(m) => Error::Mismatch(format!("{}: {m}", sp.display())),
        Error::Parse(m) => Error::Parse(format!("{}: {m}", sp.display())),
        Error::Param(m) => Error::Param(format!("{}: {m}", sp.display())),
        e => e,
    })?;
    let csv_digest = side.csv_sha256.clone();
    if side.conventions.lmax != lmax {
        if let Some(want) = &csv_digest {
            return Err(torn_pair(path, want, &format!("of lmax {lmax}, the sidecar's {}", side.conventions.lmax)));
        }
        return Err(Error::Mismatch(format!("{}: sidecar says lmax {} but the CSV has lmax {lmax}", sp.display(), side.conventions.lmax)));
    }
    Ok(Some((side.conventions, csv_digest)))
}

/// Reads every record of `rdr` into `t` (columns `name_col` and `ccols`; the first record is
/// on line 2 of `path`). Records are split on this thread (csv quoting is sequential) while
/// the previous batch is parsed on the thread pool; the first error in row order is reported.
fn read_rows<R: std::io::Read + Send>(
    rdr: &mut csv::Reader<R>,
    t: &mut CoeffTable,
    name_col: usize,
    ccols: &[(usize, usize)],
    path: &Path,
) -> Result<()> {
    let mut cur = vec![csv::ByteRecord::new(); ROWS_PER_BATCH];
    let mut next = cur.clone();
    let mut first_line = 2;
    let (mut n, mut split_error) = split_batch(rdr, &mut cur, path, first_line);
    loop {
        let mut rows = Vec::new();
        // A short last batch (a small table, most often) is parsed on this thread: handing it
        // to the pool costs more than parsing it (a wake-up per call: milliseconds on a busy
        // machine).
        let (n_next, next_error) = if n < SEQUENTIAL_ROWS {
            rows = cur[..n].iter().enumerate().map(|(k, rec)| parse_row(rec, name_col, ccols, path, first_line + k)).collect();
            (0, None)
        } else {
            rayon::in_place_scope(|s| {
                s.spawn(|_| {
                    rows = cur[..n].par_iter().enumerate().map(|(k, rec)| parse_row(rec, name_col, ccols, path, first_line + k)).collect();
                });
                if n == ROWS_PER_BATCH && split_error.is_none() {
                    split_batch(rdr, &mut next, path, first_line + n)
                } else {
                    (0, None)
                }
            })
        };
        for r in rows {
            let (name, v): (String, Vec<f64>) = r?;
            t.names.push(name);
            t.values.push(v);
        }
        if let Some(e) = split_error {
            return Err(e);
        }
        if n < ROWS_PER_BATCH {
            return Ok(());
        }
        first_line += n;
        std::mem::swap(&mut cur, &mut next);
        (n, split_error) = (n_next, next_error);
    }
}

/// Splits up to `batch.len()` records into `batch`, the first being on line `first_line` of
/// `path`; returns how many were read and the error that stopped the reading, if any.
fn split_batch<R: std::io::Read>(
    rdr: &mut csv::Reader<R>,
    batch: &mut [csv::ByteRecord],
    path: &Path,
    first_line: usize,
) -> (usize, Option<Error>) {
    for (n, rec) in batch.iter_mut().enumerate() {
        match rdr.read_byte_record(rec) {
            Ok(true) => {}
            Ok(false) => return (n, None),
            Err(e) => return (n, Some(Error::Parse(format!("{}:{}: {e}", path.display(), first_line + n)))),
        }
    }
    (batch.len(), None)
}

/// One data row, on `line` of `path`: the name and the coefficients `c0…` (`ccols`:
/// (coefficient index, column)). Fields are trimmed of ASCII white space.
fn parse_row(rec: &csv::ByteRecord, name_col: usize, ccols: &[(usize, usize)], path: &Path, line: usize) -> Result<(String, Vec<f64>)> {
    let at = || format!("{}:{line}", path.display());
    let name = std::str::from_utf8(rec.get(name_col).unwrap_or(b"").trim_ascii())
        .map_err(|_| Error::Parse(format!("{}: the name is not UTF-8", at())))?
        .to_string();
    let mut v = Vec::with_capacity(ccols.len());
    for &(i, j) in ccols {
        let b = rec.get(j).ok_or_else(|| Error::Parse(format!("{}: missing column c{i}", at())))?.trim_ascii();
        let not_a_number = || Error::Parse(format!("{}: c{i} = {:?} is not a number", at(), String::from_utf8_lossy(b)));
        let x: f64 = std::str::from_utf8(b).map_err(|_| not_a_number())?.parse().map_err(|_| not_a_number())?;
        if !x.is_finite() {
            return Err(Error::Numeric(format!("{}: c{i} of grain {name} is {x}", at())));
        }
        v.push(x);
    }
    Ok((name, v))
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
    // parsed in parallel; checked and collected in input order (the first bad file is reported)
    let parsed: Vec<Result<Coeffs>> = paths.par_iter().map(|p| super::anm::read_anm(p)).collect();
    let mut table: Option<CoeffTable> = None;
    for (p, c) in paths.iter().zip(parsed) {
        let c = c?;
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

    /// A table of `n` grains at lmax 1 whose values are awkward for a float formatter.
    fn awkward_table(n: usize) -> CoeffTable {
        let special = [
            0.0,
            -0.0,
            1.0,
            -3.0,
            0.1,
            1e-5,
            9.999999999999999e-6,
            1e16,
            1e-7,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            -f64::MAX,
            1.0 / 3.0,
            123456789012345680.0,
        ];
        let mut t = CoeffTable::new(Conventions::new(1, FrameKind::Principal));
        let mut bits = 0x9E37_79B9_7F4A_7C15u64;
        for i in 0..n {
            let v: Vec<f64> = (0..4)
                .map(|k| {
                    bits = bits.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    let x = f64::from_bits(bits);
                    if (i + k) % 3 == 0 || !x.is_finite() {
                        special[(i * 4 + k) % special.len()]
                    } else {
                        x
                    }
                })
                .collect();
            t.push(format!("g{i}"), &Coeffs::new(v, t.conventions.clone()).unwrap()).unwrap();
        }
        t
    }

    #[test]
    fn awkward_values_round_trip_bit_for_bit_across_batches() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.csv");
        let t = awkward_table(2 * ROWS_PER_BATCH + 7);
        write_coeff_table(&p, &t).unwrap();
        let back = read_coeff_table(&p).unwrap();
        assert_eq!(back.names, t.names);
        for (a, b) in back.values.iter().zip(&t.values) {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b));
        }
    }

    #[test]
    fn bytes_do_not_depend_on_the_thread_count() {
        let d = tempfile::tempdir().unwrap();
        let t = awkward_table(ROWS_PER_BATCH + 3 * ROWS_PER_TASK + 1);
        let bytes = |threads: usize| {
            let p = d.path().join(format!("c{threads}.csv"));
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| write_coeff_table(&p, &t)).unwrap();
            std::fs::read(&p).unwrap()
        };
        assert_eq!(bytes(1), bytes(3));
    }

    #[test]
    fn numbers_are_written_in_ryu_form() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.csv");
        let mut t = CoeffTable::new(Conventions::new(1, FrameKind::Principal));
        t.push("a \"b\"".into(), &Coeffs::new(vec![3.0, 0.25, -1.5e-7, 1e20], t.conventions.clone()).unwrap()).unwrap();
        write_coeff_table(&p, &t).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "name,c0,c1,c2,c3\n\"a \"\"b\"\"\",3.0,0.25,-1.5e-7,1e20\n");
    }

    #[test]
    fn errors_in_later_batches_name_their_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.csv");
        let rows = ROWS_PER_BATCH + 10;
        let table = |bad_row: usize, bad: &str| {
            let mut s = String::from("name,c0,c1,c2,c3\n");
            for r in 0..rows {
                s.push_str(&if r == bad_row { format!("g{r},{bad}\n") } else { format!("g{r}, 1,2,3,4\n") });
            }
            s
        };
        // a non-number in the second batch, and a parse error before a split error
        std::fs::write(&p, table(ROWS_PER_BATCH + 3, "1,2,x,4")).unwrap();
        let e = read_coeff_table(&p).unwrap_err().to_string();
        assert!(e.contains(&format!(":{}: c2", ROWS_PER_BATCH + 5)), "{e}");
        std::fs::write(&p, table(ROWS_PER_BATCH - 1, "1,2,3")).unwrap();
        let e = read_coeff_table(&p).unwrap_err().to_string();
        assert!(e.contains(&format!(":{}:", ROWS_PER_BATCH + 1)), "{e}");
        let mut s = table(5, "1,2,x,4");
        s.push_str("short,1\n");
        std::fs::write(&p, s).unwrap();
        let e = read_coeff_table(&p).unwrap_err().to_string();
        assert!(e.contains(":7: c2"), "{e}");
        // trimmed fields still parse
        std::fs::write(&p, table(usize::MAX, "")).unwrap();
        assert_eq!(read_coeff_table(&p).unwrap().values[0], vec![1.0, 2.0, 3.0, 4.0]);
    }

    /// Tables just under and at [`SEQUENTIAL_ROWS`] (parsed on this thread / on the pool) read
    /// the same rows and report the first bad row by its line alike.
    #[test]
    fn small_tables_parse_like_batched_ones() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.csv");
        for rows in [1, SEQUENTIAL_ROWS - 1, SEQUENTIAL_ROWS, SEQUENTIAL_ROWS + 1] {
            let mut s = String::from("name,c0,c1,c2,c3\n");
            for r in 0..rows {
                s.push_str(&format!("g{r},{r},0.5,-1e-3,{}\n", r * 2));
            }
            std::fs::write(&p, &s).unwrap();
            let t = read_coeff_table(&p).unwrap();
            assert_eq!(t.len(), rows);
            for r in 0..rows {
                assert_eq!(t.names[r], format!("g{r}"));
                assert_eq!(t.values[r], vec![r as f64, 0.5, -1e-3, (r * 2) as f64]);
            }
            // two bad rows: the first (line 2 + its row) is the one named
            let bad = rows / 2;
            let mut s = String::from("name,c0,c1,c2,c3\n");
            for r in 0..rows {
                s.push_str(&if r == bad || r == rows - 1 { format!("g{r},1,y,3,4\n") } else { format!("g{r},1,2,3,4\n") });
            }
            std::fs::write(&p, &s).unwrap();
            let e = read_coeff_table(&p).unwrap_err().to_string();
            assert!(e.contains(&format!(":{}: c1", bad + 2)), "{rows} rows: {e}");
        }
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
