//! The C ABI of shgrain (`libshgrain.so` + `include/shgrain.h`): the only `extern "C"` code
//! in the crate.
//!
//! Rules (after rustls-ffi; see `docs/ffi.md`):
//! * Opaque handles (`shg_mesh`, `shg_coeffs`, `shg_fit_options`, `shg_string`, ...) made by
//!   `shg_<type>_new` (or another constructor) and released by `shg_<type>_free`;
//!   `_free(NULL)` does nothing. Functions are named `shg_<type>_<verb>`; the first argument
//!   is the handle, `const` when the function only reads it.
//! * Every fallible function returns a [`shg_status`] with fixed numbers that are never
//!   reused. Outputs (`out` pointers, caller buffers) are written only when it returns
//!   [`SHG_OK`]. The message of the last failure on the calling thread is copied
//!   out by [`shg_last_error`].
//! * One panic boundary (`guard`) around the body of every exported function: a panic
//!   becomes [`SHG_ERR_PANIC`], never an abort of the host program.
//! * Meshes cross as flat arrays: positions `double[3·nv]`, triangles `uint32_t[3·nf]`
//!   (counter-clockwise seen from outside). The caller owns output memory: fixed-size results
//!   are written into caller buffers whose size the caller passes (and can query first);
//!   variable-size results come back as result handles with `_len`/`_copy_into`/`_free`.
//! * Thread safety: handles hold no shared state; independent handles may be used from
//!   several threads at once, and a handle only read (`const`) may be shared between threads.
//!   The last-error message is per thread.
#![allow(non_camel_case_types)]
// The exported functions are called from C, where Rust's `unsafe` marker means nothing; each
// one checks its pointers for NULL (through `arg`/`out`/`slice`/`fill`) and the header
// documents what a non-NULL pointer must point to. Marking them `unsafe fn` would change
// nothing for C callers, so the lint is allowed for this module only.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

pub mod clump;
pub mod coeffs;
pub mod dem;
pub mod descriptors;
pub mod fit;
pub mod frame;
pub mod limits;
pub mod mesh;
pub mod model;
pub mod overlap;
pub mod population;
pub mod string;
pub mod tables;
pub mod triage;

use std::cell::RefCell;
use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::error::Error;

/// Version of the library as `MAJOR.MINOR.PATCH` (from Cargo.toml), NUL-terminated.
const VERSION_CSTR: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");

/// Major version of the library the header belongs to (Cargo.toml `version`).
pub const SHG_VERSION_MAJOR: u32 = 0;
/// Minor version of the library the header belongs to (Cargo.toml `version`).
pub const SHG_VERSION_MINOR: u32 = 1;
/// Patch version of the library the header belongs to (Cargo.toml `version`).
pub const SHG_VERSION_PATCH: u32 = 0;
/// ABI number (Cargo.toml `[package.metadata.shgrain] abi`): raised on every change that
/// breaks a program compiled against an older header. Compare with `shg_abi_version()` at
/// load time.
pub const SHG_ABI_VERSION: u32 = 1;

