#!/bin/sh
# make-team-keys.sh: every credential a roleswap team needs for DDS Security and for the HMAC mode,
# made with openssl, so that nobody writes certificates by hand (docs/security.md).
#
#   scripts/make-team-keys.sh --team T --robots N --out DIR [--days D]
#
# DIR/identity_ca.pem, DIR/permissions_ca.pem   the team's two CAs (public certificates)
# DIR/governance.p7s                            governance.xml, S/MIME-signed by the permissions CA
# DIR/team.key                                  32 random bytes: the HMAC team key (--team-key)
# DIR/robot<R>/{cert.pem,key.pem,permissions.p7s}  one identity and one grant per robot
# DIR/monitor/{cert.pem,key.pem,permissions.p7s}   a read-only identity for roleswap-monitor
# DIR/ca/*_key.pem                              the CAs' private keys: keep them offline
#
# Keys never belong in the repository: write DIR outside it (or under build/, which git ignores).
set -eu
team=""; robots=""; out=""; days=3650
while [ $# -gt 0 ]; do
  case "$1" in
    --team) team="$2"; shift 2;;
    --robots) robots="$2"; shift 2;;
    --out) out="$2"; shift 2;;
    --days) days="$2"; shift 2;;
    -h|--help) sed -n '2,16p' "$0"; exit 0;;
    *) echo "make-team-keys.sh: unknown argument '$1'" >&2; exit 2;;
  esac
done
case "$team" in ''|*[!0-9]*) echo "make-team-keys.sh: --team must be a number 1..65535" >&2; exit 2;; esac
case "$robots" in ''|*[!0-9]*) echo "make-team-keys.sh: --robots must be a number 2..16" >&2; exit 2;; esac
[ "$team" -ge 1 ] && [ "$team" -le 65535 ] || { echo "make-team-keys.sh: --team must be 1..65535" >&2; exit 2; }
[ "$robots" -ge 2 ] && [ "$robots" -le 16 ] || { echo "make-team-keys.sh: --robots must be 2..16" >&2; exit 2; }
[ -n "$out" ] || { echo "make-team-keys.sh: --out DIR is required" >&2; exit 2; }
command -v openssl >/dev/null || { echo "make-team-keys.sh: openssl not found" >&2; exit 1; }

umask 077
mkdir -p "$out/ca"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
q() { "$@" >/dev/null 2>"$tmp/err" || { cat "$tmp/err" >&2; exit 1; }; }
newkey() { q openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1"; }
org="O=roleswap,OU=team $team"

# The two CAs (self-signed).
for ca in identity permissions; do
  newkey "$out/ca/${ca}_ca_key.pem"
  q openssl req -new -x509 -sha256 -days "$days" -key "$out/ca/${ca}_ca_key.pem" \
    -subj "/O=roleswap/OU=team $team/CN=roleswap team $team $ca CA" -out "$out/${ca}_ca.pem"
done

domains='<domains><id_range><min>0</min><max>229</max></id_range></domains>'
sign() {  # sign FILE.xml into FILE.p7s with the permissions CA (S/MIME, text)
  q openssl smime -sign -text -in "$1" -out "$2" -signer "$out/permissions_ca.pem" -inkey "$out/ca/permissions_ca_key.pem"
}

cat > "$out/governance.xml" <<GOV
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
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
GOV
sign "$out/governance.xml" "$out/governance.p7s"

not_before=$(date -u +%Y-%m-%dT%H:%M:%S -d '-1 day' 2>/dev/null || date -u +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u +%Y-%m-%dT%H:%M:%S -d "+$days days" 2>/dev/null || echo 2099-01-01T00:00:00)
team_part="roleswap.team.$team"

# identity NAME CN PUBLISH_PARTITIONS SUBSCRIBE_PARTITIONS (partition lists as XML)
identity() {
  d="$out/$1"; mkdir -p "$d"
  newkey "$d/key.pem"
  q openssl req -new -sha256 -key "$d/key.pem" -subj "/O=roleswap/OU=team $team/CN=$2" -out "$tmp/req.pem"
  q openssl x509 -req -sha256 -days "$days" -in "$tmp/req.pem" -CA "$out/identity_ca.pem" \
    -CAkey "$out/ca/identity_ca_key.pem" -set_serial "0x$(openssl rand -hex 8)" -out "$d/cert.pem"
  publish=""
  [ -n "$3" ] && publish="<publish><topics><topic>roleswap_*</topic></topics><partitions>$3</partitions></publish>"
  cat > "$d/permissions.xml" <<PERM
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$1">
      <subject_name>CN=$2,OU=team $team,O=roleswap</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        $domains
        $publish
        <subscribe><topics><topic>roleswap_*</topic></topics><partitions>$4</partitions></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
PERM
  sign "$d/permissions.xml" "$d/permissions.p7s"
}

r=0
while [ "$r" -lt "$robots" ]; do
  # A robot publishes on the team partition and on its teammates' direct partitions; it subscribes
  # to the team partition and its own direct partition only.
  identity "robot$r" "roleswap team $team robot $r" \
    "<partition>$team_part</partition><partition>$team_part.robot.*</partition>" \
    "<partition>$team_part</partition><partition>$team_part.robot.$r</partition>"
  r=$((r + 1))
done
identity monitor "roleswap team $team monitor" "" "<partition>$team_part</partition>"

openssl rand -out "$out/team.key" 32
echo "make-team-keys.sh: team $team, $robots robots -> $out"
