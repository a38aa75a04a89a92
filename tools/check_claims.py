"""Recompute the v2 claims table of an ensemble from its rows, independently.

usage: check_claims.py DIR [--self-test]

DIR holds `rows.csv` and `summary.json` (`claims_v2`) as `slope-sim study
paper` writes them. The rules are docs/paper-study.md, "Claims table v2";
everything here is written from that text with numpy, scipy and statsmodels,
none of the study's code:
  - the geometric nulls: chords from the rows' plate edges and exit points,
    N1's exit-held geometric part, N2's uniform exits (Monte Carlo);
  - every raw p: Fisher's exact test (scipy), exact or random sign-flip
    tests, two-sample and Spearman permutation tests, binomial tails;
    exact ones to 1e-9, Monte Carlo ones within their sampling error;
  - Holm's adjustment of the summary's raw p-values (statsmodels, 1e-9);
  - every verdict from the rules, with the summary's adjusted p-values (a
    verdict that a recomputed p would flip across 0.05 is reported as a
    borderline note, not a mismatch).
Exit 1 on any mismatch, listing each.
"""

import argparse
import copy
import csv
import itertools
import json
import math
import pathlib
import sys

import numpy as np
from scipy import stats
from statsmodels.stats.multitest import multipletests

PAPER = {"A": 63.0, "B": 40.0, "C": 31.0}
MARGIN = 5.0
FALL = 32.0
ALPHA = 0.05
MIN_N = 5
DRAWS = 100_000
GRID_S = 5e-3
problems, notes = [], []


def fail(msg):
    problems.append(msg)


def num(v):
    return float(v) if v not in ("", None) else None


def chord(edge, exit_, side):
    return abs(math.degrees(math.atan2(edge[1] - exit_[1], side * (exit_[0] - edge[0]))))


class Run:
    def __init__(self, r):
        self.seed = int(r["seed"])
        self.position = r["position"]
        self.complete = r["run_status"] == "complete" and r["problems"] == ""
        self.face_slip = r["class"] == "face slip"
        self.angle = num(r["angle_deg"])
        self.kind = r.get("exit_kind") or None
        pts = [num(r.get(k)) for k in ("plate_edge_x_mm", "plate_edge_y_mm", "exit_x_mm", "exit_y_mm",
                                         "crest_x_mm", "crest_y_mm", "toe_x_mm", "toe_y_mm")]
        self.geo = None
        if self.kind and all(p is not None for p in pts):
            self.geo = {"edge": pts[0:2], "exit": pts[2:4], "crest": pts[4:6], "toe": pts[6:8], "kind": self.kind}
            self.geo["side"] = 1.0 if pts[6] >= pts[4] else -1.0
        self.depth = num(r.get("exit_depth_d"))
        self.formed = num(r["formed_s"])
        self.warning = num(r["warning_s"])
        g = r.get("h1_beyond_5ms", "")
        self.h1 = [int(x) for x in g.split(";")] if g else []
        self.e_up = num(r["e_up_s"])
        down = num(r["e_down_m_s"])
        self.e_down = abs(down) if down is not None else None
        self.h0 = int(r["h0_levels_all"]) if r["h0_levels_all"] != "" else None
        m, rnd = num(r.get("h1_place_mean_d")), num(r.get("h1_place_random_mean_d"))
        self.place = (m, rnd) if m is not None and rnd is not None else None


def support(g, u):
    if g["kind"] in ("face", "toe"):
        c, t = g["crest"], g["toe"]
        return [c[0] + u * (t[0] - c[0]), c[1] + u * (t[1] - c[1])]
    e, t = g["edge"], g["toe"]
    return [e[0] + u * (t[0] - e[0]), g["exit"][1]]


