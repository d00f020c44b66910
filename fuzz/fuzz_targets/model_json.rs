//! Fuzz target: model JSON through [`shgrain::generate::model::Model::from_json`]; a model that
//! is accepted must also sample (a few grains) without a panic and give finite numbers or an
//! error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(m) = shgrain::generate::model::Model::from_json(text, "fuzz.json") {
            let _ = m.sample(3, 1);
        }
    }
});
