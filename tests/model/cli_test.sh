#!/usr/bin/env bash
# The roleswap-check command-line contract: exit codes 0/1/2/3, JSON report fields, trace files and
# --replay reproducing the violation.
set -u
check="$1"; dir="$2"; mkdir -p "$dir"; fail=0
expect() { # expect CODE ARGS...
  local want="$1"; shift
  "$check" "$@" > "$dir/out.txt" 2> "$dir/err.txt"; local got=$?
  if [ "$got" != "$want" ]; then echo "FAIL: roleswap-check $* exited $got, expected $want"; cat "$dir/err.txt"; fail=1; fi
}
small=(--robots 3 --initiators 0 --attempts 1 --resends 1 --retries 0 --proposals changing)
expect 0 --variant hardened "${small[@]}" --json "$dir/hardened.json"
expect 1 --variant paper-resend "${small[@]}" --json "$dir/paper.json" --trace-out "$dir/paper"
expect 3 --variant hardened "${small[@]}" --max-states 100
expect 3 --variant hardened "${small[@]}" --max-depth 4 --json "$dir/bounded.json"
grep -q '"checked_depth": 4' "$dir/bounded.json" && grep -q '"layers"' "$dir/bounded.json" || { echo "FAIL: bounded check fields"; fail=1; }
grep -q "every execution of up to 4 steps" "$dir/out.txt" || { echo "FAIL: bounded check not reported"; fail=1; }
expect 2 --max-depth 4 --search dfs
mkdir -p "$dir/spill"
expect 0 --variant hardened "${small[@]}" --spill-dir "$dir/spill" --frontier-memory-mb 8 --json "$dir/spilled.json"
grep -q '"peak_spilled_bytes"' "$dir/spilled.json" || { echo "FAIL: spill report fields"; fail=1; }
[ -z "$(ls -A "$dir/spill")" ] || { echo "FAIL: the spill file outlived the run"; fail=1; }
expect 2 --spill-dir "$dir/does-not-exist"
expect 2 --frontier-memory-mb 64
expect 2 --spill-dir "$dir/spill" --frontier-memory-mb 1
expect 2 --spill-dir "$dir/spill" --search dfs
expect 2 --max-depth -1
expect 2 --robots 99
expect 2 --variant nonsense
expect 2 --pinned 0=7
expect 2 --initiators 0,x
expect 2 --timing sometimes
expect 2 --search sideways
expect 2 --config "$dir/does-not-exist.json"
expect 2 --replay "$dir/does-not-exist.json"
expect 2 --symmetry --crash 1
for field in variant robots attempts drop dup crash timing verdict states transitions depth seconds states_per_second bytes_per_state violations; do
  grep -q "\"$field\"" "$dir/paper.json" || { echo "FAIL: JSON report lacks $field"; fail=1; }
