//! Resource limits of the C ABI ([`crate::limits`]): the memory and work one call may ask
//! for before it is refused with `SHG_ERR_PARAM` (instead of an allocation failure that
//! would abort the host).

use super::{guard, out, shg_status, FfiError};
use crate::limits::{limits, set_limits, Limits};

/// Sets the process-wide resource limits of every later call (all threads): `max_bytes` of
/// memory and `max_work` elementary operations (about 10⁹ per second) per request. Defaults:
/// 8 GiB and 1e13. `INFINITY` as `max_work` removes the work limit.
///
/// # Errors
/// `SHG_ERR_PARAM` for `max_bytes = 0` or a `max_work` that is not positive (nothing changes).
#[no_mangle]
pub extern "C" fn shg_set_resource_limits(max_bytes: u64, max_work: f64) -> shg_status {
    guard(|| set_limits(Limits { max_bytes, max_work }).map_err(FfiError::from))
}

/// The current resource limits (see `shg_set_resource_limits`).
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_resource_limits(out_max_bytes: *mut u64, out_max_work: *mut f64) -> shg_status {
    guard(|| {
        let b = out(out_max_bytes, "out_max_bytes")?;
        let w = out(out_max_work, "out_max_work")?;
        let l = limits();
        *b = l.max_bytes;
        *w = l.max_work;
        Ok(())
    })
}
