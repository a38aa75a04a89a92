#!/usr/bin/env python3
"""Generate reference barcodes for the persistence engine.

For every case writes  OUT/<case>.points.csv  (x,y with full f64 precision) and
OUT/<case>.gudhi.json  ({"dim0": [[b, d|null], ...], ..., "threshold": t|null,
"max_dim": k, "n": n}), computed by GUDHI in f64 over Z/2:
  * n <= 320: RipsComplex + SimplexTree with persistence_dim_max=True
    (without it gudhi skips the complex's top dimension, notes/topology.md §2);
  * n > 320:  gudhi.sklearn RipsPersistence (gudhi's Ripser port).
Noise bars of length <= 1e-9*max(1,|death|) are dropped. A few cases are
cross-checked against ripser.py (f32, rtol 1e-6) and Z/11 against Z/2.

Located H1 bars: for the cases of GEN_CASES (point clouds of at most 320
points, and two filtered graphs written as OUT/<case>.edges.csv with
OUT/<case>.births.csv) also OUT/<case>.gudhi-gen.json, GUDHI's
SimplexTree.flag_persistence_generators() for H1: {"input": "points"|"edges",
"threshold", "max_dim", "n", "unique", "finite": [[b0, b1, d0, d1], ...]
(birth edge, death edge), "essential": [[b0, b1], ...], "dim0", "dim1"}.
"unique" says whether every edge of the complex has its own value: only then
is the pairing, hence each bar's birth and death edge, the same for every
engine (src/topo/located.rs); tools/compare_generators.py compares edges
exactly there and values elsewhere.

Usage: tools/gen_ph_refs.py [OUT_DIR]   (default tests/data/ph)
"""
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_barcodes  # noqa: E402


def ring(k, chord=1.0, center=(0.0, 0.0)):
    r = chord / (2 * math.sin(math.pi / k))
    a = 2 * math.pi * np.arange(k) / k
    return np.c_[center[0] + r * np.cos(a), center[1] + r * np.sin(a)]


def square_lattice(m):
    return np.array([[i, j] for i in range(m) for j in range(m)], dtype=float)


def tri_lattice(m):
    h = math.sqrt(3) / 2
    return np.array([[i + 0.5 * (j % 2), j * h] for j in range(m) for i in range(m)], dtype=float)