const fn parse_u32(s: &str) -> u32 {
    let b = s.as_bytes();
    let mut i = 0;
    let mut v = 0u32;
    while i < b.len() {
        v = v * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    v
}

// The version macros of the header cannot drift from Cargo.toml: the build fails.
const _: () = assert!(SHG_VERSION_MAJOR == parse_u32(env!("CARGO_PKG_VERSION_MAJOR")));
const _: () = assert!(SHG_VERSION_MINOR == parse_u32(env!("CARGO_PKG_VERSION_MINOR")));
const _: () = assert!(SHG_VERSION_PATCH == parse_u32(env!("CARGO_PKG_VERSION_PATCH")));

/// Result of every fallible function of the C ABI (`uint32_t`; one of the `SHG_OK`,
/// `SHG_ERR_*` numbers). The numbers are fixed forever: a number once given is never reused
/// for another meaning. 1–99 mirror the variants of `shgrain::Error` (the message says what
/// and where); 100 and up are ABI-level failures.
///
/// A plain integer rather than a C `enum`, so that its size is fixed (4 bytes) on every
/// compiler and the header stays C89 (cbindgen writes enums with a trailing comma).
pub type shg_status = u32;

/// Success: outputs were written.
pub const SHG_OK: shg_status = 0;
/// A file could not be read or written (`Error::Io`).
pub const SHG_ERR_IO: shg_status = 1;
/// Bytes or text do not follow their format (`Error::Parse`).
pub const SHG_ERR_PARSE: shg_status = 2;
/// A mesh is unusable for the operation: open, non-manifold, empty, NaN, bad index
/// (`Error::Mesh`).
pub const SHG_ERR_MESH: shg_status = 3;
/// A parameter is out of range (`Error::Param`).
pub const SHG_ERR_PARAM: shg_status = 4;
/// Numbers went bad inside a computation (`Error::Numeric`).
pub const SHG_ERR_NUMERIC: shg_status = 5;
/// Inputs that cannot be combined (`Error::Mismatch`).
pub const SHG_ERR_MISMATCH: shg_status = 6;
/// An empty input where at least one item is needed (`Error::Empty`).
pub const SHG_ERR_EMPTY: shg_status = 7;
/// A pointer argument that must not be NULL was NULL.
pub const SHG_ERR_NULL_ARGUMENT: shg_status = 100;
/// A caller buffer is too small, or a length is not what the data needs (or overflows).
pub const SHG_ERR_BAD_SIZE: shg_status = 101;
/// The library panicked (a bug in shgrain: please report the message); outputs were not
/// written.
pub const SHG_ERR_PANIC: shg_status = 102;

/// Every status with its name (the table the tests hold fixed).
const STATUS_NAMES: [(shg_status, &str); 11] = [
    (SHG_OK, "SHG_OK\0"),
    (SHG_ERR_IO, "SHG_ERR_IO\0"),
    (SHG_ERR_PARSE, "SHG_ERR_PARSE\0"),
    (SHG_ERR_MESH, "SHG_ERR_MESH\0"),
    (SHG_ERR_PARAM, "SHG_ERR_PARAM\0"),
    (SHG_ERR_NUMERIC, "SHG_ERR_NUMERIC\0"),
    (SHG_ERR_MISMATCH, "SHG_ERR_MISMATCH\0"),
    (SHG_ERR_EMPTY, "SHG_ERR_EMPTY\0"),
    (SHG_ERR_NULL_ARGUMENT, "SHG_ERR_NULL_ARGUMENT\0"),
    (SHG_ERR_BAD_SIZE, "SHG_ERR_BAD_SIZE\0"),
    (SHG_ERR_PANIC, "SHG_ERR_PANIC\0"),
];

/// The status for a core error (every variant has its own number).
pub fn status_of_error(e: &Error) -> shg_status {
    match e {
        Error::Io(_) => SHG_ERR_IO,
        Error::Parse(_) => SHG_ERR_PARSE,
        Error::Mesh(_) => SHG_ERR_MESH,
        Error::Param(_) => SHG_ERR_PARAM,
        Error::Numeric(_) => SHG_ERR_NUMERIC,
        Error::Mismatch(_) => SHG_ERR_MISMATCH,
        Error::Empty(_) => SHG_ERR_EMPTY,
    }
}

/// A failure inside the ABI layer: a core error or an argument the ABI itself rejects.
#[derive(Debug)]
pub(crate) enum FfiError {
    /// An error of the core.
    Core(Error),
    /// A NULL pointer: the argument's name.
    Null(&'static str),
    /// A wrong length or too small buffer: what and by how much.
    BadSize(String),
}

impl From<Error> for FfiError {
    fn from(e: Error) -> Self {
        FfiError::Core(e)
    }
}

pub(crate) type FfiResult<T> = std::result::Result<T, FfiError>;

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn set_last_error(msg: String) {
    LAST_ERROR.with(|e| *e.borrow_mut() = msg);
}

/// The panic boundary: runs `f`, turning errors into a status (and the last-error message)
/// and a panic into [`SHG_ERR_PANIC`]. Clears the last error first, so that after
/// a success `shg_last_error` gives the empty string.
pub(crate) fn guard<F: FnOnce() -> FfiResult<()>>(f: F) -> shg_status {
    set_last_error(String::new());
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SHG_OK,
        Ok(Err(FfiError::Core(e))) => {
            let s = status_of_error(&e);
            set_last_error(e.to_string());
            s
        }
        Ok(Err(FfiError::Null(name))) => {
            set_last_error(format!("argument `{name}` is NULL"));
            SHG_ERR_NULL_ARGUMENT
        }
        Ok(Err(FfiError::BadSize(msg))) => {
            set_last_error(format!("bad size: {msg}"));
            SHG_ERR_BAD_SIZE
        }
        Err(p) => {
            let what = crate::error::panic_message(p.as_ref());
            set_last_error(format!("internal error (panic) in shgrain {}: {what}", env!("CARGO_PKG_VERSION")));
            SHG_ERR_PANIC
        }
    }
}

/// The panic boundary for functions that cannot fail (getters, `_free`): a panic gives
/// `fallback` instead of unwinding into C.
pub(crate) fn guard_value<T, F: FnOnce() -> T>(fallback: T, f: F) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

/// A shared reference from a pointer that must not be NULL.
pub(crate) fn arg<'a, T>(p: *const T, name: &'static str) -> FfiResult<&'a T> {
    // SAFETY: the caller of the exported function promises `p` is NULL or valid.
    unsafe { p.as_ref() }.ok_or(FfiError::Null(name))
}

