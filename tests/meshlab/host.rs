//! Builds the MeshLab filter plugin for each host and finds the host programs.
//!
//! Every function returns `Err(reason)` when something the host needs is absent (a program,
//! the MeshLab headers, `libshgrain.so`); the tests print `SKIPPED: <reason>` and return.
//! `.ci/install-meshlab.sh` installs everything on a fresh Debian 12 machine.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// The two MeshLab hosts the plugin is built for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Host {
    /// MeshLab 2025.07 inside pymeshlab 2025.7.post1 (double precision).
    Py2025,
    /// Debian bookworm's desktop MeshLab 2020.09 (float precision).
    Desktop2020,
}

impl Host {
    fn code(self) -> &'static str {
        match self {
            Host::Py2025 => "2025",
            Host::Desktop2020 => "2020",
        }
    }
    fn source_name(self) -> &'static str {
        match self {
            Host::Py2025 => "2025.07",
            Host::Desktop2020 => "2020.09",
        }
    }
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `${SHGRAIN_CACHE:-/opt/shgrain-cache}/meshlab`, where the install script unpacks MeshLab.
pub fn cache() -> PathBuf {
    std::env::var_os("SHGRAIN_CACHE").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("/opt/shgrain-cache")).join("meshlab")
}

/// Is `prog` on PATH?
pub fn have(prog: &str) -> bool {
    std::env::var_os("PATH").map(|p| std::env::split_paths(&p).any(|d| d.join(prog).is_file())).unwrap_or(false)
}

/// The Python that imports pymeshlab (the oracle venv, or the install script's own venv).
pub fn pymeshlab_python() -> Result<PathBuf, String> {
    let venvs = std::env::var_os("SHGRAIN_VENVS").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("/opt/shgrain-venvs"));
    for name in ["oracle", "meshlab"] {
        let py = venvs.join(name).join("bin/python");
        if py.is_file() {
            let ok = Command::new(&py).args(["-c", "import pymeshlab"]).output().map(|o| o.status.success()).unwrap_or(false);
            if ok {
                return Ok(py);
            }
        }
    }
    Err(format!("no Python with pymeshlab under {} (run .ci/install-meshlab.sh)", venvs.display()))
}

/// The folder of the wheel's own libraries (libmeshlab-common.so and its Qt).
fn pymeshlab_lib_dir(py: &Path) -> Result<PathBuf, String> {
    let o = Command::new(py)
        .args(["-c", "import os, pymeshlab; print(os.path.join(os.path.dirname(pymeshlab.__file__), 'lib'))"])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", py.display()))?;
    let d = PathBuf::from(String::from_utf8_lossy(&o.stdout).trim());
    if d.join("libmeshlab-common.so").is_file() {
        Ok(d)
    } else {
        Err(format!("pymeshlab has no libmeshlab-common.so in {}", d.display()))
    }
}

/// The unpacked MeshLab source tree of `host` (headers only), or why it is absent.
fn meshlab_source(host: Host) -> Result<PathBuf, String> {
    let c = cache();
    let missing = c.join(format!("src-{}.missing", host.source_name()));
    if let Ok(why) = std::fs::read_to_string(&missing) {
        return Err(format!("MeshLab {} headers unavailable: {}", host.source_name(), why.trim()));
    }
    let d = c.join(format!("src-{}", host.source_name()));
    if d.join(".ok").is_file() {
        Ok(d)
    } else {
        Err(format!("MeshLab {} source is not unpacked in {} (run .ci/install-meshlab.sh)", host.source_name(), d.display()))
    }
}

/// `libshgrain.so` built by cargo for this test binary: `cargo test` builds the cdylib in
/// `target/<profile>/deps/` and does not always copy it up to `target/<profile>/` (which may
/// then hold a stale one from an earlier `cargo build`), so the newer of the two is taken.
pub fn libshgrain() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let deps = exe.parent().ok_or("test binary has no folder")?;
    let candidates = [deps.join("libshgrain.so"), deps.parent().unwrap_or(deps).join("libshgrain.so")];
    candidates
        .iter()
        .filter_map(|p| Some((std::fs::metadata(p).ok()?.modified().ok()?, p.clone())))
        .max()
        .map(|(_, p)| p)
        .ok_or_else(|| format!("libshgrain.so is not built in {} (the cdylib target)", deps.display()))
}

