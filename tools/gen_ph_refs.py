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
        print(f"{name}: n={len(pts)} t={t} max_dim={max_dim}: {summary} {' '.join(notes)}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