/// An output location that must not be NULL.
pub(crate) fn out<'a, T>(p: *mut T, name: &'static str) -> FfiResult<&'a mut T> {
    // SAFETY: the caller of the exported function promises `p` is NULL or valid.
    unsafe { p.as_mut() }.ok_or(FfiError::Null(name))
}

/// A slice from a pointer and a length (`len == 0` accepts NULL).
pub(crate) fn slice<'a, T>(p: *const T, len: usize, name: &'static str) -> FfiResult<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(FfiError::Null(name));
    }
    // SAFETY: the caller promises `p` points to `len` readable elements.
    Ok(unsafe { std::slice::from_raw_parts(p, len) })
}

/// Copies `src` into the caller buffer `(p, len)`, which must hold at least `src.len()`
/// elements (else [`FfiError::BadSize`], nothing written).
pub(crate) fn fill<T: Copy>(src: &[T], p: *mut T, len: usize, name: &'static str) -> FfiResult<()> {
    if len < src.len() {
        return Err(FfiError::BadSize(format!("`{name}` holds {len} elements, {} are needed", src.len())));
    }
    if src.is_empty() {
        return Ok(());
    }
    if p.is_null() {
        return Err(FfiError::Null(name));
    }
    // SAFETY: `p` points to `len >= src.len()` writable elements (caller's promise).
    unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), p, src.len()) };
    Ok(())
}

/// `a · b` for array lengths, [`FfiError::BadSize`] on overflow.
pub(crate) fn mul(a: usize, b: usize, what: &str) -> FfiResult<usize> {
    a.checked_mul(b).ok_or_else(|| FfiError::BadSize(format!("{what}: {a} × {b} overflows")))
}

/// A path argument (NUL-terminated; bytes as given on Unix, UTF-8 elsewhere).
pub(crate) fn path_arg(p: *const c_char, name: &'static str) -> FfiResult<std::path::PathBuf> {
    if p.is_null() {
        return Err(FfiError::Null(name));
    }
    // SAFETY: the caller promises a NUL-terminated string.
    let c = unsafe { std::ffi::CStr::from_ptr(p) };
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        Ok(std::path::PathBuf::from(std::ffi::OsStr::from_bytes(c.to_bytes())))
    }
    #[cfg(not(unix))]
    {
        c.to_str().map(std::path::PathBuf::from).map_err(|e| FfiError::Core(Error::Param(format!("`{name}` is not UTF-8: {e}"))))
    }
}