/// The folders of the C header `include/shgrain.h` and its C++ layer `cpp/include/shgrain.hpp`,
/// as one CMake list.
fn header_dir() -> Result<String, String> {
    let c = repo().join("include");
    let cpp = repo().join("cpp/include");
    for f in [c.join("shgrain.h"), cpp.join("shgrain.hpp")] {
        if !f.is_file() {
            return Err(format!("{} is absent", f.display()));
        }
    }
    Ok(format!("{};{}", c.display(), cpp.display()))
}

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    let o = cmd.output().map_err(|e| format!("{what}: cannot start: {e}"))?;
    if o.status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({}):\n{}\n{}", o.status, String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
    }
}

/// What building the plugin for one host gave: `Ok(plugin .so)` or a skip reason.
/// A build *failure* (compiler error) is a panic: that is a real defect, not a missing host.
pub enum Built {
    /// The plugin file, with `libshgrain.so` beside it (pymeshlab) or one folder up (2020.09).
    Plugin(PathBuf),
    /// Why the host cannot be built here.
    Skip(String),
}

fn build_uncached(host: Host) -> Built {
    let pre = || -> Result<(PathBuf, PathBuf, PathBuf, String), String> {
        for p in ["cmake", "make", "g++"] {
            if !have(p) {
                return Err(format!("{p} is not installed (run .ci/install-meshlab.sh)"));
            }
        }
        let src = meshlab_source(host)?;
        let common = match host {
            Host::Py2025 => pymeshlab_lib_dir(&pymeshlab_python()?)?,
            Host::Desktop2020 => {
                let d = PathBuf::from("/usr/lib/x86_64-linux-gnu/meshlab");
                if !d.join("libmeshlab-common.so").is_file() {
                    return Err("Debian's meshlab 2020.09 is not installed".into());
                }
                d
            }
        };
        Ok((src, common, libshgrain()?, header_dir()?))
    };
    let (src, common, lib, inc) = match pre() {
        Ok(x) => x,
        Err(e) => return Built::Skip(e),
    };
    let out = repo().join("target/meshlab-plugin").join(host.code());
    let build = out.join("build");
    // A build folder copied from another checkout (a copied target/) still names that
    // checkout's sources: its generated makefiles would compile them. Start it afresh.
    let src_dir = repo().join("meshlab-filter");
    if let Ok(cache) = std::fs::read_to_string(build.join("CMakeCache.txt")) {
        let home = cache.lines().find_map(|l| l.strip_prefix("CMAKE_HOME_DIRECTORY:INTERNAL=")).map(PathBuf::from);
        if home.as_deref() != Some(src_dir.as_path()) {
            std::fs::remove_dir_all(&build).expect("remove a stale plugin build folder");
        }
    }
    std::fs::create_dir_all(&build).expect("create the plugin build folder");
    let libdir = lib.parent().unwrap().to_path_buf();
    let r = run(
        Command::new("cmake")
            .arg("-S")
            .arg(&src_dir)
            .arg("-B")
            .arg(&build)
            .arg(format!("-DSHG_HOST={}", host.code()))
            .arg(format!("-DMESHLAB_SRC={}", src.display()))
            .arg(format!("-DMESHLAB_COMMON_DIR={}", common.display()))
            .arg(format!("-DSHGRAIN_INCLUDE={inc}"))
            .arg(format!("-DSHGRAIN_LIB_DIR={}", libdir.display())),
        "cmake configure",
    )
    .and_then(|_| run(Command::new("make").arg("-C").arg(&build).arg("-j2"), "make"));
    if let Err(e) = r {
        panic!("building the MeshLab {} plugin: {e}", host.source_name());
    }
    let so = build.join("libfilter_shgrain.so");
    assert!(so.is_file(), "the build made no {}", so.display());
    // Lay out: pymeshlab -> plugin + libshgrain.so in one folder ($ORIGIN);
    // 2020.09 -> a private prefix, libshgrain.so one folder above plugins/ ($ORIGIN/..).
    let placed = match host {
        Host::Py2025 => {
            let d = out.join("plugin");
            std::fs::create_dir_all(&d).unwrap();
            copy(&so, &d.join("libfilter_shgrain.so"));
            copy(&lib, &d.join("libshgrain.so"));
            d.join("libfilter_shgrain.so")
        }
        Host::Desktop2020 => {
            let p = prefix_2020(&out.join("prefix"), &lib);
            let dst = p.join("lib/x86_64-linux-gnu/meshlab/plugins/libfilter_shgrain.so");
            copy(&so, &dst);
            dst
        }
    };
    Built::Plugin(placed)
}

