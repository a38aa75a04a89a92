#!/usr/bin/env python3
"""Side-by-side benchmark: slope-topo ph against GUDHI RipsPersistence and ripser.py.

Dense packings of unit discs (phi ~ 0.8) at threshold 3, H0+H1, one thread (this
process pins itself to CPU 0; children inherit). Times are compute only, median
of K runs after a warm-up: ours via `slope-topo ph --bench-repeat K` (file parsing
excluded), GUDHI's fit_transform, ripser.py's ripser() (which includes its dense
distance matrix). Barcodes are checked identical with compare_barcodes' rule.

Usage: tools/bench_ph.py [--sizes 1000,2000,5000] [--repeat 7] [--bin target/release/slope-topo]
"""
import os

for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_barcodes  # noqa: E402
from gen_ph_refs import dense_packing, clean, to_cmp  # noqa: E402


def median_ms(f, k):
    f()
    ts = []
    for _ in range(k):
        t0 = time.perf_counter()
        f()
        ts.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="1000,2000,5000")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--threshold", type=float, default=3.0)
    ap.add_argument("--bin", default="target/release/slope-topo")
    ap.add_argument("--no-ripser", action="store_true")
    a = ap.parse_args()
    os.sched_setaffinity(0, {0})
    from gudhi.sklearn.rips_persistence import RipsPersistence

    t = a.threshold
    rows = []
    ok_all = True
    with tempfile.TemporaryDirectory() as tmp:
        for n in [int(s) for s in a.sizes.split(",")]:
            pts = dense_packing(n, seed=100 + n)
            f = os.path.join(tmp, f"p{n}.csv")
            with open(f, "w") as fh:
                fh.write("".join(f"{float(x)!r},{float(y)!r}\n" for x, y in pts))
            cand = os.path.join(tmp, f"p{n}.ours.json")
            r = subprocess.run(
                [a.bin, "ph", "--points", f, "--threshold", str(t), "--bench-repeat", str(a.repeat), "--out", cand],
                capture_output=True, text=True, check=True,
            )
            ours = float(re.search(r"median_ms=([0-9.]+)", r.stderr).group(1))
            rp = RipsPersistence(homology_dimensions=[0, 1], threshold=t, homology_coeff_field=2, n_jobs=1)
            gud = median_ms(lambda: rp.fit_transform([pts]), a.repeat)
            dg = rp.fit_transform([pts])[0]
            ref = {k: clean(np.asarray(dg[k]).tolist()) for k in (0, 1)}
            with open(cand) as fh:
                mine = compare_barcodes.load(cand)
            ok, _ = compare_barcodes.compare(to_cmp(ref), mine, rtol=1e-6, atol=1e-9)
            ok_all &= ok
            rip = math.nan
            if not a.no_ripser:
                from ripser import ripser

                rip = median_ms(lambda: ripser(pts, maxdim=1, thresh=t), max(3, a.repeat // 2))
                dr = ripser(pts, maxdim=1, thresh=t)["dgms"]
                rref = {k: clean(np.asarray(dr[k]).tolist()) for k in (0, 1)}
                ok_r, _ = compare_barcodes.compare(to_cmp(ref), to_cmp(rref), rtol=1e-6, atol=1e-9)
                ok_all &= ok_r
            rows.append((n, ours, gud, ours / gud, rip, len(ref[1]), "identical" if ok else "DIFFERENT"))
    print(f"Dense packings (phi~0.8), t={t}, H0+H1, 1 thread pinned to CPU 0, median of {a.repeat} (compute only)\n")
    print("| n | ours ms | gudhi ms | ratio | ripser.py ms | H1 bars | barcodes |")
    print("|---|---|---|---|---|---|---|")
    for n, o, g, q, rp_, h1, s in rows:
        print(f"| {n} | {o:.1f} | {g:.1f} | {q:.2f} | {rp_:.1f} | {h1} | {s} |")
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
