//! `shgrain convergence`: relative errors of the SH-form descriptors against the mesh (or an
//! analytic shape) as lmax grows — the thesis's Figs 3.7, 3.9 and 3.13 as a command.

use super::common::{Finished, Outcome};
use crate::descriptors::{describe_mesh, describe_sh, Descriptors, ShOptions};
use crate::error::{Error, Result};
use crate::fit::{fit_mesh, FitOptions};
use crate::mesh::triage::{outer_shell, TriageRules};
use crate::sh::analytic::Shape;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain convergence`.
#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// A mesh file, or an analytic shape: `sphere:R`, `ellipsoid:A,B,C`, `smoothcube:EPS`,
    /// `superquadric:A,RE,RF,E1,E2`.
    pub input: String,
    /// Degrees as `FIRST..LAST` (inclusive) or a comma list.
    #[arg(long, default_value = "5..40")]
    pub lmax: String,
    /// Step of a `FIRST..LAST` range.
    #[arg(long, default_value_t = 5)]
    pub step: usize,
    /// Grid oversampling of the SH integrals.
    #[arg(long, default_value_t = 3.0)]
    pub oversampling: f64,
    /// Write the table as CSV here (it is printed otherwise).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Plot to this PNG or SVG file (log-scale relative errors against lmax).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Descriptors compared, with their accessors.
pub const QUANTITIES: [&str; 14] =
    ["volume", "area", "I1", "I2", "I3", "a", "b", "c", "sphericity", "convexity", "inscribed_radius", "roundness", "mean_H", "mean_K"];

fn values(d: &Descriptors) -> [f64; 14] {
    [
        d.volume,
        d.area,
        d.moments[0],
        d.moments[1],
        d.moments[2],
        d.semi_axes[0],
        d.semi_axes[1],
        d.semi_axes[2],
        d.sphericity,
        d.convexity,
        d.inscribed_radius,
        d.roundness,
        d.mean_h,
        d.mean_k,
    ]
}

/// Parses an analytic spec (`ellipsoid:1,1,2`, ...).
///
/// # Errors
/// [`Error::Param`] for an unknown name or wrong number of parameters.
pub fn parse_shape(s: &str) -> Result<Shape> {
    let (name, args) = s.split_once(':').ok_or_else(|| Error::Param(format!("{s:?} is neither a mesh file nor NAME:PARAMS")))?;
    let p: Vec<f64> = args
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|_| Error::Param(format!("bad number {x:?} in {s:?}"))))
        .collect::<Result<_>>()?;
    let need = |n: usize| if p.len() == n { Ok(()) } else { Err(Error::Param(format!("{name} takes {n} parameters, got {}", p.len()))) };
    let shape = match name {
        "sphere" => need(1).map(|_| Shape::Sphere { r: p[0] })?,
        "ellipsoid" => need(3).map(|_| Shape::Ellipsoid { a: p[0], b: p[1], c: p[2] })?,
        "smoothcube" => need(1).map(|_| Shape::SmoothCube { eps: p[0] })?,
        "superquadric" => need(5).map(|_| Shape::Superquadric { a: p[0], re: p[1], rf: p[2], e1: p[3], e2: p[4] })?,
        _ => return Err(Error::Param(format!("unknown shape {name:?} (sphere, ellipsoid, smoothcube, superquadric)"))),
    };
    shape.validate()?;
    Ok(shape)
}

fn parse_lmax(s: &str, step: usize) -> Result<Vec<usize>> {
    let bad = || Error::Param(format!("--lmax {s:?}: use FIRST..LAST or a comma list"));
    if let Some((a, b)) = s.split_once("..") {
        let (a, b): (usize, usize) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        if a > b || step == 0 {
            return Err(bad());
        }
        Ok((a..=b).step_by(step).collect())
    } else {
        s.split(',').map(|x| x.trim().parse().map_err(|_| bad())).collect()
    }
}

/// The table: per lmax, the relative error of each quantity; and the reference's name.
fn table(a: &ConvergenceArgs) -> Result<(Vec<usize>, Vec<[f64; 14]>, String)> {
    let ls = parse_lmax(&a.lmax, a.step)?;
    let opt = ShOptions { oversampling: a.oversampling };
    let path = PathBuf::from(&a.input);
    #[allow(clippy::type_complexity)] // one local binding: the reference and how to compute each degree
    let (reference, what, sh_at): (Descriptors, String, Box<dyn Fn(usize) -> Result<Descriptors> + Sync>) = if path.exists()
        || crate::io::mesh::MeshFormat::is_mesh_path(&path)
    {
        // a mesh file name that does not exist is a failed input (read_mesh names it), not a spec
        let m = crate::io::mesh::read_mesh(&path)?;
        let (shell, _) = outer_shell(&m, &TriageRules::default())?;
        let r = describe_mesh(&shell)?;
        (r, "mesh".into(), Box::new(move |l| describe_sh(&fit_mesh(&shell, &FitOptions { lmax: l, ..Default::default() })?.coeffs, &opt)))
    } else {
        let shape = parse_shape(&a.input)?;
        // reference: the series at a degree well above the study's, on a finer grid; exact
        // values replace it where closed forms exist (volume always; ellipsoid inertia)
        let lref = (2 * ls.iter().copied().max().unwrap_or(20)).clamp(40, 100);
        let mut r = describe_sh(&shape.coefficients(lref, 4.0)?, &ShOptions { oversampling: a.oversampling.max(6.0) })?;
        r.volume = shape.volume();
        if let Shape::Ellipsoid { a: x, b: y, c: z } = shape {
            let v = r.volume;
            let mut m = [v * (y * y + z * z) / 5.0, v * (x * x + z * z) / 5.0, v * (x * x + y * y) / 5.0];
            m.sort_by(|p, q| q.total_cmp(p));
            r.moments = m;
            let mut s = [x, y, z];
            s.sort_by(f64::total_cmp);
            r.semi_axes = s;
        }
        (
            r,
            format!("analytic (volume exact; the rest from lmax {lref})"),
            Box::new(move |l| describe_sh(&shape.coefficients(l, 4.0)?, &opt)),
        )
    };
    let rv = values(&reference);
    let mut rows = Vec::new();
    for &l in &ls {
        let d = sh_at(l)?;
        let v = values(&d);
        let mut e = [0.0; 14];
        for k in 0..14 {
            e[k] = if rv[k] != 0.0 { ((v[k] - rv[k]) / rv[k]).abs() } else { (v[k] - rv[k]).abs() };
        }
        rows.push(e);
    }
    Ok((ls, rows, what))
}

fn plot(path: &std::path::Path, title: &str, ls: &[usize], rows: &[[f64; 14]]) -> Result<()> {
    use plotters::prelude::*;
    super::common::register_plot_font()?;
    let (lo, hi) =
        rows.iter().flatten().filter(|v| **v > 0.0 && v.is_finite()).fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() { (lo / 2.0, hi * 2.0) } else { (1e-16, 1.0) };
    let x0 = *ls.first().unwrap_or(&0) as f64;
    let x1 = *ls.last().unwrap_or(&1) as f64;
    let svg = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let bytes = if svg {
        let mut s = String::new();
        draw_chart(SVGBackend::with_string(&mut s, (900, 600)).into_drawing_area(), title, ls, rows, (x0, x1, lo, hi))
            .map_err(|e| Error::Io(format!("{}: plot failed: {e}", path.display())))?;
        s.into_bytes()
    } else {
        let mut buf = vec![0u8; 900 * 600 * 3];
        draw_chart(BitMapBackend::with_buffer(&mut buf, (900, 600)).into_drawing_area(), title, ls, rows, (x0, x1, lo, hi))
            .map_err(|e| Error::Io(format!("{}: plot failed: {e}", path.display())))?;
        image_png(&buf, 900, 600).map_err(|e| Error::Io(format!("{}: PNG encoding failed: {e}", path.display())))?
    };
    crate::io::atomic::write_text(path, &bytes)?;
    Ok(())
}

fn draw_chart<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    ls: &[usize],
    rows: &[[f64; 14]],
    (x0, x1, lo, hi): (f64, f64, f64, f64),
) -> std::result::Result<(), String> {
    use plotters::prelude::*;
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut ch = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1.max(x0 + 1.0), (lo..hi).log_scale())
        .map_err(|e| e.to_string())?;
    ch.configure_mesh()
        .x_desc("lmax")
        .y_desc("relative error")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, name) in QUANTITIES.iter().enumerate() {
        let col = Palette99::pick(k).to_rgba();
        let pts: Vec<(f64, f64)> =
            ls.iter().zip(rows).filter(|(_, r)| r[k] > 0.0 && r[k].is_finite()).map(|(&l, r)| (l as f64, r[k])).collect();
        ch.draw_series(LineSeries::new(pts, col.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], col));
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// PNG bytes of an RGB buffer (plotters' bitmap encoder writes files itself; this keeps the
/// write atomic).
pub(crate) fn image_png(rgb: &[u8], w: u32, h: u32) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(|e| e.to_string())?;
        wr.write_image_data(rgb).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Runs `shgrain convergence`; exit code 0, 1 on failure.
pub fn run(a: ConvergenceArgs) -> Outcome {
    let (ls, rows, what) = table(&a)?;
    let mut text = format!("# relative errors of the SH form against the {what}\nlmax,{}\n", QUANTITIES.join(","));
    for (l, r) in ls.iter().zip(&rows) {
        text.push_str(&format!("{l},{}\n", r.iter().map(|v| format!("{v:.3e}")).collect::<Vec<_>>().join(",")));
    }
    match &a.output {
        Some(p) => crate::io::atomic::write_text(p, text.as_bytes())?,
        None => print!("{text}"),
    }
    if let Some(p) = &a.plot {
        plot(p, &format!("{}: SH vs {}", a.input, what.split(' ').next().unwrap_or("")), &ls, &rows)?;
    }
    Ok(Finished::AllOk)
}
