#!/bin/bash
# The default configuration keeps `sail server` on loopback in fact: a host
# with a second interface (a network namespace joined to another by a veth
# pair) runs the server on the shipped loopback configuration, and a peer on
# the other side of the link sends datagrams to the server's RTPS ports.
# None may reach a socket of the server: the host answers each with ICMP
# port unreachable (no socket for it on that interface), and `ss` shows
# every UDP socket of the server on a loopback address or bound to `lo`.
# Then the control: a server whose configuration picks loopback by address
# (not recognised as loopback-only, so its sockets stay on every address)
# takes the same datagrams in, so the count measures what it claims.
# Needs root (ip netns); exits 77 (skipped) without it.
#
# usage: loopback_only_netns.sh <sail executable> <source dir>
set -euo pipefail
sail=$1
src=$2
source "$(dirname "$0")/netns_pair.sh"
command -v ss >/dev/null || skip "no 'ss' command (iproute2)"
(exec 3>/dev/udp/127.0.0.1/9) 2>/dev/null || skip "this bash has no /dev/udp"

tag=$$
ns_host=sail_lohost_$tag
ns_peer=sail_lopeer_$tag
work=$(mktemp -d /tmp/sail_lo_netns_XXXXXX)
server_pid=
stop_server() {
  if [ -n "$server_pid" ]; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
    server_pid=
  fi
}
on_exit() {
  stop_server
  rm -rf "$work"
}
netns_pair "$ns_host" "$ns_peer" "slh$tag" "slp$tag" 10.232.0.1 10.232.0.2
dev_peer=slp$tag

fail() {
  echo "FAILED: $*"
  echo "--- server log"; cat "$work/server.log" 2>/dev/null || true
  exit 1
}

# Starts the server in the host namespace on configuration $1 and waits for
# its domain-0 receive sockets (7410: discovery unicast, 7411: user unicast).
start_server() {
  ip netns exec "$ns_host" env SAIL_DDS_CONFIG="$1" "$sail" server \
    --world "$src/worlds/lift.yaml" --domain 0 >"$work/server.log" 2>&1 &
  server_pid=$!
  for _ in $(seq 1 300); do
    if ip netns exec "$ns_host" ss -Hunap | grep -q ":7411 "; then return 0; fi
    kill -0 "$server_pid" 2>/dev/null || fail "the server exited"
    sleep 0.1
  done
  fail "the server never opened its receive sockets"
}

# Sends datagrams from the peer to each of the server's receive ports, over
# a connected socket each: where no socket takes them, the host answers ICMP
# port unreachable and the peer's next write fails (ECONNREFUSED). Prints
# how many of the ports refused.
probe() {
  ip netns exec "$ns_peer" bash -c '
    refused=0
    for port in 7410 7411; do
      exec 3>/dev/udp/10.232.0.1/$port
      echo RTPS >&3
      sleep 0.3
      if ! { echo RTPS >&3; } 2>/dev/null; then refused=$((refused + 1)); fi
      exec 3>&-
    done
    echo $refused'
}

# 1. The shipped loopback configuration.
start_server "$src/protocol/config/cyclonedds-loopback.xml"
sockets=$(ip netns exec "$ns_host" ss -Hunap | grep "pid=$server_pid," || true)
[ -n "$sockets" ] || fail "ss lists no UDP socket of the server"
echo "$sockets"
while read -r _ _ _ local _; do
  case "$local" in
    127.*:* | "[::1]":* | *%lo:*) ;;
    *) fail "a server socket on $local: not on loopback" ;;
  esac
done <<<"$sockets"
refused=$(probe)
kill -0 "$server_pid" 2>/dev/null || fail "the server died"
[ "$refused" = 2 ] || fail "$refused of the 2 ports refused datagrams from $dev_peer (both should)"
stop_server

# 2. Control: loopback chosen by address leaves the sockets on every address,
# and the same datagrams reach them.
sed 's|<NetworkInterface name="lo"/>|<NetworkInterface address="127.0.0.1"/>|' \
  "$src/protocol/config/cyclonedds-loopback.xml" >"$work/by_address.xml"
grep -q 'address="127.0.0.1"' "$work/by_address.xml" || fail "the control configuration was not made"
start_server "$work/by_address.xml"
refused=$(probe)
[ "$refused" = 0 ] || fail "the control server's wildcard sockets refused datagrams on $refused of 2 ports"
stop_server
echo "OK: on the loopback configuration both receive ports refused datagrams from $dev_peer" \
  "(the control, on every address, took them)"
