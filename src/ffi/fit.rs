//! Fitting SH coefficients to a mesh: `shg_fit_options` (every option of `shgrain fit`),
//! `shg_fitter` (a reusable plan, shareable between threads) and the `shg_fit` result.

use super::coeffs::shg_coeffs;
use super::frame::shg_frame;
use super::mesh::{mesh_ref, shg_mesh};
use super::{arg, guard, guard_value, out, put, shg_status, FfiResult};
use crate::fit::{Fit, FitOptions, Fitter, RaySampling};
use crate::sh::elements::ElementLayout;
use crate::Error;

/// Element layout code: constant Δθ and Δφ.
pub const SHG_LAYOUT_UNIFORM: u32 = 0;
/// Element layout code: constant Δθ, equal-area φ bands.
pub const SHG_LAYOUT_SEMI_UNIFORM: u32 = 1;
/// Element layout code: equal-area elements.
pub const SHG_LAYOUT_IGLOO: u32 = 2;

/// Options of a fit. Defaults: lmax 20, Gauss–Legendre quadrature with oversampling 2, no
/// Lanczos filter. Ranges are checked when a fitter is made (`shg_fitter_new`, `shg_fit_mesh`).
pub struct shg_fit_options {
    pub(crate) opts: FitOptions,
}

/// A fitter: the quadrature plan for one set of options, built once. Read-only once made, so
/// one fitter may be used from several threads at once.
pub struct shg_fitter {
    pub(crate) fitter: Fitter,
}

/// A fitted grain: coefficients in the principal frame, the frame, and ray statistics.
pub struct shg_fit {
    pub(crate) fit: Fit,
}

/// Default options (lmax 20, Gauss–Legendre with oversampling 2, no filter).
#[no_mangle]
pub extern "C" fn shg_fit_options_new(out_options: *mut *mut shg_fit_options) -> shg_status {
    guard(|| {
        put(out(out_options, "out_options")?, shg_fit_options { opts: FitOptions::default() });
        Ok(())
    })
}

/// Releases options; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_fit_options_free(options: *mut shg_fit_options) {
    guard_value((), || super::drop_handle(options))
}

fn opts_mut<'a>(o: *mut shg_fit_options) -> FfiResult<&'a mut FitOptions> {
    Ok(&mut out(o, "options")?.opts)
}

/// Highest degree `lmax` (0..=200; `--lmax` of the command line).
#[no_mangle]
pub extern "C" fn shg_fit_options_set_lmax(options: *mut shg_fit_options, lmax: usize) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        crate::fit::check_lmax(lmax)?;
        o.lmax = lmax;
        Ok(())
    })
}

/// The highest degree `lmax` a fit accepts (200); hosts size their lmax fields from it.
#[no_mangle]
pub extern "C" fn shg_fit_lmax_max() -> usize {
    crate::fit::LMAX_MAX
}

/// Lanczos σ filter from degree `l0` (`--lanczos L0`; must be ≤ lmax when fitting).
#[no_mangle]
pub extern "C" fn shg_fit_options_set_lanczos(options: *mut shg_fit_options, l0: usize) -> shg_status {
    guard(|| {
        opts_mut(options)?.lanczos = Some(l0);
        Ok(())
    })
}

/// No Lanczos filter (the default).
#[no_mangle]
pub extern "C" fn shg_fit_options_clear_lanczos(options: *mut shg_fit_options) -> shg_status {
    guard(|| {
        opts_mut(options)?.lanczos = None;
        Ok(())
    })
}

/// Gauss–Legendre × FFT quadrature with `oversampling` in [1, 64] (`--quadrature gl
/// --oversampling X`).
#[no_mangle]
pub extern "C" fn shg_fit_options_set_gauss_legendre(options: *mut shg_fit_options, oversampling: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        crate::fit::check_oversampling(oversampling)?;
        o.sampling = RaySampling::GaussLegendre { oversampling };
        Ok(())
    })
}

/// The thesis's element quadrature (eq. 2.23): `layout` (`SHG_LAYOUT_*`), about
/// `n_elements` elements, `ng × ng` Gauss points per element (`--quadrature elements`).
#[no_mangle]
pub extern "C" fn shg_fit_options_set_elements(options: *mut shg_fit_options, layout: u32, n_elements: usize, ng: usize) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        let layout = match layout {
            SHG_LAYOUT_UNIFORM => ElementLayout::Uniform,
            SHG_LAYOUT_SEMI_UNIFORM => ElementLayout::SemiUniform,
            SHG_LAYOUT_IGLOO => ElementLayout::Igloo,
            _ => return Err(Error::Param(format!("element layout code {layout} is not one of SHG_LAYOUT_* (0, 1, 2)")).into()),
        };
        if n_elements == 0 || ng == 0 {
            return Err(Error::Param(format!("element quadrature needs n_elements ≥ 1 and ng ≥ 1 (got {n_elements}, {ng})")).into());
        }
        o.sampling = RaySampling::Elements { layout, n_elements, ng };
        Ok(())
    })
}

