#!/usr/bin/env bash
# Speed of `shgrain describe --repr sh` at its default settings, timed as a whole process.
# KIND: rough  — N random star-shaped grains at lmax L (bench/make_grains.py, c_lm ~ N(0, (0.06/l)²));
#       smooth — N smooth, nearly convex grains (sand: c_lm ~ N(0, (0.08·c0/(l+1)²)²));
#       real   — the real grains of ../shared/data at lmax L (`--lmax L` truncates): FDOT-57 and the
#                THAMES sika-cement07 and cement133 `.anm` files (N ignored), and the five stones'
#                SH fits (fitted first by `shgrain fit --lmax L`, not timed).
# usage: bench/describe_bench.sh [N=10000] [L=20] [KIND=rough]   (after cargo build --release;
#        SHGRAIN_BIN=path/to/shgrain compares another build; THREADS=1 for CPU per grain on one thread)
set -euo pipefail
N="${1:-10000}"
L="${2:-20}"
KIND="${3:-rough}"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
BIN="${SHGRAIN_BIN:-$(dirname "$0")/../target/release/shgrain}"
export RAYON_NUM_THREADS="${THREADS:-${RAYON_NUM_THREADS:-}}"
[ -n "$RAYON_NUM_THREADS" ] || unset RAYON_NUM_THREADS
run() { # label, inputs...
  local label="$1"; shift
  /usr/bin/time -f "describe --repr sh: $label at L = $L, %e s wall, %U s user, %S s sys, %M KiB" \
    "$BIN" describe "$@" --repr sh --lmax "$L" -o "$T/d.csv" || echo "($label: some inputs failed, listed above)"
}
case "$KIND" in
  rough | smooth)
    python3 "$(dirname "$0")/make_grains.py" "$T/g.csv" "$N" "$L" 1 "$KIND"
    run "$N $KIND grains" "$T/g.csv" ;;
  real)
    D="$(dirname "$0")/../../shared/data"
    [ -d "$D" ] || { echo "SKIPPED: $D is absent"; exit 0; }
    for set in fdot57 thames-real/sika-cement07 thames-real/cement133; do
      # the data ship as *-anm-*.dat; describe knows .anm files by their extension
      mkdir -p "$T/$set"
      for f in "$D/$set"/*-anm-*.dat; do ln -sf "$(realpath "$f")" "$T/$set/$(basename "$f" .dat).anm"; done
      F=("$T/$set"/*.anm)
      run "${#F[@]} grains of $set" "${F[@]}"
    done
    "$BIN" fit "$D"/stones/stone-*.stl --lmax "$L" -o "$T/stones.csv" >/dev/null 2>&1
    run "the 5 stones' fits" "$T/stones.csv" ;;
  *) echo "KIND must be rough, smooth or real" >&2; exit 2 ;;
esac
