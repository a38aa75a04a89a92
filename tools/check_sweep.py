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
Rust code, and must equal levels.json's. With a floor_rule (accuracy rule
v2), each level's excess and steps in floor.json are recomputed here too,
and its pick must be the passing candidate with the fewest steps.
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


WIDTH_KEY = {"angle": "angle_width_deg", "rate": "rate_width", "time": "time_width_s",
             "velocity": "velocity_width_m_s", "count": "count_width"}


def rule_values(by, level, seeds, positions):
    """(statistic, kind) -> {seed: value} of the v1 rule's statistics, from the rows alone."""
    def ok(s, p):
        r = by.get((level, str(s), p))
        return r if r is not None and r["run_status"] == "complete" and not r["problems"] else None

    def angle(s, p):
        r = ok(s, p)
        return num(r["angle_deg"]) if r and r["class"] == "face slip" else None

    out = {}
    for p in positions:
        out[(f"angle {p}", "angle")] = {s: angle(s, p) for s in seeds}
    if "A" in positions and "C" in positions:
        out[("A - C", "angle")] = {
            s: angle(s, "A") - angle(s, "C") for s in seeds if angle(s, "A") is not None and angle(s, "C") is not None
        }
    cols = [("face slip", "rate", None), ("formed", "time", "formed_s"), ("E up time", "time", "e_up_s"),
            ("E up", "velocity", "e_up_m_s"), ("H1 at formation", "count", "h1_beyond_at_formation")]
    for name, kind, col in cols:
        for p in positions:
            v = {}
            for s in seeds:
                r = ok(s, p)
                if r is None:
                    continue
                v[s] = (1.0 if r["class"] == "face slip" else 0.0) if col is None else num(r[col])
            out[(f"{name} {p}", kind)] = v
    return {k: {s: x for s, x in v.items() if x is not None} for k, v in out.items()}


def check_floor(d, rows, by, spec, seeds, levels, problems):
    fr = spec.get("floor_rule")
    path = d / "floor.json"
    if fr is None:
        if path.exists():
            problems.append("floor.json without a floor_rule in the spec")
        return
    if not path.exists():
        problems.append("the spec has a floor_rule and floor.json is missing")
        return
    got = json.loads(path.read_text())["floor_rule"]
    base = spec["base"]["name"]
    ps = spec["base"].get("positions", spec["positions"])
    ref = rule_values(by, base, seeds, ps)

    def changes(level):
        v = rule_values(by, level, seeds, ps)
        return {k: {s: x - ref[k][s] for s, x in v[k].items() if s in ref[k]} for k in v}

    floor = changes(fr["floor"])

    def steps(level):
        rs = [r for r in rows if r["level"] == level]
        if any(num(r["dt_s"]) in (None, 0.0) for r in rs):
            return None
        return sum(round(num(r["duration_s"]) / num(r["dt_s"])) for r in rs)

    verdicts = {v["level"]: v for v in got["levels"]}
    expect = [l["name"] for l in levels if l["name"] not in (base, fr["floor"])]
    if list(verdicts) != expect:
        problems.append(f"floor.json judges {list(verdicts)}, expected {expect}")
        return
    for name in expect:
        lv, v = changes(name), verdicts[name]
        used = [k for k in lv if len(lv[k]) >= fr["min_pairs"] and len(floor[k]) >= fr["min_pairs"]]
        ms = lambda c: sum(x * x for x in c.values()) / len(c)
        w2 = lambda k: spec["rule"][WIDTH_KEY[k[1]]] ** 2
        den = sum(ms(floor[k]) / w2(k) for k in used)
        excess = sum(ms(lv[k]) / w2(k) for k in used) / den if den > 0 else None
        if v["statistics"] != len(used):
            problems.append(f"floor.json {name}: {v['statistics']} statistics, the rows give {len(used)}")
        if (excess is None) != (v["excess"] is None) or (excess is not None and abs(excess - v["excess"]) > 1e-9 * max(1, excess)):
            problems.append(f"floor.json {name}: excess {v['excess']}, the rows give {excess}")
        if v["steps"] != steps(name):
            problems.append(f"floor.json {name}: steps {v['steps']}, the rows give {steps(name)}")
        upper = v["excess_upper"]
        if v["passes"] != (upper is not None and upper < fr["excess_max"]
                           and all(r["run_status"] == "complete" and not r["problems"] for r in rows if r["level"] == name)):
            problems.append(f"floor.json {name}: passes = {v['passes']} with upper bound {upper}")
    null_passes = verdicts[fr["null"]]["passes"]
    if got["null_passes"] != null_passes:
        problems.append(f"floor.json: null_passes {got['null_passes']}, its verdict says {null_passes}")
    # Ties go to the first in the spec's order, the base last.
    candidates = [(verdicts[n]["steps"], i, n) for i, n in enumerate(expect)
                  if n != fr["null"] and verdicts[n]["passes"] and verdicts[n]["steps"] is not None]
    if steps(base) is not None:
        candidates.append((steps(base), len(expect), base))
    pick = min(candidates)[2] if null_passes and candidates else None
    if got["pick"] != pick:
        problems.append(f"floor.json: pick {got['pick']!r}, the verdicts give {pick!r}")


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
    check_floor(d, rows, by, spec, seeds, levels, problems)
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
    floor = ""
    if spec.get("floor_rule"):
        got = json.loads((d / "floor.json").read_text())["floor_rule"]
        floor = f"; accuracy rule v2 recomputed: {len(got['levels'])} excesses, null passes {got['null_passes']}, pick {got['pick']}"
    print(f"{d}: {len(rows)} runs over {len(levels)} levels, paired, every interval present; figures {', '.join(figures)}{floor}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
