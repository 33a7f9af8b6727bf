#!/usr/bin/env bash
# Keys for a secured robot command path (DDS Security: authentication,
# access control and cryptography) for `sail server --security`, the
# clients (`sail client`, `sail rollout --transport dds`, `sail monitor`)
# and a real-robot bridge. Creates, under <robot dir>:
#
#   ca/ca.pem, ca/ca_key.pem   the robot's certificate authority (made once,
#                              reused by later runs; keep ca_key.pem private)
#   <name>/                    one bundle per process, to copy to its host:
#     identity_ca.pem          the robot CA (identities are checked against it)
#     permissions_ca.pem       the same CA (it signs governance and permissions)
#     identity.pem             this member's certificate, subject CN=<name>
#     identity_key.pem         its private key
#     governance.p7s           the domain's rules (below)
#     permissions.p7s          what this member may publish and read (its role)
#
# Roles, given as <role>:<name>:
#
#   server:<name>              serves worlds: publishes the description, clock,
#                              robot states, camera frames, object states and
#                              episode status of every world (and the ROS 2
#                              clock and raw frames of --ros), reads
#                              everything; may not publish commands
#   commander:<name>[@<world>] commands robots: publishes joint_command
#                              (torques and gripper), episode_control and
#                              client_health of <world> (default every world),
#                              reads everything
#   ros-commander:<name>[@<world>]
#                              a commander that is a ROS 2 node (rclcpp on
#                              rmw_cyclonedds): also publishes the topics
#                              every node writes, ros_discovery_info,
#                              rt/rosout, rt/parameter_events and its
#                              services' rq/* and rr/* topics
#   observer:<name>            reads every topic and publishes nothing (a
#                              dashboard, `sail monitor`, a logger)
#
# Governance (every domain 0-230, the most the access-control plugin
# accepts): participants without a certificate from this CA are never
# discovered; joins, reads and writes are checked against each member's
# permissions; discovery and liveliness are encrypted; commands and episode
# control are encrypted and authenticated (data and submessages), every
# other topic except camera frames is authenticated (submessages signed);
# camera frames are access-controlled but neither signed nor encrypted, to
# keep their cost off the 20 Hz frame path. See docs/dds.md, "Security".
#
# usage: scripts/make-robot-keys.sh <robot dir> <role>:<name>[@<world>] ...
#   e.g. scripts/make-robot-keys.sh keys server:sim commander:policy observer:monitor
set -euo pipefail

if [ $# -lt 2 ]; then
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
KEYS_TOOL=make-robot-keys
# shellcheck source=lib/dds-keys.sh
source "$(dirname "$0")/lib/dds-keys.sh"
robot=$1
shift

# Parse and check every member before making anything.
roles=() names=() worlds=()
for spec in "$@"; do
  role=${spec%%:*}
  rest=${spec#*:}
  [ "$rest" != "$spec" ] || {
    echo "$KEYS_TOOL: '$spec' is not <role>:<name> (roles: server, commander, ros-commander, observer)" >&2
    exit 2
  }
  name=${rest%%@*}
  world=""
  [ "$name" = "$rest" ] || world=${rest#*@}
  case "$role" in
    server | observer)
      [ -z "$world" ] || {
        echo "$KEYS_TOOL: '$spec': only a commander or ros-commander is scoped to a world" >&2
        exit 2
      }
      ;;
    commander | ros-commander) ;;
    *)
      echo "$KEYS_TOOL: unknown role '$role' in '$spec' (server, commander, ros-commander or observer)" >&2
      exit 2
      ;;
  esac
  keys_check_names "$name"
  [ -z "$world" ] || keys_check_names "$world"
  roles+=("$role") names+=("$name") worlds+=("$world")
done

org="sail-sim robot"
keys_ca "$robot" "$org" "sail-sim robot CA"

# The first topic rule that matches a topic applies.
governance_xml=$robot/ca/governance.xml
{
  keys_governance_head NONE
  keys_topic_rule 'rt/*/joint_command' ENCRYPT ENCRYPT
  keys_topic_rule 'rt/*/episode_control' ENCRYPT ENCRYPT
  keys_topic_rule 'rt/*/image' NONE NONE
  keys_topic_rule 'rt/*/image_raw' NONE NONE
  keys_topic_rule 'rt/*/depth' NONE NONE
  keys_topic_rule '*' SIGN NONE
  keys_governance_tail
} >"$governance_xml"
keys_sign "$governance_xml" "$robot/ca/governance.p7s" "$robot"

# Permission rules of a role: publish what the role sends, read everything.
topics() {
  local t
  for t in "$@"; do printf '<topic>%s</topic>' "$t"; done
}
rules_for() {
  local role=$1 world=${2:-*} publish=""
  case "$role" in
    server)
      publish=$(topics 'rt/*/description' 'rt/*/clock' 'rt/*/state' 'rt/*/image' 'rt/*/depth' \
        'rt/*/camera_info' 'rt/*/object_states' 'rt/*/episode_status' 'rt/clock' 'rt/*/image_raw')
      ;;
    commander)
      publish=$(topics "rt/$world/*/joint_command" "rt/$world/episode_control" \
        "rt/$world/client_health")
      ;;
    ros-commander)
      publish=$(topics "rt/$world/*/joint_command" "rt/$world/episode_control" \
        "rt/$world/client_health" 'ros_discovery_info' 'rt/rosout' 'rt/parameter_events' \
        'rq/*' 'rr/*')
      ;;
  esac
  echo '      <allow_rule>'
  echo '        <domains><id_range><min>0</min><max>230</max></id_range></domains>'
  [ -z "$publish" ] || echo "        <publish><topics>$publish</topics></publish>"
  echo '        <subscribe><topics><topic>*</topic></topics></subscribe>'
  echo '      </allow_rule>'
}

for i in "${!names[@]}"; do
  keys_member "$robot" "${names[$i]}" "$org" "$(rules_for "${roles[$i]}" "${worlds[$i]}")" \
    "$robot/ca/governance.p7s"
done
