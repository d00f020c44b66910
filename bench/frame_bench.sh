#!/usr/bin/env bash
# Speed of `shgrain convert --frame principal` (issue #14: every grain of a real set moved into
# its principal frame by a Wigner-D rotation, after re-expansion about the centroid), timed as a
# whole process against the plain `convert`, on a folder of .anm files (default: THAMES
# sika-cement07, 751 grains, lmax 30). The principal run also prints how far the raw files are
# from their principal frames (rotation angle, centroid offset / R_eq).
# usage: bench/frame_bench.sh [DIR=../shared/data/thames-real/sika-cement07]   (after
#        cargo build --release; SHGRAIN_BIN=path/to/shgrain compares another build)
set -euo pipefail
DIR="${1:-$(dirname "$0")/../../shared/data/thames-real/sika-cement07}"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
BIN="${SHGRAIN_BIN:-$(dirname "$0")/../target/release/shgrain}"
mapfile -t F < <(find "$DIR" -name '*-anm-*' | sort)
/usr/bin/time -f "convert (frame input): ${#F[@]} grains, %e s wall, %U s user, %S s sys, %M KiB" \
  "$BIN" convert "${F[@]}" -o "$T/raw.csv"
/usr/bin/time -f "convert --frame principal: ${#F[@]} grains, %e s wall, %U s user, %S s sys, %M KiB" \
  "$BIN" convert "${F[@]}" -o "$T/principal.csv" --frame principal