def n2(geos, observed, rng):
    u = rng.random((DRAWS, len(geos)))
    chords = np.empty_like(u)
    for j, g in enumerate(geos):
        if g["kind"] in ("face", "toe"):
            c, t = np.array(g["crest"]), np.array(g["toe"])
            x = c[0] + u[:, j] * (t[0] - c[0])
            y = c[1] + u[:, j] * (t[1] - c[1])
        else:
            x = g["edge"][0] + u[:, j] * (g["toe"][0] - g["edge"][0])
            y = np.full(DRAWS, g["exit"][1])
        chords[:, j] = np.abs(np.degrees(np.arctan2(g["edge"][1] - y, g["side"] * (x - g["edge"][0]))))
    means = chords.mean(axis=1)
    centre = means.mean()
    hits = np.sum(np.abs(means - centre) >= abs(observed - centre) - 1e-12)
    return centre, (hits + 1) / (DRAWS + 1)


def sign_flip(d, tail, rng):
    d = np.asarray(d, float)
    n, obs = len(d), d.mean()
    if 2**n <= DRAWS:
        signs = np.array(list(itertools.product([1.0, -1.0], repeat=n)))
        exact = True
    else:
        signs = rng.choice([1.0, -1.0], size=(DRAWS, n))
        exact = False
    m = (signs * d).mean(axis=1)
    tol = 1e-12 * max(abs(obs), 1.0)
    hits = {"greater": m >= obs - tol, "less": m <= obs + tol, "both": np.abs(m) >= abs(obs) - tol}[tail].sum()
    return (hits / len(m), True) if exact else ((hits + 1) / (DRAWS + 1), False)


def two_sample(x, y, rng):
    pool = np.concatenate([x, y])
    obs = np.mean(x) - np.mean(y)
    perm = np.argsort(rng.random((DRAWS, len(pool))), axis=1)
    p = pool[perm]
    d = p[:, : len(x)].mean(axis=1) - p[:, len(x):].mean(axis=1)
    return (np.sum(d >= obs - 1e-12) + 1) / (DRAWS + 1)


def spearman_perm(x, y, rng):
    obs = stats.spearmanr(x, y).statistic
    rx = stats.rankdata(x) - np.mean(stats.rankdata(x))
    ry = stats.rankdata(y)
    a = ry[np.argsort(rng.random((DRAWS, len(y))), axis=1)]
    a = a - a.mean(axis=1, keepdims=True)
    rho = (a * rx).sum(axis=1) / np.sqrt((a**2).sum(axis=1) * (rx**2).sum())
    return obs, (np.sum(rho >= obs - 1e-12) + 1) / (DRAWS + 1)


def boot_ci(v, rng, resamples=100_000):
    v = np.asarray(v, float)
    m = v[rng.integers(0, len(v), size=(resamples, len(v)))].mean(axis=1)
    return np.quantile(m, [0.025, 0.975])


def wilson(k, n):
    if n == 0:
        return None
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    return max(ci.low, 0.0), min(ci.high, 1.0)


def median(v):
    return float(np.median(v))


class Expect:
    """What a claim should read: its statistics' flags and its raw p-values."""

    def __init__(self, rule, ps, tol, **flags):
        self.rule, self.ps, self.tol, self.flags = rule, ps, tol, flags


def decide(e, adj):
    sig = lambda k: k < len(adj) and adj[k] is not None and adj[k] < ALPHA
    f = e.flags
    if not f.get("enough", True):
        return "not resolved"
    if e.rule == "equivalence":
        if f["contradicted"]:
            return "contradicted"
        if f["matched"]:
            return "reproduced" if sig(0) else "set by geometry"
        return "not resolved"
    if e.rule == "no_slip":
        if f["above_half"]:
            return "contradicted"
        return "reproduced" if f["below_half"] and sig(0) else "not resolved"
    if e.rule == "directed":
        if f["supports"] and sig(0):
            return "reproduced"
        return "contradicted" if f["against"] else "not resolved"
    if e.rule == "order":
        return "reproduced" if sig(0) else ("contradicted" if sig(1) else "not resolved")
    if e.rule == "warning":
        if sig(0) and sig(1) and sig(2):
            return "reproduced"
        return "contradicted" if sig(3) else "not resolved"
    raise ValueError(e.rule)


def ci_flags(ci, target, margin):
    lo, hi = ci
    return target - margin <= lo and hi <= target + margin, hi < target - margin or lo > target + margin


