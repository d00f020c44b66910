//! Atomic file output: temporary files beside the target renamed into place, pairs of files
//! (a CSV and its sidecar) written as one unit, output locks, and the removal of temporary
//! files that dead processes left behind.
//!
//! Temporary files are named `.<name>.tmp-<pid>-<n>` in the target's folder and created with
//! `O_EXCL` ([`create_temp`] is the one function that names and opens them).

use crate::error::{Error, Result};
use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The folder of `path` (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `path` with `suffix` appended to its file name (`out.csv` + `.lock` → `out.csv.lock`).
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// Creates a new temporary file for `path`: `.<name>.tmp-<pid>-<n>` in the same folder, opened
/// exclusively (`O_CREAT | O_EXCL`: an existing file or a planted symbolic link of that name is
/// never opened or followed). `<n>` is unpredictable: a hash of a counter, the clock and the
/// standard library's per-process random keys (the pid stays readable so that stale files of
/// dead processes can be found); a name that already exists is skipped.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn create_temp(path: &Path) -> Result<(PathBuf, File)> {
    use std::hash::{BuildHasher, Hasher};
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| Error::Io(format!("{}: not a file name", path.display())))?;
    let dir = parent_dir(path);
    let mut last = None;
    for _ in 0..64 {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u64(COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed));
        let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        h.write_u128(t);
        let tmp = dir.join(format!(".{}.tmp-{}-{}", name.to_string_lossy(), std::process::id(), h.finish()));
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

/// The process id in a temporary file name made by [`create_temp`], or `None` for other names.
fn temp_pid(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?;
    let at = rest.rfind(".tmp-")?;
    let mut it = rest[at + 5..].splitn(2, '-');
    let pid = it.next()?.parse().ok()?;
    it.next()?.parse::<usize>().ok()?;
    Some(pid)
}

/// Whether process `pid` is alive on this machine (`/proc/<pid>` exists; where there is no
/// `/proc`, every process counts as alive and nothing is removed).
fn pid_alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// Removes the temporary files ([`create_temp`]'s names) in `dir` whose process is dead; returns
/// how many were removed. A missing folder is not an error.
///
/// # Errors
/// [`Error::Io`] when the folder cannot be listed or a stale file cannot be removed.
pub fn remove_stale_temps(dir: &Path) -> Result<usize> {
    let rd = match std::fs::read_dir(dir) {
        Ok(r) => r,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(Error::io(dir, e)),
    };
    let mut n = 0;
    for ent in rd {
        let ent = ent.map_err(|e| Error::io(dir, e))?;
        let name = ent.file_name().to_string_lossy().into_owned();
        if let Some(pid) = temp_pid(&name) {
            if !pid_alive(pid) {
                let p = ent.path();
                match std::fs::remove_file(&p) {
                    Ok(()) => n += 1,
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => return Err(Error::io(&p, e)),
                }
            }
        }
    }
    Ok(n)
}

/// A writer that hashes (SHA-256) what passes through it.
pub struct HashingWriter<W: Write> {
    inner: W,
    hash: Sha256,
}

impl<W: Write> HashingWriter<W> {
    /// Wraps `inner`.
    pub fn new(inner: W) -> Self {
        HashingWriter { inner, hash: Sha256::new() }
    }
    /// The inner writer and the digest of everything written, as `sha256:<hex>`.
    pub fn finish(self) -> (W, String) {
        (self.inner, hex_digest(self.hash))
    }
}

impl<W: Write> Write for HashingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// A reader that hashes (SHA-256) what is read through it.
pub struct HashingReader<R: std::io::Read> {
    inner: R,
    hash: Sha256,
}

impl<R: std::io::Read> HashingReader<R> {
    /// Wraps `inner`.
    pub fn new(inner: R) -> Self {
        HashingReader { inner, hash: Sha256::new() }
    }
    /// The digest of everything read so far, as `sha256:<hex>`.
    pub fn digest(&self) -> String {
        hex_digest(self.hash.clone())
    }
}

impl<R: std::io::Read> std::io::Read for HashingReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
}

