#!/bin/bash
# `sail eval --slurm` against a real one-node Slurm cluster started here
# from Debian's packages (scripts/slurm/local-cluster.sh: munged,
# slurmctld, slurmd, this host with its real CPU count):
#   1. a small grid (Lift, dp and dp_fast, 3 scenarios) as a job array of
#      2 tasks gives, after sorting, the records of a local run line for
#      line, and the same tables;
#   2. one array task cancelled while it runs (scancel <job>_1) leaves the
#      episodes it finished, the other task finishes; a rerun submits only
#      the rest, and ends with every episode recorded once and equal to a
#      local run's;
#   3. an array task whose checkpoints differ from the evaluation's
#      recorded digests refuses to run and says why.
# Exits 77 (skipped) only where the daemons cannot start (local-cluster.sh
# exit 3, e.g. no slurm-wlm); anything else that fails fails the test. The
# daemons are stopped by PID at the end.
#
# usage: slurm_eval_test.sh <sail executable> <source dir>
set -euo pipefail
sail=$(realpath "$1")
src=$2
work=$(mktemp -d /tmp/sail_slurm_XXXXXX)
fail_logs() {
  for f in "$cluster"/slurmctld.log "$cluster"/slurmd.log; do
    [ -f "$f" ] && { echo "--- $f"; tail -n 20 "$f"; }
  done
}
# shellcheck source=tests/integration/slurm_test_lib.sh
source "$src/tests/integration/slurm_test_lib.sh"
start_cluster
export OPENBLAS_NUM_THREADS=1

grid=(--tasks lift --methods dp,dp_fast --scenarios 3 --trials 1 --transport process --no-video)
policies=(--policies "$src/policy/checkpoints")
sorted() { sort "$1"; }

# The reference: the same grid on one local worker.
"$sail" eval "${grid[@]}" "${policies[@]}" --workers 1 --out "$work/local" >"$work/local.log" 2>&1 ||
  fail "local run: $(tail -n 5 "$work/local.log")"
[ "$(wc -l <"$work/local/results.jsonl")" = 6 ] || fail "the local run has no 6 records"

# 1. The grid as a job array of 2 tasks, waited for and merged.
"$sail" eval "${grid[@]}" "${policies[@]}" --out "$work/array" --slurm --slurm-array-tasks 2 >"$work/array.log" 2>&1 ||
  fail "sail eval --slurm: $(tail -n 5 "$work/array.log")"
grep -q "submitted job array" "$work/array.log" || fail "no job array was submitted"
cmp <(sorted "$work/local/results.jsonl") <(sorted "$work/array/results.jsonl") ||
  fail "the merged records differ from the local run's"
cmp "$work/local/table1.md" "$work/array/table1.md" || fail "Table 1 differs from the local run's"
for k in 0 1; do
  [ -s "$work/array/slurm/job_1/shard_$k.jsonl" ] || fail "array task $k wrote no shard"
done
echo "1. a job array of 2 tasks recorded what a local run records"

# A dry run of a recorded evaluation has nothing to submit.
"$sail" eval "${grid[@]}" "${policies[@]}" --out "$work/array" --slurm --slurm-dry-run | grep -q "nothing to submit" ||
  fail "a dry run of a complete evaluation wants to submit"

# 2. Cancel one array task while it runs, then rerun.
"$sail" eval "${grid[@]}" "${policies[@]}" --out "$work/cancel" --slurm --slurm-array-tasks 2 \
  --slurm-no-wait >"$work/cancel1.log" 2>&1 || fail "submission: $(tail -n 5 "$work/cancel1.log")"
job=$(cat "$work/cancel/slurm/job_1/job_id")
# While it runs, a rerun is refused: it would run the same episodes twice.
if "$sail" eval "${grid[@]}" "${policies[@]}" --out "$work/cancel" --slurm >"$work/early.log" 2>&1; then
  fail "a rerun while the array runs was not refused"
fi
grep -q "job array $job .* is still queued or running" "$work/early.log" ||
  fail "the refusal does not name the running array: $(cat "$work/early.log")"
shard0=$work/cancel/slurm/job_1/shard_0.jsonl
shard1=$work/cancel/slurm/job_1/shard_1.jsonl
# Each task has 3 episodes of a second or more; cancel task 1 once its
# first is recorded.
for _ in $(seq 1200); do
  [ -s "$shard1" ] && break
  sleep 0.05
done
[ -s "$shard1" ] || fail "array task 1 recorded nothing within 60 s"
scancel "${job}_1"
wait_job_end "$job" 60
left=$(wc -l <"$shard1")
[ "$left" -lt 3 ] || fail "array task 1 finished its 3 episodes before it was cancelled"
[ "$(wc -l <"$shard0")" = 3 ] || fail "array task 0 did not finish its 3 episodes"
"$sail" eval "${grid[@]}" "${policies[@]}" --out "$work/cancel" --slurm --slurm-array-tasks 2 \
  >"$work/cancel2.log" 2>&1 || fail "rerun: $(tail -n 5 "$work/cancel2.log")"
submitted=$(sed -n 's/.*submitted job array [0-9]*: \([0-9]*\) episodes.*/\1/p' "$work/cancel2.log")
[ "$submitted" = $((3 - left)) ] ||
  fail "the rerun submitted '$submitted' episodes, the cancelled task left $((3 - left))"
# The local run's 6 distinct records, each once.
cmp <(sorted "$work/local/results.jsonl") <(sorted "$work/cancel/results.jsonl") ||
  fail "after the cancel and the rerun the records differ from the local run's"
echo "2. task 1 cancelled after $left of its 3 episodes, task 0 finished; the rerun ran the other $((3 - left))"

# 3. Other checkpoints on the node: the array task refuses.
cp -r "$src/policy/checkpoints" "$work/policies"
"$sail" eval "${grid[@]}" --policies "$work/policies" --out "$work/refuse" --slurm \
  --slurm-no-wait --sbatch-arg=--hold >"$work/refuse1.log" 2>&1 ||
  fail "submission: $(tail -n 5 "$work/refuse1.log")"
job=$(cat "$work/refuse/slurm/job_1/job_id")
printf 'x' >>"$work/policies/lift_commanded/policy.json"
scontrol release "$job"
wait_job_end "$job" 120
grep -q "refuses to run" "$work/refuse/slurm/job_1/logs/task_0.out" ||
  fail "an array task ran on other checkpoints: $(cat "$work/refuse/slurm/job_1/logs/task_0.out")"
[ ! -s "$work/refuse/slurm/job_1/shard_0.jsonl" ] || fail "the refusing task recorded episodes"
echo "3. an array task on other checkpoints refused: $(grep -m1 'refuses' "$work/refuse/slurm/job_1/logs/task_0.out" | cut -c1-160)"
echo "PASSED"
