#!/usr/bin/env bash
# The main job on built-in defaults:
# 1. the paper's swap by a 4-robot team over an in-memory network, with a lost COMMIT, printed as a
#    message sequence with the roles after every change;
# 2. a short chaos match (hardened protocol, lossy network), its summary and its replay
#    (out/chaos-demo.html), when the simulator is built.
set -euo pipefail
cd "$(dirname "$0")/.."
./build/examples/roleswap-demo hardened --lose-commit
if [ -x build/sim/roleswap-sim ] && [ -f scripts/chaos-demo.sh ]; then
  echo
  sh scripts/chaos-demo.sh
fi
