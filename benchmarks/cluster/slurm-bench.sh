#!/bin/bash
# The Table I grid as a Slurm job array: one shard per array task, merged by a dependent job.
#
#   mkdir -p out/logs                                      # Slurm does not create the log directory
#   sbatch --array=0-15 benchmarks/cluster/slurm-bench.sh  # SHARDS below must be 16
#   sbatch --dependency=afterok:<jobid> --wrap \
#     "foliated bench merge out/shards/* --out out/bench"  # when all have finished
#
# Every shard gets the same settings (edit ARGS and SHARDS once, here); `bench merge` refuses
# shards whose settings differ and names the setting. A shard killed by the scheduler (time
# limit, preemption) is finished by submitting its array index again (sbatch --array=7 ...):
# --resume keeps its finished trials. Each shard runs one trial at a time on one core, so ask
# for 1 CPU; the motion-time limits are wall clock, so do not oversubscribe the node.
#SBATCH --job-name=foliated-bench
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --output=out/logs/slurm-%A_%a.log
set -euo pipefail
ARGS=(--robot all --tasks all --planners all --trials 50 --seed 0 --oracle)
SHARDS=16
I=${SLURM_ARRAY_TASK_ID:?run this with sbatch --array=0-$((SHARDS - 1))}
if [ "$I" -ge "$SHARDS" ]; then
  echo "array index $I is not below SHARDS=$SHARDS" >&2
  exit 2
fi
mkdir -p out/shards
exec foliated bench "${ARGS[@]}" --shard "$I/$SHARDS" --resume --out "out/shards/$I"
