#!/usr/bin/env bash
# Keys for a secured evaluation channel (`sail eval --remote` and `sail worker`
# with --eval-security, DDS Security: authentication, access control and
# encryption). Creates, under <fleet dir>:
#
#   ca/ca.pem, ca/ca_key.pem   the fleet's certificate authority (made once,
#                              reused by later runs; keep ca_key.pem private)
#   <name>/                    one bundle per host or process, to copy there:
#     identity_ca.pem          the fleet CA (identities are checked against it)
#     permissions_ca.pem       the same CA (it signs governance and permissions)
#     identity.pem             this member's certificate, subject CN=<name>
#     identity_key.pem         its private key
#     governance.p7s           domain rules: no unauthenticated participant,
#                              discovery, liveliness and data encrypted
#     permissions.p7s          this member may publish and subscribe every
#                              topic on every domain (0-230, the most the
#                              access-control plugin accepts)
#
# A member of another fleet (another CA) or one without keys is never
# discovered. Adding a member later needs only the CA: run again with the
# new name. See docs/evaluation.md.
#
# usage: scripts/make-eval-keys.sh <fleet dir> <name> [<name> ...]
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: $0 <fleet dir> <name> [<name> ...]" >&2
  exit 2
fi
KEYS_TOOL=make-eval-keys
# shellcheck source=lib/dds-keys.sh
source "$(dirname "$0")/lib/dds-keys.sh"
fleet=$1
shift
keys_check_names "$@"
org="sail-sim evaluation fleet"
keys_ca "$fleet" "$org" "sail-sim eval CA"

# Governance: every domain closed to unauthenticated participants, joins
# checked against permissions, discovery, liveliness, messages and data
# encrypted.
governance_xml=$fleet/ca/governance.xml
{
  keys_governance_head ENCRYPT
  keys_topic_rule '*' ENCRYPT ENCRYPT
  keys_governance_tail
} >"$governance_xml"
keys_sign "$governance_xml" "$fleet/ca/governance.p7s" "$fleet"

# Every member may publish and subscribe every topic.
rules='      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>'
for name in "$@"; do
  keys_member "$fleet" "$name" "$org" "$rules" "$fleet/ca/governance.p7s"
done
