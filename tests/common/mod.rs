//! Fixtures shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// `../shared/data/<sub>` beside the repository, or `None` (with a printed reason) when absent,
/// so that tests using it skip cleanly on a machine without the shared data.
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(sub);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("SKIPPED: {} is absent (the shared test data lives beside the repository)", p.display());
        None
    }
}

/// The path of the built `shgrain` binary.
pub fn shgrain_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_shgrain"))
}
