#!/usr/bin/env bash
# Issue 2 speed check: `shgrain fit` against the Python peer (trimesh-free lean path: numpy
# moments + Embree via embreex + ducc0 Gauss-Legendre transform, /work/shared/peers/sh_peer.py)
# on 100 grains of 81,920 triangles at lmax 20, and against shgrain's own read+decode floor.
#
# usage: bench/fit_vs_peer.sh [WORKDIR]   (needs ../shared/peers and a venv with
#        ../shared/peers/requirements.txt at $PEER_VENV, default /opt/shgrain-venvs/peers)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
peers="$here/../shared/peers"
V="${PEER_VENV:-/opt/shgrain-venvs/peers}"
W="${1:-/tmp/shgrain-bench-fit}"
mkdir -p "$W"
if [ ! -f "$W/meshes/meshes.json" ]; then
  "$V/bin/python" "$peers/make_meshes.py" "$W/meshes" --kind population --subdiv 6 --count 100 --seed 1 >/dev/null
fi
cargo build --release --quiet --manifest-path "$here/Cargo.toml"
bin="$here/target/release/shgrain"
files=("$W"/meshes/*.stl)
echo "inputs: ${#files[@]} STL files of $(( $(stat -c %s "${files[0]}") / 50 )) triangles"
cat "${files[@]}" > /dev/null   # warm the page cache
t() { local s=$(date +%s.%N); "$@" > /dev/null 2>&1; echo "$(date +%s.%N) - $s" | bc; }
T_READ=$(t "$bin" bench-read "${files[@]}")
T_DECODE=$(t "$bin" bench-read --decode-only "${files[@]}")
T1=$(RAYON_NUM_THREADS=1 t "$bin" fit "${files[@]}" -o "$W/ours1.csv")
T2=$(RAYON_NUM_THREADS=2 t "$bin" fit "${files[@]}" -o "$W/ours2.csv")
TP=$(OPENBLAS_NUM_THREADS=1 t "$V/bin/python" "$peers/sh_peer.py" "${files[@]}" --out "$W/peer.csv" --warmup 1)
cmp -s "$W/ours1.csv" "$W/ours2.csv" && same=yes || same=no
n=${#files[@]}
per() { echo "scale=3; 1000 * $1 / $n" | bc; }
echo "shgrain read+decode+weld (bench-read):     $(per $T_READ) ms/grain"
echo "shgrain decode only (bench-read --decode-only): $(per $T_DECODE) ms/grain"
echo "shgrain fit, 1 thread:                    $(per $T1) ms/grain"
echo "shgrain fit, 2 threads:                   $(per $T2) ms/grain   (speed-up $(echo "scale=2; $T1 / $T2" | bc)x; same bytes: $same)"
echo "python peer (numpy+embree+ducc0):         $(per $TP) ms/grain   (ratio peer/shgrain-2-threads $(echo "scale=1; $TP / $T2" | bc)x)"
echo "fit / read+decode+weld:                   $(echo "scale=2; $T2 / $T_READ" | bc)x"
/usr/bin/time -v "$bin" fit "${files[@]}" -o "$W/ours2.csv" 2>&1 | grep -E "Maximum resident" || true
