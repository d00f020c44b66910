//! Mesh input benchmarks on a real scan: binary STL decoding, exact welding, the whole
//! `read_mesh`, triage and outer-shell extraction.
//!
//! Input: `../shared/data/stones/stone-5.stl` (77 976 triangles, binary STL); the bench
//! prints `SKIPPED` and does nothing when the shared data is absent.
//! Run: `cargo bench --bench mesh_io`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use shgrain::io::mesh::read_mesh;
use shgrain::io::stl::read_stl_soup;
use shgrain::mesh::triage::{outer_shell, triage, TriageRules};
use shgrain::mesh::weld::weld_exact;
use std::path::PathBuf;

fn stone() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/stones/stone-5.stl");
    if p.exists() {
        Some(p)
    } else {
        eprintln!("SKIPPED: {} is absent (the shared test data lives beside the repository)", p.display());
        None
    }
}

fn bench(c: &mut Criterion) {
    let Some(path) = stone() else { return };
    let bytes = std::fs::read(&path).expect("stone readable");
    let soup = read_stl_soup(&bytes).expect("stone decodes");
    let mesh = weld_exact(&soup);
    let rules = TriageRules::default();
    let mut g = c.benchmark_group(format!("stone-5 ({} triangles)", soup.len()));
    g.sample_size(30);
    g.bench_function("decode binary STL (bytes in memory)", |b| b.iter(|| read_stl_soup(black_box(&bytes)).unwrap()));
    g.bench_function("weld exact", |b| b.iter(|| weld_exact(black_box(&soup))));
    g.bench_function("decode + weld", |b| b.iter(|| weld_exact(&read_stl_soup(black_box(&bytes)).unwrap())));
    g.bench_function("read_mesh (file, decode, weld, validate)", |b| b.iter(|| read_mesh(black_box(&path)).unwrap()));
    g.bench_function("triage", |b| b.iter(|| triage(black_box(&mesh), &rules)));
    g.bench_function("outer_shell", |b| b.iter(|| outer_shell(black_box(&mesh), &rules).unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
