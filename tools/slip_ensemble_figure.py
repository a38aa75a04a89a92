#!/usr/bin/env python3
"""One figure of slip-angle ensembles against the paper (Zhang et al. §3.3):
left, the onset angle of every run per load position (a dot per packing, the
mean with two standard errors as a bar, the paper's angle as a red diamond);
right, the per-packing differences A − B, B − C, A − C (mean ± 2 se) against
the paper's. Reads the ensemble.csv files of tools/slip_ensemble_summary.py.
Standard library only.
Usage: slip_ensemble_figure.py OUT.svg "LABEL=path/ensemble.csv" [...]"""
import csv
import statistics
import sys
from html import escape

from slip_ensemble_summary import PAPER_DEG as PAPER  # tools/ is the script's directory
COLOURS = ["#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"]
W, H = 980, 420
LEFT = (70, 40, 560, 340)     # x0, y0, x1, y1 of the angle panel
RIGHT = (650, 40, 950, 340)   # and of the difference panel


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [r for r in rows if r.get("onset_deg", "") != ""]


def mean_se(v):
    if len(v) < 2:
        return (v[0], 0.0) if v else (None, None)
    return statistics.mean(v), statistics.stdev(v) / len(v) ** 0.5


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out = sys.argv[1]
    series = []
    for arg in sys.argv[2:]:
        label, _, path = arg.partition("=")
        series.append((label, load(path)))
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           f'font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>']

    # Angle panel: 0-90 degrees.
    x0, y0, x1, y1 = LEFT
    ya = lambda deg: y1 - (y1 - y0) * deg / 90.0
    for deg in range(0, 91, 15):
        svg.append(f'<line x1="{x0}" x2="{x1}" y1="{ya(deg):.1f}" y2="{ya(deg):.1f}" stroke="#ddd"/>')
        svg.append(f'<text x="{x0 - 6}" y="{ya(deg) + 4:.1f}" text-anchor="end">{deg}°</text>')
    svg.append(f'<text x="{(x0 + x1) / 2}" y="{y0 - 18}" text-anchor="middle" font-size="14">'
               'slip angle at onset, every packing</text>')
    group = (x1 - x0) / 4
    for gi, p in enumerate("ABCD"):
        cx = x0 + group * (gi + 0.5)
        svg.append(f'<text x="{cx:.1f}" y="{y1 + 18}" text-anchor="middle">{p}</text>')
        for si, (label, rows) in enumerate(series):
            sx = cx + group * 0.7 * ((si + 0.5) / len(series) - 0.5)
            colour = COLOURS[si % len(COLOURS)]
            v = [float(r["onset_deg"]) for r in rows if r["position"] == p]
            for k, deg in enumerate(v):
                jitter = ((k * 7) % 11 - 5) * 0.8
                svg.append(f'<circle cx="{sx + jitter:.1f}" cy="{ya(deg):.1f}" r="2.6" '
                           f'fill="{colour}" fill-opacity="0.45"/>')
            m, se = mean_se(v)
            if m is not None:
                svg.append(f'<line x1="{sx:.1f}" x2="{sx:.1f}" y1="{ya(m - 2 * se):.1f}" '
                           f'y2="{ya(m + 2 * se):.1f}" stroke="{colour}" stroke-width="2.5"/>')
                svg.append(f'<line x1="{sx - 8:.1f}" x2="{sx + 8:.1f}" y1="{ya(m):.1f}" '
                           f'y2="{ya(m):.1f}" stroke="{colour}" stroke-width="3"/>')
        # The paper's value on top, as a dashed line across the group.
        if p in PAPER:
            y = ya(PAPER[p])
            svg.append(f'<line x1="{cx - 0.45 * group:.1f}" x2="{cx + 0.45 * group:.1f}" y1="{y:.1f}" '
                       f'y2="{y:.1f}" stroke="#d62728" stroke-dasharray="5 3"/>')
            svg.append(f'<path d="M {cx - 0.45 * group - 6:.1f} {y:.1f} l 6 -6 l 6 6 l -6 6 z" fill="#d62728"/>')
        else:
            svg.append(f'<text x="{cx:.1f}" y="{y0 + 14}" text-anchor="middle" fill="#d62728">paper: none</text>')
    svg.append(f'<rect x="{x0}" y="{y0}" width="{x1 - x0}" height="{y1 - y0}" fill="none" stroke="#333"/>')

    # Difference panel: -60..+60 degrees.
    x0, y0, x1, y1 = RIGHT
    yd = lambda deg: y0 + (y1 - y0) * (60.0 - deg) / 120.0
    for deg in range(-60, 61, 20):
        svg.append(f'<line x1="{x0}" x2="{x1}" y1="{yd(deg):.1f}" y2="{yd(deg):.1f}" '
                   f'stroke="{"#999" if deg == 0 else "#ddd"}"/>')
        svg.append(f'<text x="{x0 - 6}" y="{yd(deg) + 4:.1f}" text-anchor="end">{deg:+d}°</text>')
    svg.append(f'<text x="{(x0 + x1) / 2}" y="{y0 - 18}" text-anchor="middle" font-size="14">'
               'same packing, two positions</text>')
    pairs = (("A", "B"), ("B", "C"), ("A", "C"))
    group = (x1 - x0) / len(pairs)
    for gi, (a, b) in enumerate(pairs):
        cx = x0 + group * (gi + 0.5)
        svg.append(f'<text x="{cx:.1f}" y="{y1 + 18}" text-anchor="middle">{a} − {b}</text>')
        pd = PAPER[a] - PAPER[b]
        svg.append(f'<line x1="{cx - 0.45 * group:.1f}" x2="{cx + 0.45 * group:.1f}" y1="{yd(pd):.1f}" '
                   f'y2="{yd(pd):.1f}" stroke="#d62728" stroke-dasharray="5 3"/>')
        svg.append(f'<path d="M {cx - 0.45 * group - 6:.1f} {yd(pd):.1f} l 6 -6 l 6 6 l -6 6 z" fill="#d62728"/>')
        for si, (label, rows) in enumerate(series):
            by = {(r["seed"], r["position"]): float(r["onset_deg"]) for r in rows}
            d = [by[(s, a)] - by[(s, b)] for (s, p) in by if p == a and (s, b) in by]
            m, se = mean_se(d)
            if m is None:
                continue
            sx = cx + group * 0.6 * ((si + 0.5) / len(series) - 0.5)
            colour = COLOURS[si % len(COLOURS)]
            svg.append(f'<line x1="{sx:.1f}" x2="{sx:.1f}" y1="{yd(m - 2 * se):.1f}" '
                       f'y2="{yd(m + 2 * se):.1f}" stroke="{colour}" stroke-width="2.5"/>')
            svg.append(f'<circle cx="{sx:.1f}" cy="{yd(m):.1f}" r="4" fill="{colour}"/>')
    svg.append(f'<rect x="{x0}" y="{y0}" width="{x1 - x0}" height="{y1 - y0}" fill="none" stroke="#333"/>')

    # Legend.
    lx, ly = 70, H - 30
    svg.append(f'<path d="M {lx - 6} {ly - 4} l 6 -6 l 6 6 l -6 6 z" fill="#d62728"/>')
    svg.append(f'<text x="{lx + 10}" y="{ly}">paper</text>')
    lx += 70
    for si, (label, rows) in enumerate(series):
        colour = COLOURS[si % len(COLOURS)]
        n = len({r["seed"] for r in rows})
        svg.append(f'<rect x="{lx}" y="{ly - 9}" width="14" height="10" fill="{colour}"/>')
        text = f"{escape(label)} ({n} packings)"
        svg.append(f'<text x="{lx + 20}" y="{ly}">{text}</text>')
        lx += 30 + 7 * len(text)
    svg.append(f'<text x="{W - 10}" y="{H - 8}" text-anchor="end" fill="#666" font-size="10">'
               'bars: mean ± 2 standard errors</text>')
    svg.append("</svg>")
    with open(out, "w") as f:
        f.write("\n".join(svg) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