/// `sha256:<hex>` of a finished hash.
pub fn hex_digest(h: Sha256) -> String {
    let d = h.finalize();
    let mut s = String::with_capacity(7 + 64);
    s.push_str("sha256:");
    for b in d {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// The digest (`sha256:<hex>`) of `bytes`.
pub fn digest_bytes(bytes: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(bytes);
    hex_digest(h)
}

/// Writes `f`'s bytes to a new temporary file for `path`, flushed and fsync'd; returns the
/// temporary path and the digest of the bytes. On error the temporary file is removed.
fn write_temp<F>(path: &Path, f: F) -> Result<(PathBuf, String)>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let (tmp, file) = create_temp(path)?;
    let mut w = HashingWriter::new(BufWriter::new(file));
    let res = f(&mut w).and_then(|_| w.flush().map_err(|e| Error::io(&tmp, e))).and_then(|_| {
        let (bw, digest) = w.finish();
        let file = bw.into_inner().map_err(|e| Error::io(&tmp, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&tmp, e))?;
        Ok(digest)
    });
    match res {
        Ok(d) => Ok((tmp, d)),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// fsyncs a folder so that renames in it survive a crash (best effort where folders cannot be
/// opened).
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Writes `path` through `f` so that the file appears complete or not at all: the bytes go to a
/// temporary file ([`create_temp`]) in the same folder, which is renamed over `path` only after
/// `f` succeeded and the data was fsync'd. On error the temporary file is removed.
///
/// # Errors
/// [`Error::Io`] for file-system failures; any error `f` returns is passed on.
pub fn write_atomic<F>(path: &Path, f: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let (tmp, _) = write_temp(path, f)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// Writes `bytes` (text or binary) to `path` atomically ([`write_atomic`]).
///
/// # Errors
/// [`Error::Io`] naming `path`.
pub fn write_text(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes.as_ref()).map_err(|e| Error::io(path, e)))
}

/// Puts a copy of `src` at `dst` atomically: a hard link under a temporary name renamed over
/// `dst` (no bytes copied: the way `shgrain merge` gathers a million small clump files), or,
/// where `src` and `dst` are on different file systems, a byte copy through [`write_atomic`].
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn link_or_copy_atomic(src: &Path, dst: &Path) -> Result<()> {
    let (tmp, f) = create_temp(dst)?;
    drop(f);
    let _ = std::fs::remove_file(&tmp);
    if std::fs::hard_link(src, &tmp).is_ok() {
        return std::fs::rename(&tmp, dst).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::io(dst, e)
        });
    }
    let mut r = File::open(src).map_err(|e| Error::io(src, e))?;
    write_atomic(dst, |w| std::io::copy(&mut r, w).map(|_| ()).map_err(|e| Error::io(src, e)))
}

/// Writes a data file and its sidecar as one unit: the data through `data`, then the sidecar
/// through `sidecar`, which is given the data's digest (`sha256:<hex>`) to record. Both go to
/// temporary files first (fsync'd); then the sidecar is renamed into place, and the data last.
/// A kill between the two renames leaves a new sidecar beside an old (or no) data file, which
/// a reader detects by the digest; before them, the old pair is untouched. Returns the digest.
///
/// # Errors
/// [`Error::Io`] for file-system failures; errors of `data`/`sidecar` are passed on (both
/// temporary files are then removed).
pub fn write_pair<F, G>(data_path: &Path, sidecar_path: &Path, data: F, sidecar: G) -> Result<String>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
    G: FnOnce(&str, &mut dyn Write) -> Result<()>,
{
    let (data_tmp, digest) = write_temp(data_path, data)?;
    install_pair(&data_tmp, data_path, &digest, sidecar_path, sidecar)?;
    Ok(digest)
}

/// The second half of [`write_pair`] for a data file already written and fsync'd elsewhere in
/// `data_path`'s folder (`data_file`, e.g. a batch run's journal data, whose digest the caller
/// computed while writing it): the sidecar goes to a temporary file, is renamed into place, and
/// `data_file` is renamed over `data_path` last. On error the sidecar's temporary file is
/// removed and `data_file` is left as it was.
///
/// # Errors
/// [`Error::Io`] for file-system failures; errors of `sidecar` are passed on.
pub fn install_pair<G>(data_file: &Path, data_path: &Path, digest: &str, sidecar_path: &Path, sidecar: G) -> Result<()>
where
    G: FnOnce(&str, &mut dyn Write) -> Result<()>,
{
    let fail = |e: Error| {
        if data_file.file_name().is_some_and(|n| temp_pid(&n.to_string_lossy()).is_some()) {
            let _ = std::fs::remove_file(data_file);
        }
        e
    };
    let (side_tmp, _) = write_temp(sidecar_path, |w| sidecar(digest, w)).map_err(fail)?;
    let cleanup = |e: Error| {
        let _ = std::fs::remove_file(&side_tmp);
        fail(e)
    };
    std::fs::rename(&side_tmp, sidecar_path).map_err(|e| cleanup(Error::io(sidecar_path, e)))?;
    std::fs::rename(data_file, data_path).map_err(|e| cleanup(Error::io(data_path, e)))?;
    sync_dir(&parent_dir(data_path));
    Ok(())
}

