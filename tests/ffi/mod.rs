//! Tests of the C ABI from outside: the committed header (drift, C89/C++17, versions), the C
//! test program under valgrind, the C and C++ examples, the Python ctypes test and the oracle
//! comparisons against OpenMesh and MeshLab. Each external tool that is absent makes its test
//! print `SKIPPED: <why>` and return (`.ci/install-ffi.sh` installs them all).

mod fixtures;
mod hosts;
mod meshlab;
mod openmesh;

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The folder holding the `libshgrain.so` built for this test run: `target/<profile>/deps/`,
/// beside the test executable. (`cargo test` rebuilds the cdylib there; only `cargo build`
/// copies it up to `target/<profile>/`, so that copy may be stale or absent.)
fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe.parent().expect("target/<profile>/deps").to_path_buf();
    assert!(
        dir.join("libshgrain.so").exists(),
        "{} is missing: the cdylib is built with the crate (crate-type cdylib in Cargo.toml)",
        dir.join("libshgrain.so").display()
    );
    dir
}

/// Whether a program can be started (`prog --version` runs).
fn have(prog: &str) -> bool {
    Command::new(prog).arg("--version").output().map(|o| o.status.success()).unwrap_or(false)
}

/// Runs a command, panicking with its output when it fails; returns stdout.
fn run_ok(cmd: &mut Command, what: &str) -> String {
    let o = cmd.output().unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{what} failed ({}):\n--- stdout\n{out}\n--- stderr\n{err}", o.status);
    out
}

/// Compiles C or C++ sources against the header and the library into `exe`, with an rpath
/// so that it runs from the build folder. `extra` are more flags (standard, libraries).
fn compile(compiler: &str, sources: &[PathBuf], exe: &Path, extra: &[&str]) {
    let lib = lib_dir();
    let mut c = Command::new(compiler);
    c.args(["-Wall", "-Wextra", "-Werror", "-g"])
        .arg(format!("-I{}", root().join("include").display()))
        .arg(format!("-I{}", root().join("cpp/include").display()))
        .args(sources)
        .arg("-o")
        .arg(exe)
        .arg(format!("-L{}", lib.display()))
        .arg("-lshgrain")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .args(extra);
    run_ok(&mut c, &format!("{compiler} {:?}", sources));
}

/// The value of `#define NAME value` in the committed header.
fn header_define(header: &str, name: &str) -> String {
    header
        .lines()
        .find_map(|l| l.strip_prefix(&format!("#define {name} ")))
        .unwrap_or_else(|| panic!("#define {name} not in include/shgrain.h"))
        .trim()
        .to_string()
}

/// The `[package.metadata.shgrain] abi` number of Cargo.toml.
fn cargo_abi() -> u32 {
    let toml = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let sec = toml.split("[package.metadata.shgrain]").nth(1).expect("[package.metadata.shgrain] in Cargo.toml");
    let line = sec.lines().find(|l| l.trim_start().starts_with("abi")).expect("abi = N");
    line.split('=').nth(1).unwrap().trim().parse().expect("abi is a number")
}

#[test]
fn version_macros_string_and_abi_agree_with_cargo_toml() {
    let header = std::fs::read_to_string(root().join("include/shgrain.h")).unwrap();
    let v = env!("CARGO_PKG_VERSION");
    let parts: Vec<&str> = v.split('.').collect();
    assert_eq!(header_define(&header, "SHG_VERSION_MAJOR"), parts[0], "major");
    assert_eq!(header_define(&header, "SHG_VERSION_MINOR"), parts[1], "minor");
    assert_eq!(header_define(&header, "SHG_VERSION_PATCH"), parts[2].split('-').next().unwrap(), "patch");
    // SAFETY: static NUL-terminated string.
    let rt = unsafe { std::ffi::CStr::from_ptr(shgrain::ffi::shg_version()) }.to_str().unwrap().to_string();
    assert_eq!(rt, v, "runtime version string");
    let abi = cargo_abi();
    assert_eq!(header_define(&header, "SHG_ABI_VERSION"), abi.to_string(), "header ABI");
    assert_eq!(shgrain::ffi::shg_abi_version(), abi, "runtime ABI");
}

