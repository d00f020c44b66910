//! What a new user gets (issue 15): plots that render with no system font, a small stripped
//! library for the hosts, CI that runs the README's demo on a fresh machine first, MeshLab
//! sources from the machine's own apt mirror, and the documented packaging commands run as
//! written.

use crate::common::shgrain_bin;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `libshgrain.so` as `cargo test` built it for this run (`target/<profile>/deps/`, the copy
/// the host tests ship into Blender and MeshLab).
fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("target/<profile>/deps");
    let lib = deps.join("libshgrain.so");
    assert!(lib.exists(), "{} is missing: the cdylib is built with the crate", lib.display());
    lib
}

/// The venv root the install scripts use (`SHGRAIN_VENVS`, default `/opt/shgrain-venvs`).
fn venvs() -> String {
    std::env::var("SHGRAIN_VENVS").unwrap_or_else(|_| "/opt/shgrain-venvs".into())
}

/// Section names of an ELF64 little-endian file (enough to tell debug info from none).
fn elf_sections(bytes: &[u8]) -> Vec<String> {
    let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]) as usize;
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap()) as usize;
    assert!(bytes.len() > 64 && &bytes[..4] == b"\x7fELF" && bytes[4] == 2 && bytes[5] == 1, "not an ELF64 LE file");
    let (shoff, shentsize, shnum, shstrndx) = (u64_at(0x28), u16_at(0x3a), u16_at(0x3c), u16_at(0x3e));
    let strtab = u64_at(shoff + shstrndx * shentsize + 0x18);
    (0..shnum)
        .map(|i| {
            let name = strtab + u32_at(shoff + i * shentsize);
            let end = bytes[name..].iter().position(|&b| b == 0).unwrap();
            String::from_utf8_lossy(&bytes[name..name + end]).into_owned()
        })
        .collect()
}

/// The library the hosts ship is stripped of debug info and at most 12 MB (it was 62.7 MB with
/// the release profile's old `debug = 1`). Checked on the release profile only: the
/// `profiling` profile keeps debug info on purpose.
#[test]
fn shipped_library_is_stripped_and_small() {
    let lib = library();
    let profile = lib.parent().and_then(Path::parent).and_then(Path::file_name).map(|s| s.to_string_lossy().into_owned());
    if profile.as_deref() != Some("release") {
        crate::common::skip(format_args!("{} is not a release build (profile {profile:?})", lib.display()));
        return;
    }
    let bytes = std::fs::read(&lib).unwrap();
    let sections = elf_sections(&bytes);
    assert!(sections.iter().any(|s| s == ".text") && sections.iter().any(|s| s == ".dynsym"), "{sections:?}");
    let debug: Vec<&String> = sections.iter().filter(|s| s.starts_with(".debug")).collect();
    assert!(debug.is_empty(), "{} carries debug sections {debug:?}", lib.display());
    let mb = bytes.len() as f64 / 1e6;
    eprintln!("{}: {mb:.1} MB, {} sections, no debug info", lib.display(), sections.len());
    assert!(mb <= 12.0, "{} is {mb:.1} MB (limit 12 MB)", lib.display());
}

/// The section parser itself, on a file whose sections are known: the test binary (built with
/// the same profile) has `.text`; an ELF written by hand with two named sections reads back.
#[test]
fn elf_section_names_are_read() {
    // minimal ELF64: header, a string table "\0.shstrtab\0.text\0", three section headers
    let strtab = b"\0.shstrtab\0.text\0";
    let mut f = vec![0u8; 64];
    f[..6].copy_from_slice(b"\x7fELF\x02\x01");
    let str_off = 64;
    f.extend_from_slice(strtab);
    while !f.len().is_multiple_of(8) {
        f.push(0);
    }
    let shoff = f.len();
    f[0x28..0x30].copy_from_slice(&(shoff as u64).to_le_bytes());
    f[0x3a..0x3c].copy_from_slice(&64u16.to_le_bytes());
    f[0x3c..0x3e].copy_from_slice(&3u16.to_le_bytes());
    f[0x3e..0x40].copy_from_slice(&1u16.to_le_bytes());
    for name in [0u32, 1, 11] {
        let mut sh = vec![0u8; 64];
        sh[..4].copy_from_slice(&name.to_le_bytes());
        sh[0x18..0x20].copy_from_slice(&(str_off as u64).to_le_bytes());
        f.extend_from_slice(&sh);
    }
    assert_eq!(elf_sections(&f), ["", ".shstrtab", ".text"]);
    let me = std::fs::read(std::env::current_exe().unwrap()).unwrap();
    assert!(elf_sections(&me).iter().any(|s| s == ".text"));
}

