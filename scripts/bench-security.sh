#!/bin/sh
# bench-security.sh: what team-only communication costs, measured side by side in one run on
# loopback: a plain team of 4, the same team in HMAC mode (--team-key) and with DDS Security
# (--secure, credentials from `roleswap-robot keys`). Robot 0 initiates SWAPS swaps back to back;
# reported per mode: start-up (until every
# teammate was matched, slowest robot) and robot 0's swap latency (initiate -> all hold new roles).
#
#   scripts/bench-security.sh BUILD_DIR [SWAPS] [DOMAIN]      (domain ids DOMAIN..DOMAIN+2, default 130)
set -eu
build=${1:?usage: bench-security.sh BUILD_DIR [SWAPS] [DOMAIN]}
swaps=${2:-200}
domain=${3:-130}
robot="$build/transport/roleswap-robot"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
"$build/transport/roleswap-robot" keys --team 1 --robots 4 --out "$work/keys" >/dev/null
run() {  # run MODE DOMAIN ARGS...
  mode=$1; dom=$2; shift 2
  pids=""
  for id in 1 2 3; do
    "$robot" -q --domain "$dom" --team 1 --id "$id" --robots 4 --seconds 60 --wait-peers-ms 20000 \
      --json "$work/$mode-r$id.json" "$@" 2>/dev/null &
    pids="$pids $!"
  done
  "$robot" -q --domain "$dom" --team 1 --id 0 --robots 4 --back-to-back --max-swaps "$swaps" --wait-peers-ms 20000 \
    --json "$work/$mode-r0.json" "$@"
  for p in $pids; do kill -TERM "$p" 2>/dev/null || true; done
  for p in $pids; do wait "$p" || true; done
}
run plain "$domain"
run hmac $((domain + 1)) --team-key "$work/keys/team.key"
run dds-security $((domain + 2)) --secure "$work/keys"
python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
out = {}
for mode in ("plain", "hmac", "dds-security"):
    rs = [json.load(open(f"{w}/{mode}-r{i}.json")) for i in range(4)]
    lat = rs[0]["swap_latency_us"]
    out[mode] = {"startup_ms_max": max(r["startup_ms"] or float("nan") for r in rs),
                 "swaps_committed": rs[0]["swaps"]["committed"],
                 "swap_latency_us": {"median": lat["median"], "p99": lat["p99"], "count": lat["count"]},
                 "cpu_percent_robot0": round(rs[0]["cpu_after_startup"]["percent"], 1)}
for mode in ("hmac", "dds-security"):
    out[mode]["latency_ratio_vs_plain"] = round(out[mode]["swap_latency_us"]["median"] / max(1, out["plain"]["swap_latency_us"]["median"]), 2)
print(json.dumps(out, indent=2))
PY