#[test]
fn header_is_up_to_date() {
    let bin = ["cbindgen".to_string(), format!("{}/.cargo/bin/cbindgen", std::env::var("HOME").unwrap_or_default())]
        .into_iter()
        .find(|b| have(b));
    let Some(bin) = bin else {
        crate::common::skip(format_args!("cbindgen is not installed (.ci/install-ffi.sh installs 0.29.0)"));
        return;
    };
    let ver = run_ok(Command::new(&bin).arg("--version"), "cbindgen --version");
    assert_eq!(ver.trim(), "cbindgen 0.29.0", "the header is generated with the pinned cbindgen 0.29.0");
    let dir = tempfile::tempdir().unwrap();
    let fresh = dir.path().join("shgrain.h");
    run_ok(
        Command::new(&bin).current_dir(root()).args(["--quiet", "--config", "cbindgen.toml", "--output"]).arg(&fresh).arg("src/ffi/mod.rs"),
        "cbindgen",
    );
    let committed = std::fs::read_to_string(root().join("include/shgrain.h")).unwrap();
    let generated = std::fs::read_to_string(&fresh).unwrap();
    assert!(
        committed == generated,
        "include/shgrain.h differs from what cbindgen makes of src/ffi; regenerate it with\n  \
         cbindgen --config cbindgen.toml --output include/shgrain.h src/ffi/mod.rs"
    );
}

