#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for a bounded time (FUZZ_SECONDS each, default 60;
# 8 targets: about 8 minutes plus the build). Each target starts from its committed corpus
# (tests/data/fuzz/<target>, the regression files that `cargo test` also runs) and a scratch
# copy, so CI never writes into the tree. A crash, a timeout (a single input running longer
# than 10 s) or an input that takes more than 2 GB of memory fails the run; libFuzzer leaves
# the input in fuzz/artifacts/<target>/ and prints it. Called by .ci/run after the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${FUZZ_SECONDS:-60}"
targets=(mesh_stl mesh_obj mesh_ply mesh_gltf anm coeffs_csv model_json ffi_mesh)
cargo +nightly fuzz build -O -s none
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
total=0
for t in "${targets[@]}"; do
    mkdir -p "$work/$t"
    cp tests/data/fuzz/"$t"/* "$work/$t"/
    log="$work/$t.log"
    echo "== fuzz $t (${secs} s)"
    if ! cargo +nightly fuzz run -O -s none "$t" "$work/$t" -- \
        -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 >"$log" 2>&1; then
        tail -n 60 "$log"
        echo "fuzz target $t FAILED (input in fuzz/artifacts/$t/)"
        exit 1
    fi
    n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    total=$((total + n))
    echo "   $t: $n executions, 0 crashes"
done
echo "== fuzz: $total executions in all, 0 crashes, 0 timeouts, 0 over-limit allocations"
