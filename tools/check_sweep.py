#!/usr/bin/env python3
"""Checks a sweep's outputs against its spec (tools for .ci/run).

usage: check_sweep.py DIR SPEC

Every planned run has a complete row; the levels pair on the same packings
(the same psi6 for the same seed wherever the geometry is the base's); every
level is in levels.json with an interval wherever it has two or more pairs;
a level that changes the model changes some run (a level that changes
nothing would be a silent no-op); the figures are SVG; walls.json has a wall
time for every level; with a rule, its pick (walls.json) is a level that
passes it (levels.json) and no passing level is faster.
"""
import csv
import json
import sys
import tomllib
from pathlib import Path


def seeds_of(text):
    if ".." in text:
        a, b = text.split("..")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def main(d, spec_path):
    d = Path(d)
    spec = tomllib.loads(Path(spec_path).read_text())
    seeds = seeds_of(spec["seeds"])
    levels = [spec["base"]] + spec.get("levels", [])
    rows = list(csv.DictReader(open(d / "rows.csv")))
    problems = []
    expected = sum(len(seeds) * len(l.get("positions", spec["positions"])) for l in levels)
    if len(rows) != expected:
        problems.append(f"rows.csv has {len(rows)} rows, the spec plans {expected}")
    for r in rows:
        if r["run_status"] != "complete" or r["problems"]:
            problems.append(f"{r['level']} seed {r['seed']} {r['position']}: {r['run_status']} {r['problems']}")
    by = {(r["level"], r["seed"], r["position"]): r for r in rows}
    base = spec["base"]["name"]
    for l in levels[1:]:
        same_packing = not l.get("packing")
        changed = False
        for s in seeds:
            for p in l.get("positions", spec["positions"]):
                r, b = by.get((l["name"], str(s), p)), by.get((base, str(s), p))
                if r is None or b is None:
                    continue
                if same_packing and r["psi6_mean"] != b["psi6_mean"]:
                    problems.append(f"{l['name']} seed {s}: not on the base's packing (psi6 {r['psi6_mean']} vs {b['psi6_mean']})")
                if (r["peak_plate_force_n"], r["bonds_broken"]) != (b["peak_plate_force_n"], b["bonds_broken"]):
                    changed = True
        if not changed:
            problems.append(f"level {l['name']}: no run differs from the base (the level changed nothing)")
    table = json.loads((d / "levels.json").read_text())
    names = [l["level"] for l in table["levels"]]
    if names != [l["name"] for l in levels]:
        problems.append(f"levels.json has {names}")
    for l in table["levels"]:
        for st in l["stats"]:
            if st["paired_n"] >= 2 and st["change_ci"] is None:
                problems.append(f"{l['level']} {st['statistic']}: {st['paired_n']} pairs and no interval")
            if st["n"] >= 1 and st["mean"] is None:
                problems.append(f"{l['level']} {st['statistic']}: values and no mean")
    walls = json.loads((d / "walls.json").read_text())
    wall = {w["level"]: w["wall_s"] for w in walls["levels"]}
    if list(wall) != names:
        problems.append(f"walls.json has {list(wall)}")
    for n, w in wall.items():
        if w is None or not w > 0:
            problems.append(f"level {n}: wall time {w}")
    if "rule" in spec:
        passing = [l["level"] for l in table["levels"] if l["rule"] and l["rule"][0]]
        pick = walls["pick"]
        if pick not in passing:
            problems.append(f"the rule's pick {pick!r} is not a level that passes ({passing})")
        elif any(wall[n] is not None and wall[n] < wall[pick] for n in passing):
            problems.append(f"the pick {pick!r} is not the fastest passing level ({wall})")
    figures = ["effects.svg", "scatter.svg"] + (["pareto.svg"] if "rule" in spec else [])
    for f in figures:
        if not (d / f).exists():
            problems.append(f"{f} is missing")
            continue
        text = (d / f).read_text()
        if not text.lstrip().startswith("<svg") or "</svg>" not in text:
            problems.append(f"{f} is not an SVG document")
    md = (d / "levels.md").read_text()
    for n in names:
        if f"`{n}`" not in md:
            problems.append(f"levels.md does not name {n}")
    if problems:
        print(f"{d}: {len(problems)} problem(s)")
        for p in problems:
            print("  " + p)
        return 1
    print(f"{d}: {len(rows)} runs over {len(levels)} levels, paired, every interval present; figures {', '.join(figures)}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