done
grep -q '"verdict": "holds"' "$dir/hardened.json" || { echo "FAIL: hardened verdict"; fail=1; }
grep -q '"property": "S1"' "$dir/paper.json" || { echo "FAIL: paper S1 violation missing"; fail=1; }
[ -s "$dir/paper" ] && [ -s "$dir/paper.html" ] && [ -s "$dir/paper.S1.replay.json" ] || { echo "FAIL: trace files"; fail=1; }
grep -q "<svg" "$dir/paper.html" || { echo "FAIL: no sequence chart"; fail=1; }
expect 1 --replay "$dir/paper.S1.replay.json"
grep -q "reproduced: S1" "$dir/out.txt" || { echo "FAIL: replay did not reproduce S1"; fail=1; }
# A configuration file gives the same run as the flags.
python3 - "$dir/paper.json" "$dir/config.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
keep = ["variant","robots","roles","pinned","initial","initiators","attempts","drop","dup","crash","partitions","fifo","timing","channel_capacity","timeouts"]
json.dump({k: r[k] for k in keep}, open(sys.argv[2], "w"))
PY
expect 1 --config "$dir/config.json" --proposals changing --json "$dir/fromfile.json"
python3 - "$dir/paper.json" "$dir/fromfile.json" <<'PY' || fail=1
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
if a["states"] != b["states"]: print("FAIL: config file run differs", a["states"], b["states"]); sys.exit(1)
PY
# The same team from a TOML file: same states as the flags; bad TOML and non-integer values exit 2.
cat > "$dir/team.toml" <<'TOML'
variant = "paper-resend"
robots = 3
initiators = [0]
attempts = 1
[timeouts]
max_resends = 1
lock_retries = 0
TOML
expect 1 --config "$dir/team.toml" --proposals changing --json "$dir/fromtoml.json"
python3 - "$dir/paper.json" "$dir/fromtoml.json" <<'PY' || fail=1
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
if a["states"] != b["states"]: print("FAIL: TOML config run differs", a["states"], b["states"]); sys.exit(1)
PY
printf 'robots = 3\nvariant = \n' > "$dir/broken.toml"
expect 2 --config "$dir/broken.toml"
grep -q "line 2" "$dir/err.txt" || { echo "FAIL: TOML error names no position"; cat "$dir/err.txt"; fail=1; }
printf 'robots = 3.5\n' > "$dir/float.toml"
expect 2 --config "$dir/float.toml"
printf 'robots = 99\n' > "$dir/range.toml"
expect 2 --config "$dir/range.toml"
# One table of limits (model/include/roleswap/model/config_limits.hpp): a flag and the file field it
# sets reject the same value, each error naming its flag or field, with the same limits.
limits() { sed -n 's/.* must be between \(.*\)$/\1/p' "$dir/err.txt"; }
for row in "--robots 16 - robots" "--robots 1 - robots" "--attempts 21 - attempts" "--drop 51 - drop" "--dup 51 - dup" \
           "--crash 21 - crash" "--partitions 21 - partitions" "--channel-capacity 0 - channel_capacity" \
           "--quantum-us 0 - quantum_us" "--max-delay 101 - max_delay" "--drift 101 - drift" \
           "--resends 21 timeouts max_resends" "--retries 21 timeouts lock_retries" "--repairs 21 timeouts max_repairs"; do
  read -r flag value section field <<< "$row"
  expect 2 "$flag" "$value"
  grep -q -- "$flag must be between" "$dir/err.txt" || { echo "FAIL: $flag $value: the error names no flag"; cat "$dir/err.txt"; fail=1; }
  from_flag=$(limits)
  if [ "$section" = - ]; then printf '%s = %s\n' "$field" "$value"; else printf '[%s]\n%s = %s\n' "$section" "$field" "$value"; fi > "$dir/limit.toml"
  expect 2 --config "$dir/limit.toml"
  grep -q -- "'$field' must be between" "$dir/err.txt" || { echo "FAIL: $field = $value: the error names no field"; cat "$dir/err.txt"; fail=1; }
  from_file=$(limits)
  [ -n "$from_flag" ] && [ "$from_flag" = "$from_file" ] || { echo "FAIL: $flag allows $from_flag, '$field' allows $from_file"; fail=1; }
done
expect 2 --robots 3 --roles 4
grep -q -- "--roles must be between 1 and 3" "$dir/err.txt" || { echo "FAIL: --roles limit"; cat "$dir/err.txt"; fail=1; }
printf 'robots = 3\nroles = 4\n' > "$dir/roles.toml"
expect 2 --config "$dir/roles.toml"
grep -q -- "'roles' must be between 1 and 3" "$dir/err.txt" || { echo "FAIL: 'roles' limit"; cat "$dir/err.txt"; fail=1; }
# A flag overrides the file's field and is checked as a flag; the overridden run is the flags' run.
expect 2 --config "$dir/team.toml" --attempts 21
grep -q -- "--attempts must be between 0 and 20" "$dir/err.txt" || { echo "FAIL: flag over file not checked"; cat "$dir/err.txt"; fail=1; }
expect 0 --config "$dir/team.toml" --variant hardened --proposals changing --json "$dir/override.json"
python3 - "$dir/hardened.json" "$dir/override.json" <<'PY' || fail=1
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
if a["states"] != b["states"] or b["variant"] != "hardened": print("FAIL: flag over file differs", a["states"], b["states"]); sys.exit(1)
PY
# --workers: the parallel search reports the sequential one's counts and trace; bad values are refused.
expect 1 --variant paper-resend "${small[@]}" --workers 2 --json "$dir/paper2.json"
python3 - "$dir/paper.json" "$dir/paper2.json" <<'PY' || fail=1
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
same = ("states", "transitions", "depth", "verdict", "cached_steps")
if any(a[k] != b[k] for k in same) or a["violations"][0]["trace"] != b["violations"][0]["trace"] or b["workers"] != 2:
    print("FAIL: --workers 2 differs from --workers 1"); sys.exit(1)