def expected_claims(condition, runs, ci_of, rng):
    """Every claim id of one condition with what the rules give."""
    out = {}
    for pos in "ABC":
        at = [r for r in runs if r.position == pos]
        slips = [r for r in at if r.face_slip]
        for kind in ("face", "toe", "floor"):
            of = [r for r in slips if r.kind == kind and r.angle is not None]
            if not of:
                continue
            cid = f"1-{pos}-{kind}"
            v = [r.angle for r in of]
            enough = len(v) >= MIN_N
            ci = ci_of(cid, v)
            matched, excluded = ci_flags(ci, PAPER[pos], MARGIN) if ci else (False, False)
            w = wilson(len(slips), len(at))
            below = w is not None and w[1] < 0.5
            p = n2([r.geo for r in of], float(np.mean(v)), rng)[1] if enough else None
            out[cid] = Expect("equivalence", [p], "mc", enough=enough, matched=matched,
                              contradicted=(enough and excluded) or below)
    d = [r for r in runs if r.position == "D"]
    ac = [r for r in runs if r.position in "ABC"]
    kd, nd = sum(r.face_slip for r in d), len(d)
    kac, nac = sum(r.face_slip for r in ac), len(ac)
    w = wilson(kd, nd)
    p = stats.fisher_exact([[nd - kd, kd], [nac - kac, kac]], alternative="greater").pvalue if nd and nac else None
    out["2"] = Expect("no_slip", [p], "exact", below_half=w is not None and w[1] < 0.5,
                      above_half=w is not None and w[0] > 0.5)
    # the fall
    by = {}
    for r in runs:
        if r.face_slip and r.angle is not None and r.geo is not None and r.position in "AC":
            by.setdefault(r.seed, {})[r.position] = r
    pairs = [(m["A"], m["C"]) for m in by.values() if "A" in m and "C" in m and m["A"].kind == m["C"].kind]
    diff = [a.angle - c.angle for a, c in pairs]
    mech = []
    for (a, c), dd in zip(pairs, diff):
        s = a.geo["side"]
        held_a = chord(a.geo["edge"], a.geo["exit"], s) - chord(c.geo["edge"], a.geo["exit"], s)
        held_c = chord(a.geo["edge"], c.geo["exit"], s) - chord(c.geo["edge"], c.geo["exit"], s)
        mech.append(dd - 0.5 * (held_a + held_c))
    enough = len(pairs) >= MIN_N
    ci = ci_of("3a", diff) if len(diff) >= 2 else None
    matched, excluded = ci_flags(ci, FALL, MARGIN) if ci else (False, False)
    p, exact = sign_flip(mech, "both", rng) if enough else (None, True)
    out["3a"] = Expect("equivalence", [p], "exact" if exact else "mc", enough=enough, matched=matched,
                       contradicted=enough and excluded)
    depth = [c.depth - a.depth for a, c in pairs if a.depth is not None and c.depth is not None]
    enough = len(depth) >= MIN_N
    ci = ci_of("3b", depth) if len(depth) >= 2 else None
    p, exact = sign_flip(depth, "greater", rng) if enough else (None, True)
    out["3b"] = Expect("directed", [p], "exact" if exact else "mc", enough=enough,
                       supports=ci is not None and ci[0] > 0, against=ci is not None and ci[1] < 0)
    # E's orders over A, B, C against chance, and H0's three levels
    abc = [r for r in runs if r.position in "ABC"]
    for cid, attr, increasing in (("4", "e_up", True), ("5", "e_down", False)):
        by = {}
        for r in abc:
            v = getattr(r, attr)
            if v is not None:
                by.setdefault(r.seed, {})[r.position] = v
        triples = [(m["A"], m["B"], m["C"]) for m in by.values() if all(p in m for p in "ABC")]
        n = len(triples)
        up = sum(a < b < c for a, b, c in triples)
        down = sum(a > b > c for a, b, c in triples)
        k, kr = (up, down) if increasing else (down, up)
        tail = lambda k: 1.0 if k == 0 else float(stats.binom.sf(k - 1, n, 1 / 6))
        enough = n >= MIN_N
        out[cid] = Expect("order", [tail(k) if enough else None, tail(kr) if enough else None], "exact", enough=enough)
    levels = [r.h0 for r in abc if r.h0 is not None]
    k3, n3 = sum(v == 3 for v in levels), len(levels)
    w = wilson(k3, n3)
    enough = n3 >= MIN_N
    out["6"] = Expect("directed", [float(stats.binom.sf(k3 - 1, n3, 0.5)) if enough else None], "exact",
                      enough=enough, supports=w is not None and w[0] > 0.5, against=w is not None and w[1] < 0.5)
    # H1 count against its control
    by_pos = {}
    for r in runs:
        if r.face_slip and r.formed is not None:
            by_pos.setdefault(r.position, []).append(r.formed)
    matched_t = {k: median(v) for k, v in by_pos.items()}

    def change(r, t):
        i = int(max(round(t / GRID_S), 0))
        return r.h1[i] - r.h1[0] if r.h1 and i < len(r.h1) else None

    slip = [c for c in (change(r, r.formed) for r in runs if r.face_slip and r.formed is not None) if c is not None]
    ctrl = [c for c in (change(r, matched_t[r.position]) for r in runs
                        if r.complete and not r.face_slip and r.position in matched_t) if c is not None]
    enough = len(slip) >= MIN_N and len(ctrl) >= MIN_N
    ci = ci_of("7a", (slip, ctrl))
    p = two_sample(np.array(slip, float), np.array(ctrl, float), rng) if enough else None
    out["7a"] = Expect("directed", [p], "mc", enough=enough,
                       supports=ci is not None and ci[0] > 0, against=ci is not None and ci[1] < 0)
    place = [r.place[0] - r.place[1] for r in runs if r.face_slip and r.place is not None]
    enough = len(place) >= MIN_N
    ci = ci_of("7b", place) if len(place) >= 2 else None
    p, exact = sign_flip(place, "less", rng) if enough else (None, True)
    out["7b"] = Expect("directed", [p], "exact" if exact else "mc", enough=enough,
                       supports=ci is not None and ci[1] < 0, against=ci is not None and ci[0] > 0)
    # the warning
    cases = []
    for r in runs:
        if r.face_slip and r.formed is not None:
            cases.append((r.seed % 2 == 1, True, r.formed, r.warning))
        elif r.complete and not r.face_slip and r.position in matched_t:
            cases.append((r.seed % 2 == 1, False, matched_t[r.position], r.warning))
    fires = lambda t, c: t is not None and t < c[2]
    hits = sum(fires(c[3], c) for c in cases if c[1])
    slips = sum(c[1] for c in cases)
    alarms = sum(fires(c[3], c) for c in cases if not c[1])
    controls = len(cases) - slips
    enough = slips >= MIN_N and controls >= MIN_N
    pa = stats.fisher_exact([[hits, slips - hits], [alarms, controls - alarms]], alternative="greater").pvalue \
        if enough else None

    def youden(cs, fired):
        h = [f for c, f in zip(cs, fired) if c[1]]
        fa = [f for c, f in zip(cs, fired) if not c[1]]
        return (np.mean(h) - np.mean(fa)) if h and fa else None

    odd = [c for c in cases if c[0]]
    even = [c for c in cases if not c[0]]
    best = None
    for tau in sorted({c[2] for c in odd} | {0.0}):
        j = youden(odd, [fires(tau, c) for c in odd])
        if j is not None and (best is None or j > best[0] + 1e-12):
            best = (j, tau)
    pb = pb_rev = None
    if enough and best is not None and youden(even, [True] * len(even)) is not None:
        tau = best[1]
        topo = np.array([fires(c[3], c) for c in even], float)
        clock = np.array([fires(tau, c) for c in even], float)
        is_slip = np.array([c[1] for c in even])
        obs = youden(even, topo) - youden(even, clock)
        swap = rng.random((DRAWS, len(even))) < 0.5
        a = np.where(swap, clock, topo)
        b = np.where(swap, topo, clock)
        ja = a[:, is_slip].mean(axis=1) - a[:, ~is_slip].mean(axis=1)
        jb = b[:, is_slip].mean(axis=1) - b[:, ~is_slip].mean(axis=1)
        d = ja - jb
        pb = (np.sum(d >= obs - 1e-12) + 1) / (DRAWS + 1)
        pb_rev = (np.sum(d <= obs + 1e-12) + 1) / (DRAWS + 1)
    timing = [(r.warning, r.formed) for r in runs if r.face_slip and r.warning is not None and r.formed is not None]
    pc = None
    if enough and len(timing) >= 3:
        pc = spearman_perm([t[0] for t in timing], [t[1] for t in timing], rng)[1]
    out["8"] = Expect("warning", [pa, pb, pc, pb_rev], ["exact", "mc", "mc", "mc"], enough=enough)
    return out


