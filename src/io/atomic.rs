//! Atomic file output: write to a temporary file beside the target, then rename.

use crate::error::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `path` through `f` so that the file appears complete or not at all: the bytes go to
/// a new file `.<name>.tmp-<16 random hex digits>` in the same folder (created exclusively,
/// see [`create_temp`]), which is renamed over `path` only after `f`
/// succeeded and the data was flushed. On error the temporary file is removed.
///
/// # Errors
/// [`Error::Io`] for file-system failures; any error `f` returns is passed on.
pub fn write_atomic<F>(path: &Path, f: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let (tmp, file) = create_temp(path)?;
    let mut w = BufWriter::new(file);
    let res = f(&mut w).and_then(|_| w.flush().map_err(|e| Error::io(&tmp, e)));
    let res = res.and_then(|_| {
        let file = w.into_inner().map_err(|e| Error::io(&tmp, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    });
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

/// Creates the temporary file of `path` exclusively (`O_CREAT | O_EXCL`: an existing file or a
/// planted symbolic link of that name is never opened or followed) under an unpredictable
/// name `.<name>.tmp-<16 hex digits>` in the same folder; the digits mix the process id, a
/// counter, the clock and the standard library's per-process random hash keys, and a name
/// that already exists is skipped.
///
/// # Errors
/// [`Error::Io`] naming the file.
fn create_temp(path: &Path) -> Result<(PathBuf, std::fs::File)> {
    use std::hash::{BuildHasher, Hasher};
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| Error::Io(format!("{}: not a file name", path.display())))?;
    let mut last = None;
    for _ in 0..64 {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u64(COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed));
        h.write_u32(std::process::id());
        let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        h.write_u128(t);
        let tmp = dir.join(format!(".{}.tmp-{:016x}", name.to_string_lossy(), h.finish()));
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(Error::io(&tmp, e)),
        }
    }
    Err(Error::Io(format!(
        "{}: no free temporary file name in 64 tries: {}",
        path.display(),
        last.map_or_else(String::new, |e| e.to_string())
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_leaves_no_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.csv");
        let r = write_atomic(&p, |w| {
            w.write_all(b"half").unwrap();
            Err(Error::Numeric("boom".into()))
        });
        assert!(r.is_err());
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0, "temporary file left behind");
        write_atomic(&p, |w| w.write_all(b"whole").map_err(|e| Error::io(&p, e))).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"whole");
    }

    /// Issue #18 case 7: the temporary name is not predictable and a planted symbolic link
    /// is never followed (the victim file keeps its bytes).
    #[cfg(unix)]
    #[test]
    fn planted_symlink_is_not_followed() {
        let d = tempfile::tempdir().unwrap();
        let victim = d.path().join("victim.txt");
        std::fs::write(&victim, b"precious").unwrap();
        let p = d.path().join("out.csv");
        // every name the old scheme would have used for this process
        for n in 0..64 {
            std::os::unix::fs::symlink(&victim, d.path().join(format!(".out.csv.tmp-{}-{n}", std::process::id()))).unwrap();
        }
        write_atomic(&p, |w| w.write_all(b"new").map_err(|e| Error::io(&p, e))).unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        let (a, fa) = create_temp(&p).unwrap();
        let (b, fb) = create_temp(&p).unwrap();
        drop((fa, fb));
        assert_ne!(a, b);
        let tail = a.file_name().unwrap().to_str().unwrap().rsplit('-').next().unwrap().to_string();
        assert_eq!(tail.len(), 16, "{a:?}");
        assert!(tail.chars().all(|c| c.is_ascii_hexdigit()), "{a:?}");
    }
}
