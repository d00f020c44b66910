//! `shgrain spectrum`: the energy per degree E(l) (thesis eq. 2.18) of each grain, as a table
//! and optionally an SVG plot of log10 E(l).

use super::common::{Finished, Outcome};
use crate::io::coeffs::read_coeff_inputs;
use crate::sh::filter::energy_spectrum;
use clap::Args;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `shgrain spectrum`.
#[derive(Args, Debug)]
pub struct SpectrumArgs {
    /// A coefficient CSV or any number of `.anm` files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Write the table (`name,E0,…,E{lmax}`) here instead of printing it.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also plot log10 E(l + 1) against l + 1 (the thesis's Fig. 2.14b) as SVG here.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Runs `shgrain spectrum`.
pub fn run(a: SpectrumArgs) -> Outcome {
    let t = read_coeff_inputs(&a.inputs)?;
    let lmax = t.conventions.lmax;
    let spectra: Vec<Vec<f64>> = t.values.iter().map(|v| energy_spectrum(v)).collect();
    let mut s = String::from("name");
    for l in 0..=lmax {
        let _ = write!(s, ",E{l}");
    }
    s.push('\n');
    for (n, e) in t.names.iter().zip(&spectra) {
        s.push_str(&crate::io::csv_text::field(n));
        for v in e {
            let _ = write!(s, ",{v:e}");
        }
        s.push('\n');
    }
    match &a.output {
        Some(p) => crate::io::atomic::write_text(p, s.as_bytes())?,
        None => print!("{s}"),
    }
    if let Some(p) = &a.plot {
        let svg = spectrum_svg(&spectra);
        crate::io::atomic::write_text(p, svg.as_bytes())?;
    }
    Ok(Finished::AllOk)
}

/// A log-log SVG plot of E(l+1) against l+1, one polyline per grain.
fn spectrum_svg(spectra: &[Vec<f64>]) -> String {
    let (w, h, m) = (640.0, 420.0, 50.0);
    let lmax = spectra.first().map_or(1, |e| e.len().max(2) - 1);
    let vals: Vec<f64> = spectra.iter().flatten().copied().filter(|v| *v > 0.0).collect();
    let (lo, hi) = vals.iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v.log10()), b.max(v.log10())));
    let (lo, hi) = if lo < hi { (lo.floor(), hi.ceil()) } else { (-1.0, 1.0) };
    let xl = ((lmax + 1) as f64).log10();
    let x = |l: usize| m + (w - 2.0 * m) * ((l + 1) as f64).log10() / xl;
    let y = |v: f64| h - m - (h - 2.0 * m) * (v.max(1e-300).log10() - lo) / (hi - lo);
    let mut s = format!(r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#);
    let _ = write!(s, r#"<rect x="{m}" y="{m}" width="{}" height="{}" fill="none" stroke="black"/>"#, w - 2.0 * m, h - 2.0 * m);
    let _ = write!(s, r#"<text x="{}" y="{}" text-anchor="middle">l + 1 (log scale, 1 to {})</text>"#, w / 2.0, h - 15.0, lmax + 1);
    let _ = write!(
        s,
        r#"<text x="15" y="{}" transform="rotate(-90 15 {})" text-anchor="middle">log10 E(l): {lo} to {hi}</text>"#,
        h / 2.0,
        h / 2.0
    );
    for (i, e) in spectra.iter().enumerate() {
        let pts: Vec<String> = e.iter().enumerate().filter(|(_, v)| **v > 0.0).map(|(l, v)| format!("{:.1},{:.1}", x(l), y(*v))).collect();
        let hue = (i * 137) % 360;
        let _ = write!(s, r#"<polyline fill="none" stroke="hsl({hue},70%,40%)" stroke-width="1.2" points="{}"/>"#, pts.join(" "));
    }
    s.push_str("</svg>\n");
    s
}
