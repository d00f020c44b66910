//! `shgrain convert`: `.anm` files → one coefficient CSV, or a CSV → one `.anm` per grain;
//! `--frame principal` also moves every grain into its principal frame (the rule of `fit`,
//! [`crate::sh::principal`]).

use super::batch::{check_unique, csv_output, folder_output, BatchFlags, Run};
use super::common::{ensure_dir, file_stem, grain_name, Finished, Outcome};
use crate::io::anm::{read_anm, write_anm};
use crate::io::coeffs::{coeff_row, read_coeff_table, write_coeff_csv};
use crate::sh::Conventions;
use crate::Error;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Arguments of `shgrain convert`.
#[derive(Args, Debug, Clone)]
pub struct ConvertArgs {
    /// `.anm` files (→ CSV) or one coefficient CSV (→ `.anm` files).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output: a `.csv` file for `.anm` inputs, a folder for a CSV input.
    #[arg(short, long)]
    pub output: PathBuf,
    /// `input` keeps every grain in the frame it is given in (an `.anm` round trip is then
    /// token-identical); `principal` moves each grain into its principal frame (centroid at
    /// the origin, the axes and sign rule of `fit`) by an exact Wigner-D rotation, after a
    /// re-expansion about the centroid when that is off the origin.
    #[arg(long, value_enum, default_value_t = FrameArg::Input)]
    pub frame: FrameArg,
    /// Sharding and resuming.
    #[command(flatten)]
    pub batch: BatchFlags,
}

/// The frame `convert` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FrameArg {
    /// The frame the input is in.
    Input,
    /// Each grain's principal frame.
    Principal,
}

/// `c` in the frame asked for (unchanged when it is already principal), and the move as
/// `"<rotation angle in degrees> <centroid offset / R_eq>"` (empty when not moved).
fn in_frame(c: crate::sh::Coeffs, frame: FrameArg) -> crate::Result<(crate::sh::Coeffs, String)> {
    if frame == FrameArg::Input || c.conventions.frame == crate::sh::FrameKind::Principal {
        return Ok((c, String::new()));
    }
    let (p, pose) = crate::sh::principal::to_principal_frame(&c)?;
    Ok((p, format!("{} {}", pose.angle.to_degrees(), pose.offset)))
}

/// Prints how far the grains were from their principal frames (`moves` from [`in_frame`]).
fn report_moves(moves: &[String]) {
    let mut a: Vec<f64> = Vec::new();
    let mut o: Vec<f64> = Vec::new();
    for m in moves {
        let mut it = m.split_whitespace().filter_map(|x| x.parse::<f64>().ok());
        if let (Some(x), Some(y)) = (it.next(), it.next()) {
            a.push(x);
            o.push(y);
        }
    }
    if a.is_empty() {
        return;
    }
    a.sort_by(f64::total_cmp);
    o.sort_by(f64::total_cmp);
    eprintln!(
        "shgrain convert: {} grains moved into their principal frames; rotation angle median {:.1}°, max {:.1}°; centroid offset / R_eq median {:.2e}, max {:.2e}",
        a.len(),
        a[a.len() / 2],
        a[a.len() - 1],
        o[o.len() / 2],
        o[o.len() - 1]
    );
}

/// Runs `shgrain convert`.
pub fn run(a: ConvertArgs) -> Outcome {
    let is_csv = |p: &PathBuf| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.batch = BatchFlags::default();
    let view = format!("{v:?}");
    if !a.inputs.iter().any(is_csv) {
        return anm_to_csv(&a, &view);
    }
    if a.inputs.len() != 1 {
        return Err(Error::Param("give one coefficient CSV, or any number of .anm files (not both)".into()));
    }
    let t = read_coeff_table(&a.inputs[0])?;
    let stems: Vec<String> = t.names.iter().map(|n| format!("{}.anm", file_stem(n))).collect();
    check_unique(stems.iter().cloned().zip(t.names.iter().map(|n| format!("row {n:?}"))))?;
    let dir = ensure_dir(&a.output)?;
    let run = Run::start("convert", &view, &a.output, &a.batch, t.len(), &[&dir])?;
    let idx: Vec<usize> = (0..t.len()).collect();
    let out = run.batch(
        &idx,
        |&i| t.names[i].clone(),
        |&i| {
            let (g, moved) = in_frame(t.coeffs(i), a.frame)?;
            write_anm(&dir.join(&stems[i]), &g)?;
            Ok(vec![stems[i].clone(), moved])
        },
    );
    if !out.failed.is_empty() {
        return Ok(out.report("convert"));
    }
    let mut files = Vec::new();
    let mut moves = Vec::new();
    let listed = run.for_each_done(|_, p| {
        files.push(p[0].clone());
        moves.extend(p.get(1).cloned());
        Ok(())
    });
    report_moves(&moves);
    let n = files.len();
    listed.and_then(|_| run.finish(vec![folder_output("output", &dir, files)]))?;
    eprintln!("shgrain convert: {n} .anm files written to {}", dir.display());
    Ok(Finished::AllOk)
}

/// `.anm` files → one coefficient CSV (all of one lmax and conventions).
fn anm_to_csv(a: &ConvertArgs, view: &str) -> Outcome {
    check_unique(a.inputs.iter().map(|p| (grain_name(p), p.display().to_string())))?;
    let run = Run::start("convert", view, &a.output, &a.batch, a.inputs.len(), &[])?;
    let out = run.batch(
        &a.inputs,
        |p| p.display().to_string(),
        |p| {
            let (c, moved) = in_frame(read_anm(p)?, a.frame)?;
            let conv = serde_json::to_string(&c.conventions).map_err(|e| Error::Parse(e.to_string()))?;
            Ok(vec![coeff_row(&grain_name(p), &c.values), conv, p.display().to_string(), moved])
        },
    );
    // like `fit`: the grains that converted are written, the failures listed, exit 1
    // the conventions of the first file; every other must agree
    let mut first: Option<(Conventions, String)> = None;
    let mut moves = Vec::new();
    run.for_each_done(|_, p| {
        moves.extend(p.get(3).cloned());
        let c: Conventions = serde_json::from_str(&p[1]).map_err(|e| Error::Parse(e.to_string()))?;
        match &first {
            None => first = Some((c, p[2].clone())),
            Some((c0, f0)) if *c0 != c => {
                return Err(Error::Mismatch(format!(
                    "{} has lmax {}, filter {:?}, frame {:?} but {f0} has lmax {}, filter {:?}, frame {:?}: .anm inputs must share their conventions",
                    p[2], c.lmax, c.filter, c.frame, c0.lmax, c0.filter, c0.frame
                )))
            }
            Some(_) => {}
        }
        Ok(())
    })?;
    report_moves(&moves);
    let Some((conventions, _)) = first else {
        if !out.failed.is_empty() {
            let _ = out.report("convert");
            return Err(Error::Empty("no .anm file could be converted; nothing written".into()));
        }
        return Err(Error::Param("no coefficient input given".into()));
    };
    let fp = run.fingerprint().to_string();
    let written = write_coeff_csv(&a.output, &conventions, Some(&fp), |w| {
        let mut n = 0;
        run.for_each_done(|_, p| {
            n += 1;
            w.write_all(p[0].as_bytes()).map_err(|e| Error::io(&a.output, e))
        })?;
        Ok(n)
    });
    let n = run.range().len();
    written.and_then(|d| run.finish(vec![csv_output("output", "coeff-csv", &a.output, d)]))?;
    eprintln!("shgrain convert: {} of {n} grains written to {}", out.ok.len(), a.output.display());
    Ok(out.report("convert"))
}
