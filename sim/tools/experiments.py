#!/usr/bin/env python3
"""The experiments of docs/experiments.md: runs roleswap-sim --matches for every cell, then writes
the markdown tables and SVG plots. Standard library only.

  python3 sim/tools/experiments.py --sim build/sim/roleswap-sim --scale full    # docs/experiments.md
  python3 sim/tools/experiments.py --sim build/sim/roleswap-sim --scale ci      # the CTest smoke run

Scales: full = 30 matches of 60 s per cell; pilot = 12 x 45 s; medium = 6 x 30 s; ci = 2 x 5 s (format check only).
Exit status 1 if the hardened variant breached exclusive roles anywhere (it must never)."""
import argparse
import json
import os
import subprocess
import sys
import time

SCALES = {"full": (30, 60), "pilot": (12, 45), "medium": (6, 30), "ci": (2, 5)}
LOSSES = [0.0, 0.2, 0.35, 0.5]


def experiments():
    """(key, title, cells); a cell is (label, roleswap-sim arguments)."""
    base = ["--away", "chase"]
    e = []
    e.append(("collaboration", "1. Collaboration versus the 2000-style team (interference)", [
        ("2000 style (no collaboration, two forwards)", base + ["--home", "hammerheads-2000"]),
        ("2001 collaboration, no role swaps", base + ["--home", "hammerheads", "--policy", "none"]),
        ("2001 collaboration + case-based swaps", base + ["--home", "hammerheads"]),
    ]))
    e.append(("goalie_support", "2. Goalie support (time the goal is unguarded)", [
        ("goalie support off", base + ["--home", "hammerheads", "--disable", "goalie-support"]),
        ("goalie support on", base + ["--home", "hammerheads"]),
    ]))
    cells = []
    for loss in LOSSES:
        for pol in ["none", "case-based", "utility"]:
            cells.append((f"loss {int(loss * 100)} %, policy {pol}",
                          base + ["--home", "hammerheads", "--policy", pol, "--loss", str(loss)]))
    e.append(("dynamic_roles", "3. Dynamic role assignment as loss rises (wasted travel, goal difference)", cells))
    cells = []
    for chaos in ["lossy", "hostile"]:
        for var in ["hardened", "paper-resend", "paper-rollback"]:
            cells.append((f"{chaos}, {var}", base + ["--home", "hammerheads", "--policy", "utility",
                                                     "--chaos", chaos, "--variant", var]))
    e.append(("variants", "4. The paper's protocol variants versus the hardened one under the same chaos", cells))
    e.append(("policies", "5. The decision policies against each other (lossy chaos)", [
        (f"policy {p}", base + ["--home", "hammerheads", "--policy", p, "--chaos", "lossy"])
        for p in ["none", "case-based", "utility", "cost"]] + [
        ("policy case-based, trigger anywhere in the offensive zone",
         base + ["--home", "hammerheads", "--policy", "case-based", "--trigger-zone", "offensive", "--chaos", "lossy"])]))
    return e


def run_cell(sim, args, matches, seconds, jobs, seed, breach_dir):
    cmd = [sim, "--matches", str(matches), "--jobs", str(jobs), "--seconds", str(seconds), "--seed", str(seed),
           "--breach-dir", breach_dir] + args
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 3):
        sys.exit(f"experiments: {' '.join(cmd)} failed ({p.returncode}): {p.stderr}")
    lines = [json.loads(l) for l in p.stdout.splitlines() if l.strip()]
    return cmd, lines[:-1], lines[-1]["summary"], p.returncode


def fmt(summary, key, digits=1):
    m = summary["metrics"].get(key)
    if not m:
        return "n/a"
    lo, hi = m["ci95"]
    return f"{m['mean']:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


