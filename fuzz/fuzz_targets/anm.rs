//! Fuzz target: `.anm` text through [`shgrain::io::anm::parse_anm`] (bytes that are not UTF-8
//! are refused by the file reader before parsing, as here).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = shgrain::io::anm::parse_anm(text, "fuzz.anm");
    }
});
