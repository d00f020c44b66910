#!/bin/bash
# One shard of a shgrain batch command, as a Slurm array task (docs/cluster.md):
#   sbatch --array=0-$((N-1)) shard.sbatch OUT EXT COMMAND ARGS...
# runs `shgrain COMMAND ARGS... -o OUT.<task>.EXT --shard <task>/N --resume` (EXT empty: a
# folder output OUT.<task>); an interrupted or requeued task continues from its journal.
# Extra per-shard outputs: write `@` in ARGS where the task number goes (e.g. --frames fr.@.csv).
#SBATCH --job-name=shgrain-shard
#SBATCH --cpus-per-task=1
#SBATCH --requeue
set -euo pipefail
out=$1 ext=$2 cmd=$3
shift 3
id=${SLURM_ARRAY_TASK_ID:?run as an array job}
n=${SLURM_ARRAY_TASK_COUNT:?run as an array job}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
args=()
for a in "$@"; do args+=("${a//@/$id}"); done
o="$out.$id${ext:+.$ext}"
exec "${SHGRAIN:-shgrain}" "$cmd" "${args[@]}" -o "$o" --shard "$id/$n" --resume