COLUMNS = {
    "collaboration": [("interference (s)", "interference_home", 1), ("goal difference", "goal_difference", 2),
                      ("distance (m)", "distance_home", 0)],
    "goalie_support": [("goal unguarded (s)", "goal_unguarded_home", 2), ("goal difference", "goal_difference", 2),
                       ("goals against", "goals_away", 2)],
    "dynamic_roles": [("wasted travel (m)", "wasted_travel_home", 1), ("goal difference", "goal_difference", 2),
                      ("swaps committed", "swaps_committed_home", 2), ("role-less (s)", "roleless_seconds_home", 2),
                      ("loss measured", "loss_fraction_home", 2)],
    "variants": [("double-role moments", "double_role_moments_home", 2),
                 ("double-role time (s)", "double_role_seconds_home", 2),
                 ("role-less time (s)", "roleless_seconds_home", 2), ("swaps committed", "swaps_committed_home", 2),
                 ("swaps attempted", "swaps_attempted_home", 1)],
    "policies": [("swaps committed", "swaps_committed_home", 2), ("wasted travel (m)", "wasted_travel_home", 1),
                 ("goal difference", "goal_difference", 2), ("interference (s)", "interference_home", 1),
                 ("role-less (s)", "roleless_seconds_home", 2)],
}
PLOTS = {"collaboration": "interference_home", "goalie_support": "goal_unguarded_home",
         "variants": "double_role_seconds_home", "policies": "swaps_committed_home"}


def svg_bars(title, labels, summaries, key, path):
    w, h, left, bottom, top = 640, 60 + 28 * len(labels), 300, 30, 30
    vals = [s["metrics"].get(key, {"mean": 0, "ci95": [0, 0]}) for s in summaries]
    vmax = max([v["ci95"][1] for v in vals] + [1e-9])
    scale = (w - left - 20) / vmax
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<text x="{w / 2}" y="18" text-anchor="middle" font-weight="bold">{title}</text>']
    for i, (lab, v) in enumerate(zip(labels, vals)):
        y = top + 28 * i
        out.append(f'<text x="{left - 6}" y="{y + 14}" text-anchor="end">{lab}</text>')
        out.append(f'<rect x="{left}" y="{y + 2}" width="{max(0, v["mean"]) * scale:.1f}" height="18" fill="#4a7ab5"/>')
        lo, hi = (max(0, x) * scale + left for x in v["ci95"])
        out.append(f'<line x1="{lo:.1f}" x2="{hi:.1f}" y1="{y + 11}" y2="{y + 11}" stroke="black"/>')
        out.append(f'<text x="{hi + 4:.1f}" y="{y + 15}">{v["mean"]:.2f}</text>')
    out.append(f'<text x="{left}" y="{h - 8}">{key}: mean and 95 % interval</text></svg>')
    with open(path, "w") as f:
        f.write("\n".join(out))


