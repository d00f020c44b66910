//! Benchmark (issue 4): sample 100,000 virtual grains from an M-KDE model with m = 64 and
//! write their coefficients (lmax 20, 441 per grain) as CSV. Target: under 10 s.
//!
//! The model is fitted (not timed) to 300 manufactured boxes at lmax 20 with 64 components
//! forced. Run: `cargo bench --bench gen_sample` (`SHGRAIN_BENCH_N` changes the count); the
//! output file goes to a temporary folder.

use shgrain::generate::model::{Calibration, Components, FitOptions, Model, ModelKind, SizeMode};
use shgrain::io::coeffs::{write_coeff_table, CoeffTable};
use shgrain::stats::manufacture::{manufacture, Family};
use std::time::Instant;

fn main() {
    let n = std::env::var("SHGRAIN_BENCH_N").ok().and_then(|s| s.parse().ok()).unwrap_or(100_000usize);
    let p = manufacture(&[Family::Box], 300, 1, 20, 2.0).expect("manufacture");
    let conv = shgrain::sh::Conventions::new(20, shgrain::sh::FrameKind::Principal);
    let t0 = Instant::now();
    let opts = FitOptions { kind: ModelKind::Mkde, components: Components::Count(64), size: SizeMode::Independent, folds: 4, seed: 1 };
    let model = Model::fit(&p.coeffs, &conv, &opts, None).expect("fit");
    let fit_s = t0.elapsed().as_secs_f64();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("virtual.csv");
    let t1 = Instant::now();
    let rows = model.sample(n, 7).expect("sample");
    let sample_s = t1.elapsed().as_secs_f64();
    let width = n.to_string().len();
    let t = CoeffTable { names: (0..n).map(|i| format!("virtual_{i:0width$}")).collect(), conventions: conv, values: rows, sidecar_found: true };
    write_coeff_table(&path, &t).expect("write");
    let total = t1.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let k = match &model.clusters[0].calibration {
        Calibration::Mkde(r) => r.k,
        _ => 0,
    };
    println!(
        "gen_sample: M-KDE m = {} (k = {k}), fit {fit_s:.2} s (not in the figure); {n} grains: sample {sample_s:.2} s, sample + write {total:.2} s ({:.0} MB), threads {}",
        model.components(),
        bytes as f64 / 1e6,
        rayon::current_num_threads()
    );
}
