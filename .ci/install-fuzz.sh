#!/usr/bin/env bash
# Tools for the fuzz targets (fuzz/, run by .ci/fuzz.sh): a nightly toolchain and cargo-fuzz.
# Idempotent.
set -euo pipefail
if ! rustup toolchain list | grep -q '^nightly'; then
    rustup toolchain install nightly --profile minimal
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --version 0.13.2 --locked
fi
