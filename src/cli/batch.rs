//! Batch runs over many inputs: every core (rayon), a progress bar on a terminal, keep going
//! past a bad input (also one that makes shgrain panic: each input runs inside its own panic
//! boundary), and a list of every failure with its reason at the end.
//!
//! Beyond one process ([`Run`]): a run takes `--shard I/N` (a contiguous, machine-independent
//! share of its inputs, [`Shard::range`]) and `--resume`. Every finished input's output lines
//! go to a journal `<output>.journal` (one JSON line per input, fsync'd), from which the
//! outputs are assembled in input order at the end, so an interrupted run continued with
//! `--resume` gives the bytes of an uninterrupted one ([`Run::batch`]); a command whose
//! output is one concatenation of large per-input parts (`sample`) streams them in input order
//! to `<output>.journal-data` instead and journals only their extents
//! ([`Run::batch_streamed`]). A lock `<output>.lock` refuses a second
//! writer of the same output; temporary files that dead processes left beside it are removed.
//! A sharded run also writes `<output>.shard.json` (the run's fingerprint, the shard, and
//! what it wrote) for `shgrain merge`. See docs/cluster.md.

use crate::error::{Error, Result};
use crate::io::atomic::{digest_bytes, remove_stale_temps, with_suffix, OutputLock};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::{BufRead, IsTerminal, Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The outcome of a batch: results in input order, and failures `(input, message)`.
pub struct BatchOutcome<T> {
    /// `(input name, result)` of every input that succeeded, in input order.
    pub ok: Vec<(String, T)>,
    /// `(input name, error message)` of every input that failed, in input order.
    pub failed: Vec<(String, String)>,
}

/// Runs `f` on every input in parallel, in input order, with a progress bar when stderr is a
/// terminal. `name` gives each input's display name.
pub fn run_batch<I, T, F>(inputs: &[I], name: impl Fn(&I) -> String + Sync, f: F) -> BatchOutcome<T>
where
    I: Sync,
    T: Send,
    F: Fn(&I) -> crate::Result<T> + Sync,
{
    let bar = progress_bar(inputs.len());
    let results: Vec<(String, crate::Result<T>)> = inputs
        .par_iter()
        .map(|i| {
            let r = run_one(&f, i);
            bar.inc(1);
            (name(i), r)
        })
        .collect();
    bar.finish_and_clear();
    let mut out = BatchOutcome { ok: Vec::new(), failed: Vec::new() };
    for (n, r) in results {
        match r {
            Ok(v) => out.ok.push((n, v)),
            Err(e) => out.failed.push((n, e.to_string())),
        }
    }
    out
}

/// A progress bar of `n` inputs on a terminal (hidden otherwise or for one input).
fn progress_bar(n: usize) -> ProgressBar {
    if std::io::stderr().is_terminal() && n > 1 {
        let b = ProgressBar::new(n as u64);
        b.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed_precise} eta {eta}").unwrap());
        b
    } else {
        ProgressBar::hidden()
    }
}

/// Runs `f` on one input inside a panic boundary: a panic (a bug in shgrain or in a crate it
/// uses) becomes an error of that input alone, reported like any failed input, and the other
/// inputs complete.
fn run_one<I, T, F>(f: &F, i: &I) -> crate::Result<T>
where
    F: Fn(&I) -> crate::Result<T>,
{
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(i))) {
        Ok(r) => r,
        Err(p) => {
            let what = crate::error::panic_message(p.as_ref());
            Err(crate::Error::Numeric(format!(
                "internal error (panic) in shgrain {} on this input: {what}; please report it with the file",
                env!("CARGO_PKG_VERSION")
            )))
        }
    }
}

impl<T> BatchOutcome<T> {
    /// Prints the failures (if any) to stderr as `shgrain <cmd>: F of N inputs failed:` and one
    /// line `  <input>: <reason>` each; returns how the batch finished.
    pub fn report(&self, cmd: &str) -> super::common::Finished {
        if self.failed.is_empty() {
            return super::common::Finished::AllOk;
        }
        eprintln!("shgrain {cmd}: {} of {} inputs failed:", self.failed.len(), self.failed.len() + self.ok.len());
        for (n, e) in &self.failed {
            eprintln!("  {n}: {e}");
        }
        super::common::Finished::SomeFailed
    }
}

