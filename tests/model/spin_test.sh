#!/usr/bin/env bash
# Differential check against SPIN: the independent Promela model (model/promela/roleswap.pml) and
# roleswap-check on the same abstraction (3 robots, robot 0 initiates once, --fifo) must agree on S1:
# violated for paper-rollback, holds for hardened. State counts are printed, not compared: the
# Promela state also holds what the C++ abstraction drops (each participant's copy of the plan; the
# plan rides on every initiator message), so the abstractions do not match exactly.
set -u
check="$1"; pml="$2"; dir="$3"; mkdir -p "$dir"; cd "$dir" || exit 1
command -v spin > /dev/null || { echo "spin not installed (scripts/install-deps.sh)"; exit 77; }
fail=0
for variant in paper-rollback hardened; do
  def=""; [ "$variant" = hardened ] && def="-DHARDENED"
  rm -f pan pan.* ./*.trail
  spin $def -a "$pml" > spin.log 2>&1 || { echo "FAIL: spin -a"; cat spin.log; exit 1; }
  cc -O2 -w -DSAFETY -DNOREDUCE -o pan pan.c || { echo "FAIL: cc pan.c"; exit 1; }
  ./pan -m1000000 > pan.log 2>&1
  errors=$(sed -n 's/.*errors: \([0-9]*\).*/\1/p' pan.log)
  stored=$(sed -n 's/^ *\([0-9.e+]*\) states, stored.*/\1/p' pan.log)
  if grep -q "assertion violated" pan.log; then spin_s1=violated; else spin_s1=holds; fi
  "$check" --variant "$variant" --robots 3 --initiators 0 --attempts 1 --resends 1 --retries 0 --proposals changing \
    --fifo --no-liveness --json "$dir/$variant.json" > /dev/null
  ours=$(python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(r['properties']['S1'], r['states'])" "$dir/$variant.json")
  echo "$variant: SPIN S1 $spin_s1 (errors $errors, $stored states stored); roleswap-check S1/states $ours"
  want=holds; [ "$variant" = paper-rollback ] && want=violated
  [ "$spin_s1" = "$want" ] || { echo "FAIL: SPIN says S1 $spin_s1 for $variant, expected $want"; fail=1; }
  [ "${ours%% *}" = "$want" ] || { echo "FAIL: roleswap-check says S1 ${ours%% *} for $variant, expected $want"; fail=1; }
  grep -q "Search not completed" pan.log && [ "$want" = holds ] && { echo "FAIL: pan did not complete"; fail=1; }
done
exit $fail
