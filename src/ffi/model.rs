//! `shg_model`: generative models of a population (`shgrain model fit`, `shgrain sample`):
//! fit from a `shg_population` with `shg_model_options` (every option of `model fit` except
//! labels from a file), read/write the versioned JSON model file, sample N virtual grains.

use super::population::{shg_population, table_ref};
use super::string::shg_string;
use super::{arg, guard, guard_value, out, path_arg, put, shg_status, text_arg, FfiResult};
use crate::generate::labels::{cluster_labels, Clusters};
use crate::generate::model::{Components, FitOptions, Model, ModelKind, SizeMode};
use crate::io::coeffs::CoeffTable;
use crate::Error;
use nalgebra::DMatrix;
use std::ffi::c_char;

/// Model kind code: independent normal principal components.
pub const SHG_MODEL_GAUSSIAN: u32 = 0;
/// Model kind code: Nataf transform of KDE marginals, then independent normals.
pub const SHG_MODEL_NATAF: u32 = 1;
/// Model kind code: Gaussian-kernel KDE (eq. 4.46; Scott + cross-validation).
pub const SHG_MODEL_KDE: u32 = 2;
/// Model kind code: manifold KDE (eqs. 4.50–4.53).
pub const SHG_MODEL_MKDE: u32 = 3;
/// Model kind code: form–texture KDE of the log-radius (the default; docs/gen.md).
pub const SHG_MODEL_FTKDE: u32 = 4;

/// A fitted generative model (read-only once made: one model may be sampled from several
/// threads at once).
pub struct shg_model {
    pub(crate) model: Model,
}

/// Options of a model fit. Defaults as `shgrain model fit`: the form–texture KDE
/// (`SHG_MODEL_FTKDE`, which chooses its own components and models size jointly; for the
/// other kinds: components for 99% of the variance, size independent of shape), no clusters,
/// 4 folds, seed 0.
pub struct shg_model_options {
    pub(crate) opts: FitOptions,
    pub(crate) clusters: Clusters,
}

fn opts_mut<'a>(o: *mut shg_model_options) -> FfiResult<&'a mut shg_model_options> {
    out(o, "options")
}

/// Default options (see `shg_model_options`).
#[no_mangle]
pub extern "C" fn shg_model_options_new(out_options: *mut *mut shg_model_options) -> shg_status {
    guard(|| {
        put(out(out_options, "out_options")?, shg_model_options { opts: FitOptions::default(), clusters: Clusters::None });
        Ok(())
    })
}

/// Releases options; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_model_options_free(options: *mut shg_model_options) {
    guard_value((), || super::drop_handle(options))
}

/// The density (`SHG_MODEL_*`; `--model`).
#[no_mangle]
pub extern "C" fn shg_model_options_set_kind(options: *mut shg_model_options, kind: u32) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        o.opts.kind = match kind {
            SHG_MODEL_GAUSSIAN => ModelKind::Gaussian,
            SHG_MODEL_NATAF => ModelKind::Nataf,
            SHG_MODEL_KDE => ModelKind::Kde,
            SHG_MODEL_MKDE => ModelKind::Mkde,
            SHG_MODEL_FTKDE => ModelKind::Ftkde,
            _ => return Err(Error::Param(format!("model kind code {kind} is not one of SHG_MODEL_* (0..=4)")).into()),
        };
        Ok(())
    })
}

/// Keep the smallest m with cumulative variance ≥ `fraction` in (0, 1] (`--variance`).
#[no_mangle]
pub extern "C" fn shg_model_options_set_variance(options: *mut shg_model_options, fraction: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(Error::Param(format!("variance fraction {fraction} must be in (0, 1]")).into());
        }
        o.opts.components = Components::Variance(fraction);
        Ok(())
    })
}

/// Keep exactly `m ≥ 1` components (`--components`).
#[no_mangle]
pub extern "C" fn shg_model_options_set_components(options: *mut shg_model_options, m: usize) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if m == 0 {
            return Err(Error::Param("components m = 0: at least one is needed".into()).into());
        }
        o.opts.components = Components::Count(m);
        Ok(())
    })
}

/// Clusters (`--clusters`): `n = 0` none (the default), `n ≥ 1` a Gaussian mixture of n
/// components; see `shg_model_options_set_clusters_auto`.
#[no_mangle]
pub extern "C" fn shg_model_options_set_clusters(options: *mut shg_model_options, n: usize) -> shg_status {
    guard(|| {
        opts_mut(options)?.clusters = if n == 0 { Clusters::None } else { Clusters::Count(n) };
        Ok(())
    })
}

/// Clusters chosen automatically (`--clusters auto`: Gaussian mixture, Nc = 1..8 by silhouette).
#[no_mangle]
pub extern "C" fn shg_model_options_set_clusters_auto(options: *mut shg_model_options) -> shg_status {
    guard(|| {
        opts_mut(options)?.clusters = Clusters::Auto;
        Ok(())
    })
}

/// Size modelled jointly with shape (`joint` ≠ 0, `--size joint`) or independently (0).
#[no_mangle]
pub extern "C" fn shg_model_options_set_size_joint(options: *mut shg_model_options, joint: i32) -> shg_status {
    guard(|| {
        opts_mut(options)?.opts.size = if joint != 0 { SizeMode::Joint } else { SizeMode::Independent };
        Ok(())
    })
}

