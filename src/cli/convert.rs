//! `shgrain convert`: `.anm` files → one coefficient CSV, or a CSV → one `.anm` per grain;
//! `--frame principal` also moves every grain into its principal frame (the rule of `fit`,
//! [`crate::sh::principal`]).

use super::batch::{check_unique, csv_output, folder_output, report_failures, BatchFlags, Run};
use super::common::{ensure_dir, fail, file_stem, grain_name};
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
        "convert: {} grains moved into their principal frames; rotation angle median {:.1}°, max {:.1}°; centroid offset / R_eq median {:.2e}, max {:.2e}",
        a.len(),
        a[a.len() / 2],
        a[a.len() - 1],
        o[o.len() / 2],
        o[o.len() - 1]
    );
}

/// Runs `shgrain convert`.
pub fn run(a: ConvertArgs) -> i32 {
    let is_csv = |p: &PathBuf| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.batch = BatchFlags::default();
    let view = format!("{v:?}");
    if !a.inputs.iter().any(is_csv) {
        return anm_to_csv(&a, &view);
    }
    if a.inputs.len() != 1 {
        return super::common::usage("convert", "give one coefficient CSV, or any number of .anm files (not both)");
    }
    let t = match read_coeff_table(&a.inputs[0]) {
        Ok(t) => t,
        Err(e) => return fail("convert", e),
    };
    let stems: Vec<String> = t.names.iter().map(|n| format!("{}.anm", file_stem(n))).collect();
    if let Err(e) = check_unique(stems.iter().cloned().zip(t.names.iter().map(|n| format!("row {n:?}")))) {
        return fail("convert", e);
    }
    let dir = match ensure_dir(&a.output) {
        Ok(d) => d,
        Err(e) => return fail("convert", e),
    };
    let run = match Run::start("convert", &view, &a.output, &a.batch, t.len(), &[&dir]) {
        Ok(r) => r,
        Err(e) => return fail("convert", e),
    };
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
        return report_failures("convert", &out);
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
    if let Err(e) = listed.and_then(|_| run.finish(vec![folder_output("output", &dir, files)])) {
        return fail("convert", e);
    }
    eprintln!("convert: {n} .anm files written to {}", dir.display());
    0
}

/// `.anm` files → one coefficient CSV (all of one lmax and conventions).
fn anm_to_csv(a: &ConvertArgs, view: &str) -> i32 {
    if let Err(e) = check_unique(a.inputs.iter().map(|p| (grain_name(p), p.display().to_string()))) {
        return fail("convert", e);
    }
    let run = match Run::start("convert", view, &a.output, &a.batch, a.inputs.len(), &[]) {
        Ok(r) => r,
        Err(e) => return fail("convert", e),
    };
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
    let checked = run.for_each_done(|_, p| {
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
    });
    if let Err(e) = checked {
        return fail("convert", e);
    }
    report_moves(&moves);
    let Some((conventions, _)) = first else {
        if !out.failed.is_empty() {
            report_failures("convert", &out);
            return fail("convert", "no .anm file could be converted; nothing written");
        }
        return super::common::usage("convert", "no coefficient input given");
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
    if let Err(e) = written.and_then(|d| run.finish(vec![csv_output("output", "coeff-csv", &a.output, d)])) {
        return fail("convert", e);
    }
    eprintln!("convert: {} of {n} grains written to {}", out.ok.len(), a.output.display());
    report_failures("convert", &out)
}
