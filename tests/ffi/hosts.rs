//! The facts the hosts type again, checked against the library: the ABI number each host
//! expects, the C structs the ctypes layers declare field by field (they allocate them, so
//! they cannot read them from a table), the Blender add-on's ctypes function signatures, and
//! the DEM formats the Blender panel labels. Plain text reading: no compiler or Python needed,
//! so these never skip.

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

/// The Blender add-on's ctypes classes and the header structs they declare (checked field by
/// field in [`ctypes_structs_match_the_header`]).
const NATIVE_CLASSES: [(&str, &str); 4] =
    [("shg_measures", "Measures"), ("shg_frame", "Frame"), ("shg_descriptors", "Descriptors"), ("shg_clump_quality", "ClumpQuality")];

/// `text` without its `/* … */` and `// …` comments and preprocessor lines.
fn c_code(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("/*") {
        out.push_str(&rest[..i]);
        rest = rest[i..].split_once("*/").map_or("", |(_, r)| r);
    }
    out.push_str(rest);
    out.lines().map(|l| l.split("//").next().unwrap()).filter(|l| !l.trim_start().starts_with('#')).collect::<Vec<_>>().join("\n")
}

/// The function prototypes of a C header: name -> (return type, parameter declarations),
/// `(void)` as no parameter.
fn c_prototypes(header: &str) -> std::collections::BTreeMap<String, (String, Vec<String>)> {
    let mut out = std::collections::BTreeMap::new();
    for stmt in c_code(header).split(';') {
        let Some((before, args)) = stmt.split_once('(') else { continue };
        let before = &before[before.rfind(['{', '}']).map_or(0, |i| i + 1)..];
        let Some((_, name)) = before.trim().rsplit_once(|c: char| c.is_whitespace() || c == '*') else { continue };
        if !name.starts_with("shg_") {
            continue;
        }
        let ret = before.trim().strip_suffix(name).unwrap().trim().to_string();
        let args = args.rsplit_once(')').unwrap_or_else(|| panic!("include/shgrain.h: {name}: no closing parenthesis")).0;
        let params: Vec<String> = args.split(',').map(|a| a.split_whitespace().collect::<Vec<_>>().join(" ")).collect();
        let params = if params == ["void"] { Vec::new() } else { params };
        assert!(out.insert(name.to_string(), (ret, params)).is_none(), "include/shgrain.h: {name} declared twice");
    }
    out
}

/// The ctypes type a C type must be declared as (`decl` a parameter with its name, or a return
/// type when `named` is false): scalars by width (`size_t` → `c_size_t`, `shg_status` →
/// `c_uint32`), `char *` → `c_char_p`, a pointer to a struct the add-on declares →
/// `POINTER(Class)`, any other object pointer (opaque handles, `void *`) → `c_void_p`, and
/// pointers to those as `POINTER(…)`.
fn ctypes_of(decl: &str, named: bool) -> Result<String, String> {
    let spaced = decl.replace('*', " * ");
    let mut toks: Vec<&str> = spaced.split_whitespace().filter(|t| *t != "const" && *t != "struct").collect();
    if named {
        toks.pop();
    }
    let stars = toks.iter().filter(|t| **t == "*").count();
    let base = match toks.iter().filter(|t| **t != "*").collect::<Vec<_>>()[..] {
        [b] => *b,
        _ => return Err(format!("cannot read the C type {decl:?}")),
    };
    let scalar = match base {
        "double" => Some("c_double"),
        "uint32_t" | "shg_status" => Some("c_uint32"),
        "int32_t" => Some("c_int32"),
        "uint64_t" => Some("c_uint64"),
        "size_t" => Some("c_size_t"),
        "bool" => Some("c_bool"),
        _ => None,
    };
    let pointee = match (base, scalar) {
        ("void", _) if stars == 0 => return Ok("None".into()),
        (_, Some(c)) if stars == 0 => return Ok(c.into()),
        (_, None) if stars == 0 => return Err(format!("C type {decl:?} is not mapped to ctypes here")),
        ("char", _) => "c_char_p".to_string(),
        (_, Some(c)) => format!("POINTER({c})"),
        (b, None) => match NATIVE_CLASSES.iter().find(|(s, _)| *s == b) {
            Some((_, class)) => format!("POINTER({class})"),
            None => "c_void_p".to_string(),
        },
    };
    // `pointee` already stands for one level of pointer
    Ok((1..stars).fold(pointee, |t, _| format!("POINTER({t})")))
}

