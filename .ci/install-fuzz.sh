#!/usr/bin/env bash
# Tools for the fuzz targets (fuzz/, run by .ci/fuzz.sh): cargo-fuzz 0.13.2, from crates.io.
# Idempotent. No nightly toolchain is needed (.ci/fuzz.sh uses one where rustup has it):
# without a sanitizer (`-s none`) cargo-fuzz passes rustc no unstable flag, so the machine's
# own toolchain (the only one a fresh machine has) is enough. Fails, saying why, when
# cargo-fuzz cannot be had: the fuzz step of .ci/run is fatal.
set -euo pipefail
if ! command -v cargo >/dev/null 2>&1; then
    echo "install-fuzz: no cargo on PATH: the fuzz targets cannot be built" >&2
    exit 1
fi
if cargo fuzz --version >/dev/null 2>&1; then
    echo "install-fuzz: $(cargo fuzz --version) present"
    exit 0
fi
if ! cargo install cargo-fuzz --version 0.13.2 --locked; then
    echo "install-fuzz: \`cargo install cargo-fuzz --version 0.13.2 --locked\` failed: the fuzz step cannot run" >&2
    exit 1
fi
cargo fuzz --version
