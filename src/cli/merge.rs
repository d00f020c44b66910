//! `shgrain merge`: joins the outputs of the shards of one run (`--shard I/N`) into exactly
//! the bytes the unsharded run writes.
//!
//! Each shard's `<output>.shard.json` names the run (fingerprint of command, inputs, options and
//! version), the shard and what it wrote; shards of different runs are refused and missing
//! shards reported. CSVs are streamed (header once, then each shard's rows in shard order,
//! each shard's bytes checked against its recorded digest while they are copied), so memory
//! does not grow with the number of rows; folder outputs are gathered file by file (hard links where possible).

use super::batch::{manifest_path, ShardManifest, ShardOutput};
use super::common::{Finished, Outcome};
use crate::error::{Error, Result};
use crate::io::atomic::{link_or_copy_atomic, write_atomic, HashingReader, OutputLock};
use crate::io::coeffs::{coeff_header, read_sidecar_run, write_coeff_csv};
use clap::Args;
use rayon::prelude::*;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// Arguments of `shgrain merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The shards' outputs (the `-o` of each `--shard` run), in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// The merged output (a CSV, or a folder for `clump`, `reconstruct`, `convert` to `.anm`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The merged `--frames` table of sharded `fit` runs.
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// The merged `--meshes` folder of sharded `sample` runs.
    #[arg(long)]
    pub meshes: Option<PathBuf>,
}

/// Reads and checks the manifests: one run, every shard once; returned in shard order.
///
/// # Errors
/// [`Error::Mismatch`] for shards of different runs, duplicate or missing shards;
/// [`Error::Io`]/[`Error::Parse`] for an absent or unreadable manifest.
pub fn read_manifests(shards: &[PathBuf]) -> Result<Vec<ShardManifest>> {
    let mut ms: Vec<(PathBuf, ShardManifest)> = Vec::new();
    for s in shards {
        let mp = manifest_path(s);
        let text = std::fs::read_to_string(&mp).map_err(|e| {
            Error::Io(format!("{}: no shard manifest {} ({e}): not the output of a finished --shard run", s.display(), mp.display()))
        })?;
        let m: ShardManifest = serde_json::from_str(&text).map_err(|e| Error::Parse(format!("{}: {e}", mp.display())))?;
        if m.format != "shgrain-shard" || m.version > 1 {
            return Err(Error::Mismatch(format!("{}: not a shard manifest this shgrain reads", mp.display())));
        }
        ms.push((s.clone(), m));
    }
    let (p0, m0) = &ms[0];
    for (p, m) in &ms[1..] {
        if m.command != m0.command || m.fingerprint != m0.fingerprint || m.shard.count != m0.shard.count || m.n_inputs != m0.n_inputs {
            return Err(Error::Mismatch(format!(
                "{} ({} shard {}, run {}) and {} ({} shard {}, run {}) are shards of different runs (command, inputs, options \
                 or shgrain version differ): merge only the shards of one run",
                p0.display(),
                m0.command,
                m0.shard,
                m0.fingerprint,
                p.display(),
                m.command,
                m.shard,
                m.fingerprint
            )));
        }
    }
    let count = m0.shard.count;
    let run = m0.fingerprint.clone();
    let mut by_index: Vec<Option<(PathBuf, ShardManifest)>> = vec![None; count];
    for (p, m) in ms {
        if let Some((q, _)) = &by_index[m.shard.index] {
            return Err(Error::Mismatch(format!("{} and {} are both shard {}", q.display(), p.display(), m.shard)));
        }
        let i = m.shard.index;
        by_index[i] = Some((p, m));
    }
    let missing: Vec<String> = (0..count).filter(|&i| by_index[i].is_none()).map(|i| i.to_string()).collect();
    if !missing.is_empty() {
        return Err(Error::Mismatch(format!(
            "missing shard{} {} of {count} (of run {}): run them, then merge all {count}",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            run
        )));
    }
    Ok(by_index.into_iter().map(|x| x.expect("checked").1).collect())
}

/// Copies the rows (all but the header line) of one shard's CSV `src` to `w`, checking the
/// bytes against the recorded digest; returns the header line and the number of rows.
fn copy_rows(src: &ShardOutput, w: &mut dyn Write) -> Result<(Vec<u8>, usize)> {
    let p = &src.path;
    let f = std::fs::File::open(p).map_err(|e| Error::io(p, e))?;
    let mut r = BufReader::with_capacity(1 << 16, HashingReader::new(f));
    let mut header = Vec::new();
    r.read_until(b'\n', &mut header).map_err(|e| Error::io(p, e))?;
    let mut rows = 0;
    loop {
        let buf = r.fill_buf().map_err(|e| Error::io(p, e))?;
        if buf.is_empty() {
            break;
        }
        rows += buf.iter().filter(|&&b| b == b'\n').count();
        w.write_all(buf).map_err(|e| Error::io(p, e))?;
        let n = buf.len();
        r.consume(n);
    }
    let got = r.into_inner().digest();
    if let Some(want) = &src.sha256 {
        if &got != want {
            return Err(Error::Mismatch(format!(
                "{}: the file is not the one its shard wrote (digest {got}, the manifest records {want}): rerun that shard",
                p.display()
            )));
        }
    }
    Ok((header, rows))
}