/// Shard `index` of `count` (0-based): the inputs `⌊n·index/count⌋ .. ⌊n·(index+1)/count⌋` of a
/// batch of `n`, so the shards are contiguous, in order, within one input of equal size, and
/// the same on every machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based shard number.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = || format!("--shard {s:?}: expected I/N with 0 ≤ I < N (0-based), e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// This shard's share of `n` inputs (see [`Shard`]).
    pub fn range(&self, n: usize) -> std::ops::Range<usize> {
        let at = |k: usize| (n as u128 * k as u128 / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }
}

/// The flags every batch command takes.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct BatchFlags {
    /// Run only shard I of N (0-based): a contiguous share of the inputs (of the grain indices
    /// for `sample`), the same on any machine; join the shards' outputs with `shgrain merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Continue an interrupted run of the same command from its journal `<output>.journal`:
    /// finished inputs are not redone, and the outputs are the bytes of an uninterrupted run.
    #[arg(long)]
    pub resume: bool,
}

/// The fingerprint of a run: SHA-256 of the shgrain version, the command and `view` (the
/// command's inputs and options as given, without output paths, `--shard` or `--resume`).
pub fn fingerprint(command: &str, view: &str) -> String {
    digest_bytes(format!("shgrain {}\n{command}\n{view}", env!("CARGO_PKG_VERSION")).as_bytes())
}

/// An error when two inputs give the same output name: `names` yields `(output name, input)`.
///
/// # Errors
/// [`Error::Mismatch`] naming the output name and both inputs.
pub fn check_unique(names: impl IntoIterator<Item = (String, String)>) -> Result<()> {
    let mut seen: HashMap<String, String> = HashMap::new();
    for (n, input) in names {
        if let Some(first) = seen.get(&n) {
            return Err(Error::Mismatch(format!(
                "inputs {first} and {input} both give the output name {n:?}: rename one of them (output names come from the input's file name)"
            )));
        }
        seen.insert(n, input);
    }
    Ok(())
}

#[derive(Serialize, Deserialize, PartialEq, Debug)]
struct JournalHeader {
    format: String,
    version: u32,
    command: String,
    fingerprint: String,
    shard: Option<Shard>,
    n_inputs: usize,
}

#[derive(Serialize, Deserialize)]
struct JournalRecord {
    i: usize,
    parts: Vec<String>,
    /// `[offset, length]` of the input's bytes in the journal data (a streamed run,
    /// [`Run::batch_streamed`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    data: Option<[u64; 2]>,
}

/// The append-only journal of a run: a header line, then one JSON line per finished input
/// (`{"i": index, "parts": [...]}`), each fsync'd before the input counts as done.
struct Journal {
    path: PathBuf,
    file: Mutex<std::fs::File>,
    /// input index → (offset, length) of its record line.
    index: Mutex<HashMap<usize, (u64, usize)>>,
    /// input index → `[offset, length]` in the journal data, for the records that have one
    /// (as read when the journal was opened).
    extents: HashMap<usize, [u64; 2]>,
}

