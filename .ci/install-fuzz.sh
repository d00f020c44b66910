#!/usr/bin/env bash
# Tools for the fuzz targets (fuzz/, run by .ci/fuzz.sh): a nightly toolchain and cargo-fuzz.
# Idempotent. Advisory like the fuzz step itself (see .ci/run): a failure here is printed and
# the fuzz step then reports that it could not run.
set -uo pipefail
if ! rustup toolchain list | grep -q '^nightly'; then
    rustup toolchain install nightly --profile minimal || echo "install-fuzz: no nightly toolchain (fuzzing will not run)"
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --version 0.13.2 --locked || echo "install-fuzz: cargo-fuzz could not be installed (fuzzing will not run)"
fi
exit 0