/// A PNG plot renders with every system font hidden (as `../shared/tools/fresh-machine.sh`
/// hides them: a tmpfs over `/usr/share/fonts` in a private mount namespace), byte-identical
/// to the plot drawn with the fonts visible, with its labels drawn (dark pixels).
#[test]
fn plot_renders_with_system_fonts_hidden() {
    let tmp = tempfile::tempdir().unwrap();
    let plot = |png: &Path, hide: bool| {
        let run = "exec \"$@\"";
        let hidden = "for d in /usr/share/fonts /usr/local/share/fonts; do [ -d $d ] && mount -t tmpfs -o size=1m tmpfs $d; done; \
                      [ ! -e /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || exit 97; exec \"$@\"";
        let mut c = if hide { Command::new("unshare") } else { Command::new("bash") };
        if hide {
            c.args(["-m", "--propagation", "private", "bash"]);
        }
        c.args(["-c", if hide { hidden } else { run }, "plot"]).arg(shgrain_bin());
        c.args(["convergence", "ellipsoid:1,1,2", "--lmax", "4,8"]).arg("-o").arg(tmp.path().join("c.csv")).arg("--plot").arg(png);
        c.output().unwrap()
    };
    let (seen, hidden) = (tmp.path().join("seen.png"), tmp.path().join("hidden.png"));
    let out = plot(&seen, false);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let probe = Command::new("unshare")
        .args(["-m", "--propagation", "private", "mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs"])
        .arg(tmp.path())
        .output();
    if !probe.as_ref().map(|o| o.status.success()).unwrap_or(false) {
        crate::common::skip(format_args!("the fonts-hidden part: no private mount namespace here (needs root and unshare): {probe:?}"));
        return;
    }
    let out = plot(&hidden, true);
    assert_ne!(out.status.code(), Some(97), "the fonts were not hidden");
    assert!(out.status.success(), "plot with fonts hidden failed: {}", String::from_utf8_lossy(&out.stderr));
    let (a, b) = (std::fs::read(&seen).unwrap(), std::fs::read(&hidden).unwrap());
    assert!(a == b, "the plot differs when the system fonts are hidden");
    let dec = png::Decoder::new(std::io::Cursor::new(&a));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.line_size / info.width as usize;
    // the title band (top 40 rows): only text is drawn there
    let dark = (0..40 * info.line_size).step_by(ch).filter(|&i| buf[i] < 100 && buf[i + 1] < 100 && buf[i + 2] < 100).count();
    assert!(dark > 200, "the title band has only {dark} dark pixels: no text drawn");
}

