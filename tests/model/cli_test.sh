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
exit $fail