def mc_close(p_got, p_want):
    if p_got is None or p_want is None:
        return p_got is p_want or (p_got is None and p_want is None)
    sd = math.sqrt(max(p_want * (1 - p_want), 1e-6) / DRAWS)
    return abs(p_got - p_want) <= 5 * sd + 2e-3


def check(name, rows, table, quiet=False):
    """Recomputes `table` from `rows`; returns the mismatches (and prints
    what it did unless `quiet`)."""
    problems.clear()
    notes.clear()
    say = (lambda *_: None) if quiet else print
    rng = np.random.default_rng(20261224)

    # Each judged interval: the summary's must match numpy's percentile
    # bootstrap (100 000 resamples) within 0.25 se (the study draws 4000);
    # the verdict flags then use the summary's own endpoints, so a verdict
    # that disagrees with the rules is a mismatch, not noise.
    def ci_checker(cond, claims):
        def ci_of(cid, v):
            got = claims.get(cid, {}).get("interval")
            if isinstance(v, tuple):
                x, y = (np.asarray(a, float) for a in v)
                if len(x) < 2 or len(y) < 2:
                    want, se = None, 0.0
                else:
                    bx = x[rng.integers(0, len(x), size=(DRAWS, len(x)))].mean(axis=1)
                    by = y[rng.integers(0, len(y), size=(DRAWS, len(y)))].mean(axis=1)
                    want = tuple(np.quantile(bx - by, [0.025, 0.975]))
                    se = math.hypot(x.std(ddof=1) / math.sqrt(len(x)), y.std(ddof=1) / math.sqrt(len(y)))
            elif len(v) < 2:
                want, se = None, 0.0
            else:
                want = tuple(boot_ci(v, rng))
                se = float(np.std(v, ddof=1) / math.sqrt(len(v)))
            if (got is None) != (want is None):
                fail(f"{cond} {cid}: interval {got}, recomputed {want}")
                return want
            if got is not None and (abs(got[0] - want[0]) > 0.25 * se + 1e-9 or abs(got[1] - want[1]) > 0.25 * se + 1e-9):
                fail(f"{cond} {cid}: interval {got}, numpy's {want} (se {se:.4f})")
            return tuple(got) if got is not None else None
        return ci_of

    raw = [t["p"] for c in table for t in c["tests"] if t["p"] is not None]
    if raw:
        want = multipletests(raw, method="holm")[1]
        got = [t["p_holm"] for c in table for t in c["tests"] if t["p"] is not None]
        for g, w in zip(got, want):
            if g is None or not math.isclose(g, w, rel_tol=1e-9, abs_tol=1e-12):
                fail(f"Holm: summary {g}, statsmodels {w}")
    for cond in sorted({c["condition"] for c in table}):
        runs = [Run(r) for r in rows if r["condition"] == cond]
        claims = {c["id"]: c for c in table if c["condition"] == cond}
        exp = expected_claims(cond, runs, ci_checker(cond, claims), rng)
        for cid, e in exp.items():
            c = claims.get(cid)
            if c is None:
                fail(f"{cond} {cid}: the rules give this claim, the summary lacks it")
                continue
            tols = e.tol if isinstance(e.tol, list) else [e.tol] * len(e.ps)
            got = [t["p"] for t in c["tests"]]
            for k, (g, w, tol) in enumerate(zip(got, e.ps, tols)):
                ok = (g is None and w is None) or (
                    g is not None and w is not None and (
                        math.isclose(g, w, rel_tol=1e-9, abs_tol=1e-12) if tol == "exact" else mc_close(g, w)))
                if not ok:
                    fail(f"{cond} {cid} test {k} ({c['tests'][k]['name']}): summary p {g}, recomputed {w}")
            adj = [t["p_holm"] for t in c["tests"]]
            v = decide(e, adj)
            if v != c["verdict"]:
                fail(f"{cond} {cid}: summary {c['verdict']}, the rules give {v}")
            # A Monte Carlo p recomputed here on the other side of 0.05
            # would flip the verdict: said, not failed.
            near = [k for k, (g, w) in enumerate(zip(got, e.ps)) if g is not None and w is not None and (g < ALPHA) != (w < ALPHA)]
            if near:
                notes.append(f"{cond} {cid}: test(s) {near} lie within Monte Carlo error of 0.05")
        for cid in claims:
            if cid not in exp:
                fail(f"{cond} {cid}: in the summary, not given by the rules")
        say(f"{name} {cond}: {len(exp)} v2 claims recomputed from {len(runs)} rows")
    for n in notes:
        say(f"NOTE {n}")
    return list(problems)


