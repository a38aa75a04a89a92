#!/usr/bin/env python3
"""Collects tools/slip_ensemble.sh's kinematics.json files into OUT/ensemble.csv
and prints, per load position, the slip angle's mean and spread over the seeds
next to the paper's (Zhang et al. §3.3). Standard library only.
Usage: slip_ensemble_summary.py OUT_DIR SEED [SEED ...]"""
import csv
import json
import statistics
import sys
from pathlib import Path

# Zhang et al. §3.3: the slip angle at A-C; D has no slip surface.
PAPER_DEG = {"A": 63.0, "B": 40.0, "C": 31.0}
PAPER = {**{p: f"{v:.0f}°" for p, v in PAPER_DEG.items()}, "D": "none"}


def surface(j):
    """(angle_deg, time_s) of a slip entry of kinematics.json, or None."""
    if not j or j.get("no_slip_surface"):
        return None
    return j["angle_deg"], j.get("formed_at_s")


def spread(values):
    if not values:
        return "–"
    if len(values) == 1:
        return f"{values[0]:.1f}°"
    return (f"{statistics.mean(values):.1f}° ± {statistics.stdev(values):.1f}° "
            f"({min(values):.0f}–{max(values):.0f}°)")


def main():
    out, seeds = Path(sys.argv[1]), sys.argv[2:]
    rows = []
    for seed in seeds:
        for p in "ABCD":
            path = out / f"seed{seed}" / f"{p}-kin" / "kinematics.json"
            if not path.exists():
                print(f"missing {path}", file=sys.stderr)
                continue
            j = json.loads(path.read_text())
            onset, last = surface(j.get("slip_onset")), surface(j.get("slip"))
            rows.append({
                "seed": seed, "position": p,
                "onset_deg": onset[0] if onset else "", "onset_s": onset[1] if onset else "",
                "last_deg": last[0] if last else "", "last_formed_s": last[1] if last else "",
                "bonds_broken": j["bonds"]["broken"],
                "end_s": j["time_range_s"][1],
            })
    with open(out / "ensemble.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["seed"])
        w.writeheader()
        w.writerows(rows)
    print("| position | paper | at onset: mean ± sd (range) | with a surface | at the last frame | bonds broken | runs stopped early |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    full = max((r["end_s"] for r in rows), default=0.0)
    for p in "ABCD":
        rs = [r for r in rows if r["position"] == p]
        if not rs:
            continue  # a position this ensemble did not run
        on = [r["onset_deg"] for r in rs if r["onset_deg"] != ""]
        la = [r["last_deg"] for r in rs if r["last_deg"] != ""]
        bb = [r["bonds_broken"] for r in rs]
        stopped = [f"seed {r['seed']} at {r['end_s']:.3f} s" for r in rs if r["end_s"] < full - 1e-6]
        print(f"| {p} | {PAPER[p]} | {spread(on)} | {len(on)} of {len(rs)} | {spread(la)} | "
              f"{statistics.mean(bb):.0f} | {', '.join(stopped) or 'none'} |")
    print()
    paired_trends(rows)
    print(f"wrote {out / 'ensemble.csv'}")


def paired_trends(rows):
    """The paper's trend is a decrease of the angle from A to C. The same
    packing loaded at two positions differs only in the position, so the
    per-seed difference removes the packing's share of the spread; its mean
    over the seeds, with the standard error, says whether the ensemble
    resolves the trend (|mean| > 2 se: resolved)."""
    by = {(r["seed"], r["position"]): r for r in rows}
    seeds = sorted({r["seed"] for r in rows}, key=lambda s: (len(s), s))
    lines = []
    paper = PAPER_DEG
    for a, b in (("A", "B"), ("B", "C"), ("A", "C")):
        cells = []
        for key in ("onset_deg", "last_deg"):
            d = [by[(s, a)][key] - by[(s, b)][key] for s in seeds
                 if (s, a) in by and (s, b) in by
                 and by[(s, a)][key] != "" and by[(s, b)][key] != ""]
            if len(d) < 2:
                cells += ["–", "–"]
                continue
            m, sd = statistics.mean(d), statistics.stdev(d)
            se = sd / len(d) ** 0.5
            cells += [f"{m:+.1f}° ± {se:.1f}° ({sd:.1f}°, {len(d)})",
                      "yes" if abs(m) > 2 * se else "no"]
        if any(c != "–" for c in cells):
            lines.append(f"| {a} − {b} | {paper[a] - paper[b]:+.0f}° | " + " | ".join(cells) + " |")
    if lines:
        print("| difference (same packing) | paper | mean ± se (sd, seeds) at onset | resolved (> 2 se) | at the last frame | resolved (> 2 se) |")
        print("| --- | --- | --- | --- | --- | --- |")
        print("\n".join(lines))


if __name__ == "__main__":
    main()
