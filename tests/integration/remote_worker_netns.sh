#!/bin/bash
# Two hosts stood in for by two network namespaces joined by a veth pair
# (each with its own interfaces, loopback and routing): `sail eval --remote
# --workers 0` in one, `sail worker` in the other, the worker channel on the
# shipped network configuration over the veth link. Every episode must run
# on the remote worker and give, byte for byte, the records an evaluation
# of the same grid on a local server/client pair gives. The channel is
# secured (DDS Security, keys from scripts/make-eval-keys.sh), as it would
# be on a shared network. Needs root (ip
# netns); exits 77 (skipped) without it.
#
# usage: remote_worker_netns.sh <sail executable> <source dir>
set -euo pipefail
sail=$1
src=$2
source "$(dirname "$0")/netns_pair.sh"

tag=$$
ns_a=sail_coord_$tag
ns_b=sail_worker_$tag
dev_a=sva$tag
dev_b=svb$tag
work=$(mktemp -d /tmp/sail_netns_XXXXXX)
worker_pid=
on_exit() {
  [ -n "$worker_pid" ] && kill "$worker_pid" 2>/dev/null || true
  rm -rf "$work"
}
netns_pair "$ns_a" "$ns_b" "$dev_a" "$dev_b" 10.231.0.1 10.231.0.2

net_xml=$src/protocol/config/cyclonedds-network.xml
"$src/scripts/make-eval-keys.sh" "$work/keys" host_a host_b >/dev/null
grid=(--tasks lift --methods dp_fast --scenarios 2 --trials 1 --no-video
  --policies "$src/policy/checkpoints")

# The worker host: its own server/client pair on its loopback.
ip netns exec "$ns_b" env SAIL_DDS_INTERFACE="$dev_b" "$sail" worker --name host_b \
  --eval-domain 229 --eval-dds-config "$net_xml" --eval-security "$work/keys/host_b" \
  --policies "$src/policy/checkpoints" \
  --log-dir "$work/b" --max-jobs 2 >"$work/worker.log" 2>&1 &
worker_pid=$!

# The coordinator host: no local workers, every episode remote.
if ! timeout 300 ip netns exec "$ns_a" env SAIL_DDS_INTERFACE="$dev_a" "$sail" eval "${grid[@]}" \
  --workers 0 --remote --eval-domain 229 --eval-dds-config "$net_xml" \
  --eval-security "$work/keys/host_a" \
  --out "$work/a" >"$work/coordinator.log" 2>&1; then
  echo "the coordinator failed:"; cat "$work/coordinator.log"; echo "worker:"; cat "$work/worker.log"
  exit 1
fi
wait "$worker_pid" || { echo "the worker failed:"; cat "$work/worker.log"; exit 1; }
worker_pid=

fail() {
  echo "FAILED: $*"
  echo "--- coordinator"; cat "$work/coordinator.log"; echo "--- worker"; cat "$work/worker.log"
  exit 1
}
grep -q "worker 'host_b' joined" "$work/coordinator.log" || fail "the coordinator never heard host_b"
grep -q "secured" "$work/worker.log" || fail "host_b's channel was not secured"
[ "$(grep -c ' done: ' "$work/worker.log")" = 2 ] || fail "host_b did not run both episodes"
[ "$(grep -c . "$work/a/results.jsonl")" = 2 ] || fail "results.jsonl does not hold 2 records"

# The same grid on a local server/client pair gives the same episodes, bit
# for bit (lockstep: a pure function of world, seed, policy and settings).
"$sail" eval "${grid[@]}" --workers 1 --transport dds --out "$work/local" >/dev/null 2>&1 ||
  fail "the local evaluation failed"
if ! diff <(sort "$work/a/results.jsonl") <(sort "$work/local/results.jsonl"); then
  fail "remote records differ from local ones"
fi
echo "OK: 2 episodes on the remote worker over $dev_a/$dev_b, as on a local pair"
