#!/usr/bin/env python3
"""Check the located H1 bars of `slope-topo ph --generators` against the input
and against GUDHI's flag_persistence_generators (tools/gen_ph_refs.py).

Usage: compare_generators.py OURS.json REF.gudhi-gen.json INPUT.csv [--births B.csv] [--mutants]

OURS.json is `ph --generators` JSON ("dim1" and "h1_bars"); INPUT.csv the
points (x,y per row) or, with --births, the graph's u,v,value rows. Edge values
are recomputed from the input (sqrt(dx*dx + dy*dy), as the engine does; a
graph's edge raised to its vertices' births), cut at the reference's threshold.

Checked on every case, for every bar of ours:
  * "h1_bars" holds the bars of "dim1", in its order;
  * the birth edge is an edge whose value is the bar's birth;
  * a finite bar's death triangle has three edges, the largest of value the
    bar's death, and its death edge is one of them with that value; an
    infinite bar has neither;
  * the cycle is a simple closed path from one end of the birth edge to the
    other through edges of value <= the birth;
  * the values of GUDHI's generators, (value(birth edge), value(death edge)),
    match our (birth, death) as multisets (compare_barcodes' rule, rtol 1e-6).
Where the reference says "unique" (every edge has its own value, so the pairing
is the same for every engine) also, exactly: the multiset of (birth edge, death
edge) of the finite bars and of birth edges of the infinite ones equals GUDHI's.
With ties these edges are not unique and only the values are compared; the
report says which.

--mutants (for a case with unique values): each of five broken copies of
OURS (a birth-edge vertex off by one, a vertex of the death edge off by one in
the death triangle, the death edge replaced by another side of its triangle,
a cycle with a vertex dropped, two bars' birth edges swapped) must fail; exit
1 if one passes.
Exit: 0 ok, 1 mismatch, 2 unreadable input.
"""
import argparse
import copy
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_barcodes  # noqa: E402

RTOL = 1e-12


def close(a, b):
    return abs(a - b) <= RTOL * max(1.0, abs(a), abs(b))


def read_rows(path):
    rows = []
    with open(path) as f:
        for line in f:
            body = line.split("#")[0].strip()
            if not body:
                continue
            try:
                rows.append([float(x) for x in body.replace(",", " ").split()])
            except ValueError:
                if rows:
                    raise
    return rows


def values_of(inp, births, threshold):
    """value(a, b) -> the edge's value, or None when it is not an edge."""
    if births is None:
        pts = inp

        def value(a, b):
            if a == b or not (0 <= a < len(pts) and 0 <= b < len(pts)):
                return None
            d = math.sqrt(sum((x - y) * (x - y) for x, y in zip(pts[a], pts[b])))
            return d if threshold is None or d <= threshold else None

        return value
    table = {}
    for u, v, w in inp:
        u, v = int(u), int(v)
        key = (min(u, v), max(u, v))
        w = max(w, births[u], births[v])
        table[key] = min(w, table.get(key, math.inf))
    if threshold is not None:
        table = {k: w for k, w in table.items() if w <= threshold}
    return lambda a, b: table.get((min(a, b), max(a, b)))


def problems(ours, ref, value):
    """Every problem of OURS, and a note on what was compared exactly."""
    out = []
    bars = ours.get("h1_bars")
    if bars is None:
        return ["no h1_bars in our output (run ph with --generators)"], ""
    dim1 = [(b, math.inf if d is None else d) for b, d in ours.get("dim1", [])]
    mine = [(b["birth"], math.inf if b["death"] is None else b["death"]) for b in bars]
    if mine != dim1:
        out.append(f"h1_bars ({len(mine)}) are not the bars of dim1 ({len(dim1)}) in order")
    for k, b in enumerate(bars):
        where = f"bar {k} [{b['birth']}, {b['death']})"
        u, v = b["birth_edge"]
        bv = value(u, v)
        if bv is None or not close(bv, b["birth"]):
            out.append(f"{where}: birth edge {u}-{v} has value {bv}, not the birth")
        t, e = b["death_triangle"], b["death_edge"]
        if b["death"] is None:
            if t is not None or e is not None:
                out.append(f"{where}: an infinite bar with a death triangle {t} / edge {e}")
        elif t is None or e is None or len(t) != 3 or len(set(t)) != 3:
            out.append(f"{where}: death triangle {t}, death edge {e}")
        else:
            sides = [value(t[0], t[1]), value(t[0], t[2]), value(t[1], t[2])]
            if any(s is None for s in sides):
                out.append(f"{where}: death triangle {t} is not in the complex (sides {sides})")
            elif not close(max(sides), b["death"]):
                out.append(f"{where}: death triangle {t} has value {max(sides)}, not the death")
            ev = value(e[0], e[1])
            if not (set(e) <= set(t)) or ev is None or not close(ev, b["death"]):
                out.append(f"{where}: death edge {e} is not the side of {t} of the death value ({ev})")
        c = b.get("cycle", [])
        if len(c) < 3 or len(set(c)) != len(c) or c[0] != u or c[-1] != v:
            out.append(f"{where}: cycle {c} is not a simple path from {u} to {v}")
        else:
            for x, y in zip(c, c[1:]):
                w = value(x, y)
                if w is None or (w > b["birth"] and not close(w, b["birth"])):
                    out.append(f"{where}: cycle edge {x}-{y} has value {w}, after the birth")
                    break
    # GUDHI's generators carry the same values
    gv = []
    for b0, b1, d0, d1 in ref["finite"]:
        gv.append((value(b0, b1), value(d0, d1)))
    gv += [(value(b0, b1), math.inf) for b0, b1 in ref["essential"]]
    if any(x is None or y is None for x, y in gv):
        out.append("a GUDHI generator edge is not an edge of the input (reading the reference wrong?)")
    else:
        ok, reps = compare_barcodes.compare({1: gv}, {1: mine}, rtol=1e-6, atol=1e-9)
        if not ok:
            out.append(f"values of GUDHI's generators differ from our bars: {compare_barcodes.summary(ok, reps)}")
    if not ref["unique"]:
        return out, "tied values: edges not unique, values compared"
    fin = sorted(sorted(b["birth_edge"]) + sorted(b["death_edge"]) for b in bars if b["death"] is not None)
    ess = sorted(sorted(b["birth_edge"]) for b in bars if b["death"] is None)
    for name, a, r in (("finite", fin, ref["finite"]), ("essential", ess, ref["essential"])):
        if a != r:
            diff = [x for x in a if x not in r][:3]
            out.append(f"{name} bars: {len(a)} ours, {len(r)} GUDHI's; edges differ, e.g. ours {diff}")
    return out, f"unique values: birth and death edges equal GUDHI's ({len(fin)} finite, {len(ess)} infinite)"


