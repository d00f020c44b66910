#!/usr/bin/env bash
# Tools for the C ABI tests (tests/ffi): C/C++ compilers, valgrind, OpenMesh 9.0 (oracle),
# the pinned cbindgen (header drift test). Idempotent.
set -euo pipefail
need=()
for p in gcc g++ valgrind pkg-config libopenmesh-dev python3; do
    dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get -o DPkg::Lock::Timeout=900 update
    apt-get -o DPkg::Lock::Timeout=900 install -y --no-install-recommends "${need[@]}"
fi
CBINDGEN_VERSION=0.29.0
if ! cbindgen --version 2>/dev/null | grep -qx "cbindgen $CBINDGEN_VERSION"; then
    cargo install cbindgen --version "$CBINDGEN_VERSION" --locked
fi
