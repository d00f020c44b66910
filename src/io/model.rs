//! Model files (`model.json`, see [`crate::generate::model::Model`]): read with their version
//! check, written atomically.

use crate::error::{Error, Result};
use crate::generate::model::Model;
use crate::io::atomic::write_text;
use std::path::Path;

/// Reads and checks a model file.
///
/// # Errors
/// [`Error::Io`] when unreadable; [`Error::Parse`] naming the file for bytes that are not
/// UTF-8 and for every error of [`Model::from_json`] (bad contents), [`Error::Mismatch`] for
/// a newer format.
pub fn read_model(path: &Path) -> Result<Model> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let p = path.display().to_string();
    let s = std::str::from_utf8(&bytes)
        .map_err(|e| Error::Parse(format!("{p}: not a model file: byte {} is not UTF-8 text (model files are JSON)", e.valid_up_to())))?;
    // every message names the file (the consistency checks of `Model::validate` do not know it)
    Model::from_json(s, &p).map_err(|e| match e {
        Error::Parse(m) if !m.starts_with(&p) => Error::Parse(format!("{p}: {m}")),
        e => e,
    })
}

/// Writes a model file atomically.
///
/// # Errors
/// [`Error::Io`] naming the file; as [`Model::to_json`].
pub fn write_model(path: &Path, model: &Model) -> Result<()> {
    let json = model.to_json()?;
    write_text(path, json.as_bytes())
}
