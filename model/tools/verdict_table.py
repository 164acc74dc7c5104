#!/usr/bin/env python3
"""Fills docs/verification.md's verdict tables: every variant x fault on the base configuration under
one timing model, each cell from `roleswap-check --json -` (the command is printed beside each row).

  python3 model/tools/verdict_table.py --check build/model/roleswap-check --timing ordered-timers
"""
import argparse
import json
import shlex
import subprocess
import sys

BASE = ["--robots", "3", "--initiators", "0", "--attempts", "1", "--resends", "1", "--retries", "0",
        "--proposals", "changing"]
VARIANTS = ["paper-resend", "paper-rollback", "hardened"]
FAULTS = [("none", []), ("`--drop 1`", ["--drop", "1"]), ("`--dup 1`", ["--dup", "1"]),
          ("`--crash 1`", ["--crash", "1"])]
PROPERTIES = ["S1", "S2", "S3", "deadlock", "L1", "L2"]
MARK = {"holds": "✓", "violated": "✗", "unchecked": "–"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", required=True, help="path to roleswap-check")
    ap.add_argument("--timing", default="async", choices=["async", "ordered-timers", "bounded"])
    ap.add_argument("--max-states", type=int, default=1_500_000)
    ap.add_argument("--extra", default="", help="more roleswap-check flags for every cell (e.g. '--max-delay 2')")
    args = ap.parse_args()
    extra = shlex.split(args.extra)
    print(f"Timing `{args.timing}`: `roleswap-check {' '.join(BASE)} --timing {args.timing}"
          f"{' ' + args.extra if extra else ''} --max-states {args.max_states} --variant V [FAULT]`\n")
    print("| variant | fault | " + " | ".join(PROPERTIES) + " | states | CPU s |")
    print("|---|---|" + "---|" * len(PROPERTIES) + "---|---|")
    for variant in VARIANTS:
        for fault_name, fault in FAULTS:
            cmd = [args.check, *BASE, "--timing", args.timing, *extra, "--max-states", str(args.max_states),
                   "--variant", variant, *fault, "--json", "-"]
            run = subprocess.run(cmd, capture_output=True, text=True)
            if run.returncode not in (0, 1, 3):
                print(f"roleswap-check failed ({run.returncode}): {' '.join(cmd)}\n{run.stderr}", file=sys.stderr)
                return 2
            r = json.loads(run.stdout)
            props = r["properties"]
            if r["verdict"] == "incomplete":
                decided = [p for p in PROPERTIES if props.get(p) == "violated"]
                cells = ["✗" if p in decided else "?" for p in PROPERTIES]
                states = f"incomplete at {r['states']:,}"
            else:
                cells = [MARK.get(props.get(p, "unchecked"), "?") for p in PROPERTIES]
                states = f"{r['states']:,}"
            print(f"| {variant} | {fault_name} | " + " | ".join(cells) + f" | {states} | {r['cpu_seconds']:.2f} |")
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
