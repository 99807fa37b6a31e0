#!/bin/bash
# The Table I grid on one machine in N shards run side by side by GNU parallel, then merged.
#
#   benchmarks/cluster/parallel-bench.sh 2 out/bench --robot fetch --tasks all --trials 20
#
# N = 2 on a 2-core machine: one shard per core (more shards than cores shortens every motion
# task's wall-clock budget and lowers the success rates). Run it again after an interruption:
# --resume keeps each shard's finished trials. Not for --motion-times (each budget is a run of
# its own: shard and merge one --motion-time at a time).
set -euo pipefail
N=${1:?usage: parallel-bench.sh N OUT [bench options...]}
OUT=${2:?usage: parallel-bench.sh N OUT [bench options...]}
shift 2
for a in "$@"; do
  if [ "$a" = "--motion-times" ]; then
    echo "parallel-bench.sh: --motion-times is not supported; run one --motion-time at a time" >&2
    exit 2
  fi
done
command -v parallel >/dev/null || { echo "GNU parallel is missing (apt-get install parallel)" >&2; exit 1; }
# -q: the options reach foliated as given (paths with spaces stay one argument).
seq 0 $((N - 1)) | parallel -q -j "$N" --halt now,fail=1 \
  foliated bench "$@" --shard "{}/$N" --resume --out "$OUT/shards/{}"
foliated bench merge "$OUT"/shards/* --out "$OUT"
