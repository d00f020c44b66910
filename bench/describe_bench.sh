#!/usr/bin/env bash
# Speed of `shgrain describe --repr sh`: N random star-shaped grains at lmax L
# (bench/make_grains.py, seeded), timed as a whole process (issue #3 target: 10,000 at L = 20
# in under 60 s on two cores).
# usage: bench/describe_bench.sh [N=10000] [L=20]   (after cargo build --release;
#        SHGRAIN_BIN=path/to/shgrain compares another build)
set -euo pipefail
N="${1:-10000}"
L="${2:-20}"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
python3 "$(dirname "$0")/make_grains.py" "$T/g.csv" "$N" "$L"
BIN="${SHGRAIN_BIN:-$(dirname "$0")/../target/release/shgrain}"
/usr/bin/time -f "describe --repr sh: $N grains at L = $L, %e s wall, %U s user, %S s sys, %M KiB" \
  "$BIN" describe "$T/g.csv" --repr sh -o "$T/d.csv"