def mutants(ours):
    """(name, broken copy) pairs; each must be caught."""
    bars = ours["h1_bars"]
    fin = [k for k, b in enumerate(bars) if b["death"] is not None]
    out = []

    def make(name, f):
        m = copy.deepcopy(ours)
        if f(m["h1_bars"]) is not False:
            out.append((name, m))

    make("birth-edge vertex off by one", lambda bs: bs[0]["birth_edge"].__setitem__(1, bs[0]["birth_edge"][1] + 1))
    if fin:
        k = fin[0]

        def triangle_off(bs):
            # a vertex of the death edge off by one, so the triangle loses that side
            t, e = bs[k]["death_triangle"], bs[k]["death_edge"]
            if e[1] + 1 in t:
                return False
            t[t.index(e[1])] = e[1] + 1

        make("death-triangle vertex off by one", triangle_off)

        def other_side(bs):
            t, e = bs[k]["death_triangle"], bs[k]["death_edge"]
            bs[k]["death_edge"] = next(sorted([a, b]) for a, b in ((t[0], t[1]), (t[0], t[2]), (t[1], t[2])) if sorted([a, b]) != e)

        make("death edge another side of its triangle", other_side)
    long = [k for k, b in enumerate(bars) if len(b["cycle"]) >= 4]
    if long:
        make("cycle with a vertex dropped", lambda bs: bs[long[0]]["cycle"].pop(1))
    pair = [k for k in range(1, len(bars)) if bars[k]["birth"] != bars[0]["birth"]]
    if pair:
        j = pair[0]

        def swap(bs):
            bs[0]["birth_edge"], bs[j]["birth_edge"] = bs[j]["birth_edge"], bs[0]["birth_edge"]

        make("two bars' birth edges swapped", swap)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ours")
    ap.add_argument("ref")
    ap.add_argument("input")
    ap.add_argument("--births")
    ap.add_argument("--mutants", action="store_true")
    a = ap.parse_args()
    try:
        ours = json.load(open(a.ours))
        ref = json.load(open(a.ref))
        inp = read_rows(a.input)
        births = None if a.births is None else [r[0] for r in read_rows(a.births)]
    except (OSError, ValueError) as e:
        print(f"compare_generators: {e}", file=sys.stderr)
        return 2
    value = values_of(inp, births, ref["threshold"])
    name = os.path.basename(a.ref).replace(".gudhi-gen.json", "")
    found, note = problems(ours, ref, value)
    status = 0
    if found:
        print(f"FAIL {name}: {len(ours.get('h1_bars') or [])} located H1 bars; {note}")
        for p in found[:10]:
            print(f"     {p}")
        status = 1
    else:
        print(f"ok   {name}: {len(ours['h1_bars'])} located H1 bars; {note}")
    if a.mutants:
        ms = mutants(ours)
        if len(ms) < 3:
            print(f"FAIL {name}: only {len(ms)} mutants could be made")
            status = 1
        for mname, m in ms:
            caught, _ = problems(m, ref, value)
            print(f"{'ok  ' if caught else 'FAIL'} {name} mutant: {mname}: {'caught' if caught else 'NOT caught'}{' (' + caught[0] + ')' if caught else ''}")
            status |= 0 if caught else 1
    return status


if __name__ == "__main__":
    sys.exit(main())