impl Journal {
    /// Opens the journal for `header`: continued when `resume` and one of the same run exists,
    /// otherwise started afresh. A torn last line (a kill while appending) is cut off.
    fn open(path: &Path, header: &JournalHeader, resume: bool) -> Result<(Journal, usize)> {
        let head_line = format!("{}\n", serde_json::to_string(header).map_err(|e| Error::Parse(e.to_string()))?);
        let mut index = HashMap::new();
        let mut extents = HashMap::new();
        if resume && path.exists() {
            let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
            let mut r = std::io::BufReader::new(f);
            let mut line = Vec::new();
            r.read_until(b'\n', &mut line).map_err(|e| Error::io(path, e))?;
            let found: Option<JournalHeader> = serde_json::from_slice(&line).ok();
            match found {
                Some(h) if &h == header => {}
                Some(h) => {
                    return Err(Error::Mismatch(format!(
                        "{}: the journal is of another run ({} shard {}, fingerprint {}) than this one ({} shard {}, fingerprint {}): \
                         run without --resume to start afresh",
                        path.display(),
                        h.command,
                        h.shard.map_or("-".into(), |s| s.to_string()),
                        h.fingerprint,
                        header.command,
                        header.shard.map_or("-".into(), |s| s.to_string()),
                        header.fingerprint
                    )))
                }
                None => return Err(Error::Parse(format!("{}: not an shgrain journal (bad first line)", path.display()))),
            }
            let mut good = line.len() as u64;
            loop {
                line.clear();
                let n = r.read_until(b'\n', &mut line).map_err(|e| Error::io(path, e))?;
                if n == 0 || line.last() != Some(&b'\n') {
                    break;
                }
                match serde_json::from_slice::<JournalRecord>(&line) {
                    Ok(rec) if rec.i < header.n_inputs => {
                        index.insert(rec.i, (good, n));
                        match rec.data {
                            Some(x) => extents.insert(rec.i, x),
                            None => extents.remove(&rec.i),
                        };
                    }
                    _ => break,
                }
                good += n as u64;
            }
            let f = std::fs::OpenOptions::new().write(true).open(path).map_err(|e| Error::io(path, e))?;
            f.set_len(good).map_err(|e| Error::io(path, e))?;
            let mut f = f;
            f.seek(std::io::SeekFrom::End(0)).map_err(|e| Error::io(path, e))?;
            f.sync_data().map_err(|e| Error::io(path, e))?;
            let n = index.len();
            return Ok((Journal { path: path.to_path_buf(), file: Mutex::new(f), index: Mutex::new(index), extents }, n));
        }
        let mut f = std::fs::OpenOptions::new().write(true).create(true).truncate(true).open(path).map_err(|e| Error::io(path, e))?;
        f.write_all(head_line.as_bytes()).and_then(|_| f.sync_data()).map_err(|e| Error::io(path, e))?;
        Ok((Journal { path: path.to_path_buf(), file: Mutex::new(f), index: Mutex::new(index), extents }, 0))
    }

    fn is_done(&self, i: usize) -> bool {
        self.index.lock().unwrap().contains_key(&i)
    }

    /// Appends input `i`'s parts and fsyncs.
    fn record(&self, i: usize, parts: Vec<String>) -> Result<()> {
        self.record_all(vec![JournalRecord { i, parts, data: None }])
    }

    /// Appends the records in one write and fsyncs once.
    fn record_all(&self, recs: Vec<JournalRecord>) -> Result<()> {
        let mut text = Vec::new();
        let mut lines = Vec::with_capacity(recs.len());
        for r in &recs {
            let at = text.len();
            serde_json::to_writer(&mut text, r).map_err(|e| Error::Parse(e.to_string()))?;
            text.push(b'\n');
            lines.push((r.i, at as u64, text.len() - at));
        }
        // appended under the lock; fsync'd outside it, so that concurrent inputs share the
        // file system's commits (one fsync covers every line written before it)
        let (at, sync) = {
            let mut f = self.file.lock().unwrap();
            let at = f.stream_position().map_err(|e| Error::io(&self.path, e))?;
            f.write_all(&text).map_err(|e| Error::io(&self.path, e))?;
            (at, f.try_clone().map_err(|e| Error::io(&self.path, e))?)
        };
        sync.sync_data().map_err(|e| Error::io(&self.path, e))?;
        let mut index = self.index.lock().unwrap();
        for (i, off, len) in lines {
            index.insert(i, (at + off, len));
        }
        Ok(())
    }
}

/// One output of a sharded run, as recorded in its `<output>.shard.json`.
#[derive(Serialize, Deserialize, Debug, Clone)]
pub struct ShardOutput {
    /// `output`, `frames` or `meshes`: the option of `shgrain merge` that takes it.
    pub role: String,
    /// `coeff-csv` (a coefficient CSV with its sidecar), `csv`, or `folder`.
    pub kind: String,
    /// The path written (absolute).
    pub path: PathBuf,
    /// Digest of the file (`csv`, `coeff-csv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
    /// The files written in the folder (`folder`), in input order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<String>,
}

/// The `<output>.shard.json` of a sharded run.
#[derive(Serialize, Deserialize, Debug, Clone)]
pub struct ShardManifest {
    /// Always `shgrain-shard`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The command (`fit`, …).
    pub command: String,
    /// The run's [`fingerprint`].
    pub fingerprint: String,
    /// Which shard.
    pub shard: Shard,
    /// Inputs of the whole (unsharded) run.
    pub n_inputs: usize,
    /// What this shard wrote.
    pub outputs: Vec<ShardOutput>,
}

