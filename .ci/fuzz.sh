#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for a bounded time (FUZZ_SECONDS each, default 45;
# 8 targets: 6 minutes plus the build, which takes about 12 minutes from scratch on a loaded
# 2-core machine: docs/reliability.md). Each target starts from a scratch copy of its committed
# corpus (tests/data/fuzz/<target>: the seeds and every input a fuzzer ever stopped on, which
# `cargo test` also runs through tests/io/regressions.rs), so CI never writes into the tree.
# A crash (a panic, even one that shgrain would catch: libFuzzer's hook aborts on every panic),
# a timeout (one input running longer than 10 s) or an input that takes more than 2 GB of
# memory fails the run: the input is kept in $FUZZ_ARTIFACTS/<target>/ and printed in hex.
# Called by .ci/run after the tests (fatal); needs cargo-fuzz (.ci/install-fuzz.sh).
#
# Toolchain: FUZZ_TOOLCHAIN if set, else nightly where rustup has one (the campaign of
# docs/reliability.md was built with it), else the machine's default toolchain: without a
# sanitizer (`-s none`) cargo-fuzz passes rustc no unstable flag, so stable builds the targets
# too (a fresh machine has only its one toolchain).
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${FUZZ_SECONDS:-45}"
arts="${FUZZ_ARTIFACTS:-/tmp/shgrain-fuzz-artifacts}"
targets=(mesh_stl mesh_obj mesh_ply mesh_gltf anm coeffs_csv model_json ffi_mesh)
# Longest input per target: a few times the largest seed of each format (docs/reliability.md).
declare -A max_len=([mesh_stl]=16384 [mesh_obj]=16384 [mesh_ply]=16384 [mesh_gltf]=16384
    [anm]=40960 [coeffs_csv]=8192 [model_json]=8192 [ffi_mesh]=4096)
if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz: cargo-fuzz is not installed (run .ci/install-fuzz.sh)" >&2
    exit 1
fi
tc=()
if [ -n "${FUZZ_TOOLCHAIN:-}" ]; then
    tc=("+$FUZZ_TOOLCHAIN")
elif rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
    tc=(+nightly)
fi
echo "== fuzz build ($(cargo "${tc[@]}" --version), cargo-fuzz $(cargo fuzz --version | awk '{print $2}'))"
t0=$(date +%s)
(cd fuzz && cargo "${tc[@]}" fuzz build -O -s none)
echo "   built in $(($(date +%s) - t0)) s"
bin=fuzz/target/x86_64-unknown-linux-gnu/release
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
total=0
for t in "${targets[@]}"; do
    mkdir -p "$work/$t" "$arts/$t"
    cp tests/data/fuzz/"$t"/* "$work/$t"/
    log="$work/$t.log"
    echo "== fuzz $t (${secs} s, -max_len=${max_len[$t]})"
    if ! "$bin/$t" "$work/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
        -max_len="${max_len[$t]}" -print_final_stats=1 -artifact_prefix="$arts/$t/" >"$log" 2>&1; then
        tail -n 60 "$log"
        for a in "$arts/$t"/*; do
            [ -f "$a" ] || continue
            echo "-- $a ($(wc -c <"$a") bytes):"
            od -A d -t x1z -v "$a" | head -n 40
        done
        echo "fuzz target $t FAILED: minimise the input (cargo fuzz tmin $t <input>), commit it to"
        echo "tests/data/fuzz/$t/ and fix the reader (docs/reliability.md)"
        exit 1
    fi
    n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    total=$((total + n))
    echo "   $t: $n executions, 0 crashes, 0 timeouts, 0 over-limit allocations"
done
echo "== fuzz: $total executions in all, 0 crashes, 0 timeouts, 0 over-limit allocations"
