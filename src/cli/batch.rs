//! Batch runs over many inputs: every core (rayon), a progress bar on a terminal, keep going
//! past a bad input (also one that makes shgrain panic: each input runs inside its own panic
//! boundary), and a list of every failure with its reason at the end.

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;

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
    let bar = if std::io::stderr().is_terminal() && inputs.len() > 1 {
        let b = ProgressBar::new(inputs.len() as u64);
        b.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed_precise} eta {eta}").unwrap());
        b
    } else {
        ProgressBar::hidden()
    };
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

/// Prints the failures of a batch to stderr; returns the exit code (0 when none failed, 1 else).
pub fn report_failures<T>(what: &str, o: &BatchOutcome<T>) -> i32 {
    if o.failed.is_empty() {
        return 0;
    }
    eprintln!("{what}: {} of {} inputs failed:", o.failed.len(), o.failed.len() + o.ok.len());
    for (n, e) in &o.failed {
        eprintln!("  {n}: {e}");
    }
    1
}
