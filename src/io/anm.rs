//! The NIST/Garboczi `.anm` format: one line `n m Re Im` per complex coefficient, for
//! `n = 0..N` and, within each degree, `m = n, n−1, …, −n`.
//!
//! Complex coefficients are converted to and from our real ones by [`crate::sh::complex`]
//! (the `.anm` basis carries the Condon–Shortley phase; ours does not). Reading checks every
//! line's `(n, m)` labels against its row and says which line is wrong; the `m < 0` entries
//! are checked against the symmetry `a_{n,−m} = (−1)^m conj(a_{n,m})` of a real surface
//! (relative tolerance 1e-8, since files print 10 decimals). Coefficients read from a file
//! are in the file's own frame ([`FrameKind::Input`]).

use crate::error::{Error, Result};
use crate::sh::complex::{complex_to_real, real_to_complex};
use crate::sh::{n_coeffs, Coeffs, Conventions, FrameKind};
use std::path::Path;

/// Parses `.anm` text; `source` names it in error messages.
///
/// # Errors
/// [`Error::Parse`] naming the line for a malformed line, a wrong `(n, m)` label, a missing
/// tail (the last degree incomplete), an empty file, non-finite numbers, or a broken
/// real-function symmetry.
pub fn parse_anm(text: &str, source: &str) -> Result<Coeffs> {
    let mut a: Vec<(f64, f64)> = Vec::new();
    let mut row = 0usize;
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 4 {
            return Err(Error::Parse(format!("{source}:{}: expected `n m Re Im`, found {:?}", ln + 1, line)));
        }
        let bad = |what: &str| Error::Parse(format!("{source}:{}: {what} in {:?}", ln + 1, line));
        let n: i64 = f[0].parse().map_err(|_| bad("bad degree n"))?;
        let m: i64 = f[1].parse().map_err(|_| bad("bad order m"))?;
        let re: f64 = f[2].parse().map_err(|_| bad("bad real part"))?;
        let im: f64 = f[3].parse().map_err(|_| bad("bad imaginary part"))?;
        if !re.is_finite() || !im.is_finite() {
            return Err(bad("non-finite coefficient"));
        }
        // row r holds degree l = floor(sqrt(r)) and order m = l − (r − l²)
        let l = (row as f64).sqrt() as i64;
        let l = if (l + 1) * (l + 1) <= row as i64 { l + 1 } else { l };
        let em = l - (row as i64 - l * l);
        if n != l || m != em {
            return Err(Error::Parse(format!("{source}:{}: labels (n={n}, m={m}) but row {} must be (n={l}, m={em})", ln + 1, row + 1)));
        }
        a.push((re, im));
        row += 1;
    }
    if a.is_empty() {
        return Err(Error::Parse(format!("{source}: no coefficients")));
    }
    let lmax = crate::sh::lmax_of_len(a.len()).ok_or_else(|| {
        Error::Parse(format!("{source}: {} rows is not a whole number of degrees ((N+1)^2 rows): the file is truncated", a.len()))
    })?;
    // rows are in order m = l..−l; reorder into i = l²+l+m and check the symmetry
    let mut z = vec![(0.0, 0.0); n_coeffs(lmax)];
    for l in 0..=lmax {
        for k in 0..(2 * l + 1) {
            let m = l as isize - k as isize;
            z[crate::sh::index(l, m)] = a[l * l + k];
        }
        for m in 1..=l {
            let (p, q) = (z[l * l + l + m], z[l * l + l - m]);
            let s = if m % 2 == 0 { 1.0 } else { -1.0 };
            let scale = p.0.abs().max(p.1.abs()).max(1e-300);
            let tol = 1e-8 * scale + 2e-10;
            if (q.0 - s * p.0).abs() > tol || (q.1 + s * p.1).abs() > tol {
                return Err(Error::Parse(format!(
                    "{source}: a(n={l}, m=-{m}) = ({}, {}) is not (-1)^m conj(a(n={l}, m={m})) = ({}, {}): not a real surface",
                    q.0,
                    q.1,
                    s * p.0,
                    -s * p.1
                )));
            }
        }
    }
    Coeffs::new(complex_to_real(&z), Conventions::new(lmax, FrameKind::Input))
}

/// Reads an `.anm` file.
///
/// # Errors
/// [`Error::Io`] when unreadable, otherwise as [`parse_anm`].
pub fn read_anm(path: &Path) -> Result<Coeffs> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|_| Error::Parse(format!("{}: not text", path.display())))?;
    parse_anm(&text, &path.display().to_string())
}

/// Formats coefficients as `.anm` text with 10 decimals, as NIST's files are written.
pub fn format_anm(c: &Coeffs) -> String {
    let a = real_to_complex(&c.values);
    let mut s = String::with_capacity(a.len() * 48);
    for l in 0..=c.lmax() {
        for k in 0..(2 * l + 1) {
            let m = l as isize - k as isize;
            let (re, im) = a[crate::sh::index(l, m)];
            // + 0.0 turns −0 into 0 so that zeros print without a sign
            s.push_str(&format!("{l:4}{m:4}{:20.10}{:20.10}\n", re + 0.0, im + 0.0));
        }
    }
    s
}

/// Writes an `.anm` file (atomically).
///
/// # Errors
/// [`Error::Io`] for file-system failures.
pub fn write_anm(path: &Path, c: &Coeffs) -> Result<()> {
    let text = format_anm(c);
    super::atomic::write_text(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "   0   0       31.3931155190        0.0000000000
   1   1       -0.1661257997       -0.1600440591
   1   0        0.3613512623        0.0000000000
   1  -1        0.1661257997       -0.1600440591
";

    #[test]
    fn parse_and_format_round_trip() {
        let c = parse_anm(SMALL, "t").unwrap();
        assert_eq!(c.lmax(), 1);
        assert_eq!(format_anm(&c), SMALL);
        assert!((c.values[0] - 31.3931155190).abs() < 1e-12);
    }

    #[test]
    fn wrong_labels_and_truncation_are_named() {
        let bad = SMALL.replace("   1   0 ", "   1   1 ");
        let e = parse_anm(&bad, "t").unwrap_err().to_string();
        assert!(e.contains("t:3") && e.contains("must be (n=1, m=0)"), "{e}");
        let e = parse_anm(&SMALL.lines().take(3).collect::<Vec<_>>().join("\n"), "t").unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        assert!(parse_anm("", "t").is_err());
        assert!(parse_anm("0 0 abc 0", "t").unwrap_err().to_string().contains("real part"));
        let asym = SMALL.replace("   1  -1        0.1661257997       -0.1600440591", "   1  -1        0.1661257997        0.1600440591");
        assert!(parse_anm(&asym, "t").unwrap_err().to_string().contains("not a real surface"));
    }
}