/// The manifest path of a shard output.
pub fn manifest_path(output: &Path) -> PathBuf {
    with_suffix(output, ".shard.json")
}

/// One batch run of a command: its lock, journal and shard (see the module doc).
pub struct Run {
    command: String,
    fingerprint: String,
    shard: Option<Shard>,
    output: PathBuf,
    n_inputs: usize,
    range: std::ops::Range<usize>,
    journal: Journal,
    resumed: usize,
    _lock: OutputLock,
}

impl Run {
    /// Starts (or, with `--resume`, continues) a run of `command` over `n_inputs` inputs that
    /// writes `output` (a file or a folder): takes the output's lock, removes stale temporary
    /// files beside it and in `dirs` (output folders), and opens the journal.
    ///
    /// # Errors
    /// [`Error::Io`] when another process holds the lock or files cannot be written;
    /// [`Error::Mismatch`] when `--resume` finds the journal of another run.
    pub fn start(command: &str, view: &str, output: &Path, flags: &BatchFlags, n_inputs: usize, dirs: &[&Path]) -> Result<Run> {
        let lock = OutputLock::acquire(output)?;
        let parent = match output.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        remove_stale_temps(&parent)?;
        for d in dirs {
            remove_stale_temps(d)?;
        }
        let fingerprint = fingerprint(command, view);
        let header = JournalHeader {
            format: "shgrain-journal".into(),
            version: 1,
            command: command.into(),
            fingerprint: fingerprint.clone(),
            shard: flags.shard,
            n_inputs,
        };
        let jp = with_suffix(output, ".journal");
        if !flags.resume && jp.exists() {
            eprintln!(
                "shgrain {command}: starting afresh over the journal of an interrupted run ({}; --resume continues it)",
                jp.display()
            );
        }
        let (journal, resumed) = Journal::open(&jp, &header, flags.resume)?;
        let range = flags.shard.map_or(0..n_inputs, |s| s.range(n_inputs));
        if flags.resume {
            eprintln!("shgrain {command}: resuming: {resumed} of {} inputs done before", range.len());
        }
        Ok(Run {
            command: command.into(),
            fingerprint,
            shard: flags.shard,
            output: output.to_path_buf(),
            n_inputs,
            range,
            journal,
            resumed,
            _lock: lock,
        })
    }

    /// Makes the journal's units `0..n_units` instead of the share's inputs, for a command
    /// that groups its share into blocks (`sample`: blocks of grain indices): [`Run::batch`]
    /// then takes the blocks as its items.
    pub fn regroup(&mut self, n_units: usize) {
        self.range = 0..n_units;
    }

    /// The run's fingerprint.
    pub fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    /// Whether this is one shard of a run.
    pub fn is_sharded(&self) -> bool {
        self.shard.is_some()
    }

    /// Inputs finished before this process started (from the journal).
    pub fn resumed(&self) -> usize {
        self.resumed
    }

    /// This run's share of the inputs (indices into the whole run's input list).
    pub fn range(&self) -> std::ops::Range<usize> {
        self.range.clone()
    }

    /// Runs `f` on this run's share of `items` (the whole run's list) that the journal does
    /// not have yet, in parallel; each success's parts (the output lines that input gives)
    /// are journaled as it finishes. Returns the names of every input of the share that is
    /// done (this time or before) and the failures, in input order.
    pub fn batch<I, F>(&self, items: &[I], name: impl Fn(&I) -> String + Sync, f: F) -> BatchOutcome<()>
    where
        I: Sync,
        F: Fn(&I) -> Result<Vec<String>> + Sync,
    {
        let share: Vec<(usize, &I)> = self.range.clone().map(|k| (k, &items[k])).collect();
        let todo: Vec<&(usize, &I)> = share.iter().filter(|(k, _)| !self.journal.is_done(*k)).collect();
        let out = run_batch(&todo, |(_, it)| name(it), |(k, it)| self.journal.record(*k, f(it)?));
        let ok = share.iter().filter(|(k, _)| self.journal.is_done(*k)).map(|(_, it)| (name(it), ())).collect();
        BatchOutcome { ok, failed: out.failed }
    }

