#!/usr/bin/env bash
# The reverse direction of the differential test: a counterexample the explorer finds
# (roleswap-check --trace-out ... writes FILE.<property>.replay.json) re-executes step for step in
# roleswap-fuzz --replay, which runs the same step code, and breaks the same property at the last step.
set -u
check="$1"; fuzz="$2"; dir="$3"; mkdir -p "$dir"; fail=0
run_case() { # run_case NAME PROPERTY CHECK-ARGS...
  local name="$1" prop="$2"; shift 2
  rm -f "$dir/$name".*
  "$check" "$@" --json "$dir/$name.json" --trace-out "$dir/$name" > /dev/null 2>&1
  local file="$dir/$name.$prop.replay.json"
  [ -s "$file" ] || { echo "FAIL: $name: roleswap-check wrote no $prop replay"; fail=1; return; }
  local steps; steps=$(python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["steps"]))' "$file")
  "$fuzz" --replay "$file" > "$dir/$name.out" 2>&1; local got=$?
  [ "$got" = 1 ] || { echo "FAIL: $name: roleswap-fuzz --replay exited $got, expected 1"; cat "$dir/$name.out"; fail=1; return; }
  grep -q "^$prop violated at step $steps:" "$dir/$name.out" ||
    { echo "FAIL: $name: expected '$prop violated at step $steps' (every step enabled)"; cat "$dir/$name.out"; fail=1; return; }
  echo "ok: $name: the explorer's $steps-step $prop trace replays in roleswap-fuzz"
}
small=(--robots 3 --initiators 0 --attempts 1 --resends 1 --retries 0 --proposals changing --stop-at-first)
run_case paper-resend S1 --variant paper-resend "${small[@]}"
run_case paper-resend-dup S3 --variant paper-resend "${small[@]}" --drop 1 --dup 1
grep -q "\"duplicate\"" "$dir/paper-resend-dup.S3.replay.json" || { echo "FAIL: the duplicate-fault trace has no duplicate step"; fail=1; }
run_case paper-rollback-s3 S3 --variant paper-rollback --robots 3 --initiators 0,1 --attempts 1 --resends 1 --retries 0 --proposals changing --no-liveness --stop-at-first
# A step the fuzzer cannot give a meaning to is refused with exit 2, not crashed on.
printf '{"format":"roleswap-replay/1","config":{"variant":"hardened","robots":3},"steps":[{"kind":"advance"}]}' > "$dir/advance.json"
"$fuzz" --replay "$dir/advance.json" > "$dir/advance.out" 2>&1; got=$?
[ "$got" = 2 ] || { echo "FAIL: an advance step: exit $got, expected 2"; fail=1; }
exit $fail
