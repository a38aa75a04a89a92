"""Recompute an ensemble study's statistics from its rows, independently.

usage: check_ensemble.py DIR [--min-runs N]

DIR holds `rows.csv` and `summary.json` as `slope-sim study paper --seeds ...`
writes them. Every statistic of each condition's summary is recomputed here
from the rows with numpy and scipy (not from the study's own code) and
compared:
  - counts: runs, packings, failed runs, mechanism classes per position;
  - means, sample sd and se of the angles per position, of the paired
    per-packing differences A - B, B - C, A - C, of the H1 change and of
    the warning leads (exact, 1e-9);
  - bootstrap 95 % intervals: they hold the mean, lie within the values'
    range and match numpy's own percentile bootstrap (100 000 resamples)
    within 0.25 se (the study draws 4000: its Monte Carlo error is about
    0.04 se);
  - Wilson 95 % intervals of every rate (scipy's binomtest, 1e-9);
  - exact binomial tails of E's orders against 1/6 (scipy, 1e-9);
  - the within-packing Spearman rho (mean of each packing's scipy rho,
    1e-9) and its permutation p (exact enumeration here when small, else
    100 000 random permutations, within 0.01);
  - the KS statistic of the pooled angles against uniform on [0, 90]
    (scipy, 1e-9) and its p (scipy's exact p, within 0.02 + 10 %);
  - the verdict of every claim, re-derived from the rules in
    docs/paper-study.md ("Claims table v1").
Exit 1 on any mismatch, listing each.
"""

import argparse
import csv
import itertools
import json
import math
import pathlib
import sys

import numpy as np
from scipy import stats

ORDER = ["A", "B", "C", "D"]
PAPER = {"A": 63.0, "B": 40.0, "C": 31.0}
MIN_N = 5
problems = []


def fail(msg):
    problems.append(msg)


def close(what, got, want, tol=1e-9):
    if got is None or want is None:
        if got is not want and not (got is None and want is None):
            fail(f"{what}: summary {got}, recomputed {want}")
        return
    if not math.isclose(got, want, rel_tol=tol, abs_tol=tol):
        fail(f"{what}: summary {got}, recomputed {want}")


def num(v):
    return float(v) if v not in ("", None) else None


def mean_stat(v):
    v = np.asarray(v, float)
    n = len(v)
    return {
        "n": n,
        "mean": float(v.mean()) if n else None,
        "sd": float(v.std(ddof=1)) if n >= 2 else None,
        "se": float(v.std(ddof=1) / math.sqrt(n)) if n >= 2 else None,
    }


def bootstrap_ci(v, rng, resamples=100_000):
    v = np.asarray(v, float)
    means = v[rng.integers(0, len(v), size=(resamples, len(v)))].mean(axis=1)
    return np.quantile(means, [0.025, 0.975])


def check_mean(what, s, v, rng):
    want = mean_stat(v)
    if s["n"] != want["n"]:
        fail(f"{what}: n {s['n']}, recomputed {want['n']}")
        return
    for k in ("mean", "sd", "se"):
        close(f"{what} {k}", s[k], want[k])
    if want["n"] < 2:
        if s["ci"] is not None:
            fail(f"{what}: an interval from {want['n']} value(s)")
        return
    lo, hi = s["ci"]
    m, se = want["mean"], want["se"]
    if not (min(v) - 1e-9 <= lo <= m + 1e-9 and m - 1e-9 <= hi <= max(v) + 1e-9):
        fail(f"{what}: interval [{lo}, {hi}] is not around the mean {m} within the values")
    if se > 0:
        rlo, rhi = bootstrap_ci(v, rng)
        if abs(lo - rlo) > 0.25 * se or abs(hi - rhi) > 0.25 * se:
            fail(f"{what}: bootstrap [{lo:.4f}, {hi:.4f}], numpy's [{rlo:.4f}, {rhi:.4f}] (se {se:.4f})")