fn copy(from: &Path, to: &Path) {
    // Replace (not overwrite in place): a loaded .so must not be rewritten under a process.
    let tmp = to.with_extension("tmp");
    std::fs::copy(from, &tmp).unwrap_or_else(|e| panic!("copy {} -> {}: {e}", from.display(), tmp.display()));
    std::fs::rename(&tmp, to).unwrap();
}

/// A private MeshLab 2020.09 prefix: copies of meshlab/meshlabserver (they load plugins only
/// from `<exe dir>/../lib/x86_64-linux-gnu/meshlab/plugins`), links to Debian's plugins and
/// libmeshlab-common.so; `libshgrain.so` in `lib/x86_64-linux-gnu/meshlab/`, out of plugins/.
fn prefix_2020(p: &Path, lib: &Path) -> PathBuf {
    let ml = p.join("lib/x86_64-linux-gnu/meshlab");
    let plugins = ml.join("plugins");
    std::fs::create_dir_all(&plugins).unwrap();
    std::fs::create_dir_all(p.join("bin")).unwrap();
    for exe in ["meshlab", "meshlabserver"] {
        copy(&Path::new("/usr/bin").join(exe), &p.join("bin").join(exe));
    }
    let sys = Path::new("/usr/lib/x86_64-linux-gnu/meshlab");
    let link = |from: &Path, to: &Path| {
        let _ = std::fs::remove_file(to);
        std::os::unix::fs::symlink(from, to).unwrap();
    };
    link(&sys.join("libmeshlab-common.so"), &ml.join("libmeshlab-common.so"));
    for e in std::fs::read_dir(sys.join("plugins")).unwrap() {
        let e = e.unwrap();
        link(&e.path(), &plugins.join(e.file_name()));
    }
    copy(lib, &ml.join("libshgrain.so"));
    p.to_path_buf()
}

/// The plugin built for one host, or why it could not be built (shared by the tests).
type BuildCell = OnceLock<Mutex<Option<Result<PathBuf, String>>>>;

/// Builds the plugin for `host` once per test run (tests share it).
pub fn plugin(host: Host) -> Result<PathBuf, String> {
    static CELLS: [BuildCell; 2] = [OnceLock::new(), OnceLock::new()];
    let cell = CELLS[host as usize].get_or_init(|| Mutex::new(None));
    let mut g = cell.lock().unwrap_or_else(|e| e.into_inner());
    if g.is_none() {
        *g = Some(match build_uncached(host) {
            Built::Plugin(p) => Ok(p),
            Built::Skip(s) => Err(s),
        });
    }
    g.clone().unwrap()
}

/// The private prefix's `meshlabserver` for a built 2020.09 plugin, with `xvfb-run`.
pub fn meshlabserver(plugin: &Path) -> Result<PathBuf, String> {
    if !have("xvfb-run") {
        return Err("xvfb-run is not installed (run .ci/install-meshlab.sh)".into());
    }
    let exe = plugin.ancestors().nth(5).unwrap().join("bin/meshlabserver");
    if exe.is_file() {
        Ok(exe)
    } else {
        Err(format!("{} is absent", exe.display()))
    }
}
