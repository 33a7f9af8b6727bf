# Sourced by the Slurm integration tests (slurm_*_test.sh): a one-node
# cluster for the test's lifetime and the waits on its jobs. Expects $src
# (the source dir) and $work (the test's temporary folder), and a function
# fail_logs printing what the test would show on a failure.

cluster=$work/cluster

cleanup() {
  "$src/scripts/slurm/local-cluster.sh" stop "$cluster" || true
  rm -rf "$work"
}
trap cleanup EXIT

fail() {
  echo "FAILED: $*"
  fail_logs
  exit 1
}

# Starts the cluster (scripts/slurm/local-cluster.sh) and points Slurm's
# commands at it; exits 77 (skipped) only where its daemons cannot start.
start_cluster() {
  local rc=0
  "$src/scripts/slurm/local-cluster.sh" start "$cluster" >"$work/cluster.out" 2>&1 || rc=$?
  if [ "$rc" = 3 ]; then
    echo "SKIPPED: $(cat "$work/cluster.out")"
    exit 77
  fi
  [ "$rc" = 0 ] || fail "the one-node cluster did not come up: $(cat "$work/cluster.out")"
  export SLURM_CONF=$cluster/slurm.conf
}

# Whether Slurm has job $1 no longer queued or running; a squeue that
# fails (a controller busy under load) says nothing.
job_ended() {
  local out
  out=$(squeue -h -j "$1" -o %i 2>/dev/null) || return 1
  [ -z "$out" ]
}

# Waits up to $2 s for job $1 to end, and fails otherwise.
wait_job_end() {
  local _
  for _ in $(seq "$(($2 * 10))"); do
    job_ended "$1" && return 0
    sleep 0.1
  done
  job_ended "$1" || fail "job array $1 did not end within $2 s"
}
