#!/usr/bin/env bash
# The maintainer's gates, cheapest first (also run by .ci/run; run it locally before a push):
#   fmt     cargo fmt --check                                   (rustfmt.toml)
#   clippy  cargo clippy --all-targets -- -D warnings           (lint policy: ARCHITECTURE.md "Gates")
#   doc     RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
#   header  include/shgrain.h is what cbindgen 0.29.0 makes of src/ffi (needs cbindgen: .ci/install-ffi.sh)
# `bash .ci/gates.sh fmt clippy` runs only those; no argument runs all four. Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
gates=("$@")
[ ${#gates[@]} -gt 0 ] || gates=(fmt clippy doc header)
for g in "${gates[@]}"; do
  echo "== gate: $g"
  case "$g" in
    fmt) cargo fmt --check ;;
    clippy) cargo clippy --all-targets -- -D warnings ;;
    doc) RUSTDOCFLAGS="-D warnings" cargo doc --no-deps ;;
    header)
      if ! cbindgen --version 2>/dev/null | grep -qx "cbindgen 0.29.0"; then
        echo "gate header: cbindgen 0.29.0 is not on PATH (.ci/install-ffi.sh installs it)" >&2
        exit 1
      fi
      tmp=$(mktemp -d)
      trap 'rm -rf "$tmp"' EXIT
      cbindgen --quiet --config cbindgen.toml --output "$tmp/shgrain.h" src/ffi/mod.rs
      if ! diff -u include/shgrain.h "$tmp/shgrain.h"; then
        echo "gate header: include/shgrain.h drifted from src/ffi; regenerate it with" >&2
        echo "  cbindgen --quiet --config cbindgen.toml --output include/shgrain.h src/ffi/mod.rs" >&2
        exit 1
      fi
      ;;
    *) echo "unknown gate $g (fmt, clippy, doc, header)" >&2; exit 2 ;;
  esac
done
