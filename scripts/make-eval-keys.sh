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
command -v openssl >/dev/null || {
  echo "make-eval-keys: 'openssl' is missing (scripts/install-deps.sh installs it)" >&2
  exit 1
}
fleet=$1
shift
for name in "$@"; do
  [[ $name =~ ^[A-Za-z0-9_.-]+$ ]] || {
    echo "make-eval-keys: a name may hold letters, digits, '_', '.', '-' only, got '$name'" >&2
    exit 2
  }
done

# Runs an openssl step; on failure says which and what openssl printed.
run() {
  local out
  if ! out=$("$@" 2>&1); then
    echo "make-eval-keys: '$*' failed:" >&2
    echo "$out" >&2
    exit 1
  fi
}

mkdir -p "$fleet/ca"
ca=$fleet/ca/ca.pem
ca_key=$fleet/ca/ca_key.pem
days=3650

# The certificate authority (ECDSA P-256, as the DDS Security spec's
# builtin plugins accept), made once.
if [ ! -f "$ca" ]; then
  run openssl ecparam -name prime256v1 -genkey -noout -out "$ca_key"
  chmod 600 "$ca_key"
  run openssl req -new -x509 -key "$ca_key" -out "$ca" -days "$days" -sha256 \
    -subj "/O=sail-sim evaluation fleet/CN=sail-sim eval CA $(basename "$(realpath "$fleet")")"
  echo "make-eval-keys: new CA $ca"
fi

# Signs an XML document as S/MIME (what the access-control plugin reads).
sign() {
  run openssl smime -sign -in "$1" -text -out "$2" -signer "$ca" -inkey "$ca_key"
}

# Governance: every domain closed to unauthenticated participants, joins
# checked against permissions, discovery, liveliness, messages and data
# encrypted.
governance_xml=$fleet/ca/governance.xml
cat >"$governance_xml" <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$governance_xml" "$fleet/ca/governance.p7s"

# Valid from a day ago, so that a host whose clock lags a little still
# accepts the grant.
not_before=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
for name in "$@"; do
  dir=$fleet/$name
  mkdir -p "$dir"
  # The member's identity, signed by the CA.
  run openssl ecparam -name prime256v1 -genkey -noout -out "$dir/identity_key.pem"
  chmod 600 "$dir/identity_key.pem"
  run openssl req -new -key "$dir/identity_key.pem" -out "$dir/identity.csr" -sha256 \
    -subj "/O=sail-sim evaluation fleet/CN=$name"
  run openssl x509 -req -in "$dir/identity.csr" -CA "$ca" -CAkey "$ca_key" -CAcreateserial \
    -out "$dir/identity.pem" -days "$days" -sha256
  rm -f "$dir/identity.csr"
  # The subject exactly as the access-control plugin compares it.
  subject=$(openssl x509 -in "$dir/identity.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  cat >"$dir/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$subject</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
  cp "$ca" "$dir/identity_ca.pem"
  cp "$ca" "$dir/permissions_ca.pem"
  cp "$fleet/ca/governance.p7s" "$dir/governance.p7s"
  echo "make-eval-keys: $dir ($subject)"
done
