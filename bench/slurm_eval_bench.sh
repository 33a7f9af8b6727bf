#!/bin/bash
# What `sail eval --slurm` costs against local workers on this machine's
# one-node cluster (scripts/slurm/local-cluster.sh): Lift, dp, 20 episodes
# in process, local --workers 1 and 2 against 1 and 2 array tasks, the four
# alternated, twice. Prints each run's wall time, then how many distinct
# results files the eight runs wrote (1: all the same records).
#
# usage: bench/slurm_eval_bench.sh [<sail executable>]   (from the repository root)
set -euo pipefail
sail=$(realpath "${1:-build/release/cli/sail}")
src=$(pwd)
work=$(mktemp -d /tmp/sail_slurm_bench_XXXXXX)
trap 'scripts/slurm/local-cluster.sh stop "$work/cluster"; rm -rf "$work"' EXIT
scripts/slurm/local-cluster.sh start "$work/cluster" >/dev/null
export SLURM_CONF=$work/cluster/slurm.conf OPENBLAS_NUM_THREADS=1
grid=(--tasks lift --methods dp --scenarios 10 --trials 2 --transport process --no-video
  --policies "$src/policy/checkpoints")
run() {  # name, options
  local t0 t1
  t0=$(date +%s.%N)
  "$sail" eval "${grid[@]}" --out "$work/$1" "${@:2}" >"$work/$1.log" 2>&1
  t1=$(date +%s.%N)
  awk -v n="$1" -v a="$t0" -v b="$t1" 'BEGIN { printf "%-10s %6.1f s\n", n, b - a }'
}
for round in 1 2; do
  run "local1_$round" --workers 1
  run "slurm1_$round" --slurm --slurm-array-tasks 1
  run "local2_$round" --workers 2
  run "slurm2_$round" --slurm --slurm-array-tasks 2
done
echo "distinct results files: $(for f in "$work"/*/results.jsonl; do sort "$f" | md5sum; done | sort -u | wc -l)"
