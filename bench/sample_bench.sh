#!/bin/bash
# `shgrain sample -n N` (default 100,000; issue 14: under 10 s wall on 2 cores) from the default
# model (`model fit` with no --model) fitted to FDOT-57 (.anm, lmax 26), THAMES sika-cement07
# (.anm, its lmax 30) and 300 manufactured boxes at lmax 20. Models are fitted once into
# WORKDIR (not timed); each timed line is one `sample` run writing its CSV into WORKDIR.
# Usage: bench/sample_bench.sh [N] [WORKDIR]   (SHGRAIN=path/to/shgrain, DATA=../shared/data)
set -euo pipefail
N=${1:-100000}
W=${2:-$(mktemp -d)}
B=${SHGRAIN:-target/release/shgrain}
DATA=${DATA:-../shared/data}
mkdir -p "$W"
[ -f "$W/box.csv" ] || "$B" manufacture box -n 300 --seed 1 --lmax 20 --oversampling 2 -o "$W/box.csv"
[ -f "$W/box.json" ] || "$B" model fit "$W/box.csv" --seed 1 -o "$W/box.json"
if [ -d "$DATA/fdot57" ]; then
  [ -f "$W/fdot57.json" ] || "$B" model fit "$DATA"/fdot57/*-anm-* --seed 1 -o "$W/fdot57.json"
fi
if [ -d "$DATA/thames-real/sika-cement07" ]; then
  [ -f "$W/sika.json" ] || "$B" model fit "$DATA"/thames-real/sika-cement07/*-anm-* --seed 1 -o "$W/sika.json"
fi
for m in box fdot57 sika; do
  [ -f "$W/$m.json" ] || { echo "$m: no model (data absent), skipped"; continue; }
  rm -f "$W/$m-virtual.csv"*
  /usr/bin/time -f "sample $m -n $N: %e s wall, %U s user, %S s sys, %M KB peak" \
    "$B" sample "$W/$m.json" -n "$N" --seed 7 -o "$W/$m-virtual.csv"
  rm -f "$W/$m-virtual.csv"*
done