#[test]
fn header_compiles_as_c89_and_cpp17() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("h.c");
    // Included twice: the include guard and the extern "C" block must nest.
    std::fs::write(
        &src,
        "#include \"shgrain.h\"\n#include \"shgrain.h\"\nint main(void) { return shg_abi_version() == SHG_ABI_VERSION ? 0 : 1; }\n",
    )
    .unwrap();
    let cpp = dir.path().join("h.cpp");
    std::fs::copy(&src, &cpp).unwrap();
    let inc = format!("-I{}", root().join("include").display());
    for (cc, std, file) in [("gcc", "-std=c89", &src), ("g++", "-std=c++17", &cpp)] {
        if !have(cc) {
            crate::common::skip(format_args!("{cc} is absent"));
            continue;
        }
        run_ok(
            Command::new(cc).args([std, "-pedantic", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", &inc]).arg(file),
            &format!("{cc} {std} include/shgrain.h"),
        );
    }
}

#[test]
fn c_test_program_under_valgrind() {
    if !have("cc") {
        crate::common::skip(format_args!("no C compiler (cc)"));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("test_shgrain");
    compile("cc", &[root().join("tests/c/test_shgrain.c")], &exe, &["-std=c99", "-D_DEFAULT_SOURCE", "-lpthread", "-lm"]);
    run_counted(&exe, &[dir.path().as_os_str()], "tests/c/test_shgrain.c");
}

/// Runs a test program (under valgrind when present) and checks its "N passed, 0 failed".
fn run_counted(exe: &Path, args: &[&std::ffi::OsStr], what: &str) {
    let mut cmd = if have("valgrind") {
        let mut c = Command::new("valgrind");
        // "possibly lost" is reported but not an error: the library's parallel functions start
        // rayon's global worker pool, whose threads live until the process exits by design,
        // and glibc hands them cached thread stacks whose TLS blocks valgrind then calls
        // "possibly lost" (576 bytes, allocated by the C test's own pthread_create). Definite
        // and indirect leaks fail the test.
        c.args(["--leak-check=full", "--error-exitcode=1", "--errors-for-leak-kinds=definite,indirect", "-q"]).arg(exe);
        c
    } else {
        crate::common::skip(format_args!("the valgrind part of {what}: valgrind is absent"));
        Command::new(exe)
    };
    cmd.args(args).env("RUST_BACKTRACE", "0");
    let out = run_ok(&mut cmd, what);
    let last = out.lines().last().unwrap_or("");
    assert!(last.ends_with(" passed, 0 failed") && !last.starts_with("0 "), "{what} summary: {last}");
}

#[test]
fn cpp_layer_test_under_valgrind() {
    if !have("g++") {
        crate::common::skip(format_args!("g++ is absent"));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("test_shgrain_cpp");
    compile("g++", &[root().join("tests/cpp/test_shgrain.cpp")], &exe, &["-std=c++17", "-pedantic"]);
    run_counted(&exe, &[], "tests/cpp/test_shgrain.cpp");
}

/// The README's C and C++ examples compile (C89 / C++17, warnings as errors) and run.
#[test]
fn readme_examples_compile_and_run() {
    let dir = tempfile::tempdir().unwrap();
    for (cc, std, src, expect) in [
        ("cc", "-std=c89", "examples/c/fit_sphere.c", "c0 = 3.54"),
        ("g++", "-std=c++17", "examples/cpp/fit_ellipsoid.cpp", "semi-axes 0.99"),
    ] {
        if !have(cc) {
            crate::common::skip(format_args!("{cc} is absent"));
            continue;
        }
        let exe = dir.path().join(Path::new(src).file_stem().unwrap());
        compile(cc, &[root().join(src)], &exe, &[std, "-pedantic"]);
        let out = run_ok(&mut Command::new(&exe), src);
        assert!(out.contains(expect), "{src} printed {out:?}, expected {expect:?}");
    }
}

/// Plain Python (no Blender, no numpy) loads the library through ctypes and fits a mesh.
#[test]
fn python_ctypes_loads_the_library_and_fits_a_mesh() {
    if !have("python3") {
        crate::common::skip(format_args!("python3 is absent"));
        return;
    }
    let lib = lib_dir().join("libshgrain.so");
    let out = run_ok(Command::new("python3").arg(root().join("tests/ffi/ctypes_fit.py")).arg(&lib), "tests/ffi/ctypes_fit.py");
    let last = out.lines().last().unwrap_or("");
    assert!(last.ends_with(" passed, 0 failed") && !last.starts_with("0 "), "ctypes summary: {last}");
}

/// The ABI calls the one core: a stone read, triaged and fitted through the C functions gives
/// the same bytes as the Rust API (`io::mesh::read_mesh` → `outer_shell` → `fit_mesh`).
#[test]
fn abi_fit_of_a_stone_is_the_rust_fit_bit_for_bit() {
    use shgrain::ffi::{coeffs::*, fit::*, mesh::*, triage::*, SHG_OK};
    let Some(stones) = crate::common::shared_data("stones") else { return };
    let path = stones.join("stone-3.stl"); // inside out: triage turns it outward
    let cpath = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    let (mut m, mut shell, mut opts, mut fit, mut c) =
        (std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut());
    assert_eq!(shg_mesh_read(cpath.as_ptr(), &mut m), SHG_OK);
    assert_eq!(shg_mesh_outer_shell(m, std::ptr::null(), &mut shell), SHG_OK);
    assert_eq!(shg_fit_options_new(&mut opts), SHG_OK);
    assert_eq!(shg_fit_options_set_lmax(opts, 12), SHG_OK);
    assert_eq!(shg_fit_options_set_lanczos(opts, 8), SHG_OK);
    assert_eq!(shg_fit_mesh(shell, opts, &mut fit), SHG_OK);
    assert_eq!(shg_fit_coeffs(fit, &mut c), SHG_OK);
    let mut via_abi = vec![0.0; shg_coeffs_len(c)];
    assert_eq!(shg_coeffs_copy_into(c, via_abi.as_mut_ptr(), via_abi.len()), SHG_OK);
    shg_coeffs_free(c);
    shg_fit_free(fit);
    shg_fit_options_free(opts);
    shg_mesh_free(shell);
    shg_mesh_free(m);

    let mesh = shgrain::io::mesh::read_mesh(&path).unwrap();
    let (shell, _) = shgrain::mesh::triage::outer_shell(&mesh, &Default::default()).unwrap();
    let o = shgrain::fit::FitOptions { lmax: 12, lanczos: Some(8), ..Default::default() };
    let rust = shgrain::fit::fit_mesh(&shell, &o).unwrap();
    assert_eq!(via_abi.len(), 169);
    assert!(via_abi.iter().zip(&rust.coeffs.values).all(|(a, b)| a.to_bits() == b.to_bits()), "ABI and Rust fits differ");
}

/// Every function the header declares is called by the C test program (so the ABI cannot grow
/// a function that the valgrind-checked test never exercises).
#[test]
fn c_test_calls_every_exported_function() {
    let header = std::fs::read_to_string(root().join("include/shgrain.h")).unwrap();
    let test = std::fs::read_to_string(root().join("tests/c/test_shgrain.c")).unwrap();
    let mut names = Vec::new();
    for line in header.lines() {
        // Declarations start at column 0 with the return type: `shg_status shg_mesh_new(...`.
        if line.starts_with(' ') || line.starts_with('#') || line.starts_with('/') || line.starts_with('}') {
            continue;
        }
        if let Some(open) = line.find('(') {
            if let Some(name) = line[..open].split([' ', '*']).next_back() {
                if name.starts_with("shg_") {
                    names.push(name.to_string());
                }
            }
        }
    }
    assert!(names.len() >= 60, "found only {} functions in the header", names.len());
    let missing: Vec<&String> = names.iter().filter(|n| !test.contains(&format!("{n}("))).collect();
    assert!(missing.is_empty(), "tests/c/test_shgrain.c never calls {missing:?}");
}

/// The ABI's model fit, sampling, clumps and DEM export run the commands' own code: the same
/// bytes as `shgrain model fit`, `sample`, `clump` and `export-dem` with the same options.
#[test]
fn abi_model_sample_clump_and_dem_give_the_commands_bytes() {
    use shgrain::ffi::{clump::*, dem::*, mesh::*, model::*, population::*, triage::shg_mesh_outer_shell, SHG_OK};
    use std::ffi::CString;
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n);
    let c = |q: &Path| CString::new(q.to_str().unwrap()).unwrap();
    let cli = |args: &[&str]| {
        run_ok(Command::new(crate::common::shgrain_bin()).args(args).current_dir(d.path()), &format!("shgrain {}", args.join(" ")));
    };
    cli(&["manufacture", "prolate", "-n", "40", "--seed", "3", "--lmax", "8", "-o", "pop.csv"]);
    cli(&["model", "fit", "pop.csv", "--model", "kde", "--components", "3", "--seed", "5", "-o", "cli_model.json"]);
    cli(&["sample", "cli_model.json", "-n", "25", "--seed", "9", "-o", "cli_v.csv"]);

    let (mut pop, mut opts, mut model, mut virt) = (std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut());
    assert_eq!(shg_population_read(c(&p("pop.csv")).as_ptr(), &mut pop), SHG_OK);
    assert_eq!(shg_model_options_new(&mut opts), SHG_OK);
    assert_eq!(shg_model_options_set_kind(opts, SHG_MODEL_KDE), SHG_OK);
    assert_eq!(shg_model_options_set_components(opts, 3), SHG_OK);
    assert_eq!(shg_model_options_set_seed(opts, 5), SHG_OK);
    assert_eq!(shg_model_fit(pop, opts, &mut model), SHG_OK);
    assert_eq!(shg_model_write(model, c(&p("abi_model.json")).as_ptr()), SHG_OK);
    assert_eq!(shg_model_sample(model, 25, 9, &mut virt), SHG_OK);
    assert_eq!(shg_population_write(virt, c(&p("abi_v.csv")).as_ptr()), SHG_OK);
    shg_population_free(virt);
    shg_model_free(model);
    shg_model_options_free(opts);
    shg_population_free(pop);
    let same = |a: &str, b: &str| {
        if a.ends_with(".csv.json") {
            // the command's sidecar also records its batch run (fingerprint, CSV digest) that a
            // library call has no counterpart of: the conventions must agree
            let j = |f: &str| {
                serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(p(f)).unwrap()).unwrap()["conventions"].clone()
            };
            assert_eq!(j(a), j(b), "{a} and {b} record different conventions");
            return;
        }
        let (x, y) = (std::fs::read(p(a)).unwrap(), std::fs::read(p(b)).unwrap());
        assert!(x == y, "{a} and {b} differ ({} vs {} bytes)", x.len(), y.len());
    };
    same("cli_model.json", "abi_model.json");
    same("cli_v.csv", "abi_v.csv");
    same("cli_v.csv.json", "abi_v.csv.json");

    // clumps of a polyhedral ellipsoid, then LIGGGHTS and YADE inputs from the clump folder
    let mut g = shgrain::mesh::sphere::geodesic_sphere(8);
    for v in &mut g.positions {
        *v = [v[0], 1.4 * v[1], 2.0 * v[2]];
    }
    shgrain::io::mesh::write_mesh(&p("grain.stl"), &g).unwrap();
    cli(&["clump", "grain.stl", "--spheres", "6", "--voxels", "24", "-o", "cli_clumps"]);
    let (mut m, mut shell, mut co, mut cl) = (std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut());
    assert_eq!(shg_mesh_read(c(&p("grain.stl")).as_ptr(), &mut m), SHG_OK);
    assert_eq!(shg_mesh_outer_shell(m, std::ptr::null(), &mut shell), SHG_OK);
    assert_eq!(shg_clump_options_new(&mut co), SHG_OK);
    assert_eq!(shg_clump_options_set_spheres(co, 6), SHG_OK);
    assert_eq!(shg_clump_options_set_voxels(co, 24), SHG_OK);
    assert_eq!(shg_mesh_clump(shell, co, &mut cl), SHG_OK);
    std::fs::create_dir(p("abi_clumps")).unwrap();
    assert_eq!(shg_clump_write(cl, 0, c(&p("abi_clumps/grain.txt")).as_ptr()), SHG_OK);
    same("cli_clumps/grain.txt", "abi_clumps/grain.txt");
    for (fmt, code, file) in [("liggghts", SHG_DEM_LIGGGHTS, "in.liggghts"), ("yade", SHG_DEM_YADE, "yade_run.py")] {
        cli(&["export-dem", "--format", fmt, "cli_clumps", "-o", &format!("cli_{fmt}"), "--assembly", "6", "--seed", "2"]);
        let (mut dopt, mut files) = (std::ptr::null_mut(), 0usize);
        assert_eq!(shg_dem_options_new(&mut dopt), SHG_OK);
        assert_eq!(shg_dem_options_set_format(dopt, code), SHG_OK);
        assert_eq!(shg_dem_options_set_assembly(dopt, 6), SHG_OK);
        assert_eq!(shg_dem_options_set_seed(dopt, 2), SHG_OK);
        let out = p(&format!("abi_{fmt}"));
        assert_eq!(shg_dem_export_folder(c(&p("abi_clumps")).as_ptr(), dopt, c(&out).as_ptr(), &mut files), SHG_OK);
        same(&format!("cli_{fmt}/{file}"), &format!("abi_{fmt}/{file}"));
        // from the clump handle (full-precision spheres, where the folder route reads the
        // file's 13 digits): the same script, numbers equal to 1e-9 relative (1e-12 absolute near zero)
        let close = |a: &str, b: &str| {
            let (x, y) = (std::fs::read_to_string(p(a)).unwrap(), std::fs::read_to_string(p(b)).unwrap());
            let tx: Vec<&str> = x.split(|ch: char| ch.is_whitespace() || "[](),=*".contains(ch)).collect();
            let ty: Vec<&str> = y.split(|ch: char| ch.is_whitespace() || "[](),=*".contains(ch)).collect();
            assert_eq!(tx.len(), ty.len(), "{a} and {b} have different token counts");
            for (u, v) in tx.iter().zip(&ty) {
                match (u.parse::<f64>(), v.parse::<f64>()) {
                    (Ok(f), Ok(g)) => assert!((f - g).abs() <= 1e-9 * f.abs().max(g.abs()) + 1e-12, "{a}: {u} vs {v}"),
                    _ => assert_eq!(u, v, "{a} vs {b}"),
                }
            }
        };
        let name = CString::new("grain").unwrap();
        let (clumps, names) = ([cl as *const shg_clump], [name.as_ptr()]);
        let out2 = p(&format!("abi_handle_{fmt}"));
        assert_eq!(shg_dem_export(clumps.as_ptr(), names.as_ptr(), 1, dopt, c(&out2).as_ptr(), &mut files), SHG_OK);
        close(&format!("cli_{fmt}/{file}"), &format!("abi_handle_{fmt}/{file}"));
        shg_dem_options_free(dopt);
    }
    shg_clump_free(cl);
    shg_clump_options_free(co);
    shg_mesh_free(shell);
    shg_mesh_free(m);
}

/// One `kind \t key \t value` table as a host prints it (tests/cpp/list_tables.cpp,
/// tests/ffi/list_tables.py).
fn host_table(out: &str, kind: &str) -> Vec<(String, String)> {
    out.lines()
        .filter_map(|l| {
            let mut f = l.split('\t');
            (f.next() == Some(kind)).then(|| (f.next().unwrap_or("").to_string(), f.next().unwrap_or("").to_string()))
        })
        .collect()
}

/// The tables the library owns reach every host unchanged, and no host keeps a copy: the
/// descriptor columns (names, units, order) and the DEM formats (names, codes) as the CLI
/// writes them, as the C++ layer (and so the MeshLab filter) and the Blender add-on's ctypes
/// layer list them, and the defaults (describe's oversampling, fit's lmax and its range). A
/// host whose list differs from the library's fails here. Prints the table that
/// ARCHITECTURE.md's "Shared tables" section shows.
#[test]
fn hosts_list_the_library_tables() {
    use shgrain::dem::Format;
    use shgrain::descriptors::COLUMNS;
    let lib_cols: Vec<(String, String)> = COLUMNS.iter().map(|c| (c.name.to_string(), c.unit.to_string())).collect();
    let lib_dem: Vec<(String, String)> = Format::ALL.iter().enumerate().map(|(i, f)| (i.to_string(), f.name().to_string())).collect();
    let lib_defaults = [
        ("describe_oversampling", shgrain::descriptors::ShOptions::default().oversampling.to_string()),
        ("fit_lmax", shgrain::fit::FitOptions::default().lmax.to_string()),
        ("fit_lmax_max", shgrain::fit::LMAX_MAX.to_string()),
    ];

    // the command line: describe's header, export-dem's --format choices
    let header = shgrain::io::descriptors::header();
    let cli_cols: Vec<&str> = header.split(',').skip(2).collect();
    assert_eq!(cli_cols, lib_cols.iter().map(|c| c.0.as_str()).collect::<Vec<_>>(), "shgrain describe's header");
    let help = run_ok(Command::new(crate::common::shgrain_bin()).args(["export-dem", "--help"]), "shgrain export-dem --help");
    let values = help.split("[possible values: ").nth(1).and_then(|s| s.split(']').next()).expect("export-dem --help lists --format");
    assert_eq!(values.split(", ").collect::<Vec<_>>(), Format::ALL.map(Format::name), "export-dem --format");

    // the C++ layer (the MeshLab filter's only way to the library)
    let mut hosts: Vec<(&str, String)> = Vec::new();
    if have("g++") {
        let dir = tempfile::tempdir().unwrap();
        let exe = dir.path().join("list_tables");
        compile("g++", &[root().join("tests/cpp/list_tables.cpp")], &exe, &["-std=c++17", "-pedantic"]);
        hosts.push(("C++ (shgrain.hpp, MeshLab filter)", run_ok(&mut Command::new(&exe), "list_tables")));
    } else {
        crate::common::skip("g++ is absent (the C++ host table)");
    }
    // the Blender add-on's ctypes layer (plain Python with numpy; no Blender needed)
    let py = PathBuf::from(std::env::var("SHGRAIN_VENVS").unwrap_or_else(|_| "/opt/shgrain-venvs".into())).join("oracle/bin/python");
    if py.exists() {
        let lib = lib_dir().join("libshgrain.so");
        let out = run_ok(Command::new(&py).arg(root().join("tests/ffi/list_tables.py")).arg(&lib), "tests/ffi/list_tables.py");
        // the keys Fit SH stores are `<repr>_<column>` of the library's columns, in its order
        let fit_keys: Vec<String> = host_table(&out, "fit").into_iter().map(|(k, _)| k).filter(|k| k.starts_with("sh_")).collect();
        let want: Vec<String> = lib_cols.iter().map(|c| format!("sh_{}", c.0)).collect();
        assert_eq!(fit_keys, want, "the Blender add-on's Fit SH keys");
        hosts.push(("Python (_native.py, Blender add-on)", out));
    } else {
        crate::common::skip(format_args!("{} is absent (the Python host table; .ci/install-oracle.sh makes it)", py.display()));
    }
    for (host, out) in &hosts {
        assert_eq!(host_table(out, "descriptor"), lib_cols, "{host}: descriptor columns");
        assert_eq!(host_table(out, "dem"), lib_dem, "{host}: DEM formats");
        let defaults = host_table(out, "default");
        for (k, v) in &lib_defaults {
            let got = defaults.iter().find(|(dk, _)| dk == k).map(|(_, dv)| dv.as_str());
            let same = got.and_then(|g| g.parse::<f64>().ok()) == v.parse::<f64>().ok();
            assert!(same, "{host}: default {k} is {got:?}, the library's is {v}");
        }
        if host.starts_with("C++") {
            assert!(
                defaults.contains(&("coeffs_descriptors_is_library_default".into(), "1".into())),
                "{host}: Coeffs::descriptors() default"
            );
        }
    }

    // no host keeps its own copy: CSV column names that only the table has (the C struct's
    // fields, which the ctypes layer declares, are `inscribed_center`, `mean_h`, ...)
    for f in [
        "cpp/include/shgrain.hpp",
        "meshlab-filter/filter_shgrain.cpp",
        "blender-addon/shgrain_blender/_native.py",
        "blender-addon/shgrain_blender/operators.py",
        "blender-addon/shgrain_blender/ui.py",
        "blender-addon/shgrain_blender/settings.py",
    ] {
        let text = std::fs::read_to_string(root().join(f)).unwrap();
        for copy in ["\"inscribed_cz\"", "\"mean_H\"", "\"mercurydpm\": 4", "oversampling = 4.0", "oversampling=3.0"] {
            assert!(!text.contains(copy), "{f} holds its own copy of a library table ({copy}): read it from the library");
        }
    }

    // the listing (ARCHITECTURE.md, "Shared tables")
    let mut md = String::from("| descriptor | unit | C ABI index | `describe` CSV column |");
    for (h, _) in &hosts {
        md.push_str(&format!(" {h} |"));
    }
    md.push_str(&format!("\n|{}\n", " --- |".repeat(4 + hosts.len())));
    for (i, (n, u)) in lib_cols.iter().enumerate() {
        md.push_str(&format!("| {n} | {u} | {i} | {} |", i + 3));
        for _ in &hosts {
            md.push_str(" ✓ |");
        }
        md.push('\n');
    }
    md.push_str("\n| DEM format | `SHG_DEM_*` code |\n| --- | --- |\n");
    for (c, n) in &lib_dem {
        md.push_str(&format!("| {n} | {c} |\n"));
    }
    eprintln!("{md}");
}