    /// [`Run::batch`] for a command whose main output is the concatenation of every input's
    /// bytes in input order (`sample`'s CSV): `f` gives an input's bytes and its other parts.
    /// The bytes go straight to the journal data `<output>.journal-data` (which starts with
    /// `header`), in input order, and only their extents to the journal: the inputs run in
    /// parallel in waves of a few per thread, a writer thread appends each wave's bytes and
    /// hashes them (SHA-256) while the next wave runs, fsyncs the data, then journals the
    /// wave's records (one fsync). So the journal data is always the header and the bytes of a
    /// prefix of the share, and `--resume` continues after the longest journaled prefix (a
    /// torn tail of the data is cut off; the prefix is hashed again). The first wave with a
    /// failed input is the last: the inputs before the first failure are journaled, its
    /// failure (and any other of that wave) is returned. On success the caller installs the
    /// data file as its output ([`Streamed`]); [`Run::finish`] removes what is left.
    ///
    /// # Errors
    /// [`Error::Io`] writing or reading the journal data or the journal.
    pub fn batch_streamed<I, F>(&self, items: &[I], name: impl Fn(&I) -> String + Sync, header: &[u8], f: F) -> Result<Streamed>
    where
        I: Sync,
        F: Fn(&I) -> Result<(Vec<u8>, Vec<String>)> + Sync,
    {
        use sha2::Digest;
        let dp = self.data_path();
        // the longest journaled prefix of the share whose bytes follow each other in the data
        let mut end = header.len() as u64;
        let mut prefix = self.range.start;
        while prefix < self.range.end {
            match self.journal.extents.get(&prefix) {
                Some(&[at, len]) if at == end && self.journal.is_done(prefix) => {
                    end += len;
                    prefix += 1;
                }
                _ => break,
            }
        }
        let mut hash = sha2::Sha256::new();
        let mut file = None;
        if prefix > self.range.start {
            // a continued run: the data must hold the header and the prefix's bytes
            let mut fd = std::fs::OpenOptions::new().read(true).write(true).open(&dp).ok();
            if let Some(fd) = fd.as_mut() {
                let ok = fd.metadata().is_ok_and(|m| m.len() >= end) && {
                    let mut head = vec![0; header.len()];
                    fd.read_exact(&mut head).is_ok() && head == header
                };
                if ok {
                    hash.update(header);
                    let mut rest = (&mut *fd).take(end - header.len() as u64);
                    let mut buf = vec![0; 1 << 20];
                    loop {
                        let n = rest.read(&mut buf).map_err(|e| Error::io(&dp, e))?;
                        if n == 0 {
                            break;
                        }
                        hash.update(&buf[..n]);
                    }
                    fd.set_len(end).and_then(|_| fd.seek(std::io::SeekFrom::Start(end))).map_err(|e| Error::io(&dp, e))?;
                    file = fd.try_clone().ok();
                }
            }
            if file.is_none() {
                eprintln!(
                    "shgrain {}: {}: missing or shorter than the journal says: starting the output afresh",
                    self.command,
                    dp.display()
                );
                prefix = self.range.start;
                end = header.len() as u64;
                hash = sha2::Sha256::new();
            }
        }
        let mut file = match file {
            Some(f) => f,
            None => {
                let mut f = std::fs::OpenOptions::new().write(true).create(true).truncate(true).open(&dp).map_err(|e| Error::io(&dp, e))?;
                f.write_all(header).map_err(|e| Error::io(&dp, e))?;
                hash.update(header);
                f
            }
        };
        let todo: Vec<(usize, &I)> = (prefix..self.range.end).map(|k| (k, &items[k])).collect();
        let wave = 2 * rayon::current_num_threads().max(1);
        let bar = progress_bar(todo.len());
        bar.inc((prefix - self.range.start) as u64);
        type Wave = Vec<(usize, Vec<u8>, Vec<String>)>;
        let mut failed = Vec::new();
        let written: Result<(u64, sha2::Sha256)> = std::thread::scope(|sc| {
            let (tx, rx) = std::sync::mpsc::sync_channel::<Wave>(1);
            let journal = &self.journal;
            let dp = &dp;
            let writer = sc.spawn(move || -> Result<(u64, sha2::Sha256)> {
                for w in rx {
                    let wave_start = end;
                    let mut recs = Vec::with_capacity(w.len());
                    for (k, bytes, parts) in w {
                        file.write_all(&bytes).map_err(|e| Error::io(dp, e))?;
                        hash.update(&bytes);
                        recs.push(JournalRecord { i: k, parts, data: Some([end, bytes.len() as u64]) });
                        end += bytes.len() as u64;
                    }
                    // the bytes are durable before the journal says they are there
                    file.sync_data().map_err(|e| Error::io(dp, e))?;
                    drop_written_pages(&file, wave_start, end - wave_start);
                    journal.record_all(recs)?;
                }
                Ok((end, hash))
            });
            for chunk in todo.chunks(wave) {
                let results: Vec<Result<(Vec<u8>, Vec<String>)>> = chunk.par_iter().map(|(_, it)| run_one(&f, it)).collect();
                let mut good = Vec::with_capacity(chunk.len());
                for ((k, it), r) in chunk.iter().zip(results) {
                    match r {
                        Ok((bytes, parts)) if failed.is_empty() => good.push((*k, bytes, parts)),
                        Ok(_) => {}
                        Err(e) => failed.push((name(it), e.to_string())),
                    }
                }
                bar.inc(good.len() as u64);
                if tx.send(good).is_err() || !failed.is_empty() {
                    break; // the writer failed (its error is returned) or an input did
                }
            }
            drop(tx);
            writer.join().unwrap_or_else(|_| Err(Error::Io(format!("{}: the writer of the journal data panicked", dp.display()))))
        });
        bar.finish_and_clear();
        let (len, hash) = written?;
        let ok = self.range.clone().filter(|k| self.journal.is_done(*k)).map(|k| (name(&items[k]), ())).collect();
        let digest = crate::io::atomic::hex_digest(hash);
        Ok(Streamed { outcome: BatchOutcome { ok, failed }, data: dp, digest, len })
    }

