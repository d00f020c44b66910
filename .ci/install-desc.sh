#!/bin/sh
# Build dependency of the `desc` area: the qhull crate compiles Qhull from source and runs
# bindgen, which needs libclang. (Plots need no system font: DejaVu Sans is embedded.)
# Idempotent.
set -e
export DEBIAN_FRONTEND=noninteractive
if ! ls /usr/lib/llvm-*/lib/libclang.so* >/dev/null 2>&1 && ! ls /usr/lib/x86_64-linux-gnu/libclang-[0-9]*.so* >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get -o DPkg::Lock::Timeout=900 update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=900 install -y --no-install-recommends libclang-dev
fi