def mutants(table):
    """Damaged copies of a v2 table, each of which the check must refuse."""
    out = []

    def mutant(name, edit):
        t = copy.deepcopy(table)
        if edit(t) is not False:
            out.append((name, t))

    other = {"reproduced": "not resolved", "not resolved": "contradicted", "contradicted": "reproduced",
             "set by geometry": "reproduced"}

    def flip(t):
        t[0]["verdict"] = other.get(t[0]["verdict"], "reproduced")

    def first_test(t):
        return next(((c, x) for c in t for x in c["tests"] if x["p"] is not None), (None, None))

    def halve_p(t):
        c, x = first_test(t)
        if x is None:
            return False
        x["p"] = x["p"] * 0.5 if x["p"] > 1e-6 else 0.5

    def holm(t):
        c, x = first_test(t)
        if x is None:
            return False
        x["p_holm"] = min(1.0, x["p_holm"] * 0.5 + 0.01) if x["p_holm"] < 0.98 else 0.5

    def drop(t):
        t.pop()

    def extra(t):
        c = copy.deepcopy(t[0])
        c["id"] = "99"
        t.append(c)

    def no_test(t):
        c, x = first_test(t)
        if x is None:
            return False
        x["p"] = None

    for name, edit in [("a flipped verdict", flip), ("a halved raw p", halve_p), ("a wrong Holm p", holm),
                       ("a missing claim", drop), ("a claim the rules do not give", extra),
                       ("a p-value left out", no_test)]:
        mutant(name, edit)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("--self-test", action="store_true",
                    help="also check that damaged copies of the table are refused")
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.dir / "rows.csv", newline="")))
    summary = json.load(open(a.dir / "summary.json"))
    table = summary.get("claims_v2")
    if table is None:
        sys.exit(f"{a.dir}/summary.json has no claims_v2 table")
    found = check(a.dir, rows, table)
    if found:
        print("\n".join(f"MISMATCH {p}" for p in found))
        sys.exit(1)
    print(f"{a.dir}: the v2 table's p-values, Holm adjustment and verdicts agree with the rows")
    if a.self_test:
        missed = []
        for name, t in mutants(table):
            caught = check(a.dir, rows, t, quiet=True)
            print(f"self-test: {name}: {'refused' if caught else 'MISSED'}" + (f" ({caught[0]})" if caught else ""))
            if not caught:
                missed.append(name)
        if missed:
            sys.exit(f"the check let {len(missed)} damaged table(s) through: {', '.join(missed)}")


if __name__ == "__main__":
    main()
