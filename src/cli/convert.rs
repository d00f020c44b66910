//! `shgrain convert`: `.anm` files → one coefficient CSV, or a CSV → one `.anm` per grain.

use super::common::{ensure_dir, fail, file_stem};
use crate::io::anm::write_anm;
use crate::io::coeffs::{read_coeff_inputs, write_coeff_table};
use clap::Args;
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
}

/// Runs `shgrain convert`.
pub fn run(a: ConvertArgs) -> i32 {
    let t = match read_coeff_inputs(&a.inputs) {
        Ok(t) => t,
        Err(e) => return fail("convert", e),
    };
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