/// The outputs of `role` of every shard, in shard order (shards without it are skipped).
fn role_outputs<'a>(ms: &'a [ShardManifest], role: &str) -> Vec<&'a ShardOutput> {
    ms.iter().filter_map(|m| m.outputs.iter().find(|o| o.role == role)).collect()
}

/// Merges plain CSVs: the header once (they must agree), then the rows in shard order.
fn merge_csv(parts: &[&ShardOutput], dest: &Path) -> Result<usize> {
    let mut rows = 0;
    write_atomic(dest, |w| {
        let mut first: Option<Vec<u8>> = None;
        for o in parts {
            let f = std::fs::File::open(&o.path).map_err(|e| Error::io(&o.path, e))?;
            let mut h = Vec::new();
            BufReader::new(f).read_until(b'\n', &mut h).map_err(|e| Error::io(&o.path, e))?;
            match &first {
                None => {
                    w.write_all(&h).map_err(|e| Error::io(dest, e))?;
                    first = Some(h);
                }
                Some(h0) if *h0 != h => {
                    return Err(Error::Mismatch(format!("{}: its header differs from {}'s", o.path.display(), parts[0].path.display())))
                }
                Some(_) => {}
            }
            rows += copy_rows(o, w)?.1;
        }
        Ok(())
    })?;
    Ok(rows)
}

/// Merges coefficient CSVs and writes the sidecar of the whole run (conventions and run
/// fingerprint must agree across shards).
fn merge_coeff_csv(parts: &[&ShardOutput], dest: &Path) -> Result<usize> {
    let (conv, _, _, run) = read_sidecar_run(&parts[0].path)?;
    for o in &parts[1..] {
        let (c, _, _, r) = read_sidecar_run(&o.path)?;
        if c != conv || r != run {
            return Err(Error::Mismatch(format!(
                "{} and {}: the sidecars disagree (conventions or run): not shards of one run",
                parts[0].path.display(),
                o.path.display()
            )));
        }
    }
    let header = coeff_header(conv.lmax);
    let mut rows = 0;
    write_coeff_csv(dest, &conv, run.as_deref(), |w| {
        for o in parts {
            let (h, n) = copy_rows(o, w)?;
            if h != header.as_bytes() {
                return Err(Error::Mismatch(format!("{}: its header is not that of lmax {}", o.path.display(), conv.lmax)));
            }
            rows += n;
        }
        Ok(rows)
    })?;
    Ok(rows)
}

/// Gathers the listed files of every shard's folder into `dest` (each atomically; hard links
/// where the file system allows: the merged folder then shares the shards' files).
fn merge_folder(parts: &[&ShardOutput], dest: &Path) -> Result<usize> {
    std::fs::create_dir_all(dest).map_err(|e| Error::io(dest, e))?;
    let mut seen = std::collections::HashMap::new();
    let mut jobs = Vec::new();
    for o in parts {
        for f in &o.files {
            if let Some(prev) = seen.insert(f.clone(), o.path.clone()) {
                return Err(Error::Mismatch(format!("{f} is in two shards ({} and {})", prev.display(), o.path.display())));
            }
            jobs.push((o.path.join(f), dest.join(f)));
        }
    }
    jobs.par_iter().try_for_each(|(src, dst)| link_or_copy_atomic(src, dst))?;
    Ok(jobs.len())
}

fn go(a: &MergeArgs) -> Result<String> {
    let ms = read_manifests(&a.shards)?;
    let _lock = OutputLock::acquire(&a.output)?;
    let mut roles: Vec<(String, String)> = Vec::new();
    for m in &ms {
        for o in &m.outputs {
            if !roles.iter().any(|(r, _)| *r == o.role) {
                roles.push((o.role.clone(), o.kind.clone()));
            }
        }
    }
    let mut said = Vec::new();
    // the folder first: `quality` lives in it
    roles.sort_by_key(|(r, _)| r != "output");
    for (role, kind) in &roles {
        let dest = match role.as_str() {
            "output" => a.output.clone(),
            "quality" => a.output.join("quality.csv"),
            "frames" => a.frames.clone().ok_or_else(|| Error::Param("the shards wrote --frames tables: give --frames FILE".into()))?,
            "meshes" => a.meshes.clone().ok_or_else(|| Error::Param("the shards wrote --meshes folders: give --meshes DIR".into()))?,
            other => return Err(Error::Param(format!("unknown shard output {other:?}: upgrade shgrain"))),
        };
        let parts = role_outputs(&ms, role);
        let n = match kind.as_str() {
            "csv" => merge_csv(&parts, &dest)?,
            "coeff-csv" => merge_coeff_csv(&parts, &dest)?,
            "folder" => merge_folder(&parts, &dest)?,
            other => return Err(Error::Param(format!("unknown shard output kind {other:?}: upgrade shgrain"))),
        };
        said.push(format!("{} ({n} {})", dest.display(), if kind == "folder" { "files" } else { "rows" }));
    }
    Ok(format!("{} shards of `{}` merged into {}", ms.len(), ms[0].command, said.join(", ")))
}

/// Runs `shgrain merge`; exit code 0, or 1 with the reason.
pub fn run(a: MergeArgs) -> Outcome {
    let s = go(&a)?;
    eprintln!("shgrain merge: {s}");
    Ok(Finished::AllOk)
}
