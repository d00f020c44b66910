//! LIGGGHTS 3.8 input: one `x y z r` sphere file per template and `in.liggghts`.
//!
//! Each template of the mix is a `fix particletemplate/multisphere` whose spheres have their
//! own atom type (template `j` of the mix: type `j + 1`, so the grains of each template can be
//! counted), with `mass`/`inertia_tensor` (`xx xy xz yy yz zz`, diagonal here) and
//! `use_density` when [`Setup::explicit_mass`](super::Setup::explicit_mass) is set; otherwise
//! LIGGGHTS computes them by Monte Carlo with `ntry 1000000` (printed to its log file only).
//! Every grain goes in at its lattice site of [`Setup::grains`] by its own `fix insert/pack`
//! (one particle in a small block around the site, random orientation, overlap checked) from
//! a `particledistribution/discrete/numberbased` with the intended number fractions, so all N
//! are inserted at the first step (one `insert/pack` into the whole box could not place them
//! all in the default container). Contacts: Hertz–Mindlin (`model hertz tangential history`) with Young's modulus,
//! Poisson's ratio, restitution and friction from [`super::Contact`], and the `cdt` rolling
//! model when the rolling resistance is positive. The run settles by [`super::settle`].
//! LIGGGHTS needs prime seeds > 10000: [`prime_seed`] (hash-spread, one per random stream).

use super::settle::{self, Family};
use super::{werr, Setup, Template, GRAVITY};
use crate::error::Result;
use std::io::Write;

/// The sphere file of a template: one `x y z r` line per sphere.
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_template(w: &mut dyn Write, t: &Template) -> Result<()> {
    let e = werr("LIGGGHTS template");
    for s in &t.spheres {
        writeln!(w, "{:.12e} {:.12e} {:.12e} {:.12e}", s.c[0], s.c[1], s.c[2], s.r).map_err(&e)?;
    }
    Ok(())
}

/// A prime seed > 10000 for LIGGGHTS' random streams: the smallest prime at or above
/// [`super::spread_seed`]`(seed, k)` (at least 10007). Nearby seeds of its Park–Miller
/// generator give nearly equal first draws (seeds `k`·1009 apart, as before 2026-12-18, drew
/// the templates of successive insertions in step), so every stream starts from a
/// hash-spread seed; two `k` meet the same prime with probability ~1e-8.
pub fn prime_seed(seed: u64, k: u64) -> u64 {
    let mut n = super::spread_seed(seed, k).max(10007);
    while !is_prime(n) {
        n += 1;
    }
    n
}

/// Deterministic Miller–Rabin, exact below 3.4e14 (bases 2, 3, 5, 7, 11, 13, 17).
fn is_prime(n: u64) -> bool {
    if n < 2 {
        return false;
    }
    for p in [2u64, 3, 5, 7, 11, 13, 17] {
        if n.is_multiple_of(p) {
            return n == p;
        }
    }
    let (mut d, mut r) = (n - 1, 0);
    while d.is_multiple_of(2) {
        d /= 2;
        r += 1;
    }
    let mul = |a: u64, b: u64| ((a as u128 * b as u128) % n as u128) as u64;
    let pow = |mut b: u64, mut e: u64| {
        let mut acc = 1u64;
        while e > 0 {
            if e & 1 == 1 {
                acc = mul(acc, b);
            }
            b = mul(b, b);
            e >>= 1;
        }
        acc
    };
    'bases: for a in [2u64, 3, 5, 7, 11, 13, 17] {
        let mut x = pow(a, d);
        if x == 1 || x == n - 1 {
            continue;
        }
        for _ in 1..r {
            x = mul(x, x);
            if x == n - 1 {
                continue 'bases;
            }
        }
        return false;
    }
    true
}

/// File name of template `i`'s sphere file (relative to the script).
pub fn template_file(i: usize, t: &Template) -> String {
    format!("templates/{i:04}_{}.txt", sanitize(&t.name))
}