def check_rate(what, s, k, n):
    if (s["k"], s["n"]) != (k, n):
        fail(f"{what}: {s['k']}/{s['n']}, recomputed {k}/{n}")
        return
    if n == 0:
        if s["ci"] is not None:
            fail(f"{what}: an interval of no trials")
        return
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    close(f"{what} Wilson low", s["ci"][0], max(ci.low, 0.0))
    close(f"{what} Wilson high", s["ci"][1], min(ci.high, 1.0))


def rate_verdict(r):
    if r["ci"] is not None and r["n"] >= MIN_N and r["ci"][0] > 0.5:
        return "reproduced"
    if r["ci"] is not None and r["n"] >= MIN_N and r["ci"][1] < 0.5:
        return "contradicted"
    return "not resolved"


def within_spearman(groups, rng):
    usable = [g for g in groups if len(g) >= 3 and len({x for x, _ in g}) > 1 and len({y for _, y in g}) > 1]
    if not usable:
        return None

    def stat(ys):
        return float(np.mean([stats.spearmanr([x for x, _ in g], y).statistic for g, y in zip(usable, ys)]))

    ys = [[y for _, y in g] for g in usable]
    obs = stat(ys)
    total = math.prod(math.factorial(len(y)) for y in ys)
    if total <= 20000:
        joint = itertools.product(*[list(itertools.permutations(y)) for y in ys])
        hits = [abs(stat(p)) >= abs(obs) - 1e-12 for p in joint]
        p, tol = sum(hits) / len(hits), 1e-9
    else:
        n = 100_000
        # Spearman's rho as Pearson's r of ranks, for every permutation at once
        acc = np.zeros(n)
        for g, y in zip(usable, ys):
            b = stats.rankdata([x for x, _ in g])
            b = b - b.mean()
            a = stats.rankdata(y)[np.argsort(rng.random((n, len(y))), axis=1)]
            a = a - a.mean(axis=1, keepdims=True)
            acc += (a * b).sum(axis=1) / np.sqrt((a**2).sum(axis=1) * (b**2).sum())
        acc /= len(usable)
        p, tol = float(np.mean(np.abs(acc) >= abs(obs) - 1e-12)), 0.01
    return obs, p, len(usable), tol


def order_test(rows, value, increasing):
    by = {}
    for r in rows:
        v = value(r)
        if v is not None:
            by.setdefault(r["seed"], {})[r["position"]] = v
    triples = [(m["A"], m["B"], m["C"]) for m in by.values() if all(p in m for p in "ABC")]
    if not triples:
        return None
    up = lambda t: t[0] < t[1] < t[2]
    down = lambda t: t[0] > t[1] > t[2]
    k = sum((up if increasing else down)(t) for t in triples)
    kr = sum((down if increasing else up)(t) for t in triples)
    n = len(triples)
    tail = lambda k: 1.0 if k == 0 else float(stats.binom.sf(k - 1, n, 1 / 6))
    return k, kr, n, tail(k), tail(kr)