    /// The journal data of a streamed run ([`Run::batch_streamed`]).
    fn data_path(&self) -> PathBuf {
        with_suffix(&self.output, ".journal-data")
    }

    /// Calls `g(index, parts)` for every journaled input of the share, in input order (the
    /// parts are read back from the journal one input at a time: bounded memory).
    ///
    /// # Errors
    /// [`Error::Io`] / [`Error::Parse`] reading the journal; errors of `g`.
    pub fn for_each_done(&self, mut g: impl FnMut(usize, Vec<String>) -> Result<()>) -> Result<()> {
        let p = &self.journal.path;
        let mut f = std::fs::File::open(p).map_err(|e| Error::io(p, e))?;
        let index = self.journal.index.lock().unwrap().clone();
        let mut buf = Vec::new();
        for k in self.range.clone() {
            if let Some(&(at, len)) = index.get(&k) {
                buf.resize(len, 0);
                f.seek(std::io::SeekFrom::Start(at)).and_then(|_| f.read_exact(&mut buf)).map_err(|e| Error::io(p, e))?;
                let rec: JournalRecord = serde_json::from_slice(&buf).map_err(|e| Error::Parse(format!("{}: {e}", p.display())))?;
                g(k, rec.parts)?;
            }
        }
        Ok(())
    }

    /// Ends the run after its outputs were written: a sharded run writes its manifest (what
    /// `shgrain merge` needs), then the journal is removed and the lock released.
    ///
    /// # Errors
    /// [`Error::Io`] writing the manifest.
    pub fn finish(self, outputs: Vec<ShardOutput>) -> Result<()> {
        if let Some(shard) = self.shard {
            let m = ShardManifest {
                format: "shgrain-shard".into(),
                version: 1,
                command: self.command.clone(),
                fingerprint: self.fingerprint.clone(),
                shard,
                n_inputs: self.n_inputs,
                outputs,
            };
            let json = serde_json::to_string_pretty(&m).map_err(|e| Error::Parse(e.to_string()))?;
            let mp = manifest_path(&self.output);
            crate::io::atomic::write_text(&mp, json.as_bytes())?;
        }
        let dp = self.data_path();
        if let Err(e) = std::fs::remove_file(&dp) {
            if e.kind() != std::io::ErrorKind::NotFound {
                return Err(Error::io(&dp, e));
            }
        }
        let jp = &self.journal.path;
        std::fs::remove_file(jp).map_err(|e| Error::io(jp, e))?;
        Ok(())
    }
}

