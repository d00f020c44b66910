//! Fuzz target: the C ABI's mesh entry. The bytes become `nv` positions (`f64`) and `nf`
//! triangles (`u32`, reduced modulo 80 so that most indices are in range), given to
//! `shg_mesh_new`; an accepted mesh then goes through `shg_mesh_measures`. Every call must
//! return a status other than `SHG_ERR_PANIC` (never abort), and `SHG_OK` never comes with a
//! non-finite measure. `tests/io/regressions.rs` runs the same steps on the corpus.
#![no_main]
use libfuzzer_sys::fuzz_target;
use shgrain::ffi::mesh::*;
use shgrain::ffi::{SHG_ERR_PANIC, SHG_OK};

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let nv = data[0] as usize % 64;
    let nf = data[1] as usize % 64;
    let body = &data[2..];
    let pos: Vec<f64> = body.chunks_exact(8).take(3 * nv).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    let rest = &body[(pos.len() * 8).min(body.len())..];
    let tri: Vec<u32> = rest.chunks_exact(4).take(3 * nf).map(|c| u32::from_le_bytes(c.try_into().unwrap()) % 80).collect();
    let (nv, nf) = (pos.len() / 3, tri.len() / 3);
    let mut m: *mut shg_mesh = std::ptr::null_mut();
    let s = shg_mesh_new(pos.as_ptr(), nv, tri.as_ptr(), nf, &mut m);
    assert_ne!(s, SHG_ERR_PANIC);
    if s != SHG_OK {
        return;
    }
    let mut meas = std::mem::MaybeUninit::<shg_measures>::zeroed();
    let s = shg_mesh_measures(m, meas.as_mut_ptr());
    assert_ne!(s, SHG_ERR_PANIC);
    if s == SHG_OK {
        // SAFETY: written on SHG_OK.
        let meas = unsafe { meas.assume_init() };
        assert!(meas.area.is_finite() && meas.volume.is_finite(), "SHG_OK with non-finite measures");
    }
    shg_mesh_free(m);
});
