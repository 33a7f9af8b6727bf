# Sourced by the network-namespace tests: two "hosts" stood in for by two
# network namespaces joined by a veth pair, each with its own interfaces,
# loopback and routing. Needs root; `skip` exits 77 (ctest: skipped).
#
#   netns_pair <namespace a> <namespace b> <device a> <device b> <address a> <address b>
# makes both (addresses with a /24), brings lo and the pair up, and deletes
# the namespaces when the script exits (after the caller's `on_exit`, if
# it defines one).

skip() {
  echo "SKIPPED: $*"
  exit 77
}
[ "$(id -u)" = 0 ] || skip "network namespaces need root"
command -v ip >/dev/null || skip "no 'ip' command (iproute2)"

netns_pair() {
  _netns_a=$1
  _netns_b=$2
  _netns_dev=$3
  trap _netns_cleanup EXIT
  ip netns add "$1" 2>/dev/null || skip "cannot create network namespaces here"
  ip netns add "$2"
  ip link add "$3" type veth peer name "$4" || skip "cannot create a veth pair here"
  ip link set "$3" netns "$1"
  ip link set "$4" netns "$2"
  ip -n "$1" addr add "$5/24" dev "$3"
  ip -n "$2" addr add "$6/24" dev "$4"
  for ns in "$1" "$2"; do ip -n "$ns" link set lo up; done
  ip -n "$1" link set "$3" up
  ip -n "$2" link set "$4" up
}

_netns_cleanup() {
  if declare -F on_exit >/dev/null; then on_exit; fi
  ip netns del "$_netns_a" 2>/dev/null || true
  ip netns del "$_netns_b" 2>/dev/null || true
  # A pair that never moved into the namespaces is still here.
  ip link del "$_netns_dev" 2>/dev/null || true
}