/// `.ci/run` first runs the README's demo on a fresh machine (`fresh-machine.sh`), then the
/// install scripts, then the README's test command, in that order; and the script it names exists
/// beside the repository when the shared folder is there.
#[test]
fn ci_runs_the_fresh_machine_demo_first() {
    let run = std::fs::read_to_string(repo().join(".ci/run")).unwrap();
    let at = |pat: &str| run.lines().position(|l| l.trim() == pat).unwrap_or_else(|| panic!(".ci/run has no line `{pat}`"));
    assert!(run.contains("FRESH=../shared/tools/fresh-machine.sh"));
    let (fresh, install, test) = (at("bash \"$FRESH\""), at("bash \"$s\""), at("cargo test --release"));
    assert!(fresh < install && install < test, "order: fresh {fresh}, install {install}, test {test}");
    let script = repo().join("../shared/tools/fresh-machine.sh");
    if script.exists() {
        let s = std::fs::read_to_string(&script).unwrap();
        assert!(s.contains("cargo run --release -- demo"), "fresh-machine.sh no longer runs the README's demo");
    } else {
        // ../shared is outside the repository: a skip in every mode, as for `shared_data`
        eprintln!("SKIPPED (shared tools): the script check: {} is absent", script.display());
    }
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    assert!(readme.contains("cargo run --release -- demo"), "README's demo command changed: update fresh-machine.sh and .ci/run");
}

/// `.ci/debian-sources.sh` (used by install-meshlab.sh) takes its deb-src lines from the apt
/// configuration it is given: a fake mirror (an `APT_CONFIG` whose sources name
/// `mirror.example.invalid`, with downloaded lists for its main archive and security archive)
/// gives that mirror's main archive and nothing else; no archive is an error naming the cause.
#[test]
fn meshlab_sources_follow_the_machines_apt_mirror() {
    if Command::new("apt-get").arg("--version").output().is_err() {
        crate::common::skip(format_args!("apt-get is absent"));
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let lists = t.join("lists");
    std::fs::create_dir_all(lists.join("partial")).unwrap();
    let m = "mirror.example.invalid";
    std::fs::write(
        t.join("sources.list"),
        format!("deb http://{m}/debian bookworm main\ndeb http://{m}/debian-security bookworm-security main\n"),
    )
    .unwrap();
    for (repo_, suite, label) in [("debian", "bookworm", "Debian"), ("debian-security", "bookworm-security", "Debian-Security")] {
        let stem = format!("{m}_{repo_}_dists_{suite}");
        let release =
            format!("Origin: Debian\nLabel: {label}\nSuite: {suite}\nCodename: bookworm\nComponents: main\nArchitectures: amd64\n");
        std::fs::write(lists.join(format!("{stem}_InRelease")), release).unwrap();
        std::fs::write(lists.join(format!("{stem}_main_binary-amd64_Packages")), "").unwrap();
    }
    let conf = |sources: &Path| {
        let c = t.join(format!("apt-{}.conf", sources.file_name().unwrap().to_string_lossy()));
        let text = format!(
            "Dir::Etc::SourceList \"{}\";\nDir::Etc::SourceParts \"/dev/null\";\nDir::State::Lists \"{}\";\nAPT::Architecture \"amd64\";\n",
            sources.display(),
            lists.display()
        );
        std::fs::write(&c, text).unwrap();
        c
    };
    let script = repo().join(".ci/debian-sources.sh");
    let out =
        Command::new("bash").arg(&script).args(["sid", "bookworm"]).env("APT_CONFIG", conf(&t.join("sources.list"))).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        format!("deb-src http://{m}/debian/ sid main\ndeb-src http://{m}/debian/ bookworm main\n")
    );
    // the script names no archive host of its own
    let text = std::fs::read_to_string(&script).unwrap() + &std::fs::read_to_string(repo().join(".ci/install-meshlab.sh")).unwrap();
    assert!(!text.contains("deb.debian.org"), "a fixed archive host is back in the MeshLab source setup");
}

/// The first ```sh block of `doc` that contains `needle`.
fn doc_block(doc: &str, needle: &str) -> String {
    let text = std::fs::read_to_string(repo().join(doc)).unwrap();
    let mut blocks = text.split("```sh\n").skip(1).map(|b| b.split("```").next().unwrap().to_string());
    blocks.find(|b| b.contains(needle)).unwrap_or_else(|| panic!("{doc} has no sh block with `{needle}`"))
}