def dense_packing(n, phi=0.8, seed=0, iters=400):
    """Unit discs at random, relaxed by pairwise overlap removal to packing fraction phi."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    side = math.sqrt(n * math.pi / 4 / phi)
    x = rng.uniform(0, side, size=(n, 2))
    for _ in range(iters):
        pairs = cKDTree(x).query_pairs(1.0, output_type="ndarray")
        if len(pairs) == 0:
            break
        d = x[pairs[:, 1]] - x[pairs[:, 0]]
        r = np.linalg.norm(d, axis=1)
        r = np.maximum(r, 1e-9)
        push = (0.5 * (1.0 - r) / r)[:, None] * d * 0.5
        np.add.at(x, pairs[:, 0], -push)
        np.add.at(x, pairs[:, 1], push)
        np.clip(x, 0, side, out=x)
    return x


def cases():
    rng = np.random.default_rng(7)
    c = {}
    c["circle100"] = (ring(100, chord=0.3) + rng.normal(0, 0.01, (100, 2)), None, 1)
    c["krings"] = (np.vstack([ring(k, center=(12.0 * i, 0.0)) for i, k in enumerate(range(4, 11))]), 3.5, 1)
    c["square_lattice_t1"] = (square_lattice(4), 1.0, 1)
    c["square_lattice10"] = (square_lattice(10), 3.0, 1)
    c["tri_lattice15"] = (tri_lattice(15), 3.0, 1)
    pts = rng.uniform(0, 5, (40, 2))
    c["duplicates"] = (np.vstack([pts, pts[:15], pts[:5]]), 2.0, 1)
    c["random_t_small"] = (rng.uniform(0, 10, (200, 2)), 0.8, 1)
    c["random_full"] = (rng.uniform(0, 1, (60, 2)), None, 1)
    c["random300"] = (rng.uniform(0, 15, (300, 2)), 3.0, 1)
    c["dim2_rings"] = (np.vstack([ring(6), ring(12, center=(10.0, 0.0)), ring(8, center=(0.0, 10.0))]), 4.0, 2)
    c["dim2_random"] = (rng.uniform(0, 3, (40, 2)), 1.5, 2)
    c["packing300"] = (dense_packing(300, seed=1), 3.0, 1)
    c["packing1000"] = (dense_packing(1000, seed=2), 3.0, 1)
    c["packing2500"] = (dense_packing(2500, seed=3), 3.0, 1)
    c["packing1000_t1.5"] = (dense_packing(1000, seed=4), 1.5, 1)
    return c


# Cases whose H1 bars are located against GUDHI: distinct edge values first,
# then ties (lattices, regular rings, duplicate points, rounded graph values).
GEN_CASES = [
    "random_full", "random_t_small", "random300", "circle100", "dim2_random", "packing300", "graph_distinct",
    "square_lattice_t1", "square_lattice10", "tri_lattice15", "krings", "duplicates", "dim2_rings", "graph_ties",
]


def random_graph(seed, n=120, radius=0.16, ties=False):
    """A geometric graph on random points with random edge values in [-3, 0]
    and vertex births (the force filtration's shape: -f/<f>, negative values).
    Distinct: births below every edge, so no edge is raised to a birth. With
    ties: births among the edges' values (edges raised to them tie) and every
    value rounded to a quarter."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 1, (n, 2))
    births = -rng.uniform(1.0, 3.0, n) if ties else -rng.uniform(3.05, 4.0, n)
    edges = []
    for i in range(n):
        for j in range(i):
            if np.hypot(*(x[i] - x[j])) <= radius:
                edges.append((j, i, -rng.uniform(0.0, 3.0)))
    if ties:
        births = np.round(births * 4) / 4
        edges = [(u, v, round(w * 4) / 4) for u, v, w in edges]
    return births, edges


def graph_cases():
    return {"graph_distinct": (random_graph(11), None, 1), "graph_ties": (random_graph(12, ties=True), None, 1)}


def edge_values(pts, t):
    """{(i, j): d} for i < j with d <= t (t None: every pair), d as the engine
    computes it: sqrt(dx*dx + dy*dy) in f64 (src/topo/neighbors.rs dist2d)."""
    out = {}
    n = len(pts)
    for i in range(n):
        for j in range(i + 1, n):
            d = math.sqrt(sum((float(a) - float(b)) * (float(a) - float(b)) for a, b in zip(pts[i], pts[j])))
            if t is None or d <= t:
                out[(i, j)] = d
    return out


def graph_values(births, edges):
    """{(i, j): value} of a filtered graph, each edge raised to its vertices' births."""
    return {(min(u, v), max(u, v)): max(w, births[u], births[v]) for u, v, w in edges}


def gudhi_generators(st, max_dim, values):
    """H1 of st (persistence computed) as {finite, essential}, noise pairs dropped."""
    _, regular, _, essential = st.flag_persistence_generators()
    val = lambda a, b: values[(min(a, b), max(a, b))]
    fin = []
    if len(regular) >= 1:
        for b0, b1, d0, d1 in np.asarray(regular[0]).tolist():
            b, d = val(b0, b1), val(d0, d1)
            if d - b > 1e-9 * max(1.0, abs(d)):
                fin.append(sorted([b0, b1]) + sorted([d0, d1]))
    ess = [sorted(e) for e in np.asarray(essential[0]).tolist()] if len(essential) >= 1 else []
    return {"finite": sorted(fin), "essential": sorted(ess)}


def write_generators(out, name, kind, data, t, max_dim):
    """Writes OUT/<name>.gudhi-gen.json (and the graph's CSVs for an edges case)."""
    import gudhi

    if kind == "points":
        pts = data
        values = edge_values(pts, t)
        kw = {} if t is None else {"max_edge_length": t}
        st = gudhi.RipsComplex(points=pts, **kw).create_simplex_tree(max_dimension=max_dim + 1)
        n = len(pts)
    else:
        births, edges = data
        values = graph_values(births, edges)
        with open(os.path.join(out, f"{name}.edges.csv"), "w") as f:
            f.write("u,v,value\n")
            for u, v, w in edges:
                f.write(f"{u},{v},{float(w)!r}\n")
        with open(os.path.join(out, f"{name}.births.csv"), "w") as f:
            f.write("birth\n")
            for b in births:
                f.write(f"{float(b)!r}\n")
        st = gudhi.SimplexTree()
        for i, b in enumerate(births):
            st.insert([i], float(b))
        for (u, v), w in values.items():
            st.insert([u, v], float(w))
        st.expansion(max_dim + 1)
        n = len(births)
    st.compute_persistence(homology_coeff_field=2, persistence_dim_max=True)
    doc = gudhi_generators(st, max_dim, values)
    doc.update({f"dim{k}": clean(st.persistence_intervals_in_dimension(k).tolist()) for k in range(max_dim + 1)})
    # the generators are H1's: as many as its finite and infinite bars
    fin = sum(1 for _, d in doc["dim1"] if d is not None)
    if (len(doc["finite"]), len(doc["essential"])) != (fin, len(doc["dim1"]) - fin):
        raise SystemExit(f"{name}: {len(doc['finite'])}+{len(doc['essential'])} generators for {fin} finite of {len(doc['dim1'])} H1 bars")
    unique = len(set(values.values())) == len(values)
    doc.update({"input": kind, "threshold": t, "max_dim": max_dim, "n": n, "unique": unique})
    with open(os.path.join(out, f"{name}.gudhi-gen.json"), "w") as f:
        json.dump(doc, f, separators=(",", ":"))
    return doc


def clean(bars):
    out = []
    for b, d in bars:
        if math.isfinite(d) and d - b <= 1e-9 * max(1.0, abs(d)):
            continue
        out.append([float(b), None if not math.isfinite(d) else float(d)])
    out.sort(key=lambda x: (x[0], math.inf if x[1] is None else x[1]))
    return out


def gudhi_barcodes(pts, t, max_dim, field=2):
    import gudhi

    if len(pts) <= 320:
        kw = {} if t is None else {"max_edge_length": t}
        st = gudhi.RipsComplex(points=pts, **kw).create_simplex_tree(max_dimension=max_dim + 1)
        st.compute_persistence(homology_coeff_field=field, persistence_dim_max=True)
        return {k: clean(st.persistence_intervals_in_dimension(k).tolist()) for k in range(max_dim + 1)}
    from gudhi.sklearn.rips_persistence import RipsPersistence

    rp = RipsPersistence(
        homology_dimensions=list(range(max_dim + 1)),
        threshold=math.inf if t is None else t,
        homology_coeff_field=field,
        n_jobs=1,
    )
    dgms = rp.fit_transform([pts])[0]
    return {k: clean(np.asarray(dgms[k]).tolist()) for k in range(max_dim + 1)}


def ripser_barcodes(pts, t, max_dim):
    from ripser import ripser

    kw = {} if t is None else {"thresh": t}
    dgms = ripser(pts, maxdim=max_dim, **kw)["dgms"]
    return {k: clean(np.asarray(dgms[k]).tolist()) for k in range(max_dim + 1)}


def to_cmp(bars_by_dim):
    return {k: [(b, math.inf if d is None else d) for b, d in v] for k, v in bars_by_dim.items()}


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "tests/data/ph"
    os.makedirs(out, exist_ok=True)
    cross = {"krings", "tri_lattice15", "random300", "packing1000", "dim2_rings", "duplicates"}
    failures = 0
    for name, (pts, t, max_dim) in cases().items():
        pts = np.asarray(pts, dtype=float)
        with open(os.path.join(out, f"{name}.points.csv"), "w") as f:
            f.write("x,y\n")
            for x, y in pts:
                f.write(f"{float(x)!r},{float(y)!r}\n")
        # what the engine reads back: the repr round-trips f64 exactly
        ref = gudhi_barcodes(pts, t, max_dim)
        doc = {f"dim{k}": v for k, v in ref.items()}
        doc.update({"threshold": t, "max_dim": max_dim, "n": len(pts)})
        with open(os.path.join(out, f"{name}.gudhi.json"), "w") as f:
            json.dump(doc, f, separators=(",", ":"))
        summary = ", ".join(f"H{k}: {len(v)}" for k, v in ref.items())
        notes = []
        if name in cross:
            ok, _ = compare_barcodes.compare(to_cmp(ref), to_cmp(ripser_barcodes(pts, t, max_dim)), rtol=1e-6)
            notes.append("ripser.py " + ("ok" if ok else "MISMATCH"))
            failures += not ok
            if len(pts) <= 320:
                ok11, _ = compare_barcodes.compare(
                    to_cmp(ref), to_cmp(gudhi_barcodes(pts, t, max_dim, field=11)), rtol=1e-12
                )
                notes.append("Z/11 " + ("ok" if ok11 else "MISMATCH"))
                failures += not ok11
        if name in GEN_CASES:
            g = write_generators(out, name, "points", pts, t, max_dim)
            notes.append(f"generators: {len(g['finite'])} finite, {len(g['essential'])} essential, unique={g['unique']}")
        print(f"{name}: n={len(pts)} t={t} max_dim={max_dim}: {summary} {' '.join(notes)}")
    for name, (data, t, max_dim) in graph_cases().items():
        g = write_generators(out, name, "edges", data, t, max_dim)
        print(f"{name}: n={g['n']} edges: generators: {len(g['finite'])} finite, {len(g['essential'])} essential, unique={g['unique']}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