/// An exclusive lock on an output (`<output>.lock`, an advisory `flock`): while it is held, a
/// second shgrain writing the same output is refused. Dropping it removes the lock file.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    file: File,
}

impl OutputLock {
    /// Takes the lock of `output` without waiting.
    ///
    /// # Errors
    /// [`Error::Io`] naming the output when another process holds it, or when the lock file
    /// cannot be created.
    pub fn acquire(output: &Path) -> Result<OutputLock> {
        let path = with_suffix(output, ".lock");
        loop {
            let file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| Error::io(&path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    return Err(Error::Io(format!(
                        "{}: another shgrain process is writing this output (lock {} is held); wait for it or choose another output",
                        output.display(),
                        path.display()
                    )))
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&path, e)),
            }
            // The previous holder may have removed the file between our open and lock: the
            // lock is only ours if the path still names the file we locked.
            if same_file(&file, &path) {
                let _ = writeln!(&file, "{}", std::process::id());
                return Ok(OutputLock { path, file });
            }
        }
    }
}

#[cfg(unix)]
fn same_file(f: &File, p: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (f.metadata(), std::fs::metadata(p)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, p: &Path) -> bool {
    p.exists()
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // removed while still locked, so that no one can lock the old file and believe it theirs
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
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

    #[test]
    fn pair_records_the_data_digest() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.csv");
        let s = d.path().join("out.csv.json");
        let dg = write_pair(
            &p,
            &s,
            |w| w.write_all(b"abc").map_err(|e| Error::io(&p, e)),
            |dg, w| w.write_all(dg.as_bytes()).map_err(|e| Error::io(&s, e)),
        )
        .unwrap();
        // SHA-256("abc"), FIPS 180-2 appendix B.1
        assert_eq!(dg, "sha256:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        assert_eq!(std::fs::read_to_string(&s).unwrap(), dg);
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 2);
        // a failing sidecar leaves the old pair and no temporary file
        let r = write_pair(&p, &s, |w| w.write_all(b"new").map_err(|e| Error::io(&p, e)), |_, _| Err(Error::Numeric("boom".into())));
        assert!(r.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"abc");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 2);
    }

    #[test]
    fn second_lock_is_refused_and_released_on_drop() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.csv");
        let l = OutputLock::acquire(&p).unwrap();
        let e = OutputLock::acquire(&p).unwrap_err().to_string();
        assert!(e.contains("another shgrain process") && e.contains("out.csv"), "{e}");
        drop(l);
        assert!(!with_suffix(&p, ".lock").exists());
        drop(OutputLock::acquire(&p).unwrap());
    }

    #[test]
    fn stale_temps_of_dead_processes_are_removed() {
        let d = tempfile::tempdir().unwrap();
        // pid 2^22 + 1 is above Linux's pid_max limit, so never alive
        let dead = d.path().join(".out.csv.tmp-4194305-0");
        let mine = d.path().join(format!(".out.csv.tmp-{}-7", std::process::id()));
        let other = d.path().join("out.csv.tmp-1-2");
        for p in [&dead, &mine, &other] {
            std::fs::write(p, b"x").unwrap();
        }
        assert_eq!(remove_stale_temps(d.path()).unwrap(), usize::from(Path::new("/proc/self").exists()));
        assert!(mine.exists() && other.exists());
        assert_eq!(temp_pid(".a.b.tmp-12-3"), Some(12));
        assert_eq!(temp_pid(".a.tmp-x-3"), None);
    }
    #[test]
    fn planted_symlink_is_not_followed() {
        let d = tempfile::tempdir().unwrap();
        let victim = d.path().join("victim.txt");
        std::fs::write(&victim, b"precious").unwrap();
        let p = d.path().join("out.csv");
        // every name a counter-based scheme would have used for this process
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
        assert_eq!(temp_pid(a.file_name().unwrap().to_str().unwrap()), Some(std::process::id()));
    }
}