/// Text given as `(text, len)` bytes (no NUL needed), which must be UTF-8; `what` names the
/// content in the error message.
pub(crate) fn text_arg<'a>(text: *const c_char, len: usize, name: &'static str, what: &str) -> FfiResult<&'a str> {
    let bytes = slice(text.cast::<u8>(), len, name)?;
    Ok(std::str::from_utf8(bytes).map_err(|e| Error::Parse(format!("{what} is not UTF-8 (byte {})", e.valid_up_to())))?)
}

/// A NUL-terminated UTF-8 string argument (a grain name, ...).
pub(crate) fn cstr_arg<'a>(p: *const c_char, name: &'static str) -> FfiResult<&'a str> {
    if p.is_null() {
        return Err(FfiError::Null(name));
    }
    // SAFETY: the caller promises a NUL-terminated string.
    let c = unsafe { std::ffi::CStr::from_ptr(p) };
    Ok(c.to_str().map_err(|e| Error::Param(format!("`{name}` is not UTF-8 (byte {})", e.valid_up_to())))?)
}

/// Moves a value into a new handle and writes it to `*out` (the last step of a constructor).
pub(crate) fn put<T>(o: &mut *mut T, value: T) {
    *o = Box::into_raw(Box::new(value));
}

/// Frees a handle made by [`put`]; NULL does nothing.
pub(crate) fn drop_handle<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: `p` came from `Box::into_raw` in [`put`] and is freed once (caller's promise).
        drop(unsafe { Box::from_raw(p) });
    }
}

/// The library version `"MAJOR.MINOR.PATCH"` (static, NUL-terminated; do not free).
#[no_mangle]
pub extern "C" fn shg_version() -> *const c_char {
    VERSION_CSTR.as_ptr().cast()
}

/// The ABI number of the loaded library; a program should refuse to run when it differs
/// from the `SHG_ABI_VERSION` it was compiled with.
#[no_mangle]
pub extern "C" fn shg_abi_version() -> u32 {
    SHG_ABI_VERSION
}

/// The name of a status as a static NUL-terminated string (`"SHG_ERR_MESH"`;
/// `"SHG_UNKNOWN_STATUS"` for a number this library does not know); do not free.
#[no_mangle]
pub extern "C" fn shg_status_name(status: shg_status) -> *const c_char {
    guard_value(c"SHG_UNKNOWN_STATUS".as_ptr(), || {
        STATUS_NAMES.iter().find(|(s, _)| *s == status).map_or(c"SHG_UNKNOWN_STATUS".as_ptr(), |(_, n)| n.as_ptr().cast())
    })
}

/// Copies the message of the last failed call on this thread (empty after a success) into
/// `buf`, NUL-terminated and, when longer, cut to at most `len − 1` bytes at a UTF-8
/// character boundary (the copy is always valid UTF-8).
///
/// Returns the buffer size the whole message needs (its byte length + 1). `buf` may be NULL
/// when `len` is 0, to ask for the size first.
#[no_mangle]
pub extern "C" fn shg_last_error(buf: *mut c_char, len: usize) -> usize {
    guard_value(0, || {
        LAST_ERROR.with(|e| {
            let e = e.borrow();
            let bytes = e.as_bytes();
            if !buf.is_null() && len > 0 {
                // cut at a character boundary, so that the copy is valid UTF-8
                let mut n = bytes.len().min(len - 1);
                while !e.is_char_boundary(n) {
                    n -= 1;
                }
                // SAFETY: `buf` holds `len` bytes (caller's promise), and n + 1 <= len.
                unsafe {
                    std::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), n);
                    *buf.add(n) = 0;
                }
            }
            bytes.len() + 1
        })
    })
}