/// Tells the kernel that the bytes `[at, at + len)` of `file`, written and fsync'd, will not be
/// read again soon (`posix_fadvise(POSIX_FADV_DONTNEED)`): their page-cache pages are freed and
/// reused for the next ones instead of the cache growing by the whole output (in a virtual
/// machine that hands memory back to its host, touching fresh pages was a seventh of `sample`'s
/// time). Advice only: a failure changes nothing and is ignored; nothing is done off Linux.
#[cfg(target_os = "linux")]
fn drop_written_pages(file: &std::fs::File, at: u64, len: u64) {
    use std::os::fd::AsRawFd;
    let (Ok(at), Ok(len)) = (libc::off_t::try_from(at), libc::off_t::try_from(len)) else { return };
    // SAFETY: posix_fadvise reads only its integer arguments; the descriptor is open (borrowed
    // from `file` for the call).
    unsafe {
        libc::posix_fadvise(file.as_raw_fd(), at, len, libc::POSIX_FADV_DONTNEED);
    }
}

#[cfg(not(target_os = "linux"))]
fn drop_written_pages(_: &std::fs::File, _: u64, _: u64) {}

/// What [`Run::batch_streamed`] did: the outcome, and the journal data file that holds the
/// header and, when nothing failed, every input's bytes in input order.
pub struct Streamed {
    /// The inputs done (this time or before) and the failures, in input order.
    pub outcome: BatchOutcome<()>,
    /// The journal data file (fsync'd), in the output's folder: rename it into place.
    pub data: PathBuf,
    /// Its SHA-256 (`sha256:<hex>`).
    pub digest: String,
    /// Its length in bytes.
    pub len: u64,
}

/// The absolute form of `p` (for manifests read from another folder).
pub fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// A CSV output of a shard: `kind` `csv` or `coeff-csv`, with its digest.
pub fn csv_output(role: &str, kind: &str, path: &Path, sha256: String) -> ShardOutput {
    ShardOutput { role: role.into(), kind: kind.into(), path: absolute(path), sha256: Some(sha256), files: Vec::new() }
}

/// A folder output of a shard with the files it wrote.
pub fn folder_output(role: &str, path: &Path, files: Vec<String>) -> ShardOutput {
    ShardOutput { role: role.into(), kind: "folder".into(), path: absolute(path), sha256: None, files }
}

