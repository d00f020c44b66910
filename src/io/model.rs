//! Model files (`model.json`, see [`crate::generate::model::Model`]): read with their version
//! check, written atomically.

use crate::error::{Error, Result};
use crate::generate::model::Model;
use crate::io::atomic::write_atomic;
use std::path::Path;

/// Reads and checks a model file.
///
/// # Errors
/// [`Error::Io`] and the errors of [`Model::from_json`] (newer format, bad contents).
pub fn read_model(path: &Path) -> Result<Model> {
    let s = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    Model::from_json(&s, &path.display().to_string())
}

/// Writes a model file atomically.
///
/// # Errors
/// [`Error::Io`] naming the file; as [`Model::to_json`].
pub fn write_model(path: &Path, model: &Model) -> Result<()> {
    let json = model.to_json()?;
    write_atomic(path, |w| w.write_all(json.as_bytes()).map_err(|e| Error::io(path, e)))
}
