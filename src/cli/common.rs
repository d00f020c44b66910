//! Helpers shared by the commands: grain names, output paths, error printing.

use std::path::{Path, PathBuf};

/// A grain's display name: the input's file name.
pub fn grain_name(p: &Path) -> String {
    p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| p.display().to_string())
}

/// A file-system-safe stem for per-grain outputs: the name without a mesh/coefficient
/// extension, with path separators and odd characters replaced by `_`.
pub fn file_stem(name: &str) -> String {
    let lower = name.to_ascii_lowercase();
    let mut stem = name;
    for ext in [".stl", ".obj", ".ply", ".glb", ".gltf", ".anm", ".dat"] {
        if lower.ends_with(ext) {
            stem = &name[..name.len() - ext.len()];
            break;
        }
    }
    stem.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect()
}

/// Creates an output folder (and parents).
///
/// # Errors
/// [`crate::Error::Io`] when it cannot be created.
pub fn ensure_dir(d: &Path) -> crate::Result<PathBuf> {
    std::fs::create_dir_all(d).map_err(|e| crate::Error::io(d, e))?;
    Ok(d.to_path_buf())
}

/// Prints `shgrain <cmd>: <error>` and returns exit code 1.
pub fn fail(cmd: &str, e: impl std::fmt::Display) -> i32 {
    eprintln!("shgrain {cmd}: {e}");
    1
}

/// Registers the font plotters draws labels with (DejaVu Sans, Debian's `fonts-dejavu-core`),
/// once per process. Every plotting command calls this first.
///
/// # Errors
/// [`crate::Error::Io`] naming the package when no DejaVu Sans file is found.
pub fn register_plot_font() -> crate::Result<()> {
    static DONE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let font = ["/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"]
            .iter()
            .find_map(|p| std::fs::read(p).ok())
            .ok_or_else(|| "no DejaVuSans.ttf font found for the plot labels (apt install fonts-dejavu-core)".to_string())?;
        let font: &'static [u8] = Box::leak(font.into_boxed_slice());
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, font)
            .map_err(|_| "the DejaVu Sans font could not be loaded".to_string())
    })
    .clone()
    .map_err(crate::Error::Io)
}