/// Writes a plain CSV (`header` line, then `body`'s lines) atomically; returns its digest.
///
/// # Errors
/// [`Error::Io`]; errors of `body`.
pub fn write_csv(path: &Path, header: &str, body: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<String> {
    let mut digest = String::new();
    crate::io::atomic::write_atomic(path, |w| {
        let mut hw = crate::io::atomic::HashingWriter::new(w);
        hw.write_all(header.as_bytes()).map_err(|e| Error::io(path, e))?;
        body(&mut hw)?;
        digest = hw.finish().1;
        Ok(())
    })?;
    Ok(digest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_inputs_in_order() {
        for n in [0usize, 1, 7, 100, 1001] {
            for count in [1usize, 2, 3, 10, 64] {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard { index, count }.range(n);
                    assert_eq!(r.start, next, "n {n} shard {index}/{count}");
                    assert!(r.len() == n / count || r.len() == n / count + 1);
                    next = r.end;
                }
                assert_eq!(next, n);
            }
        }
        assert_eq!("2/5".parse::<Shard>().unwrap(), Shard { index: 2, count: 5 });
        for bad in ["5/5", "1/0", "x/2", "3", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn journal_survives_a_torn_last_line_and_refuses_another_run() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("o.csv");
        let flags = BatchFlags { shard: None, resume: false };
        let items: Vec<usize> = (0..5).collect();
        {
            let run = Run::start("t", "v", &out, &flags, 5, &[]).unwrap();
            // inputs 2.. fail (failures are not journaled), as if killed after two
            let o = run.batch(
                &items,
                |i| i.to_string(),
                |&i| if i < 2 { Ok(vec![format!("row {i}\n")]) } else { Err(Error::Numeric("later".into())) },
            );
            assert_eq!(o.failed.len(), 3);
            // simulate a kill: the run is dropped without finish
        }
        let jp = with_suffix(&out, ".journal");
        let mut f = std::fs::OpenOptions::new().append(true).open(&jp).unwrap();
        f.write_all(b"{\"i\":3,\"parts\":[\"ha").unwrap();
        drop(f);
        let resume = BatchFlags { shard: None, resume: true };
        let run = Run::start("t", "v", &out, &resume, 5, &[]).unwrap();
        assert_eq!(run.resumed(), 2);
        let calls = std::sync::atomic::AtomicUsize::new(0);
        run.batch(
            &items,
            |i| i.to_string(),
            |i| {
                calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                Ok(vec![format!("row {i}\n")])
            },
        );
        assert_eq!(calls.into_inner(), 3);
        let mut all = String::new();
        run.for_each_done(|_, p| {
            all.push_str(&p[0]);
            Ok(())
        })
        .unwrap();
        assert_eq!(all, "row 0\nrow 1\nrow 2\nrow 3\nrow 4\n");
        drop(run);
        let e = Run::start("t", "other options", &out, &resume, 5, &[]).err().unwrap().to_string();
        assert!(e.contains("another run"), "{e}");
    }

    #[test]
    fn a_streamed_run_resumes_after_its_journaled_prefix() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("o.csv");
        let items: Vec<usize> = (0..10).collect();
        let want: Vec<u8> =
            std::iter::once("H\n".to_string()).chain(items.iter().map(|i| format!("row {i}\n"))).collect::<String>().into_bytes();
        let row = |i: usize| Ok((format!("row {i}\n").into_bytes(), vec![format!("p{i}")]));
        let fresh = BatchFlags { shard: None, resume: false };
        let resume = BatchFlags { shard: None, resume: true };
        {
            // inputs 6 and 8 fail: the first failure ends the run, the inputs before it are
            // journaled (whatever the wave size), and the first failure reported is 6
            let run = Run::start("t", "v", &out, &fresh, 10, &[]).unwrap();
            let s = run
                .batch_streamed(
                    &items,
                    |i| i.to_string(),
                    b"H\n",
                    |&i| if i == 6 || i == 8 { Err(Error::Numeric("bad".into())) } else { row(i) },
                )
                .unwrap();
            assert_eq!(s.outcome.failed.first().map(|f| f.0.as_str()), Some("6"));
            assert_eq!(s.outcome.ok.len(), 6);
        }
        // a torn tail (a kill while appending) is cut off on --resume
        let dp = with_suffix(&out, ".journal-data");
        std::fs::OpenOptions::new().append(true).open(&dp).unwrap().write_all(b"row 6\nro").unwrap();
        for trial in 0..2 {
            let run = Run::start("t", "v", &out, &resume, 10, &[]).unwrap();
            let calls = std::sync::Mutex::new(Vec::new());
            let s = run
                .batch_streamed(
                    &items,
                    |i| i.to_string(),
                    b"H\n",
                    |&i| {
                        calls.lock().unwrap().push(i);
                        row(i)
                    },
                )
                .unwrap();
            let mut calls = calls.into_inner().unwrap();
            calls.sort();
            // trial 0 continues after input 5; trial 1 finds no data file and starts afresh
            assert_eq!(calls, if trial == 0 { (6..10).collect::<Vec<_>>() } else { items.clone() }, "trial {trial}");
            assert!(s.outcome.failed.is_empty() && s.outcome.ok.len() == 10);
            assert_eq!(std::fs::read(&s.data).unwrap(), want, "trial {trial}");
            assert_eq!((s.digest.clone(), s.len), (digest_bytes(&want), want.len() as u64));
            let mut parts = Vec::new();
            run.for_each_done(|k, p| {
                parts.push(format!("{k}:{}", p[0]));
                Ok(())
            })
            .unwrap();
            assert_eq!(parts, items.iter().map(|i| format!("{i}:p{i}")).collect::<Vec<_>>());
            if trial == 0 {
                std::fs::remove_file(&dp).unwrap();
                drop(run);
            } else {
                run.finish(Vec::new()).unwrap();
                assert!(!dp.exists() && !with_suffix(&out, ".journal").exists());
            }
        }
    }
}