/// Folds of the cross-validation, ≥ 2 (`--folds`).
#[no_mangle]
pub extern "C" fn shg_model_options_set_folds(options: *mut shg_model_options, folds: usize) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if folds < 2 {
            return Err(Error::Param(format!("folds {folds}: cross-validation needs at least 2")).into());
        }
        o.opts.folds = folds;
        Ok(())
    })
}

/// Seed of every random step of the fit (`--seed`).
#[no_mangle]
pub extern "C" fn shg_model_options_set_seed(options: *mut shg_model_options, seed: u64) -> shg_status {
    guard(|| {
        opts_mut(options)?.opts.seed = seed;
        Ok(())
    })
}

/// Fits a model to a population: the same computation and result as `shgrain model fit`
/// on the population's coefficient table with the same options.
///
/// # Errors
/// `SHG_ERR_EMPTY` (no grains), `SHG_ERR_PARAM` (too few grains, components out of range),
/// `SHG_ERR_NUMERIC`, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_model_fit(
    population: *const shg_population,
    options: *const shg_model_options,
    out_model: *mut *mut shg_model,
) -> shg_status {
    guard(|| {
        let t = table_ref(population, "population")?;
        let o = arg(options, "options")?;
        let om = out(out_model, "out_model")?;
        let d = t.values.first().map_or(0, Vec::len);
        let c = DMatrix::from_fn(t.len(), d, |j, i| t.values[j][i]);
        let labels = cluster_labels(&c, o.opts.components, o.clusters, o.opts.seed)?;
        put(om, shg_model { model: Model::fit(&c, &t.conventions, &o.opts, labels.as_deref())? });
        Ok(())
    })
}

/// Releases a model; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_model_free(model: *mut shg_model) {
    guard_value((), || super::drop_handle(model))
}

/// Reads a model file written by `shgrain model fit` or `shg_model_write`.
///
/// # Errors
/// `SHG_ERR_IO`, `SHG_ERR_PARSE` (not a model, or a newer format version), `SHG_ERR_PARAM`
/// (inconsistent contents), `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_model_read(path: *const c_char, out_model: *mut *mut shg_model) -> shg_status {
    guard(|| {
        let p = path_arg(path, "path")?;
        let o = out(out_model, "out_model")?;
        put(o, shg_model { model: crate::io::model::read_model(&p)? });
        Ok(())
    })
}

/// Parses a model from JSON text `(text, len)`.
///
/// # Errors
/// As `shg_model_read` without `SHG_ERR_IO`.
#[no_mangle]
pub extern "C" fn shg_model_parse(text: *const c_char, len: usize, out_model: *mut *mut shg_model) -> shg_status {
    guard(|| {
        let o = out(out_model, "out_model")?;
        let s = text_arg(text, len, "text", "model text")?;
        put(o, shg_model { model: Model::from_json(s, "<memory>")? });
        Ok(())
    })
}

/// Writes the model file (atomically).
///
/// # Errors
/// `SHG_ERR_IO` with the path, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_model_write(model: *const shg_model, path: *const c_char) -> shg_status {
    guard(|| {
        let m = &arg(model, "model")?.model;
        let p = path_arg(path, "path")?;
        crate::io::model::write_model(&p, m)?;
        Ok(())
    })
}

/// The model file's JSON text.
#[no_mangle]
pub extern "C" fn shg_model_to_json(model: *const shg_model, out_text: *mut *mut shg_string) -> shg_status {
    guard(|| {
        let m = &arg(model, "model")?.model;
        let o = out(out_text, "out_text")?;
        put(o, shg_string::new(m.to_json()?));
        Ok(())
    })
}

/// Degree lmax of the coefficient sets the model samples (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_model_lmax(model: *const shg_model) -> usize {
    guard_value(0, || {
        // SAFETY: NULL or a live handle (caller's promise).
        unsafe { model.as_ref() }.map_or(0, |m| m.model.conventions.lmax)
    })
}

/// Number of principal components m the model keeps (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_model_component_count(model: *const shg_model) -> usize {
    guard_value(0, || {
        // SAFETY: NULL or a live handle (caller's promise).
        unsafe { model.as_ref() }.map_or(0, |m| m.model.components())
    })
}

/// Samples `n` virtual grains with `seed` into a new population named `virtual_<i>`:
/// the same bytes as `shgrain sample -n N --seed S` (grain i draws from ChaCha8(seed, stream
/// i), so the result does not depend on the thread count).
///
/// # Errors
/// `SHG_ERR_EMPTY` for `n = 0`, `SHG_ERR_NULL_ARGUMENT`, `SHG_ERR_PARAM` when `n` grains need more
/// memory than the resource limit (`shg_set_resource_limits`), `SHG_ERR_NUMERIC` when a sampled
/// coefficient is not finite (a model with values near the `double` range).
#[no_mangle]
pub extern "C" fn shg_model_sample(model: *const shg_model, n: usize, seed: u64, out_population: *mut *mut shg_population) -> shg_status {
    guard(|| {
        let m = &arg(model, "model")?.model;
        let o = out(out_population, "out_population")?;
        crate::limits::check(&crate::limits::Request::Sample { n, coeffs: m.n_coeffs() })?;
        let values = m.sample(n, seed)?;
        let t = CoeffTable { names: crate::generate::virtual_names(n), conventions: m.conventions.clone(), values, sidecar_found: true };
        t.check_finite()?;
        put(o, shg_population { table: Some(t) });
        Ok(())
    })
}
