#!/bin/bash
# fit -> describe -> model fit -> sample -> clump of a folder of meshes on a Slurm cluster, each
# batch stage as an array of N shards followed by a dependent merge job (docs/cluster.md).
#   pipeline.sh N WORKDIR MESH...      (run from anywhere; outputs go to WORKDIR)
# Prints the id of the last job; `sbatch --wait` style waiting is left to the caller
# (tests/cluster waits on it). Options of each stage: edit the lines below, or set
# FIT_ARGS, DESCRIBE_ARGS, MODEL_ARGS, SAMPLE_ARGS, CLUMP_ARGS.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
n=$1 w=$2
shift 2
mkdir -p "$w/shards" "$w/logs"
printf '%s\n' "$@" > "$w/meshes.txt"
S="sbatch --parsable -D $w -o $w/logs/%x-%A_%a.out"
last=$((n - 1))
mapfile -t meshes < "$w/meshes.txt"
# the N shard outputs of a stage: list PREFIX [EXT]
list() { for i in $(seq 0 $last); do printf '%s.%d%s ' "$1" "$i" "${2:+.$2}"; done; }
# 1. fit (coefficients + frames)
j=$($S -J fit --array=0-$last "$here/shard.sbatch" shards/fit csv fit "${meshes[@]}" ${FIT_ARGS:---lmax 6} --frames shards/frames.@.csv)
m=$($S -J fit-merge --dependency=afterok:$j --wrap "${SHGRAIN:-shgrain} merge $(list shards/fit csv) -o fit.csv --frames frames.csv")
# 2. describe the fitted SH forms
j=$($S -J describe --dependency=afterok:$m --array=0-$last "$here/shard.sbatch" shards/describe csv describe fit.csv ${DESCRIBE_ARGS:---oversampling 1.5})
m=$($S -J describe-merge --dependency=afterok:$j --wrap "${SHGRAIN:-shgrain} merge $(list shards/describe csv) -o describe.csv")
# 3. the population model (one job: it needs every grain) and the virtual grains
k=$($S -J model --dependency=afterok:$m --wrap "${SHGRAIN:-shgrain} model fit fit.csv ${MODEL_ARGS:---model gaussian} -o model.json")
j=$($S -J sample --dependency=afterok:$k --array=0-$last "$here/shard.sbatch" shards/sample csv sample model.json ${SAMPLE_ARGS:--n 1000 --seed 1})
m=$($S -J sample-merge --dependency=afterok:$j --wrap "${SHGRAIN:-shgrain} merge $(list shards/sample csv) -o sample.csv")
# 4. sphere clumps of the virtual grains
j=$($S -J clump --dependency=afterok:$m --array=0-$last "$here/shard.sbatch" shards/clump "" clump sample.csv ${CLUMP_ARGS:---spheres 8})
m=$($S -J clump-merge --dependency=afterok:$j --wrap "${SHGRAIN:-shgrain} merge $(list shards/clump) -o clump")
echo "$m"
