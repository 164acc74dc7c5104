#!/bin/sh
# make-team-keys.sh: every credential a roleswap team needs for DDS Security and for the HMAC mode
# (docs/security.md). A thin wrapper around `roleswap-robot keys`, which makes them with OpenSSL's
# C API; kept for scripts that called it before the subcommand existed.
#
#   scripts/make-team-keys.sh --team T --robots N --out DIR [--days D] [--force]
#
# DIR/identity_ca.pem, DIR/permissions_ca.pem   the team's two CAs (public certificates)
# DIR/governance.p7s                            governance.xml, S/MIME-signed by the permissions CA
# DIR/team.key                                  32 random bytes: the HMAC team key (--team-key)
# DIR/robot<R>/{cert.pem,key.pem,permissions.p7s}  one identity and one grant per robot
# DIR/monitor/{cert.pem,key.pem,permissions.p7s}   a read-only identity for roleswap-monitor
# DIR/ca/*_key.pem                              the CAs' private keys: keep them offline
#
# The program: $ROLESWAP_ROBOT, else build/transport/roleswap-robot of this checkout, else
# roleswap-robot on PATH. Keys never belong in the repository: write DIR outside it (or under
# build/, which git ignores).
set -eu
case "${1:-}" in -h|--help) sed -n '2,17p' "$0"; exit 0;; esac
robot=${ROLESWAP_ROBOT:-}
if [ -z "$robot" ]; then
  here=$(CDPATH= cd -- "$(dirname -- "$0")/.." && pwd)
  if [ -x "$here/build/transport/roleswap-robot" ]; then robot="$here/build/transport/roleswap-robot"
  elif command -v roleswap-robot >/dev/null; then robot=roleswap-robot
  else echo "make-team-keys.sh: roleswap-robot not found (build it, or set ROLESWAP_ROBOT)" >&2; exit 1
  fi
fi
exec "$robot" keys "$@"