/// docs/blender.md's "Package an add-on by hand" commands, run as written (the folder `/tmp/pkg`
/// becomes a temporary one, `target/release/libshgrain.so` this run's library, the venv root
/// `$SHGRAIN_VENVS` when set; the `cargo build` line is what this test binary already is):
/// both packages are made and the extension validates.
#[test]
fn blender_packaging_commands_in_the_docs_run_as_written() {
    let py = PathBuf::from(venvs()).join("bpy/bin/python");
    if !py.exists() {
        crate::common::skip(format_args!("{} is absent (run .ci/install-blender.sh)", py.display()));
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let pkg = tmp.path().join("pkg");
    let block = doc_block("docs/blender.md", "blender_ext.py");
    let script: String = block
        .lines()
        .filter(|l| !l.starts_with("cargo build"))
        .map(|l| {
            l.replace("/tmp/pkg", &pkg.display().to_string())
                .replace("target/release/libshgrain.so", &library().display().to_string())
                .replace("/opt/shgrain-venvs", &venvs())
        })
        .collect::<Vec<_>>()
        .join("\n");
    let out = Command::new("bash").args(["-euo", "pipefail", "-c", &script]).current_dir(repo()).env("HOME", tmp.path()).output().unwrap();
    assert!(out.status.success(), "{script}\n{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    for z in ["shgrain_blender-legacy.zip", "shgrain_blender-ext.zip"] {
        assert!(pkg.join(z).metadata().map(|m| m.len() > 100_000).unwrap_or(false), "{z} was not made");
    }
}

/// docs/meshlab.md's cmake line for the pymeshlab host, run as written up to the configure step
/// (its `PY=` line with `$SHGRAIN_VENVS` when set; `-B build` becomes a temporary folder,
/// `$PWD/target/release` this run's library folder): `MESHLAB_COMMON_DIR` then names the
/// folder holding pymeshlab's libmeshlab-common.so (plain `python` gave `/lib`).
#[test]
fn meshlab_cmake_line_in_the_docs_finds_pymeshlab() {
    let block = doc_block("docs/meshlab.md", "MESHLAB_COMMON_DIR=$(");
    let lines: Vec<String> = block.lines().map(|l| l.replace("/opt/shgrain-venvs", &venvs())).collect();
    let py_line = lines.iter().find(|l| l.starts_with("PY=")).expect("docs/meshlab.md sets PY");
    let py = py_line.trim_start_matches("PY=").split_whitespace().next().unwrap().to_string();
    let has_pymeshlab = Command::new(&py).args(["-c", "import pymeshlab"]).output().map(|o| o.status.success()).unwrap_or(false);
    let has_tools = ["cmake", "g++"].iter().all(|t| Command::new(t).arg("--version").output().is_ok());
    if !has_pymeshlab || !has_tools {
        crate::common::skip(format_args!("{py} with pymeshlab, cmake or g++ is absent (run .ci/install-meshlab.sh)"));
        return;
    }
    let start = lines.iter().position(|l| l.starts_with("cmake ")).unwrap();
    let end = start + lines[start..].iter().position(|l| !l.trim_end().ends_with('\\')).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let lib_dir = library().parent().unwrap().display().to_string();
    let cmake = lines[start..=end]
        .join("\n")
        .replace(" -B build ", &format!(" -B {}/build ", tmp.path().display()))
        .replace("$PWD/target/release", &lib_dir);
    let script = format!("{py_line}\n{cmake}");
    let out = Command::new("bash").args(["-euo", "pipefail", "-c", &script]).current_dir(repo()).output().unwrap();
    let cache = std::fs::read_to_string(tmp.path().join("build/CMakeCache.txt")).unwrap_or_default();
    let common = cache.lines().find_map(|l| l.strip_prefix("MESHLAB_COMMON_DIR:PATH=")).unwrap_or("").to_string();
    assert!(
        Path::new(&common).join("libmeshlab-common.so").exists(),
        "MESHLAB_COMMON_DIR={common:?}\n{script}\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "cmake configure failed:\n{}", String::from_utf8_lossy(&out.stderr));
}