/// Panics inside the library on purpose and returns what the panic boundary makes of it
/// (always `SHG_ERR_PANIC`, message in `shg_last_error`). For tests of hosts: shows that a
/// bug inside shgrain reaches them as a status, never as an abort.
#[no_mangle]
pub extern "C" fn shg_debug_panic() -> shg_status {
    guard(|| panic!("shg_debug_panic was called"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The numbers are part of the ABI: this table may only grow.
    #[test]
    fn status_numbers_are_fixed() {
        let table = [
            (SHG_OK, 0, "SHG_OK"),
            (SHG_ERR_IO, 1, "SHG_ERR_IO"),
            (SHG_ERR_PARSE, 2, "SHG_ERR_PARSE"),
            (SHG_ERR_MESH, 3, "SHG_ERR_MESH"),
            (SHG_ERR_PARAM, 4, "SHG_ERR_PARAM"),
            (SHG_ERR_NUMERIC, 5, "SHG_ERR_NUMERIC"),
            (SHG_ERR_MISMATCH, 6, "SHG_ERR_MISMATCH"),
            (SHG_ERR_EMPTY, 7, "SHG_ERR_EMPTY"),
            (SHG_ERR_NULL_ARGUMENT, 100, "SHG_ERR_NULL_ARGUMENT"),
            (SHG_ERR_BAD_SIZE, 101, "SHG_ERR_BAD_SIZE"),
            (SHG_ERR_PANIC, 102, "SHG_ERR_PANIC"),
        ];
        assert_eq!(table.len(), STATUS_NAMES.len());
        for (s, n, name) in table {
            assert_eq!(s, n, "{name}");
            // SAFETY: static NUL-terminated strings.
            let got = unsafe { std::ffi::CStr::from_ptr(shg_status_name(s)) }.to_str().unwrap();
            assert_eq!(got, name);
        }
        let unknown = unsafe { std::ffi::CStr::from_ptr(shg_status_name(55)) }.to_str().unwrap();
        assert_eq!(unknown, "SHG_UNKNOWN_STATUS");
    }

    #[test]
    fn every_error_variant_has_its_own_status() {
        let errs = [
            Error::Io("x".into()),
            Error::Parse("x".into()),
            Error::Mesh("x".into()),
            Error::Param("x".into()),
            Error::Numeric("x".into()),
            Error::Mismatch("x".into()),
            Error::Empty("x".into()),
        ];
        let mut seen: Vec<i32> = errs.iter().map(|e| status_of_error(e) as i32).collect();
        seen.sort();
        seen.dedup();
        assert_eq!(seen, vec![1, 2, 3, 4, 5, 6, 7]);
    }

    #[test]
    fn version_string_is_cargo_version() {
        // SAFETY: static NUL-terminated string.
        let v = unsafe { std::ffi::CStr::from_ptr(shg_version()) }.to_str().unwrap();
        assert_eq!(v, env!("CARGO_PKG_VERSION"));
        assert_eq!(v, format!("{SHG_VERSION_MAJOR}.{SHG_VERSION_MINOR}.{SHG_VERSION_PATCH}"));
    }

    #[test]
    fn last_error_truncates_and_reports_needed_size() {
        assert_eq!(shg_debug_panic(), SHG_ERR_PANIC);
        let need = shg_last_error(std::ptr::null_mut(), 0);
        assert!(need > 10);
        let mut small = [1 as c_char; 8];
        assert_eq!(shg_last_error(small.as_mut_ptr(), small.len()), need);
        assert_eq!(small[7], 0);
        let mut big = vec![1 as c_char; need];
        shg_last_error(big.as_mut_ptr(), need);
        // SAFETY: NUL-terminated by shg_last_error.
        let s = unsafe { std::ffi::CStr::from_ptr(big.as_ptr()) }.to_str().unwrap();
        assert!(s.contains("shg_debug_panic was called"), "{s}");
        assert_eq!(s.len() + 1, need);
        assert_eq!(&s.as_bytes()[..7], unsafe { std::slice::from_raw_parts(small.as_ptr().cast::<u8>(), 7) });
    }
}
