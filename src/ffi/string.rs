//! `shg_string`: a variable-length text result (an `.anm` file's text, a JSON report, ...).
//!
//! The caller asks for its length with `shg_string_len`, copies it into its own buffer with
//! `shg_string_copy_into` and releases it with `shg_string_free`.

use super::shg_status;
use super::{fill, guard, guard_value, FfiResult};
use std::ffi::c_char;

/// A text result owned by the library (UTF-8, no NUL inside).
pub struct shg_string {
    pub(crate) text: String,
}

impl shg_string {
    pub(crate) fn new(text: String) -> Self {
        shg_string { text }
    }
}

/// Byte length of the text, without a terminating NUL (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_string_len(s: *const shg_string) -> usize {
    guard_value(0, || {
        // SAFETY: `s` is NULL or a live handle (caller's promise).
        unsafe { s.as_ref() }.map_or(0, |s| s.text.len())
    })
}

/// Copies the text and a terminating NUL into `buf`, which must hold `shg_string_len(s) + 1`
/// bytes (else `SHG_ERR_BAD_SIZE`, nothing written).
#[no_mangle]
pub extern "C" fn shg_string_copy_into(s: *const shg_string, buf: *mut c_char, len: usize) -> shg_status {
    guard(|| -> FfiResult<()> {
        let s = super::arg(s, "s")?;
        let mut bytes = Vec::with_capacity(s.text.len() + 1);
        bytes.extend(s.text.bytes().map(|b| b as c_char));
        bytes.push(0);
        fill(&bytes, buf, len, "buf")
    })
}

/// Releases a text result; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_string_free(s: *mut shg_string) {
    guard_value((), || super::drop_handle(s))
}
