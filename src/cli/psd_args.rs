//! The gradation options shared by `shgrain sample` and `shgrain export-dem`
//! (`--psd FILE | --psd-lognormal D50,SIGMA`, `--psd-basis mass|number`).

use crate::psd::{Basis, Gradation};
use crate::{Error, Result};
use clap::Args;
use std::path::PathBuf;

/// A particle-size distribution asked for on the command line (sizes in the data's length unit).
#[derive(Args, Debug, Clone, Default)]
pub struct PsdArgs {
    /// Particle-size distribution to draw the sizes from: a CSV of `size,passing` (sieve
    /// size → fraction or percent passing, sizes in the data's length unit; docs/gen.md).
    /// Size = equivalent-sphere diameter.
    #[arg(long, conflicts_with = "psd_lognormal")]
    pub psd: Option<PathBuf>,
    /// A log-normal gradation instead: `D50,SIGMA` (median size and the standard deviation of
    /// ln d).
    #[arg(long, value_name = "D50,SIGMA")]
    pub psd_lognormal: Option<String>,
    /// What the gradation's fractions count: `mass` (sieve analyses) or `number`.
    #[arg(long, value_enum, default_value_t = BasisArg::Mass)]
    pub psd_basis: BasisArg,
}

/// `--psd-basis`: what a gradation's fractions count ([`Basis`]).
#[derive(Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BasisArg {
    /// Fraction of the total mass (sieve analyses).
    #[default]
    Mass,
    /// Fraction of the number of grains.
    Number,
}

/// Shown as the word given (`"mass"`), as the option's former `String` was: the argument view
/// that run fingerprints digest keeps its bytes.
impl std::fmt::Debug for BasisArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            BasisArg::Mass => "mass",
            BasisArg::Number => "number",
        };
        write!(f, "{name:?}")
    }
}

impl PsdArgs {
    /// The gradation asked for, if any.
    ///
    /// # Errors
    /// [`Error::Param`] for a bad basis or `D50,SIGMA`; as [`crate::io::psd::read_psd`] and
    /// [`Gradation::lognormal`].
    pub fn gradation(&self) -> Result<Option<Gradation>> {
        let basis = match self.psd_basis {
            BasisArg::Mass => Basis::Mass,
            BasisArg::Number => Basis::Number,
        };
        if let Some(p) = &self.psd {
            return crate::io::psd::read_psd(p, basis).map(Some);
        }
        if let Some(spec) = &self.psd_lognormal {
            let v: Vec<f64> = spec
                .split(',')
                .map(|t| t.trim().parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| Error::Param(format!("--psd-lognormal {spec:?}: expected two numbers D50,SIGMA (e.g. 2.5,0.4)")))?;
            if v.len() != 2 {
                return Err(Error::Param(format!("--psd-lognormal {spec:?}: expected two numbers D50,SIGMA")));
            }
            return Gradation::lognormal(v[0], v[1], basis).map(Some);
        }
        Ok(None)
    }
}