/// `s` split at the commas outside parentheses and brackets, each part trimmed, empty parts
/// (a trailing comma) left out.
fn top_level_split(s: &str) -> Vec<String> {
    let (mut parts, mut depth, mut cur) = (Vec::new(), 0i32, String::new());
    for ch in s.chars() {
        match ch {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    parts.push(cur);
    parts.into_iter().map(|p| p.trim().to_string()).filter(|p| !p.is_empty()).collect()
}

/// The `SIGNATURES` table of `_native.py`: name -> (restype, argtypes), with the module's
/// aliases (`_D = POINTER(c_double)`, …) written out and the `ctypes.` prefix dropped.
fn py_signatures(src: &str) -> Vec<(String, String, Vec<String>)> {
    let (head, table) = src.split_once("SIGNATURES = {").expect("_native.py has SIGNATURES");
    let table: String = table.split("\n}").next().unwrap().lines().map(|l| l.split('#').next().unwrap()).collect::<Vec<_>>().join("\n");
    let aliases: Vec<(&str, &str)> = head
        .lines()
        .filter_map(|l| {
            let (name, value) = l.split_once(" = ")?;
            (name.starts_with('_') && name.chars().skip(1).all(|c| c.is_ascii_uppercase() || c.is_ascii_digit()))
                .then(|| (name, value.split('#').next().unwrap().trim()))
        })
        .collect();
    let expand = |t: &str| {
        let t = t.replace("ctypes.", "");
        aliases.iter().find(|(a, _)| *a == t).map_or(t.clone(), |(_, v)| v.to_string())
    };
    top_level_split(&table)
        .iter()
        .map(|entry| {
            let (name, sig) = entry.split_once(':').unwrap_or_else(|| panic!("_native.py: SIGNATURES: cannot read {entry:?}"));
            let sig = sig.trim().strip_prefix('(').and_then(|s| s.strip_suffix(')'));
            let parts = top_level_split(sig.unwrap_or_else(|| panic!("_native.py: SIGNATURES[{name}]: not a tuple")));
            let [restype, args, _required] = &parts[..] else {
                panic!("_native.py: SIGNATURES[{name}]: not (restype, argtypes, required)")
            };
            let args = args.strip_prefix('[').and_then(|a| a.strip_suffix(']')).expect("argtypes is a list");
            (name.trim().trim_matches('"').to_string(), expand(restype), top_level_split(args).iter().map(|a| expand(a)).collect())
        })
        .collect()
}

/// What differs between the `SIGNATURES` of `_native.py` (`native`) and the prototypes of a
/// header: functions the header lacks, other argument counts, other ctypes types.
fn signature_drift(native: &str, header: &str) -> Vec<String> {
    let protos = c_prototypes(header);
    let mut bad = Vec::new();
    for (name, restype, args) in py_signatures(native) {
        let Some((ret, params)) = protos.get(&name) else {
            bad.push(format!("{name}: not in include/shgrain.h"));
            continue;
        };
        if args.len() != params.len() {
            bad.push(format!("{name}: {} argtypes, the header's prototype has {} parameters ({params:?})", args.len(), params.len()));
            continue;
        }
        match ctypes_of(ret, false) {
            Ok(want) if want == restype => {}
            Ok(want) => bad.push(format!("{name}: restype {restype}, the header returns {ret} ({want})")),
            Err(e) => bad.push(format!("{name}: {e}")),
        }
        for (i, (a, p)) in args.iter().zip(params).enumerate() {
            match ctypes_of(p, true) {
                Ok(want) if &want == a => {}
                Ok(want) => bad.push(format!("{name}: argument {i} is {a}, the header's {p:?} is {want}")),
                Err(e) => bad.push(format!("{name}: argument {i}: {e}")),
            }
        }
    }
    bad
}

/// Every function of the Blender add-on's ctypes table exists in the header with as many
/// parameters, each of the ctypes type its C type needs (a wrong count or width makes ctypes
/// pass garbage, silently).
#[test]
fn blender_ctypes_signatures_match_the_header() {
    let header = std::fs::read_to_string(root().join("include/shgrain.h")).unwrap();
    let native = std::fs::read_to_string(root().join("blender-addon/shgrain_blender/_native.py")).unwrap();
    let sigs = py_signatures(&native);
    assert!(sigs.len() >= 50 && sigs.iter().any(|s| s.0 == "shg_dem_export"), "read only {} signatures", sigs.len());
    let bad = signature_drift(&native, &header);
    assert!(bad.is_empty(), "blender-addon/shgrain_blender/_native.py: SIGNATURES differ from include/shgrain.h:\n{}", bad.join("\n"));
}

/// The signature check sees a changed prototype: a parameter more, a parameter fewer, another
/// width, a removed function.
#[test]
fn ctypes_signature_check_sees_a_changed_prototype() {
    let header = std::fs::read_to_string(root().join("include/shgrain.h")).unwrap();
    let native = std::fs::read_to_string(root().join("blender-addon/shgrain_blender/_native.py")).unwrap();
    let proto = "size_t shg_last_error(char *buf, size_t len);";
    assert!(header.contains(proto));
    for (changed, says) in [
        ("size_t shg_last_error(char *buf);", "shg_last_error: 2 argtypes, the header's prototype has 1"),
        ("size_t shg_last_error(char *buf, size_t len, int32_t x);", "shg_last_error: 2 argtypes, the header's prototype has 3"),
        ("size_t shg_last_error(char *buf, uint32_t len);", "shg_last_error: argument 1 is c_size_t"),
        ("uint32_t shg_last_error(char *buf, size_t len);", "shg_last_error: restype c_size_t"),
        ("size_t shg_last_error_v2(char *buf, size_t len);", "shg_last_error: not in include/shgrain.h"),
    ] {
        let bad = signature_drift(&native, &header.replace(proto, changed));
        assert!(bad.len() == 1 && bad[0].starts_with(says), "{changed}: {bad:?}");
    }
    let split = "shg_status shg_dem_export(const struct shg_clump *const *clumps,";
    assert!(header.contains(split), "the multi-line prototype this test changes");
    let bad =
        signature_drift(&native, &header.replace(split, "shg_status shg_dem_export(const struct shg_clump *const *clumps, double x,"));
    assert!(bad.len() == 1 && bad[0].starts_with("shg_dem_export: 6 argtypes, the header's prototype has 7"), "{bad:?}");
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
