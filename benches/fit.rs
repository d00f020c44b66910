//! Stages of `shgrain fit` on one 81,920-triangle grain (a bumpy superquadric, posed away from
//! the origin), from binary STL bytes in memory: decode, weld, triage, frame, ray casting,
//! transform, and the whole per-grain pipeline. Run: `cargo bench --bench fit`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use shgrain::fit::{FitOptions, Fitter};
use shgrain::frame::principal_frame;
use shgrain::io::mesh::{decode_mesh, MeshFormat, ReadOptions};
use shgrain::io::stl::{read_stl_soup, write_stl_binary};
use shgrain::mesh::triage::{outer_shell, TriageRules};
use shgrain::mesh::weld::weld_exact;
use shgrain::raycast::{cast, cast_grid};
use shgrain::sh::analytic::Shape;
use shgrain::sh::grid::GaussLegendreGrid;

fn grain_stl() -> Vec<u8> {
    let mut m = Shape::Superquadric { a: 1.0, re: 0.7, rf: 0.8, e1: 0.7, e2: 0.9 }.mesh(64).unwrap();
    for p in &mut m.positions {
        let bump = 1.0 + 0.05 * (3.0 * p[0]).sin() * (2.0 * p[1]).cos() + 0.03 * (4.0 * p[2]).sin();
        *p = p.map(|v| v * bump);
    }
    m.transform(&[[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]], [4.0, -1.0, 2.5]);
    let mut bytes = Vec::new();
    write_stl_binary(&mut bytes, &m).unwrap();
    bytes
}

fn stages(c: &mut Criterion) {
    let bytes = grain_stl();
    let fitter = Fitter::new(FitOptions::default()).unwrap();
    let soup = read_stl_soup(&bytes).unwrap();
    let mesh = weld_exact(&soup);
    let (shell, _) = outer_shell(&mesh, &TriageRules::default()).unwrap();
    let frame = principal_frame(&shell).unwrap();
    let local = frame.apply(&shell);
    let samples = cast(&local, fitter.directions()).unwrap();
    let mut g = c.benchmark_group("fit_81920_triangles");
    g.sample_size(20);
    g.bench_function("decode_stl", |b| b.iter(|| read_stl_soup(black_box(&bytes)).unwrap()));
    g.bench_function("weld", |b| b.iter(|| weld_exact(black_box(&soup))));
    g.bench_function("read_and_decode (decode + weld)", |b| {
        b.iter(|| decode_mesh(black_box(&bytes), MeshFormat::Stl, None, &ReadOptions::default()).unwrap())
    });
    g.bench_function("triage_outer_shell", |b| b.iter(|| outer_shell(black_box(&mesh), &TriageRules::default()).unwrap()));
    g.bench_function("principal_frame", |b| b.iter(|| principal_frame(black_box(&shell)).unwrap()));
    let grid = GaussLegendreGrid::for_lmax(20, 2.0).unwrap();
    g.bench_function("raycast_3486_rays_grid_raster", |b| b.iter(|| cast_grid(black_box(&local), &grid).unwrap()));
    g.bench_function("raycast_3486_rays_direction_bins", |b| b.iter(|| cast(black_box(&local), fitter.directions()).unwrap()));
    g.bench_function("transform_lmax20", |b| b.iter(|| fitter.transform(black_box(&samples.r)).unwrap()));
    g.bench_function("whole_grain (decode..coefficients)", |b| {
        b.iter(|| {
            let m = decode_mesh(black_box(&bytes), MeshFormat::Stl, None, &ReadOptions::default()).unwrap().mesh;
            let (s, _) = outer_shell(&m, &TriageRules::default()).unwrap();
            fitter.fit(&s).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
