//! Fixtures shared by the integration tests, and the one place a test skips.
//!
//! A test whose external program (MeshLab, pymeshlab, Blender, bpy, OpenMesh, LIGGGHTS, YADE,
//! LAMMPS, valgrind, cbindgen, Slurm, scipy, a C compiler, ...) is absent calls [`skip`] and
//! returns. On a developer machine that prints `SKIPPED: <why>` and the test passes; with
//! `SHGRAIN_REQUIRE_EXTERNAL=1` (set by `.ci/run`) it fails instead, so that a CI machine
//! missing MeshLab cannot pass every MeshLab test. `../shared/data` lives outside the
//! repository: its absence stays a skip in both modes ([`shared_data`], printed as
//! `SKIPPED (shared data): <why>`).
#![allow(dead_code)]

pub mod corpus;

use std::fmt::Display;
use std::path::PathBuf;

/// The environment variable under which a skip for a missing external program fails.
pub const REQUIRE_EXTERNAL: &str = "SHGRAIN_REQUIRE_EXTERNAL";

/// Whether [`REQUIRE_EXTERNAL`] is set to `1`.
pub fn external_required() -> bool {
    std::env::var(REQUIRE_EXTERNAL).is_ok_and(|v| v == "1")
}

/// A test (or part of one) cannot run because something external is absent: prints
/// `SKIPPED: <why>`, or panics with that reason under `SHGRAIN_REQUIRE_EXTERNAL=1`. The caller
/// returns (or leaves out the part) after it.
#[track_caller]
pub fn skip(why: impl Display) {
    if external_required() {
        panic!("{REQUIRE_EXTERNAL}=1 and this test would skip: {why}");
    }
    eprintln!("SKIPPED: {why}");
}

/// `../shared/data/<sub>` beside the repository, or `None` (with a printed reason) when absent,
/// so that tests using it skip cleanly on a machine without the shared data. This stays a
/// skip under `SHGRAIN_REQUIRE_EXTERNAL=1`: the data is not part of the repository and no
/// install script can provide it.
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(sub);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("SKIPPED (shared data): {} is absent (the shared test data lives beside the repository)", p.display());
        None
    }
}

/// The path of the built `shgrain` binary.
pub fn shgrain_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_shgrain"))
}

/// Run only by [`strict_mode_turns_a_skip_into_a_failure`] (in a child process).
#[test]
#[ignore = "a probe run in a child process by strict_mode_turns_a_skip_into_a_failure"]
fn probe_skip() {
    skip("the probe's external program is absent");
}

/// The strict-skip gate itself: the same skipping test passes with a `SKIPPED:` line
/// normally and fails under `SHGRAIN_REQUIRE_EXTERNAL=1`.
#[test]
fn strict_mode_turns_a_skip_into_a_failure() {
    let exe = std::env::current_exe().unwrap();
    let probe = |strict: &str| {
        std::process::Command::new(&exe)
            .args(["--exact", "common::probe_skip", "--ignored", "--nocapture", "--test-threads=1"])
            .env(REQUIRE_EXTERNAL, strict)
            .output()
            .unwrap()
    };
    let lax = probe("0");
    let text = String::from_utf8_lossy(&lax.stderr);
    assert!(lax.status.success(), "the probe failed without {REQUIRE_EXTERNAL}: {text}");
    assert!(text.contains("SKIPPED: the probe's external program is absent"), "{text}");
    let strict = probe("1");
    let text = String::from_utf8_lossy(&strict.stdout) + String::from_utf8_lossy(&strict.stderr);
    assert!(!strict.status.success(), "the probe passed under {REQUIRE_EXTERNAL}=1: {text}");
    assert!(text.contains("1 failed"), "{text}");
}
