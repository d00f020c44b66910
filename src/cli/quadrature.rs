//! `shgrain quadrature`: the thesis's quadrature study (Figs 2.11–2.13) as a table.

use super::common::{Finished, Outcome};
use crate::sh::elements::{element_rule, ElementLayout};
use crate::sh::transform::basis_at;
use clap::Args;

/// Arguments of `shgrain quadrature`.
#[derive(Args, Debug)]
pub struct QuadratureArgs {
    /// Gauss points per element and direction (the thesis uses 3).
    #[arg(long, default_value_t = 3)]
    pub ng: usize,
    /// Element counts to try.
    #[arg(long, value_delimiter = ',', default_value = "50,100,200,400,800,1600,3200,6400")]
    pub elements: Vec<usize>,
    /// Write the table as CSV here instead of printing it.
    #[arg(short, long)]
    pub output: Option<std::path::PathBuf>,
}

/// Prints (or writes) `layout, l, m, n_elements, n_points, abs_error` of `‖Y_l^m‖² = 1` for
/// Y_15^0, Y_20^10 and Y_10^10 on the uniform, semi-uniform and igloo meshes.
pub fn run(a: QuadratureArgs) -> Outcome {
    let mut rows = vec!["layout,l,m,n_elements,n_points,abs_error".to_string()];
    for (l, m) in [(15usize, 0isize), (20, 10), (10, 10)] {
        let i = crate::sh::index(l, m);
        for (name, layout) in
            [("uniform", ElementLayout::Uniform), ("semi-uniform", ElementLayout::SemiUniform), ("igloo", ElementLayout::Igloo)]
        {
            for &ne in &a.elements {
                let r = element_rule(layout, ne, a.ng)?;
                let e = (r.integrate(|t, p| basis_at(l, t, p)[i].powi(2)) - 1.0).abs();
                rows.push(format!("{name},{l},{m},{},{},{e:.6e}", r.n_elements, r.weight.len()));
            }
        }
    }
    let text = rows.join("\n") + "\n";
    match a.output {
        Some(p) => crate::io::atomic::write_text(&p, text.as_bytes())?,
        None => print!("{text}"),
    }
    Ok(Finished::AllOk)
}
