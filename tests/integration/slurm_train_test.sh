#!/bin/bash
# scripts/slurm/train.sbatch on a real one-node Slurm cluster
# (scripts/slurm/local-cluster.sh): two trainings of a plan side by side as
# one job array; one is requeued while it trains (`scontrol requeue`, as a
# preemption does). sail train must save its state on the SIGTERM, and the
# requeued task must continue from it: both end with every step done once
# (the learning curve's steps strictly increasing, none repeated) and a
# checkpoint. Exits 77 (skipped) only where the daemons cannot start.
#
# usage: slurm_train_test.sh <sail executable> <source dir>
set -euo pipefail
sail=$(realpath "$1")
src=$2
work=$(mktemp -d /tmp/sail_slurm_train_XXXXXX)
fail_logs() {
  for f in "$work"/slurm-train-*.out; do
    [ -f "$f" ] && { echo "--- $f"; tr '\r' '\n' <"$f" | grep -v '^train \[' | tail -n 12; }
  done
  echo "--- slurmctld.log"
  tail -n 15 "$cluster/slurmctld.log" 2>/dev/null || true
}
# shellcheck source=tests/integration/slurm_test_lib.sh
source "$src/tests/integration/slurm_test_lib.sh"
start_cluster

"$sail" collect --task lift --demos 2 --out "$work/lift2.hdf5" >"$work/collect.log" 2>&1 ||
  fail "collect: $(tail -n 3 "$work/collect.log")"
# A small model: a few thousand steps take seconds. Checkpoints only at the
# end, so what a resume starts from is the state saved on the signal.
for source in commanded reached; do
  cat >"$work/$source.yaml" <<YAML
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object]
action_source: $source
down_dims: [16, 32, 64]
batch_size: 16
train_steps: 3000
warmup_steps: 10
val_every: 0
checkpoint_every: 100000
log_every: 10
threads: 1
YAML
done
cat >"$work/plan" <<PLAN
# two trainings of one dataset
$work/lift2.hdf5 $work/commanded.yaml $work/ckpt_commanded

$work/lift2.hdf5 $work/reached.yaml $work/ckpt_reached --batch 8
PLAN
cd "$work"
job=$(sbatch --parsable --array=0-1 "$src/scripts/slurm/train.sbatch" "$work/plan" "$sail")
out0=$work/slurm-train-${job}_0.out
# Requeue task 0 once it has trained a few hundred steps.
step_of() {
  [ -f "$1" ] || return 0
  tr '\r' '\n' <"$1" | sed -n 's/^train \[[#.]*\] \([0-9]*\)\/.*/\1/p' | tail -n 1
}
for _ in $(seq 6000); do
  s=$(step_of "$out0")
  [ -n "$s" ] && [ "$s" -ge 300 ] && break
  sleep 0.05
done
[ -n "$s" ] && [ "$s" -ge 300 ] || fail "task 0 did not reach step 300 within 300 s"
[ "$s" -lt 2900 ] || fail "task 0 trained too fast to be interrupted (step $s)"
scontrol requeue "${job}_0"
# A requeued job waits for its begin time; let it start at once.
pending=
for _ in $(seq 1200); do
  if squeue -h -j "${job}_0" -o %T 2>/dev/null | grep -q PENDING; then
    pending=1
    break
  fi
  sleep 0.05
done
[ -n "$pending" ] || fail "the requeued task 0 was not pending within 60 s"
scontrol update jobid="${job}_0" StartTime=now || fail "could not release the requeued task 0"
wait_job_end "$job" 400

stopped=$(tr '\r' '\n' <"$out0" | sed -n 's/.*stopped by signal 15 after step \([0-9]*\), state saved.*/\1/p')
[ -n "$stopped" ] || fail "task 0 did not save its state on the requeue's SIGTERM"
grep -q "restart 1" "$out0" || fail "task 0 was not run again after the requeue"
for source in commanded reached; do
  dir=$work/ckpt_$source
  [ -s "$dir/model.pt" ] && [ -s "$dir/policy.json" ] || fail "$source: no checkpoint"
  # Every logged step once, in order, up to the last.
  steps=$(tail -n +2 "$dir/loss.csv" | cut -d, -f1)
  [ "$(echo "$steps" | tail -n 1)" = 3000 ] || fail "$source: the curve ends at $(echo "$steps" | tail -n 1)"
  [ "$(echo "$steps" | sort -n | uniq | wc -l)" = "$(echo "$steps" | wc -l)" ] ||
    fail "$source: a step was trained twice"
  [ "$steps" = "$(echo "$steps" | sort -n)" ] || fail "$source: the curve's steps are out of order"
done
echo "task 0 stopped after step $stopped on the requeue, resumed and finished; task 1 unbroken"
echo "PASSED"
