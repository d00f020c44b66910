//! Fuzz target: a coefficient CSV and its JSON sidecar through
//! [`shgrain::io::coeffs::read_coeff_table`]. The input is split at the first NUL byte: CSV
//! before, sidecar after (no NUL: no sidecar). Both go to files in a private temporary folder.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn dir() -> &'static PathBuf {
    static D: OnceLock<PathBuf> = OnceLock::new();
    D.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("shgrain-fuzz-coeffs-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let d = dir();
    let csv = d.join("c.csv");
    let side = shgrain::io::coeffs::sidecar_path(&csv);
    let (a, b) = match data.iter().position(|&x| x == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    std::fs::write(&csv, a).unwrap();
    match b {
        Some(b) => std::fs::write(&side, b).unwrap(),
        None => {
            let _ = std::fs::remove_file(&side);
        }
    }
    let _ = shgrain::io::coeffs::read_coeff_table(&csv);
});