def svg_lines(title, series, key, path):
    """series: {name: [(loss, summary)]}"""
    w, h, l, r, t, b = 640, 360, 60, 150, 30, 40
    allv = [s["metrics"].get(key, {"ci95": [0, 0]})["ci95"][1] for pts in series.values() for _, s in pts]
    vmax = max(allv + [1e-9])
    X = lambda x: l + x / 0.5 * (w - l - r)
    Y = lambda y: h - b - max(0, y) / vmax * (h - t - b)
    colours = ["#4a7ab5", "#c0504d", "#9bbb59", "#8064a2"]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<text x="{w / 2}" y="18" text-anchor="middle" font-weight="bold">{title}</text>',
           f'<line x1="{l}" x2="{w - r}" y1="{h - b}" y2="{h - b}" stroke="black"/>',
           f'<line x1="{l}" x2="{l}" y1="{t}" y2="{h - b}" stroke="black"/>',
           f'<text x="{(l + w - r) / 2}" y="{h - 8}" text-anchor="middle">loss</text>',
           f'<text x="{l - 6}" y="{t + 4}" text-anchor="end">{vmax:.1f}</text>',
           f'<text x="{l - 6}" y="{h - b}" text-anchor="end">0</text>']
    for x in LOSSES:
        out.append(f'<text x="{X(x):.1f}" y="{h - b + 14}" text-anchor="middle">{int(x * 100)} %</text>')
    for i, (name, pts) in enumerate(series.items()):
        c = colours[i % len(colours)]
        ms = [(x, s["metrics"].get(key)) for x, s in pts if s["metrics"].get(key)]
        out.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>' % (
            c, " ".join(f"{X(x):.1f},{Y(m['mean']):.1f}" for x, m in ms)))
        for x, m in ms:
            out.append(f'<line x1="{X(x):.1f}" x2="{X(x):.1f}" y1="{Y(m["ci95"][0]):.1f}" y2="{Y(m["ci95"][1]):.1f}" stroke="{c}"/>')
        out.append(f'<text x="{w - r + 10}" y="{t + 16 * i + 10}" fill="{c}">{name}</text>')
    out.append(f'<text x="{l + 4}" y="{t + 12}">{key}: mean and 95 % interval</text></svg>')
    with open(path, "w") as f:
        f.write("\n".join(out))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim", default="build/sim/roleswap-sim")
    ap.add_argument("--scale", choices=SCALES, default="full")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--out", default="docs/experiments-results.md", help="markdown tables")
    ap.add_argument("--svg-dir", default="docs/img", help="plots")
    ap.add_argument("--work", default="out/experiments", help="raw JSON lines and breach replays")
    ap.add_argument("--only", action="append", help="run only this experiment (collaboration, goalie_support, "
                    "dynamic_roles, variants, policies); repeatable")
    ap.add_argument("--update", help="replace the <!-- table:KEY --> ... <!-- end:KEY --> blocks of this file")
    a = ap.parse_args()
    matches, seconds = SCALES[a.scale]
    os.makedirs(a.svg_dir, exist_ok=True)
    os.makedirs(a.work, exist_ok=True)
    started = time.time()
    md = [f"<!-- made by: python3 sim/tools/experiments.py --scale {a.scale} --seed {a.seed} -->",
          f"Scale `{a.scale}`: {matches} matches of {seconds} s per cell, seeds {a.seed}..{a.seed + matches - 1} "
          f"(the same seeds in every cell), opponent `chase`. Cells show mean [95 % interval].", ""]
    hardened_breaches = 0
    all_breaches = {}
    blocks = {}
    for key, title, cells in experiments():
        if a.only and key not in a.only:
            continue
        cols = COLUMNS[key]
        block_start = len(md)
        md += [f"<!-- table:{key} -->", f"### {title}", "", "| cell | " + " | ".join(c[0] for c in cols) + " |",
               "|---|" + "---|" * len(cols)]
        summaries = []
        for label, args in cells:
            cmd, lines, summary, rc = run_cell(a.sim, args, matches, seconds, a.jobs, a.seed,
                                               os.path.join(a.work, "breaches"))
            summaries.append(summary)
            with open(os.path.join(a.work, f"{key}-{len(summaries)}.jsonl"), "w") as f:
                f.write("\n".join(json.dumps(l) for l in lines) + "\n")
            variant = args[args.index("--variant") + 1] if "--variant" in args else "hardened"
            if "hammerheads-2000" not in args and variant == "hardened":
                hardened_breaches += summary["breaches"]
            all_breaches[f"{key}: {label}"] = summary["breaches"]
            md.append(f"| {label} | " + " | ".join(fmt(summary, k, d) for _, k, d in cols) + " |")
            print(f"[{time.time() - started:6.0f} s] {key}: {label}: breaches {summary['breaches']}", file=sys.stderr)
        md.append("")
        if key in PLOTS:
            svg = os.path.join(a.svg_dir, f"exp-{key}.svg")
            svg_bars(title, [c[0] for c in cells], summaries, PLOTS[key], svg)
            md += [f"![{title}](img/exp-{key}.svg)", ""]
        else:
            for k in ("wasted_travel_home", "goal_difference"):
                series = {}
                for (label, args), s in zip(cells, summaries):
                    pol = args[args.index("--policy") + 1]
                    loss = float(args[args.index("--loss") + 1])
                    series.setdefault(pol, []).append((loss, s))
                svg = os.path.join(a.svg_dir, f"exp-{key}-{k}.svg")
                svg_lines(f"{title}: {k}", series, k, svg)
                md += [f"![{k}](img/exp-{key}-{k}.svg)", ""]
        md.append(f"<!-- end:{key} -->")
        blocks[key] = "\n".join(md[block_start:])
    elapsed = time.time() - started
    md += [f"Exclusive-role breaches by the hardened variant, all cells and seeds: **{hardened_breaches}**.",
           f"Wall time of this run: {elapsed:.0f} s with --jobs {a.jobs}.", ""]
    with open(a.out, "w") as f:
        f.write("\n".join(md) + "\n")
    if a.update:
        text = open(a.update).read()
        for key, block in blocks.items():
            begin, end = f"<!-- table:{key} -->", f"<!-- end:{key} -->"
            if begin in text and end in text:
                i, j = text.index(begin), text.index(end) + len(end)
                text = text[:i] + block + text[j:]
        with open(a.update, "w") as f:
            f.write(text)
    print("\n".join(md))
    return 1 if hardened_breaches else 0


if __name__ == "__main__":
    sys.exit(main())
