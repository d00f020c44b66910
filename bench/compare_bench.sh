#!/bin/bash
# `shgrain compare` on N real vs N virtual grains (default 10,000, issue 14: under 30 s on 2
# cores): manufactured boxes at lmax 20 (their params.csv turns the manifold distance on, 200
# grains per set by default), a Gaussian model, N virtual grains, then the timed compare.
# Usage: bench/compare_bench.sh [N] [WORKDIR]
set -euo pipefail
N=${1:-10000}
W=${2:-$(mktemp -d)}
B=${SHGRAIN:-target/release/shgrain}
mkdir -p "$W"
[ -f "$W/box.csv" ] || "$B" manufacture box -n "$N" --seed 1 --lmax 20 --oversampling 2 -o "$W/box.csv"
[ -f "$W/m.json" ] || "$B" model fit "$W/box.csv" --model gaussian --seed 1 -o "$W/m.json"
[ -f "$W/v.csv" ] || "$B" sample "$W/m.json" -n "$N" --seed 2 -o "$W/v.csv"
/usr/bin/time -f "compare $N vs $N: %e s wall, %U s user, %S s sys, %M KB peak" \
  "$B" compare "$W/box.csv" "$W/v.csv" -o "$W/cmp" --oversampling 2