def check_condition(s, rows, rng):
    c = s["condition"]
    ok = [r for r in rows if r["run_status"] == "complete" and not r["problems"]]
    if s["runs"] != len(rows):
        fail(f"{c}: runs {s['runs']}, rows {len(rows)}")
    if len(s["failed"]) != len(rows) - len(ok):
        fail(f"{c}: {len(s['failed'])} failed listed, {len(rows) - len(ok)} in the rows")
    if s["packings"] != len({r["seed"] for r in rows}):
        fail(f"{c}: packings {s['packings']}")
    face = lambda r: r["class"] == "face slip"
    verdicts = {}
    by_pos = {p["position"]: p for p in s["positions"]}
    for p in ORDER:
        at = [r for r in rows if r["position"] == p]
        if not at:
            if p in by_pos:
                fail(f"{c} {p}: statistics of no runs")
            continue
        ps = by_pos.get(p)
        if ps is None:
            fail(f"{c} {p}: {len(at)} runs but no statistics")
            continue
        classes = {}
        for r in at:
            classes[r["class"] or "n/a"] = classes.get(r["class"] or "n/a", 0) + 1
        if ps["classes"] != classes or ps["runs"] != len(at):
            fail(f"{c} {p}: classes {ps['classes']}, recomputed {classes}")
        check_rate(f"{c} {p} face slips", ps["face_slip"], sum(map(face, at)), len(at))
        angles = [num(r["angle_deg"]) for r in at if face(r) and num(r["angle_deg"]) is not None]
        check_mean(f"{c} {p} angle", ps["angle"], angles, rng)
        if p in PAPER:
            lo_hi = ps["angle"]["ci"]
            fs = ps["face_slip"]
            mostly_not = fs["n"] >= MIN_N and fs["ci"] is not None and fs["ci"][1] < 0.5
            n = ps["angle"]["n"]
            if mostly_not:
                v = "contradicted"
            elif lo_hi and n >= MIN_N and not (lo_hi[0] <= PAPER[p] <= lo_hi[1]):
                v = "contradicted"
            elif lo_hi and n >= MIN_N and lo_hi[1] - lo_hi[0] <= 20.0:
                v = "reproduced"
            else:
                v = "not resolved"
            verdicts[f"slip angle {PAPER[p]:.0f}° at {p}"] = v
        if p == "D":
            v = {"reproduced": "contradicted", "contradicted": "reproduced"}.get(rate_verdict(ps["face_slip"]), "not resolved")
            verdicts["no slip surface at D"] = v
    by = {}
    for r in rows:
        if face(r) and num(r["angle_deg"]) is not None:
            by.setdefault(r["seed"], {})[r["position"]] = num(r["angle_deg"])
    diffs = dict((k, v) for k, v in s["differences"])
    for a, b in [("A", "B"), ("B", "C"), ("A", "C")]:
        d = [m[a] - m[b] for _, m in sorted(by.items()) if a in m and b in m]
        check_mean(f"{c} {a} − {b}", diffs[f"{a} − {b}"], d, rng)
    ac = diffs["A − C"]
    if ac["ci"] and ac["n"] >= MIN_N and ac["ci"][0] > 0:
        v = "reproduced"
    elif ac["ci"] and ac["n"] >= MIN_N and (ac["ci"][1] < 0 or ac["ci"][1] < 32.0):
        v = "contradicted"
    else:
        v = "not resolved"
    verdicts["the angle falls from A to C (A − C = +32°)"] = v
    groups = [[(0.0025 + 0.010 * ORDER.index(p), a) for p, a in sorted(m.items())] for _, m in sorted(by.items())]
    sp = within_spearman(groups, rng)
    if sp is None or s["spearman"] is None:
        if (sp is None) != (s["spearman"] is None):
            fail(f"{c} Spearman: summary {s['spearman']}, recomputed {sp}")
    else:
        close(f"{c} Spearman rho", s["spearman"][0], sp[0])
        if abs(s["spearman"][1] - sp[1]) > sp[3]:
            fail(f"{c} Spearman p: summary {s['spearman'][1]}, recomputed {sp[1]}")
        if s["spearman"][2] != sp[2]:
            fail(f"{c} Spearman groups: summary {s['spearman'][2]}, recomputed {sp[2]}")
    abc = [r for r in rows if r["position"] in ("A", "B", "C")]
    for key, value, inc, claim in [
        ("e_up_later", lambda r: num(r["e_up_s"]), True, "E's upward peak comes later from A to C"),
        ("e_down_weaker", lambda r: abs(num(r["e_down_m_s"])) if num(r["e_down_m_s"]) is not None else None, False,
         "E's downward peak is weaker from A to C"),
    ]:
        t = order_test(abc, value, inc)
        got = s[key]
        if t is None or got is None:
            if (t is None) != (got is None):
                fail(f"{c} {key}: summary {got}, recomputed {t}")
            verdicts[claim] = "not resolved"
            continue
        k, kr, n, p, pr = t
        check_rate(f"{c} {key} ordered", got["ordered"], k, n)
        check_rate(f"{c} {key} reversed", got["reversed"], kr, n)
        close(f"{c} {key} p", got["p"], p)
        close(f"{c} {key} p reversed", got["p_reversed"], pr)
        verdicts[claim] = "not resolved" if n < MIN_N else "reproduced" if p < 0.05 else "contradicted" if pr < 0.05 else "not resolved"
    for key, col in [("h0_three_levels", "h0_levels_all"), ("h0_three_levels_loaded", "h0_levels_loaded")]:
        v = [int(r[col]) for r in abc if r[col] != ""]
        check_rate(f"{c} {key}", s[key], sum(x == 3 for x in v), len(v))
    verdicts["H0 shows three levels at 0.2 s"] = rate_verdict(s["h0_three_levels"])
    slips = [r for r in rows if face(r) and r["formed_s"] != ""]
    change = [int(r["h1_beyond_at_formation"]) - int(r["h1_beyond_preload"]) for r in slips
              if r["h1_beyond_at_formation"] != "" and r["h1_beyond_preload"] != ""]
    check_mean(f"{c} H1 change", s["h1_change"], change, rng)
    h = s["h1_change"]
    verdicts["H1 bars beyond ε = 1.5 mark the slip surface"] = (
        "reproduced" if h["ci"] and h["n"] >= MIN_N and h["ci"][0] > 0 else
        "contradicted" if h["ci"] and h["n"] >= MIN_N and h["ci"][1] < 0 else "not resolved")
    leads = [num(r["lead_s"]) for r in slips if r["lead_s"] != ""]
    check_mean(f"{c} lead", s["lead_s"], leads, rng)
    warned = [r for r in slips if r["warning_note"] == ""]
    check_rate(f"{c} warning first", s["warning_first"], sum(x > 0 for x in leads), len(warned))
    no_base = sum(r["warning_note"].startswith("no baseline") for r in slips)
    if s["no_baseline"] != no_base:
        fail(f"{c} no baseline: summary {s['no_baseline']}, recomputed {no_base}")
    verdicts["the topology warns before the slip"] = rate_verdict(s["warning_first"])
    pooled = [num(r["angle_deg"]) for r in rows if face(r) and num(r["angle_deg"]) is not None]
    if pooled:
        x = np.clip(np.asarray(pooled) / 90.0, 0, 1)
        ks = stats.kstest(x, "uniform", method="exact")
        close(f"{c} KS D", s["ks_uniform"][0], float(ks.statistic))
        if abs(s["ks_uniform"][1] - ks.pvalue) > 0.02 + 0.1 * ks.pvalue:
            fail(f"{c} KS p: summary {s['ks_uniform'][1]}, scipy's exact {ks.pvalue}")
    elif s["ks_uniform"] is not None:
        fail(f"{c} KS of no angles")
    claims = {cl["claim"]: cl["verdict"] for cl in s["claims"]}
    if set(claims) != set(verdicts):
        fail(f"{c} claims: summary {sorted(claims)}, rules {sorted(verdicts)}")
    for k, v in verdicts.items():
        if claims.get(k) != v:
            fail(f"{c} claim '{k}': summary {claims.get(k)}, rule gives {v}")
    return len(ok)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("--min-runs", type=int, default=1, help="fewest complete runs a condition must have")
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.dir / "rows.csv", newline="")))
    summary = json.load(open(a.dir / "summary.json"))
    if summary["one_draw"]:
        sys.exit(f"{a.dir}: a one-draw study has no ensemble statistics")
    rng = np.random.default_rng(12345)
    for s in summary["summaries"]:
        of = [r for r in rows if r["condition"] == s["condition"]]
        n_ok = check_condition(s, of, rng)
        if n_ok < a.min_runs:
            fail(f"{s['condition']}: {n_ok} complete runs, fewer than --min-runs {a.min_runs}")
        print(f"{a.dir} {s['condition']}: {len(of)} rows, {n_ok} complete, {len(s['claims'])} claims re-derived")
    if problems:
        print("\n".join(f"MISMATCH {p}" for p in problems))
        sys.exit(1)
    print(f"{a.dir}: every statistic and verdict recomputed from the rows agrees")


if __name__ == "__main__":
    main()
