//! Gradation files: a CSV of sieve size → fraction passing (see [`crate::psd`]).
//!
//! # Format
//! Two comma-separated columns per line, `size,passing`; an optional header line (any line
//! whose first field is not a number, e.g. `size,passing`), blank lines and lines starting
//! with `#` are skipped. Fractions are in `[0, 1]`, or percentages when the largest value is
//! above 1 (then all are divided by 100). A third column `basis` is not read: the basis is
//! the caller's option (`mass` unless told otherwise).

use crate::error::{Error, Result};
use crate::psd::{Basis, Gradation};
use std::path::Path;

/// Parses gradation text; `source` names it in messages.
///
/// # Errors
/// [`Error::Parse`] naming the line of a malformed row; the errors of
/// [`Gradation::from_passing`] prefixed with `source`.
pub fn parse_psd(text: &str, source: &str, basis: Basis) -> Result<Gradation> {
    let mut sizes = Vec::new();
    let mut passing = Vec::new();
    let mut header_seen = false;
    for (no, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let first = f[0].parse::<f64>();
        if first.is_err() && sizes.is_empty() && !header_seen {
            header_seen = true;
            continue;
        }
        if f.len() < 2 {
            return Err(Error::Parse(format!("{source} line {}: expected `size,passing`, got {line:?}", no + 1)));
        }
        let d = first.map_err(|_| Error::Parse(format!("{source} line {}: size {:?} is not a number", no + 1, f[0])))?;
        let p = f[1]
            .parse::<f64>()
            .map_err(|_| Error::Parse(format!("{source} line {}: fraction passing {:?} is not a number", no + 1, f[1])))?;
        sizes.push(d);
        passing.push(p);
    }
    if sizes.is_empty() {
        return Err(Error::Empty(format!("{source}: no gradation rows (expected `size,passing` lines)")));
    }
    let max = passing.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max > 1.0 + 1e-12 {
        passing.iter_mut().for_each(|p| *p /= 100.0);
    }
    Gradation::from_passing(&sizes, &passing, basis).map_err(|e| match e {
        Error::Param(s) => Error::Param(format!("{source}: {s}")),
        e => e,
    })
}

/// Reads a gradation file.
///
/// # Errors
/// [`Error::Io`] when unreadable; otherwise as [`parse_psd`].
pub fn read_psd(path: &Path, basis: Basis) -> Result<Gradation> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_psd(&text, &path.display().to_string(), basis)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_tables_with_a_header_read() {
        let g = parse_psd("size,passing\n# sieve mm\n1.18, 0\n2.36, 40\n4.75,100\n", "g.csv", Basis::Mass).unwrap();
        assert!((g.passing(2.36) - 0.4).abs() < 1e-12);
        assert_eq!(g.range(), (1.18, 4.75));
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let e = parse_psd("1,0\n2,x\n", "g.csv", Basis::Mass).unwrap_err();
        assert!(e.to_string().contains("g.csv line 2"), "{e}");
        let e = parse_psd("1,0\n2,0.8\n3,0.5\n4,1\n", "g.csv", Basis::Mass).unwrap_err();
        assert!(e.to_string().contains("g.csv") && e.to_string().contains("row 3"), "{e}");
        assert!(matches!(parse_psd("size,passing\n", "g.csv", Basis::Mass), Err(Error::Empty(_))));
    }
}
