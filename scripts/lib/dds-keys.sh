# DDS Security key material for the builtin plugins of Cyclone DDS
# (authentication, access control, cryptography), shared by
# scripts/make-eval-keys.sh and scripts/make-robot-keys.sh. Source it, set
# KEYS_TOOL (the name errors start with), then call:
#
#   keys_check_names <name> ...           names usable as file names and CNs
#   keys_ca <dir> <organisation> <cn>     <dir>/ca/ca.pem + ca_key.pem, made once;
#                                         the CA's CN is <cn> and <dir>'s name
#   keys_sign <in.xml> <out.p7s> <dir>    S/MIME-sign a document with <dir>'s CA
#   keys_governance_head <rtps protection>  a governance document's opening:
#       every domain 0-230 closed to unauthenticated participants, joins
#       checked, discovery and liveliness encrypted; the caller adds
#       topic_rule elements, then keys_governance_tail
#   keys_topic_rule <expression> <metadata> <data>   one topic_rule element
#   keys_member <dir> <name> <org> <permissions body> <governance.p7s>
#       one bundle <dir>/<name>/: identity_ca.pem, permissions_ca.pem (the
#       CA), identity.pem (CN=<name>), identity_key.pem, governance.p7s and
#       permissions.p7s holding one grant for the subject whose rules are
#       <permissions body> (XML: allow_rule / deny_rule elements, default DENY)
#
# Keys are ECDSA P-256, which the builtin authentication plugin accepts;
# certificates and grants are valid for ten years from a day ago (so a host
# whose clock lags a little still accepts them).

KEYS_TOOL=${KEYS_TOOL:-dds-keys}
KEYS_DAYS=3650

command -v openssl >/dev/null || {
  echo "$KEYS_TOOL: 'openssl' is missing (scripts/install-deps.sh installs it)" >&2
  exit 1
}

# Runs an openssl step; on failure says which and what openssl printed.
keys_run() {
  local out
  if ! out=$("$@" 2>&1); then
    echo "$KEYS_TOOL: '$*' failed:" >&2
    echo "$out" >&2
    exit 1
  fi
}

keys_check_names() {
  local name
  for name in "$@"; do
    [[ $name =~ ^[A-Za-z0-9_.-]+$ ]] || {
      echo "$KEYS_TOOL: a name may hold letters, digits, '_', '.', '-' only, got '$name'" >&2
      exit 2
    }
  done
}

keys_ca() {
  local dir=$1 org=$2 cn
  mkdir -p "$dir/ca"
  cn="$3 $(basename "$(realpath "$dir")")"
  if [ ! -f "$dir/ca/ca.pem" ]; then
    keys_run openssl ecparam -name prime256v1 -genkey -noout -out "$dir/ca/ca_key.pem"
    chmod 600 "$dir/ca/ca_key.pem"
    keys_run openssl req -new -x509 -key "$dir/ca/ca_key.pem" -out "$dir/ca/ca.pem" \
      -days "$KEYS_DAYS" -sha256 -subj "/O=$org/CN=$cn"
    echo "$KEYS_TOOL: new CA $dir/ca/ca.pem"
  fi
}

keys_sign() {
  keys_run openssl smime -sign -in "$1" -text -out "$2" -signer "$3/ca/ca.pem" \
    -inkey "$3/ca/ca_key.pem"
}

keys_governance_head() {
  cat <<HEAD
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
      <rtps_protection_kind>$1</rtps_protection_kind>
      <topic_access_rules>
HEAD
}

keys_governance_tail() {
  cat <<'TAIL'
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
TAIL
}

# One topic rule: <expression> <metadata protection> <data protection>,
# with discovery, liveliness, read and write access control on.
keys_topic_rule() {
  cat <<RULE
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$3</data_protection_kind>
        </topic_rule>
RULE
}

keys_member() {
  local dir=$1 name=$2 org=$3 rules=$4 governance=$5
  local member=$dir/$name
  mkdir -p "$member"
  # The member's identity, signed by the CA.
  keys_run openssl ecparam -name prime256v1 -genkey -noout -out "$member/identity_key.pem"
  chmod 600 "$member/identity_key.pem"
  keys_run openssl req -new -key "$member/identity_key.pem" -out "$member/identity.csr" -sha256 \
    -subj "/O=$org/CN=$name"
  keys_run openssl x509 -req -in "$member/identity.csr" -CA "$dir/ca/ca.pem" \
    -CAkey "$dir/ca/ca_key.pem" -CAcreateserial -out "$member/identity.pem" -days "$KEYS_DAYS" \
    -sha256
  rm -f "$member/identity.csr"
  # The subject exactly as the access-control plugin compares it.
  local subject
  subject=$(openssl x509 -in "$member/identity.pem" -noout -subject -nameopt RFC2253 |
    sed 's/^subject=//')
  local not_before not_after
  not_before=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)
  not_after=$(date -u -d "+$KEYS_DAYS days" +%Y-%m-%dT%H:%M:%S)
  cat >"$member/permissions.xml" <<PERMISSIONS
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$subject</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
$rules
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
PERMISSIONS
  keys_sign "$member/permissions.xml" "$member/permissions.p7s" "$dir"
  cp "$dir/ca/ca.pem" "$member/identity_ca.pem"
  cp "$dir/ca/ca.pem" "$member/permissions_ca.pem"
  cp "$governance" "$member/governance.p7s"
  echo "$KEYS_TOOL: $member ($subject)"
}
