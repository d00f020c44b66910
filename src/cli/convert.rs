//! `shgrain convert`: `.anm` files → one coefficient CSV, or a CSV → one `.anm` per grain;
//! `--frame principal` also moves every grain into its principal frame (the rule of `fit`,
//! [`crate::sh::principal`]).

use super::common::{ensure_dir, fail, file_stem};
use crate::io::anm::write_anm;
use crate::io::coeffs::{read_coeff_inputs, write_coeff_table, CoeffTable};
use crate::sh::principal::sets_to_principal_frame;
use crate::sh::FrameKind;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Arguments of `shgrain convert`.
#[derive(Args, Debug)]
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
}

/// The frame `convert` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FrameArg {
    /// The frame the input is in.
    Input,
    /// Each grain's principal frame.
    Principal,
}

/// Moves every grain of `t` into its principal frame and says how far they were from it.
fn to_principal(t: &mut CoeffTable) -> crate::Result<()> {
    if t.conventions.frame == FrameKind::Principal {
        eprintln!("convert: the input is already in the principal frame (as its sidecar says); kept as it is");
        return Ok(());
    }
    let start = std::time::Instant::now();
    let (values, poses) = sets_to_principal_frame(&t.values, &t.conventions, Some(&t.names))?;
    t.values = values;
    t.conventions.frame = FrameKind::Principal;
    let mut angles: Vec<f64> = poses.iter().map(|p| p.angle.to_degrees()).collect();
    let mut offsets: Vec<f64> = poses.iter().map(|p| p.offset).collect();
    angles.sort_by(f64::total_cmp);
    offsets.sort_by(f64::total_cmp);
    let q = |v: &[f64], f: f64| v.get(((v.len() - 1) as f64 * f).round() as usize).copied().unwrap_or(f64::NAN);
    let moved = poses.iter().filter(|p| p.recentring_passes > 0).count();
    let residual = poses.iter().map(|p| p.residual_offset).fold(0.0, f64::max);
    eprintln!(
        "convert: {} grains moved into their principal frames in {:.2} s; rotation angle median {:.1}°, max {:.1}°; \
         centroid offset / R_eq median {:.2e}, max {:.2e}; {moved} re-expanded about the centroid (largest residual offset {residual:.1e} R_eq)",
        t.len(),
        start.elapsed().as_secs_f64(),
        q(&angles, 0.5),
        q(&angles, 1.0),
        q(&offsets, 0.5),
        q(&offsets, 1.0),
    );
    Ok(())
}

/// Runs `shgrain convert`.
pub fn run(a: ConvertArgs) -> i32 {
    let mut t = match read_coeff_inputs(&a.inputs) {
        Ok(t) => t,
        Err(e) => return fail("convert", e),
    };
    if a.frame == FrameArg::Principal {
        if let Err(e) = to_principal(&mut t) {
            return fail("convert", e);
        }
    }
    let to_csv = a.inputs.iter().all(|p| !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")));
    if to_csv {
        if let Err(e) = write_coeff_table(&a.output, &t) {
            return fail("convert", e);
        }
        eprintln!("convert: {} grains written to {}", t.len(), a.output.display());
        return 0;
    }
    let dir = match ensure_dir(&a.output) {
        Ok(d) => d,
        Err(e) => return fail("convert", e),
    };
    for i in 0..t.len() {
        let p = dir.join(format!("{}.anm", file_stem(&t.names[i])));
        if let Err(e) = write_anm(&p, &t.coeffs(i)) {
            return fail("convert", e);
        }
    }
    eprintln!("convert: {} .anm files written to {}", t.len(), dir.display());
    0
}
