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

/// Whether a path names a Garboczi `.anm` coefficient file by its extension: `.anm`, or `.dat`,
/// the extension NIST's shape sets give their `.anm` files (`A-anm-00001.dat` in
/// `../shared/data`; every coefficient command reads a non-CSV input as `.anm`). A `.dat` that
/// is something else (a quadrature table, a geometry list) is told apart by its content: the
/// `.anm` reader refuses it naming the file and the first line that is not an `n m re im` row,
/// and a batch reports it as that input's failure.
pub fn is_anm_path(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("anm") || e.eq_ignore_ascii_case("dat"))
}

/// The mesh formats a command writes (`--format`); `.gltf` is read only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MeshOut {
    /// Binary STL.
    Stl,
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY (binary little-endian).
    Ply,
    /// glTF 2.0 binary.
    Glb,
}

impl MeshOut {
    /// The file extension of the format ([`crate::io::mesh::MeshFormat::extension`]).
    pub fn extension(self) -> &'static str {
        use crate::io::mesh::MeshFormat;
        match self {
            MeshOut::Stl => MeshFormat::Stl,
            MeshOut::Obj => MeshFormat::Obj,
            MeshOut::Ply => MeshFormat::Ply,
            MeshOut::Glb => MeshFormat::Glb,
        }
        .extension()
    }
}

/// The parser of an option whose fixed choices are a table the library owns (`names`, e.g.
/// `Family::ALL.map(Family::name)`): clap lists them in `--help` and refuses any other word
/// (exit 2), and `parse` (the library's own) gives the field the library's type. This is
/// clap's `ValueEnum` for types of the core, which does not depend on clap; choices that exist
/// only on the command line are `ValueEnum`s.
pub fn choice<T: Clone + Send + Sync + 'static>(
    names: impl IntoIterator<Item = &'static str>,
    parse: fn(&str) -> crate::Result<T>,
) -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(names).try_map(move |s| parse(&s))
}

/// The coefficient matrix of a population (rows = grains) read from the files `inputs`,
/// checked as the statistics require ([`crate::stats::normalize::check_coefficients`]: rows,
/// finite values, `c0 > 0`). What it finds is wrong with the files, not with the command line,
/// so every error is a data error (exit 1) naming the files.
///
/// # Errors
/// [`crate::Error::Parse`] (a value that no grain has: `c0 ≤ 0`, not finite) or
/// [`crate::Error::Empty`] (no grains), each naming `inputs`.
pub fn population_matrix(t: &crate::io::coeffs::CoeffTable, inputs: &[PathBuf]) -> crate::Result<nalgebra::DMatrix<f64>> {
    let d = crate::sh::n_coeffs(t.conventions.lmax);
    let c = nalgebra::DMatrix::from_fn(t.values.len(), d, |j, i| t.values[j][i]);
    let label = inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" ");
    crate::stats::normalize::check_coefficients(&c).map_err(|e| match e {
        crate::Error::Empty(m) => crate::Error::Empty(format!("{label}: {m}")),
        crate::Error::Param(m) | crate::Error::Numeric(m) => crate::Error::Parse(format!("{label}: {m}")),
        e => e,
    })?;
    Ok(c)
}

/// Creates an output folder (and parents).
///
/// # Errors
/// [`crate::Error::Io`] when it cannot be created.
pub fn ensure_dir(d: &Path) -> crate::Result<PathBuf> {
    std::fs::create_dir_all(d).map_err(|e| crate::Error::io(d, e))?;
    Ok(d.to_path_buf())
}

/// Exit code: every input succeeded.
pub const EXIT_OK: i32 = 0;
/// Exit code: an input could not be read or processed (the others were still written).
pub const EXIT_FAILED: i32 = 1;
/// Exit code: the command line asks for something the command cannot do (clap's own code for
/// its parse errors).
pub const EXIT_USAGE: i32 = 2;

/// How a command that ran to its end finished; a command that stops early returns the
/// [`crate::Error`] that stopped it instead. Every command's `run` returns an [`Outcome`], and
/// [`exit`] turns it into the exit code: the one error/exit path of the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use]
pub enum Finished {
    /// Every input succeeded: exit [`EXIT_OK`].
    AllOk,
    /// Some inputs failed (each was reported with its reason; the others' outputs were
    /// written): exit [`EXIT_FAILED`].
    SomeFailed,
}

/// What a command's `run` returns: how it finished, or why it stopped.
pub type Outcome = crate::Result<Finished>;