/// A fitter for `options` (the quadrature plan is built here, once).
///
/// # Errors
/// `SHG_ERR_PARAM` for options out of range (e.g. Lanczos l0 > lmax), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_fitter_new(options: *const shg_fit_options, out_fitter: *mut *mut shg_fitter) -> shg_status {
    guard(|| {
        let o = arg(options, "options")?;
        let f = out(out_fitter, "out_fitter")?;
        put(f, shg_fitter { fitter: Fitter::new(o.opts)? });
        Ok(())
    })
}

/// Releases a fitter; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_fitter_free(fitter: *mut shg_fitter) {
    guard_value((), || super::drop_handle(fitter))
}

/// Number of rays the fitter casts per grain (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_fitter_ray_count(fitter: *const shg_fitter) -> usize {
    guard_value(0, || arg(fitter, "fitter").map_or(0, |f| f.fitter.directions().len()))
}

/// Fits one closed, outward mesh (its outer shell: see `shg_mesh_triage`).
///
/// # Errors
/// `SHG_ERR_MESH` when the frame cannot be computed (open, inside out, flat) or rays escape
/// (a hole), `SHG_ERR_NUMERIC`, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_fitter_fit(fitter: *const shg_fitter, mesh: *const shg_mesh, out_fit: *mut *mut shg_fit) -> shg_status {
    guard(|| {
        let f = arg(fitter, "fitter")?;
        let m = mesh_ref(mesh, "mesh")?;
        let o = out(out_fit, "out_fit")?;
        put(o, shg_fit { fit: f.fitter.fit(m)? });
        Ok(())
    })
}

/// Fits one mesh with `options` (makes a fitter for the one call; use `shg_fitter_new` and
/// `shg_fitter_fit` for many grains).
///
/// # Errors
/// As `shg_fitter_new` and `shg_fitter_fit`.
#[no_mangle]
pub extern "C" fn shg_fit_mesh(mesh: *const shg_mesh, options: *const shg_fit_options, out_fit: *mut *mut shg_fit) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let opts = arg(options, "options")?;
        let o = out(out_fit, "out_fit")?;
        put(o, shg_fit { fit: crate::fit::fit_mesh(m, &opts.opts)? });
        Ok(())
    })
}

/// Releases a fit; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_fit_free(fit: *mut shg_fit) {
    guard_value((), || super::drop_handle(fit))
}

/// A copy of the fitted coefficients (principal frame) as a new handle.
#[no_mangle]
pub extern "C" fn shg_fit_coeffs(fit: *const shg_fit, out_coeffs: *mut *mut shg_coeffs) -> shg_status {
    guard(|| {
        let f = arg(fit, "fit")?;
        put(out(out_coeffs, "out_coeffs")?, shg_coeffs { coeffs: f.fit.coeffs.clone() });
        Ok(())
    })
}

/// The principal frame the coefficients are expressed in.
#[no_mangle]
pub extern "C" fn shg_fit_frame(fit: *const shg_fit, out_frame: *mut shg_frame) -> shg_status {
    guard(|| {
        let f = arg(fit, "fit")?;
        *out(out_frame, "out_frame")? = shg_frame::from(&f.fit.frame);
        Ok(())
    })
}

/// Fraction of ray directions with more than one surface crossing (the grain is not
/// star-shaped there; the outermost crossing was used). NaN for NULL.
#[no_mangle]
pub extern "C" fn shg_fit_multi_fraction(fit: *const shg_fit) -> f64 {
    guard_value(f64::NAN, || arg(fit, "fit").map_or(f64::NAN, |f| f.fit.multi_fraction))
}

/// Fraction of ray directions with no crossing (0 for every successful fit). NaN for NULL.
#[no_mangle]
pub extern "C" fn shg_fit_miss_fraction(fit: *const shg_fit) -> f64 {
    guard_value(f64::NAN, || arg(fit, "fit").map_or(f64::NAN, |f| f.fit.miss_fraction))
}

/// Number of rays cast (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_fit_ray_count(fit: *const shg_fit) -> usize {
    guard_value(0, || arg(fit, "fit").map_or(0, |f| f.fit.n_rays))
}
