//! The facts the hosts type again, checked against the library: the ABI number each host
//! expects, the C structs the ctypes layers declare field by field (they allocate them, so
//! they cannot read them from a table), and the DEM formats the Blender panel labels. Plain
//! text reading: no compiler or Python needed, so these never skip.

use super::root;

/// The `NAME = <number>` assignment of a Python file (`ABI_VERSION = 1`).
fn python_number(src: &str, name: &str) -> Option<u32> {
    src.lines().find_map(|l| l.strip_prefix(name)?.trim_start().strip_prefix('=')?.split('#').next()?.trim().parse().ok())
}

/// The fields of `typedef struct NAME { ... } NAME;` in the header, as `(field, ctypes type)`
/// with arrays as `c_double * 3`, in declaration order.
fn c_struct(header: &str, name: &str) -> Vec<(String, String)> {
    let open = format!("typedef struct {name} {{");
    let body = header.split(&open).nth(1).unwrap_or_else(|| panic!("include/shgrain.h has no struct {name}"));
    let body = body.split(&format!("}} {name};")).next().unwrap();
    let mut out = Vec::new();
    let mut in_comment = false;
    for l in body.lines().map(str::trim) {
        if l.starts_with("/*") {
            in_comment = !l.ends_with("*/");
            continue;
        }
        if in_comment {
            in_comment = !l.ends_with("*/");
            continue;
        }
        let Some(decl) = l.strip_suffix(';') else { continue };
        let (ty, field) = decl.rsplit_once(' ').unwrap_or_else(|| panic!("struct {name}: cannot read {l:?}"));
        let ct = match ty {
            "double" => "c_double",
            "uint32_t" => "c_uint32",
            "uint64_t" => "c_uint64",
            "int32_t" => "c_int32",
            "size_t" => "c_size_t",
            "bool" => "c_bool",
            other => panic!("struct {name}: field {field} has type {other}, which this test does not map to ctypes"),
        };
        match field.split_once('[') {
            Some((f, n)) => out.push((f.to_string(), format!("{ct} * {}", n.trim_end_matches(']')))),
            None => out.push((field.to_string(), ct.to_string())),
        }
    }
    out
}

/// The `_fields_` of `class NAME(ctypes.Structure)` in a Python file, as `(field, type)` with
/// the `ctypes.` prefix dropped.
fn py_struct(src: &str, class: &str, file: &str) -> Vec<(String, String)> {
    let body = src.split(&format!("class {class}(ctypes.Structure):")).nth(1).unwrap_or_else(|| panic!("{file}: no class {class}"));
    let fields = body.split("_fields_ = [").nth(1).unwrap_or_else(|| panic!("{file}: {class} has no _fields_"));
    let fields = fields.split(']').next().unwrap();
    fields
        .split('(')
        .skip(1)
        .map(|f| {
            let (name, ty) = f.split_once(',').unwrap_or_else(|| panic!("{file}: {class}: cannot read ({f}"));
            (name.trim().trim_matches('"').to_string(), ty.split(')').next().unwrap().trim().replace("ctypes.", ""))
        })
        .collect()
}

/// The ABI number: the library's `SHG_ABI_VERSION`, the generated header's define (checked by
/// `version_macros_string_and_abi_agree_with_cargo_toml`), the Blender add-on's compile-time
/// expectation `ABI_VERSION` (its own number: a test, not a read, is right there) and the
/// ctypes test (which reads the header's define instead of a copy).
#[test]
fn every_host_expects_the_library_abi_number() {
    let abi = shgrain::ffi::SHG_ABI_VERSION;
    assert_eq!(shgrain::ffi::shg_abi_version(), abi);
    let native = std::fs::read_to_string(root().join("blender-addon/shgrain_blender/_native.py")).unwrap();
    assert_eq!(
        python_number(&native, "ABI_VERSION"),
        Some(abi),
        "blender-addon/shgrain_blender/_native.py: ABI_VERSION differs from SHG_ABI_VERSION {abi}: update the add-on to the new ABI"
    );
    for f in ["tests/ffi/ctypes_fit.py", "tests/ffi/meshlab_oracle.py"] {
        let src = std::fs::read_to_string(root().join(f)).unwrap();
        for name in ["ABI", "ABI_VERSION", "SHG_ABI_VERSION"] {
            assert_eq!(python_number(&src, name), None, "{f}: keeps its own ABI number {name}; read the header's SHG_ABI_VERSION");
        }
    }
}

/// Every C struct a ctypes layer declares has the header's fields, in order, with the same
/// types and array lengths (a drifted layout makes the library write past a Python buffer).
#[test]
fn ctypes_structs_match_the_header() {
    let header = std::fs::read_to_string(root().join("include/shgrain.h")).unwrap();
    let cases = [
        ("blender-addon/shgrain_blender/_native.py", "Measures", "shg_measures"),
        ("blender-addon/shgrain_blender/_native.py", "Frame", "shg_frame"),
        ("blender-addon/shgrain_blender/_native.py", "Descriptors", "shg_descriptors"),
        ("blender-addon/shgrain_blender/_native.py", "ClumpQuality", "shg_clump_quality"),
        ("tests/ffi/ctypes_fit.py", "Frame", "shg_frame"),
        ("tests/ffi/meshlab_oracle.py", "Measures", "shg_measures"),
    ];
    let mut seen = std::collections::HashSet::new();
    for (file, class, c) in cases {
        let src = std::fs::read_to_string(root().join(file)).unwrap();
        let want = c_struct(&header, c);
        assert!(want.len() >= 3, "struct {c}: read only {want:?}");
        assert_eq!(py_struct(&src, class, file), want, "{file}: class {class} differs from the header's {c}");
        seen.insert((file, class));
    }
    // every ctypes struct of these files is in the table above
    for file in ["blender-addon/shgrain_blender/_native.py", "tests/ffi/ctypes_fit.py", "tests/ffi/meshlab_oracle.py"] {
        let src = std::fs::read_to_string(root().join(file)).unwrap();
        for l in src.lines().filter(|l| l.contains("(ctypes.Structure)")) {
            let class = l.trim_start_matches("class ").split('(').next().unwrap();
            assert!(seen.contains(&(file, class)), "{file}: class {class} is not checked against the header here");
        }
    }
}

/// The Blender panel labels DEM formats by name (`settings.py`'s `_DEM_LABELS`; the menu itself
/// comes from the library's table): every label names a format of the library, and every
/// format of the library has a label.
#[test]
fn blender_dem_labels_are_the_library_formats() {
    let src = std::fs::read_to_string(root().join("blender-addon/shgrain_blender/settings.py")).unwrap();
    let block = src.split("_DEM_LABELS = {").nth(1).expect("settings.py has _DEM_LABELS").split('}').next().unwrap();
    let keys: Vec<&str> = block.lines().filter_map(|l| l.trim().strip_prefix('"')?.split('"').next()).collect();
    let lib: Vec<&str> = shgrain::dem::Format::ALL.iter().map(|f| f.name()).collect();
    assert_eq!(keys, lib, "blender-addon/shgrain_blender/settings.py: _DEM_LABELS differs from the library's DEM formats");
}
