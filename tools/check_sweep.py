#!/usr/bin/env python3
"""Checks a sweep's outputs against its spec (tools for .ci/run).

usage: check_sweep.py DIR SPEC

Every planned run has a complete row; the levels pair on the same packings
(the same psi6 for the same seed wherever the geometry is the base's); every
level is in levels.json with an interval wherever it has two or more pairs;
a level that changes the model changes some run (a level that changes
nothing would be a silent no-op); the figures are SVG; walls.json has a wall
time for every level; with a rule, its pick (walls.json) is a level that
passes it (levels.json) and no passing level is faster. The statistics
reported beside the rule's (exit depths, C - A exit depth, angles by exit
kind, class counts, psi6) are recomputed here from rows.csv, apart from the
Rust code, and must equal levels.json's.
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


def num(text):
    return float(text) if text not in ("", None) else None


def mean(xs):
    return sum(xs) / len(xs) if xs else None


def reported_values(by, level, seeds, positions):
    """statistic -> {seed: value} of one level, from the rows alone."""
    def slip(s, p):
        r = by.get((level, str(s), p))
        ok = r is not None and r["run_status"] == "complete" and not r["problems"]
        return r if ok and r["class"] == "face slip" else None

    out = {}
    for p in positions:
        out[f"exit depth {p}"] = {s: num(slip(s, p)["exit_depth_d"]) for s in seeds if slip(s, p)}
    if "A" in positions and "C" in positions:
        v = {}
        for s in seeds:
            a, c = slip(s, "A"), slip(s, "C")
            if a and c and a["exit_kind"] and a["exit_kind"] == c["exit_kind"]:
                v[s] = num(c["exit_depth_d"]) - num(a["exit_depth_d"])
        out["C - A exit depth"] = v
    for kind in ("face", "toe", "floor"):
        for p in positions:
            out[f"angle {p} by {kind}"] = {
                s: num(slip(s, p)["angle_deg"]) for s in seeds if slip(s, p) and slip(s, p)["exit_kind"] == kind
            }
    return {k: {s: x for s, x in v.items() if x is not None} for k, v in out.items()}


def class_counts(rows, level, positions):
    out = []
    for p in positions:
        counts = {}
        for r in rows:
            if r["level"] != level or r["position"] != p:
                continue
            if r["run_status"] != "complete" or r["problems"]:
                c = "did not run through"
            elif r["class"] == "face slip" and r["exit_kind"]:
                c = f"face slip, {r['exit_kind']}"
            else:
                c = r["class"] or "unread"
            counts[c] = counts.get(c, 0) + 1
        out += [{"position": p, "class": c, "runs": n} for c, n in sorted(counts.items())]
    return out


def check_reported(rows, by, spec, seeds, levels, table, problems):
    base = spec["base"]["name"]
    base_positions = spec["base"].get("positions", spec["positions"])
    close = lambda a, b: (a is None and b is None) or (a is not None and b is not None and abs(a - b) < 1e-9)
    for l, got in zip(levels, table["levels"]):
        ps = l.get("positions", spec["positions"])
        mine = reported_values(by, l["name"], seeds, ps)
        theirs = reported_values(by, base, seeds, base_positions)
        stats = {st["statistic"]: st for st in got.get("reported", [])}
        if set(stats) != set(mine):
            problems.append(f"{l['name']}: reported statistics {sorted(stats)}, expected {sorted(mine)}")
            continue
        for name, v in mine.items():
            st = stats[name]
            pairs = [x - theirs[name][s] for s, x in v.items() if s in theirs.get(name, {})]
            if st["n"] != len(v) or not close(st["mean"], mean(list(v.values()))):
                problems.append(f"{l['name']} {name}: n {st['n']} mean {st['mean']}, the rows give {len(v)} and {mean(list(v.values()))}")
            if st["paired_n"] != len(pairs) or not close(st["change"], mean(pairs)):
                problems.append(f"{l['name']} {name}: change {st['change']} over {st['paired_n']}, the rows give {mean(pairs)} over {len(pairs)}")
        if got.get("classes") != class_counts(rows, l["name"], ps):
            problems.append(f"{l['name']}: classes {got.get('classes')} differ from the rows' {class_counts(rows, l['name'], ps)}")
        psi = {}
        for r in rows:
            if r["level"] == l["name"] and num(r["psi6_mean"]) is not None:
                psi.setdefault(r["seed"], num(r["psi6_mean"]))
        if not close(got.get("psi6_mean"), mean(list(psi.values()))):
            problems.append(f"{l['name']}: psi6 {got.get('psi6_mean')}, the rows give {mean(list(psi.values()))}")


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
    check_reported(rows, by, spec, seeds, levels, table, problems)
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
