#!/usr/bin/env bash
# Speed of `shgrain clump`: 1,000 SH grains (the 95 FDOT-57 .anm grains of ../shared/data,
# cycled; lmax 26) -> reconstructed meshes (resolution 12: 2,880 triangles) -> 20-sphere clumps.
# usage: bench/clump_bench.sh [N=1000]   (run from the repository root after cargo build --release;
#        SHGRAIN_BIN=path/to/shgrain compares another build)
set -euo pipefail
N="${1:-1000}"
SRC="$(dirname "$0")/../../shared/data/fdot57"
[ -d "$SRC" ] || { echo "SKIPPED: $SRC is absent"; exit 0; }
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
mapfile -t F < <(ls "$SRC"/*anm*.dat | sort)
for i in $(seq 0 $((N - 1))); do ln -s "$(realpath "${F[$((i % ${#F[@]}))]}")" "$T/g$(printf %05d "$i").anm"; done
BIN="${SHGRAIN_BIN:-$(dirname "$0")/../target/release/shgrain}"
for method in coverage edt; do
  /usr/bin/time -f "$method: $N grains, %e s wall, %U s user, %S s sys, %M KiB" \
    "$BIN" clump "$T"/*.anm -o "$T/out-$method" --spheres 20 --voxels 32 --resolution 12 --method "$method"
done