pub(crate) fn sanitize(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

/// `value` repeated `n` times, space-separated.
fn rep(value: f64, n: usize) -> String {
    vec![format!("{value:e}"); n].join(" ")
}

/// `in.liggghts`: box with six walls, Hertz contacts, gravity −z, the templates, insertion
/// of the assembly, the settling run, a final dump `final.dump` (id type x y z radius).
///
/// # Errors
/// [`crate::Error::Io`] when the writer fails.
pub fn write_script(w: &mut dyn Write, s: &Setup) -> Result<()> {
    let e = werr("in.liggghts");
    let used = s.used();
    let n: usize = s.grains.len();
    let model = if s.contact.rolling_friction > 0.0 {
        "model hertz tangential history rolling_friction cdt"
    } else {
        "model hertz tangential history"
    };
    let mut o = box_materials_and_walls(s, used.len(), model);
    o += &templates_and_distribution(s, &used);
    o += &insertions(s, used.len());
    o += "fix integr all multisphere\n";
    let fam = Family {
        ke_computes: "compute shg_ket all ke/multisphere\ncompute shg_ker all erotate/multisphere\n",
        ke_names: &["shg_ket", "shg_ker"],
        stop: "shgrain_stop_on_error",
    };
    o += &settle::prelude(&fam, s, &used);
    let dumps = "dump dfin all custom 1 final.dump id type x y z radius\nrun 0 post no\nundump dfin\n";
    o += &settle::run_and_report(&fam, s, n, s.dt, s.check_every, dumps);
    w.write_all(o.as_bytes()).map_err(&e)
}

/// The header, the box with `k` atom types, the per-type material properties, the contact
/// `model`, the time step, gravity and the six walls.
fn box_materials_and_walls(s: &Setup, k: usize, model: &str) -> String {
    let [bx, by, bz] = s.box_size;
    let n: usize = s.grains.len();
    let c = &s.contact;
    let mut o = String::new();
    o += &format!("# shgrain export-dem: {n} grains from {k} clump templates, settling under gravity (SI units)\n");
    o += "# run: liggghts -in in.liggghts\n";
    o += "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\nunits si\n";
    o += &format!("region domain block 0 {bx:e} 0 {by:e} 0 {bz:e} units box\ncreate_box {k} domain\n");
    o += &format!("neighbor {:e} bin\nneigh_modify delay 0\n", 0.5 * s.r_min());
    o += &format!("fix m1 all property/global youngsModulus peratomtype {}\n", rep(c.young, k));
    o += &format!("fix m2 all property/global poissonsRatio peratomtype {}\n", rep(c.poisson, k));
    o += &format!("fix m3 all property/global coefficientRestitution peratomtypepair {k} {}\n", rep(c.restitution, k * k));
    o += &format!("fix m4 all property/global coefficientFriction peratomtypepair {k} {}\n", rep(c.friction, k * k));
    if c.rolling_friction > 0.0 {
        o += &format!("fix m5 all property/global coefficientRollingFriction peratomtypepair {k} {}\n", rep(c.rolling_friction, k * k));
    }
    o += &format!("pair_style gran {model}\npair_coeff * *\n");
    o += &format!("timestep {:e}\n", s.dt);
    o += &format!("fix gravi all gravity {GRAVITY} vector 0.0 0.0 -1.0\n");
    for (id, plane, v) in [
        ("wz0", "zplane", 0.0),
        ("wz1", "zplane", bz),
        ("wx0", "xplane", 0.0),
        ("wx1", "xplane", bx),
        ("wy0", "yplane", 0.0),
        ("wy1", "yplane", by),
    ] {
        o += &format!("fix {id} all wall/gran {model} primitive type 1 {plane} {v:e}\n");
    }
    o
}

/// One `particletemplate/multisphere` per template in use (atom type = its place in `used`,
/// with our mass and inertia when [`Setup::explicit_mass`]) and the number-based
/// distribution `pdd` over them.
fn templates_and_distribution(s: &Setup, used: &[usize]) -> String {
    let k = used.len();
    let mut o = String::new();
    for (j, &t_k) in used.iter().enumerate() {
        let t = &s.templates[t_k];
        o += &format!("# template {t_k}: {} ({} spheres, number fraction {:.6})\n", t.name, t.spheres.len(), s.fractions[t_k]);
        o += &format!(
            "fix pts{t_k} all particletemplate/multisphere {} atom_type {} density constant {} nspheres {} ntry 1000000 spheres file {} scale 1.0 type {}",
            prime_seed(s.seed, 2 * j as u64 + 3),
            j + 1,
            s.density,
            t.spheres.len(),
            template_file(t_k, t),
            j + 1
        );
        if s.explicit_mass {
            let m = s.density * t.volume;
            let i = t.moments.map(|v| v * s.density);
            o += &format!(" mass {m:.12e} inertia_tensor {:.12e} 0 0 {:.12e} 0 {:.12e} use_density", i[0], i[1], i[2]);
        }
        o += "\n";
    }
    o += &format!("fix pdd all particledistribution/discrete/numberbased {} {k}", prime_seed(s.seed, 1));
    for &t_k in used {
        o += &format!(" pts{t_k} {:.12}", s.fractions[t_k]);
    }
    o += "\n";
    o
}

/// One insertion per lattice site of the draw (`k` templates in use): every grain goes in at
/// the first step, its template drawn by LIGGGHTS from the intended fractions, its
/// orientation random (the regions are small: LIGGGHTS' default volume_limit 1e-8 m³ refuses
/// them for mm grains).
fn insertions(s: &Setup, k: usize) -> String {
    let a = 0.02 * s.bound_max();
    let mut o = String::new();
    for (i, g) in s.grains.iter().enumerate() {
        let p = g.position;
        o += &format!(
            "region shg_s{i} block {:e} {:e} {:e} {:e} {:e} {:e} units box volume_limit 1e-30\n",
            p[0] - a,
            p[0] + a,
            p[1] - a,
            p[1] + a,
            p[2] - a,
            p[2] + a
        );
        o += &format!(
            "fix shg_i{i} all insert/pack seed {} distributiontemplate pdd insert_every once overlapcheck yes orientation random all_in no region shg_s{i} particles_in_region 1 ntry_mc 1000\n",
            prime_seed(s.seed, 2 * k as u64 + 5 + i as u64)
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prime_seeds_are_prime_spread_and_reproducible() {
        // trial division as the reference
        let slow = |n: u64| n >= 2 && (2..).take_while(|d| d * d <= n).all(|d| !n.is_multiple_of(d));
        for n in (0..20_000u64).chain([2_147_483_647, 2_147_483_646, 999_999_937, 561, 1_105, 41_041, 3_215_031_751]) {
            assert_eq!(is_prime(n), slow(n), "{n}");
        }
        let seeds: Vec<u64> = (0..200).map(|k| prime_seed(5, k)).collect();
        assert!(seeds.iter().all(|&p| p > 10_000 && p < 1 << 31 && slow(p)));
        assert_eq!(seeds, (0..200).map(|k| prime_seed(5, k)).collect::<Vec<_>>());
        let mut u = seeds.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), 200, "distinct");
        // successive streams are not in step: the mean gap between successive seeds is of the
        // order of the range, not of a fixed stride
        let gaps: f64 = seeds.windows(2).map(|w| (w[1] as f64 - w[0] as f64).abs()).sum::<f64>() / 199.0;
        assert!(gaps > 1e8, "mean gap {gaps}");
    }
}