PY
expect 2 --workers 0
expect 2 --workers 257
expect 2 --workers 2 --search dfs
grep -q -- "--workers applies to --search bfs only" "$dir/err.txt" || { echo "FAIL: --workers with dfs"; cat "$dir/err.txt"; fail=1; }
# The memory bound defaults to half the machine's memory (a run too big ends "incomplete", not killed).
python3 - "$dir/hardened.json" <<'PY' || fail=1
import json, sys
r = json.load(open(sys.argv[1]))
if not r.get("max_memory_mb", 0) > 0: print("FAIL: no default memory bound", r.get("max_memory_mb")); sys.exit(1)
PY
expect 3 --variant hardened "${small[@]}" --max-memory-mb 1 --json "$dir/membound.json"
grep -q '"stop_reason": "memory bound reached"' "$dir/membound.json" || { echo "FAIL: memory bound"; fail=1; }
# A file's pins and initiators are checked with the flags' limits and wording.
printf 'robots = 3\n[pinned]\n"0" = 7\n' > "$dir/pin.toml"
expect 2 --config "$dir/pin.toml"
grep -q -- "'pinned' robot must be between 0 and 2" "$dir/err.txt" || { echo "FAIL: file pin wording"; cat "$dir/err.txt"; fail=1; }
expect 2 --robots 3 --pinned 0=7
grep -q -- "--pinned robot must be between 0 and 2" "$dir/err.txt" || { echo "FAIL: flag pin wording"; cat "$dir/err.txt"; fail=1; }
printf 'robots = 3\n[pinned]\ngoalie = 0\n' > "$dir/pinname.toml"
expect 2 --config "$dir/pinname.toml"
grep -q -- "'pinned': role 'goalie' is not a number" "$dir/err.txt" || { echo "FAIL: file pin key"; cat "$dir/err.txt"; fail=1; }
printf 'robots = 3\ninitiators = [0, 9]\n' > "$dir/init.toml"
expect 2 --config "$dir/init.toml"
grep -q -- "'initiators' must be between 0 and 2" "$dir/err.txt" || { echo "FAIL: file initiator wording"; cat "$dir/err.txt"; fail=1; }
# --collect-inert: the reduced count, the flag in the report, a trace that replays on the unreduced
# model (the collected messages are delivered in it; also under bounded timing), and the refusal of
# the paper's variants.
expect 0 --variant hardened "${small[@]}" --no-liveness --collect-inert --json "$dir/inert.json"
python3 - "$dir/inert.json" <<'PY' || fail=1
import json, sys
r = json.load(open(sys.argv[1]))
if r["states"] != 8346 or r["collect_inert"] is not True: print("FAIL: --collect-inert report", r["states"], r.get("collect_inert")); sys.exit(1)
PY
expect 1 --variant hardened "${small[@]}" --crash 1 --no-repair --no-liveness --collect-inert --trace-out "$dir/inert"
expect 1 --replay "$dir/inert.S2.replay.json"
grep -q "reproduced: S2" "$dir/out.txt" || { echo "FAIL: --collect-inert trace did not replay"; cat "$dir/out.txt"; fail=1; }
expect 1 --variant hardened --robots 2 --initiators 0 --attempts 1 --resends 1 --retries 0 --proposals changing \
  --timing bounded --crash 1 --no-repair --no-liveness --collect-inert --trace-out "$dir/inertb"
expect 1 --replay "$dir/inertb.S2.replay.json"
grep -q "reproduced: S2" "$dir/out.txt" || { echo "FAIL: bounded --collect-inert trace did not replay"; cat "$dir/out.txt"; fail=1; }
expect 2 --collect-inert --variant paper-resend
grep -q "needs the hardened variant" "$dir/err.txt" || { echo "FAIL: --collect-inert with a paper variant"; cat "$dir/err.txt"; fail=1; }
exit $fail
