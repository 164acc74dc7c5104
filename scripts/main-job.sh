#!/usr/bin/env bash
# The main job on built-in defaults: the paper's swap by a 4-robot team over an in-memory network,
# with a lost COMMIT, printed as a message sequence with the roles after every change.
set -euo pipefail
cd "$(dirname "$0")/.."
./build/examples/roleswap-demo hardened --lose-commit