/// The exit code of an error: [`EXIT_USAGE`] for [`crate::Error::Param`] (an option out of
/// range, an unknown file extension, options that contradict each other, a request over the
/// resource limits), [`EXIT_FAILED`] for every other error (an input that cannot be read,
/// parsed or processed, an output that cannot be written).
pub fn exit_code(e: &crate::Error) -> i32 {
    match e {
        crate::Error::Param(_) => EXIT_USAGE,
        _ => EXIT_FAILED,
    }
}

/// The one exit path of every command: [`EXIT_OK`] / [`EXIT_FAILED`] for a command that ran to
/// its end ([`Finished`]); for one that stopped, prints `shgrain <cmd>: <reason>` to stderr and
/// returns [`exit_code`] of the reason.
pub fn exit(cmd: &str, outcome: Outcome) -> i32 {
    match outcome {
        Ok(Finished::AllOk) => EXIT_OK,
        Ok(Finished::SomeFailed) => EXIT_FAILED,
        Err(e) => {
            eprintln!("shgrain {cmd}: {e}");
            exit_code(&e)
        }
    }
}

/// CPU seconds (user + system, all threads) this process has used so far, from
/// `/proc/self/stat` (Linux); `None` elsewhere.
pub fn process_cpu_seconds() -> Option<f64> {
    cpu_seconds("/proc/self/stat")
}

/// utime + stime of a Linux `/proc/.../stat` file, in seconds (clock ticks of 1/100 s, Linux's
/// fixed `USER_HZ`).
fn cpu_seconds(stat_file: &str) -> Option<f64> {
    let stat = std::fs::read_to_string(stat_file).ok()?;
    // fields after the parenthesised command name: state is field 3, utime 14, stime 15
    let rest = stat.get(stat.rfind(')')? + 2..)?;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / 100.0)
}

/// DejaVu Sans 2.37 (Debian's `fonts-dejavu-core` 2.37-6, unmodified), embedded so that plots
/// render on a machine without fonts. Licence (Bitstream Vera; DejaVu changes public domain):
/// `assets/fonts/LICENSE-DejaVu.txt`.
pub static PLOT_FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the font plotters draws labels with (the embedded [`PLOT_FONT`], as `sans-serif`),
/// once per process. Every plotting command calls this first; it reads no file.
///
/// # Errors
/// [`crate::Error::Io`] if the embedded font could not be parsed (never expected).
pub fn register_plot_font() -> crate::Result<()> {
    static DONE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, PLOT_FONT)
            .map_err(|_| "the embedded DejaVu Sans font could not be loaded".to_string())
    })
    .clone()
    .map_err(crate::Error::Io)
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// The CPU clock is in seconds: spinning this thread until its own clock (same parser, the
    /// thread's stat file) advances 0.2 s takes at least 0.2 s of wall time, and it does advance;
    /// the process clock is at least the thread's.
    #[test]
    fn cpu_seconds_are_seconds() {
        let me = "/proc/thread-self/stat";
        let Some(c0) = cpu_seconds(me) else {
            eprintln!("SKIPPED: no {me}");
            return;
        };
        let t0 = std::time::Instant::now();
        let mut x = 0u64;
        while cpu_seconds(me).unwrap() < c0 + 0.2 {
            for i in 0..100_000u64 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(i);
            }
            assert!(t0.elapsed().as_secs() < 60, "the CPU clock did not advance 0.2 s in 60 s");
        }
        std::hint::black_box(x);
        assert!(t0.elapsed().as_secs_f64() >= 0.19, "0.2 CPU s in {:?} wall", t0.elapsed());
        assert!(process_cpu_seconds().unwrap() >= cpu_seconds(me).unwrap());
    }

    /// The embedded font draws glyphs: "lmax 20" rendered at 24 px darkens pixels inside its
    /// estimated box and none outside it; the box has a sane size for 7 glyphs of DejaVu Sans.
    #[test]
    fn embedded_font_draws_text() {
        register_plot_font().unwrap();
        let (w, h) = (200u32, 60u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        let style = ("sans-serif", 24).into_font().color(&BLACK);
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let (tw, th) = root.estimate_text_size("lmax 20", &style).unwrap();
            // DejaVu Sans at 24 px: "lmax 20" is about 90 px wide, and a line about 24-30 px tall
            assert!((70..=110).contains(&tw) && (15..=32).contains(&th), "text box {tw} x {th}");
            root.draw_text("lmax 20", &style, (10, 10)).unwrap();
            root.present().unwrap();
        }
        let dark = |x: u32, y: u32| buf[((y * w + x) * 3) as usize] < 128;
        let inside = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| dark(x, y)).collect::<Vec<_>>();
        assert!(inside.len() > 150, "only {} dark pixels", inside.len());
        assert!(inside.iter().all(|&(x, y)| (8..125).contains(&x) && (5..45).contains(&y)), "ink outside the text box");
    }
}
