#!/bin/sh
# usage: bench/stats_analyze.sh [WORKDIR]
# `shgrain analyze` on 5,000 manufactured grains at lmax 20 (1000 each of prolate, oblate,
# spheroid, cube, cylinder) against the scikit-learn peer (/work/shared/peers/stats_peer.py:
# PCA + GaussianMixture n_init 10, Nc 1..8 + KMeans n_init 10 + silhouette) on the same file.
# Both work on the relative perturbations c_i/c0 (the peer's --div-c00) at 99 % variance.
# Needs a release build (cargo build --release) and the oracle venv.
set -e
W=${1:-/tmp/shgrain-stats-bench}
PEERS=${SHGRAIN_PEERS:-$(dirname "$0")/../../shared/peers}
PY=${SHGRAIN_VENVS:-/opt/shgrain-venvs}/oracle/bin/python
BIN=$(dirname "$0")/../target/release/shgrain
mkdir -p "$W"
"$BIN" manufacture --mix -n 1000 --seed 1 --lmax 20 -o "$W/mix.csv"
echo "== shgrain analyze (rayon threads: ${RAYON_NUM_THREADS:-all})"
/usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M kB" \
    "$BIN" analyze "$W/mix.csv" -o "$W/an" --variance 0.99 --mi-resamples 0 --seed 0
echo "== shgrain analyze, 1 thread"
RAYON_NUM_THREADS=1 /usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M kB" \
    "$BIN" analyze "$W/mix.csv" -o "$W/an1" --variance 0.99 --mi-resamples 0 --seed 0
echo "== scikit-learn, the same stages (bench/stats_sklearn.py, OPENBLAS_NUM_THREADS=1)"
OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 /usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M kB" \
    "$PY" "$(dirname "$0")/stats_sklearn.py" "$W/mix.csv" --var 0.99
echo "== scikit-learn peer (OPENBLAS_NUM_THREADS=1)"
OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 /usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M kB" \
    "$PY" "$PEERS/stats_peer.py" "$W/mix.csv" --div-c00 --var 0.99 --kmax 8 --seed 0 --nsample 10 --json "$W/peer.json"
