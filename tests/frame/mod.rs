//! Coefficient sets moved into their principal frame (`sh::rotate`, `sh::principal`) on real
//! grains, through the library, the command line and the C ABI.

use crate::common::{shared_data, shgrain_bin};
use shgrain::io::anm::read_anm;
use shgrain::sh::principal::{sets_to_principal_frame, to_principal_frame, CENTROID_TOLERANCE};
use shgrain::sh::FrameKind;
use std::path::PathBuf;

fn anm_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains("-anm-"))
        .collect();
    v.sort();
    v
}

/// Volume, centroid, inertia and third moments of a series (exact quadrature).
fn moments(c: &shgrain::sh::Coeffs) -> (shgrain::mesh::mass::MassProperties, [f64; 3]) {
    use shgrain::descriptors::sh_integrals::{ShSurface, SurfaceGrid};
    let s = ShSurface::new(c, SurfaceGrid::for_lmax(c.lmax(), 3.0).unwrap()).unwrap();
    let mp = s.mass_properties();
    let t = s.third_moments(mp.centroid);
    (mp, [t[0][0][0], t[1][1][1], t[2][2][2]])
}

/// Every FDOT-57 grain: after the transform the inertia tensor is diagonal (1e-9 relative),
/// ordered (largest on x), the third moments follow the sign rule, the centroid is at the
/// origin, and the output is a fixed point (1e-10). The volume changes by the re-expansion
/// about the centroid (the translated surface truncated to the same lmax): measured 2.18e-4
/// relative at worst on 2026-12-17, bound 1e-3 here; the 1e-6 is NOT met (docs/frame.md).
#[test]
fn fdot57_grains_land_in_their_principal_frames() {
    let Some(dir) = shared_data("fdot57") else { return };
    let files = anm_files(&dir);
    assert_eq!(files.len(), 95);
    let sets: Vec<shgrain::sh::Coeffs> = files.iter().map(|p| read_anm(p).unwrap()).collect();
    let lmax = sets[0].lmax();
    assert!(sets.iter().all(|c| c.lmax() == lmax));
    let values: Vec<Vec<f64>> = sets.iter().map(|c| c.values.clone()).collect();
    let (out, poses) = sets_to_principal_frame(&values, &sets[0].conventions, None).unwrap();
    let (mut worst_off, mut worst_vol, mut worst_fixed, mut far) = (0.0f64, 0.0f64, 0.0f64, 0);
    for (i, (v, pose)) in out.iter().zip(&poses).enumerate() {
        let mut p = sets[i].clone();
        p.values = v.clone();
        p.conventions.frame = FrameKind::Principal;
        let (m_in, _) = moments(&sets[i]);
        let (mp, s3) = moments(&p);
        let i0 = mp.inertia[0][0];
        for a in 0..3 {
            for b in 0..3 {
                if a != b {
                    worst_off = worst_off.max(mp.inertia[a][b].abs() / i0);
                }
            }
        }
        assert!(mp.inertia[0][0] >= mp.inertia[1][1] && mp.inertia[1][1] >= mp.inertia[2][2], "{}: {:?}", files[i].display(), mp.inertia);
        assert!(s3.iter().filter(|&&s| s < 0.0).count() <= 1, "{}: third moments {s3:?}", files[i].display());
        let req = (3.0 * mp.volume / (4.0 * std::f64::consts::PI)).cbrt();
        let off = mp.centroid.iter().map(|x| x * x).sum::<f64>().sqrt() / req;
        assert!(off <= CENTROID_TOLERANCE, "{}: centroid offset {off:e} R_eq", files[i].display());
        worst_vol = worst_vol.max((mp.volume / m_in.volume - 1.0).abs());
        if pose.angle > 0.5 {
            far += 1;
        }
        if i % 10 == 0 {
            let (again, pose2) = to_principal_frame(&p).unwrap();
            assert_eq!(pose2.recentring_passes, 0);
            let d = again.values.iter().zip(&p.values).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / p.values[0];
            worst_fixed = worst_fixed.max(d);
        }
    }
    println!("fdot57: max off-diagonal inertia {worst_off:.2e}, max volume change {worst_vol:.2e}, fixed point {worst_fixed:.2e}, {far} of 95 rotated by > 0.5 rad");
    assert!(worst_off < 1e-9, "off-diagonal inertia {worst_off:e}");
    assert!(worst_vol < 1e-3, "volume change {worst_vol:e}");
    assert!(worst_fixed < 1e-10, "fixed point {worst_fixed:e}");
    assert!(far > 10, "the raw FDOT-57 files are expected to be far from their principal frames");
}

