//! Core: `.anm` data from NIST (fdot57) and the analytic references of issue 2.

use crate::common::shared_data;
use shgrain::io::anm::{format_anm, read_anm};
use shgrain::sh::transform::{PointEval, Transform};
use shgrain::sh::Coeffs;

/// `(1/3)∫ r³ dΩ` of the series (exact: r³ is band-limited to 3·lmax).
fn series_volume(c: &Coeffs) -> f64 {
    let t = Transform::for_lmax(3 * c.lmax() + 1, 1.0).unwrap();
    let r = t.synthesize(&c.values).unwrap();
    t.grid().integrate(&r.iter().map(|v| v * v * v).collect::<Vec<_>>()) / 3.0
}

/// Rows of a whitespace- or comma-separated geom table: name → fields.
fn geom(path: &std::path::Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(if text.starts_with("Name") { 1 } else { 0 })
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
            (f[0].to_string(), f[1..].iter().map(|s| s.parse().unwrap()).collect())
        })
        .collect()
}

#[test]
fn fdot57_volumes_match_nist_and_anm_round_trips() {
    let Some(dir) = shared_data("fdot57") else { return };
    let rows = geom(&dir.join("FDOT-57-geom.dat"));
    assert_eq!(rows.len(), 95);
    let mut bad = Vec::new();
    for (name, f) in &rows {
        let path = dir.join(name);
        let c = read_anm(&path).unwrap();
        // lossless: our text is the file's text, token by token
        let orig = std::fs::read_to_string(&path).unwrap();
        let ours = format_anm(&c);
        let tok = |s: &str| s.split_whitespace().map(str::to_string).collect::<Vec<_>>();
        assert_eq!(tok(&orig), tok(&ours), "{name}: .anm -> real -> .anm changed the file");
        // volume with the series truncated at Nnn (the 12th field after the name)
        let nnn = f[11] as usize;
        let v = series_volume(&c.truncated(nnn));
        let rel = (v / f[6] - 1.0).abs();
        if rel > 1e-4 {
            bad.push(format!("{name} ({rel:.2e})"));
        }
    }
    eprintln!("fdot57: {} of 95 volumes outside 1e-4: {bad:?}", bad.len());
    assert!(bad.len() <= 5, "more than 5 grains disagree with NIST: {bad:?}");
}

#[test]
fn fdot57_bounding_boxes_fix_the_complex_convention() {
    // The bounding box is not invariant under x -> -x or y -> -y: comparing the box of our
    // surface with NIST's tells the Condon-Shortley phase (x,y -> -x,-y) and the sign of the
    // imaginary parts (y -> -y) apart.
    let Some(dir) = shared_data("fdot57") else { return };
    let rows = geom(&dir.join("FDOT-57-geom.dat"));
    let (mut worst, mut total): (f64, [f64; 4]) = (0.0, [0.0; 4]);
    for (name, f) in rows.iter().take(20) {
        let c = read_anm(&dir.join(name)).unwrap();
        let mut pe = PointEval::new(c.lmax());
        let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
        let (nt, np) = (360, 180);
        for j in 0..=np {
            let phi = std::f64::consts::PI * j as f64 / np as f64;
            for k in 0..nt {
                let th = 2.0 * std::f64::consts::PI * k as f64 / nt as f64;
                let r = pe.eval(&c.values, th, phi);
                let p = [r * th.cos() * phi.sin(), r * th.sin() * phi.sin(), r * phi.cos()];
                for d in 0..3 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
        }
        let size = f[1] - f[0];
        // error of the box under the sign flips (sx, sy) of x and y
        let err = |sx: f64, sy: f64| {
            let s = [sx, sy, 1.0];
            // sum over the x and y bounds (z is unchanged by these flips)
            let mut e: f64 = 0.0;
            for d in 0..2 {
                let (a, b) = if s[d] > 0.0 { (lo[d], hi[d]) } else { (-hi[d], -lo[d]) };
                e += (a - f[2 * d]).abs() + (b - f[2 * d + 1]).abs();
            }
            e / size
        };
        for (k, (sx, sy)) in [(1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0)].into_iter().enumerate() {
            total[k] += err(sx, sy);
        }
        worst = worst.max(err(1.0, 1.0));
    }
    eprintln!("summed x/y box errors (ours, CS flip, conj, x flip): {total:.3?}; worst grain {worst:.2e}");
    // NIST's boxes are not exactly those of the series (a few grains differ by ~10%), so the
    // test is on the sum: ours must fit at least 3x better than any alternative
    for k in 1..4 {
        assert!(3.0 * total[0] < total[k], "alternative {k} fits NIST's boxes nearly as well: {total:?}");
    }
}
