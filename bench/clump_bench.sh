#!/usr/bin/env bash
# Speed of `shgrain clump`: 1,000 SH grains (the 95 FDOT-57 .anm grains of ../shared/data,
# cycled; lmax 26) -> reconstructed meshes (resolution 12: 2,880 triangles) -> 20-sphere clumps.
# usage: bench/clump_bench.sh [N=1000]   (run from the repository root after cargo build --release;
#        SHGRAIN_BIN=path/to/shgrain compares another build)
#        bench/clump_bench.sh N defaults: N manufactured boxes (`shgrain manufacture box --seed 1`)
#        clumped at the default settings (coverage, 48 voxels, resolution 20) with --spheres 20;
#        THREADS=1 for the CPU time per grain on one thread
set -euo pipefail
N="${1:-1000}"
BIN="${SHGRAIN_BIN:-$(dirname "$0")/../target/release/shgrain}"
if [ "${2:-}" = defaults ]; then
  T="$(mktemp -d)"
  trap 'rm -rf "$T"' EXIT
  export RAYON_NUM_THREADS="${THREADS:-${RAYON_NUM_THREADS:-}}"
  [ -n "$RAYON_NUM_THREADS" ] || unset RAYON_NUM_THREADS
  "$BIN" manufacture box -n "$N" --seed 1 -o "$T/box.csv" >/dev/null 2>&1
  /usr/bin/time -f "clump --spheres 20, defaults: $N boxes, %e s wall, %U s user, %S s sys, %M KiB" \
    "$BIN" clump "$T/box.csv" -o "$T/out" --spheres 20 >/dev/null
  exit 0
fi
SRC="$(dirname "$0")/../../shared/data/fdot57"
[ -d "$SRC" ] || { echo "SKIPPED: $SRC is absent"; exit 0; }
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
mapfile -t F < <(ls "$SRC"/*anm*.dat | sort)
for i in $(seq 0 $((N - 1))); do ln -s "$(realpath "${F[$((i % ${#F[@]}))]}")" "$T/g$(printf %05d "$i").anm"; done
for method in coverage edt; do
  /usr/bin/time -f "$method: $N grains, %e s wall, %U s user, %S s sys, %M KiB" \
    "$BIN" clump "$T"/*.anm -o "$T/out-$method" --spheres 20 --voxels 32 --resolution 12 --method "$method"
done