/// `convert --frame principal` writes frame `principal` in the sidecar and the same values as
/// the library; the default keeps `input`; `model fit` on an input-frame CSV records `principal`.
#[test]
fn convert_and_model_fit_use_the_principal_frame() {
    let Some(dir) = shared_data("fdot57") else { return };
    let files: Vec<PathBuf> = anm_files(&dir).into_iter().take(12).collect();
    let tmp = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = std::process::Command::new(shgrain_bin()).args(args).output().unwrap();
        (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (raw, prin) = (tmp.path().join("raw.csv"), tmp.path().join("principal.csv"));
    let mut a: Vec<&str> = vec!["convert"];
    a.extend(files.iter().map(|p| p.to_str().unwrap()));
    let mut b = a.clone();
    a.extend(["-o", raw.to_str().unwrap()]);
    b.extend(["-o", prin.to_str().unwrap(), "--frame", "principal"]);
    let (code, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let (code, err) = run(&b);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("principal frames") && err.contains("rotation angle"), "{err}");
    let (t_raw, t_p) = (shgrain::io::coeffs::read_coeff_table(&raw).unwrap(), shgrain::io::coeffs::read_coeff_table(&prin).unwrap());
    assert_eq!(t_raw.conventions.frame, FrameKind::Input);
    assert_eq!(t_p.conventions.frame, FrameKind::Principal);
    let (lib, _) = sets_to_principal_frame(&t_raw.values, &t_raw.conventions, None).unwrap();
    for (x, y) in lib.iter().zip(&t_p.values) {
        let d = x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        assert!(d <= 1e-12 * x[0], "CSV vs library: {d:e}");
    }
    // model fit on the input-frame CSV: the model is in the principal frame, like its samples
    let mj = tmp.path().join("m.json");
    let (code, err) = run(&["model", "fit", raw.to_str().unwrap(), "--model", "gaussian", "--seed", "1", "-o", mj.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&mj).unwrap()).unwrap();
    assert_eq!(m["conventions"]["frame"], "principal");
    let vc = tmp.path().join("v.csv");
    let (code, err) = run(&["sample", mj.to_str().unwrap(), "-n", "5", "--seed", "2", "-o", vc.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(shgrain::io::coeffs::read_coeff_table(&vc).unwrap().conventions.frame, FrameKind::Principal);
    // the same model as one fitted on the principal-frame CSV
    let mj2 = tmp.path().join("m2.json");
    let (code, err) = run(&["model", "fit", prin.to_str().unwrap(), "--model", "gaussian", "--seed", "1", "-o", mj2.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let m2: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&mj2).unwrap()).unwrap();
    assert_eq!(m["basis"]["mean"], m2["basis"]["mean"]);
}

/// `shg_coeffs_to_principal_frame` returns the library's result and frame, refuses NULL and a
/// non-star-shaped set with a status and message, and writes nothing on error.
#[test]
fn c_abi_moves_a_set_into_its_principal_frame() {
    use shgrain::ffi::coeffs::*;
    use shgrain::ffi::frame::*;
    use shgrain::ffi::SHG_OK;
    let Some(dir) = shared_data("fdot57") else { return };
    let c = read_anm(&anm_files(&dir)[0]).unwrap();
    let mut h = std::ptr::null_mut();
    assert_eq!(shg_coeffs_new(c.values.as_ptr(), c.values.len(), SHG_FRAME_INPUT, &mut h), SHG_OK);
    let mut p = std::ptr::null_mut();
    let mut f = shg_frame::default();
    assert_eq!(shg_coeffs_to_principal_frame(h, &mut p, &mut f), SHG_OK);
    let (lib, pose) = to_principal_frame(&c).unwrap();
    let mut got = vec![0.0; c.values.len()];
    assert_eq!(shg_coeffs_copy_into(p, got.as_mut_ptr(), got.len()), SHG_OK);
    assert_eq!(got, lib.values);
    assert_eq!(shg_coeffs_frame(p), SHG_FRAME_PRINCIPAL);
    assert_eq!(f.centroid, pose.frame.centroid);
    assert_eq!(f.rotation[3..6], pose.frame.rotation[1]);
    let mut q = std::ptr::null_mut();
    assert_eq!(shg_coeffs_to_principal_frame(h, &mut q, std::ptr::null_mut()), SHG_OK);
    shg_coeffs_free(q);
    let zeros = [0.0; 16];
    let mut z = std::ptr::null_mut();
    assert_eq!(shg_coeffs_new(zeros.as_ptr(), 16, SHG_FRAME_INPUT, &mut z), SHG_OK);
    let mut none = std::ptr::null_mut();
    assert_ne!(shg_coeffs_to_principal_frame(z, &mut none, std::ptr::null_mut()), SHG_OK);
    assert!(none.is_null());
    assert_ne!(shg_coeffs_to_principal_frame(std::ptr::null(), &mut none, std::ptr::null_mut()), SHG_OK);
    for x in [h, p, z] {
        shg_coeffs_free(x);
    }
}
