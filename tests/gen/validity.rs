//! Issue 14: no sampled grain is invalid, across 100,000 draws from each model fitted to
//! FDOT-57. Validity is checked independently of the sampler's own check: on the grid of
//! `describe --repr sh` (Gauss–Legendre, oversampling 3, `2·nlat − 1` azimuths), every node
//! must have `r > 0`.

use crate::common::shared_data;
use nalgebra::DMatrix;
use shgrain::generate::model::{FitOptions, Model, ModelKind};
use shgrain::io::coeffs::read_coeff_inputs;
use shgrain::sh::transform::Transform;

#[test]
fn no_invalid_grain_in_100000_draws_of_any_model_fitted_to_fdot57() {
    let Some(dir) = shared_data("fdot57") else { return };
    let mut anm: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains("-anm-"))
        .collect();
    anm.sort();
    let t = read_coeff_inputs(&anm).unwrap();
    let d = t.values[0].len();
    let c = DMatrix::from_fn(t.values.len(), d, |j, i| t.values[j][i]);
    let check = Transform::for_lmax(t.conventions.lmax, 3.0).unwrap();
    for kind in [ModelKind::Ftkde, ModelKind::Gaussian, ModelKind::Nataf, ModelKind::Kde, ModelKind::Mkde] {
        let model = Model::fit(&c, &t.conventions, &FitOptions { kind, seed: 1, ..Default::default() }, None).unwrap();
        let s = model.sample_checked(0, 100_000, 7, None).unwrap();
        assert_eq!(s.rows.len(), 100_000);
        use rayon::prelude::*;
        let bad = s.rows.par_iter().filter(|g| check.synthesize(g).unwrap().iter().any(|&r| !(r > 0.0))).count();
        let rate = s.rejected as f64 / (100_000 + s.rejected) as f64;
        println!("{}: {} refused draws ({:.4} %), {bad} invalid on describe's grid", kind.name(), s.rejected, 100.0 * rate);
        assert_eq!(bad, 0, "{}: {bad} of 100,000 sampled grains have r ≤ 0 on describe's grid", kind.name());
        if kind == ModelKind::Ftkde {
            // issue 14's target, 0.1 %: the 2026-12-18 default (form degree 2, normal scores,
            // novelty-calibrated kernels) refused 0.116 % here; with the support screening
            // (2026-12-25: parents whose kernels give invalid grains left out) 0.060 %
            assert!(rate <= 1e-3, "the default model refused {:.4} % of its draws (measured 0.060 %; issue target 0.1 %)", 100.0 * rate);
        }
    }
}
