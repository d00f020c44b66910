//! The one error type of the library.
//!
//! Every fallible function of the core returns [`Result<T>`]; the message of each variant says
//! what was wrong and, where one exists, where (file, line, face). The C ABI maps each variant
//! to a fixed status number (see `ffi`), so variants are only ever added, never renumbered.

use std::fmt;

/// Errors of shgrain.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A file could not be read or written (the OS message, with the path).
    Io(String),
    /// A file's bytes do not follow its format (what, and where: line or byte offset).
    Parse(String),
    /// A mesh is unusable for the requested operation (open, non-manifold, empty, NaN, ...).
    Mesh(String),
    /// A parameter is out of its valid range (name, value, range).
    Param(String),
    /// Numbers went bad inside a computation (NaN, singular matrix, no convergence).
    Numeric(String),
    /// Inputs that cannot be combined (mismatched lmax, mismatched conventions, versions).
    Mismatch(String),
    /// An empty input where at least one item is needed (empty population, N = 0, ...).
    Empty(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io(s) => write!(f, "I/O error: {s}"),
            Error::Parse(s) => write!(f, "parse error: {s}"),
            Error::Mesh(s) => write!(f, "mesh error: {s}"),
            Error::Param(s) => write!(f, "invalid parameter: {s}"),
            Error::Numeric(s) => write!(f, "numerical error: {s}"),
            Error::Mismatch(s) => write!(f, "mismatch: {s}"),
            Error::Empty(s) => write!(f, "empty input: {s}"),
        }
    }
}

impl std::error::Error for Error {}

impl Error {
    /// An [`Error::Io`] naming the path.
    pub fn io(path: &std::path::Path, e: std::io::Error) -> Self {
        Error::Io(format!("{}: {e}", path.display()))
    }
}

/// The message a panic carried (its `&str` or `String` payload), for the panic boundaries of
/// the C ABI and the batch runner.
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
