//! Benchmark (issue 4): sample 100,000 virtual grains from an M-KDE model with m = 64 and
//! write their coefficients (lmax 20, 441 per grain) as CSV. Target: under 10 s.
//!
//! The model is fitted (not timed) to 300 manufactured boxes at lmax 20 with 64 components
//! forced. Run: `cargo bench --bench gen_sample` (`SHGRAIN_BENCH_N` changes the count); the
//! output file goes to a temporary folder. The table is then read back (timed, not in the
//! figure) and checked bit for bit against what was written.

use shgrain::generate::model::{Calibration, Components, FitOptions, Model, ModelKind, SizeMode};
use shgrain::io::coeffs::{read_coeff_table, write_coeff_table, CoeffTable};
use shgrain::stats::manufacture::{manufacture, Family};
use std::time::Instant;

/// CPU seconds (user + system, all threads) this process has used so far, from
/// `/proc/self/stat` (Linux, 100 ticks a second; 0 elsewhere). With other work on the machine, wall times vary
/// and CPU times are the steadier figure.
fn cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // fields after the parenthesised command name: state is field 3, utime 14, stime 15
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest.split_whitespace().skip(11).take(2).filter_map(|x| x.parse().ok()).collect();
    f.iter().sum::<f64>() / 100.0
}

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
    let c1 = cpu_s();
    let rows = model.sample(n, 7).expect("sample");
    let sample_s = t1.elapsed().as_secs_f64();
    let cs = cpu_s();
    let width = n.to_string().len();
    let t = CoeffTable {
        names: (0..n).map(|i| format!("virtual_{i:0width$}")).collect(),
        conventions: conv,
        values: rows,
        sidecar_found: true,
    };
    write_coeff_table(&path, &t).expect("write");
    let total = t1.elapsed().as_secs_f64();
    let c2 = cpu_s();
    let t2 = Instant::now();
    let back = read_coeff_table(&path).expect("read");
    let read_s = t2.elapsed().as_secs_f64();
    let c3 = cpu_s();
    assert!(back.values == t.values, "the table read back differs from the one written");
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let k = match &model.clusters[0].calibration {
        Calibration::Mkde(r) => r.k,
        _ => 0,
    };
    println!(
        "gen_sample: M-KDE m = {} (k = {k}), fit {fit_s:.2} s (not in the figure); {n} grains: sample {sample_s:.2} s ({:.2} s CPU), sample + write {total:.2} s ({:.2} s CPU, {:.0} MB); read back {read_s:.2} s ({:.2} s CPU, not in the figure), threads {}",
        model.components(),
        cs - c1,
        c2 - c1,
        bytes as f64 / 1e6,
        c3 - c2,
        rayon::current_num_threads()
    );
}
