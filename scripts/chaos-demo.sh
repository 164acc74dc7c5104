#!/bin/sh
# The headline: a 60 s simulated match in which the CMU Hammerheads (real behaviours, real role-swap
# protocol, hardened variant) play while the network loses a fifth of their messages, delays,
# duplicates and reorders the rest (the lossy preset); the invariant monitor checks
# at every control tick that no role is held by two robots. Writes the replay to out/chaos-demo.html
# and prints the summary.
#   scripts/chaos-demo.sh [extra roleswap-sim options, e.g. --seed 7 --chaos hostile]
# Environment: ROLESWAP_BUILD (default: build), the build directory holding sim/roleswap-sim.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
sim=${ROLESWAP_BUILD:-$here/build}/sim/roleswap-sim
[ -x "$sim" ] || { echo "chaos-demo: $sim not found; build first (cmake -S . -B build -G Ninja && cmake --build build)" >&2; exit 2; }
mkdir -p "$here/out"
status=0
"$sim" --home hammerheads --away hammerheads-2000 --chaos lossy --variant hardened --policy utility \
  --seconds 60 --seed 2 --record "$here/out/chaos-demo.html" --json "$here/out/chaos-demo.json" \
  --breach-dir "$here/out" "$@" || status=$?
python3 - "$here/out/chaos-demo.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
h = r["hammerheads"]["home"]
m, n = h["monitor"], h["network"] or {}
print(f"chaos match, seed {r['seed']}: {r['home']} {r['goals']['home']} - {r['goals']['away']} {r['away']} "
      f"({r['sim_seconds']:.0f} s simulated, {r['real_time_factor']:.1f}x real time)")
print(f"network ({r['chaos_preset']}): {n.get('sends', 0)} sends, {100 * n.get('loss_fraction', 0):.0f} % lost, "
      f"{n.get('duplicates', 0)} duplicates")
s = r["teams"]["home"]["swaps"]
print(f"role swaps ({h['variant']}, {h['policy']}): attempted {s['attempted']}, committed {s['committed']}, "
      f"aborted {s['aborted']}, rolled back {s['rolled_back']}")
print(f"monitor: {m['checks']} checks, exclusive-role breaches {m['double_role_moments']}, claim breaches "
      f"{m['claim_breaches']}, lock breaches {m['lock_breaches']}, role-less {m['roleless_total']:.2f} robot-s")
print(f"interference {r['interference']['home']:.1f} s, goal unguarded {r['goal_unguarded']['home']:.1f} s, "
      f"wasted travel {h['wasted_travel']:.1f} m")
if "stopped" in r:
    print(f"STOPPED at t = {r['stopped']['tick']:.3f} s: replay {r['stopped']['replay']}")
print("replay: out/chaos-demo.html")
PY
exit $status
