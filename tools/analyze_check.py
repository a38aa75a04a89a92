#!/usr/bin/env python3
"""Independent check of `slope-topo analyze` output.

Reads the log with the upstream Python `mcap` + `mcap-protobuf-support`
packages, decoding with ONLY the schemas embedded in the log (none of our Rust
code), un-shuffles `shuffled_f32` blocks (src/record/shuffle.rs: all first
bytes, then all second bytes, ... of the little-endian f32s; the fields are
those numbered in `shuffled_fields`, named through the embedded descriptor, or
in schema v1 the fixed message order) when the repeated float fields are
empty, fills in the pairs of schema-v2 bond frames from their key frame
(`intact` bitmap over the key frame's bonds), rebuilds the force-chain
network of several frames with the rule of src/analysis/network.rs, computes
the barcodes with GUDHI (Z/2, `persistence_dim_max=True`) and compares them
with OUTDIR/barcodes.json using tools/compare_barcodes.py's rule (rtol 1e-6).
Node and edge counts must agree exactly. Each frame's located H1 bars
(`h1_bars`) are checked against the same complex: the birth edge and death
triangle of each bar have its values, the midpoint is the birth edge's, and
where every edge value is distinct (Rips on recorded positions) the (birth
edge, death edge) pairs equal GUDHI's flag_persistence_generators, as
particle ids.

Distances: for up to K consecutive pairs of analysed frames, the bottleneck
and 1-Wasserstein distances (L-infinity ground metric) of the H0 and H1
diagrams in barcodes.json are recomputed with GUDHI
(`gudhi.bottleneck_distance(e=0)`, exact; `gudhi.wasserstein.
wasserstein_distance(order=1, internal_p=inf)`, exact optimal transport by
POT) and compared with the `*_bottleneck_prev` and `*_w1_prev` columns of
indicators.csv (rtol as above, plus 1e-12 absolute). As in
src/analysis/distance/, only finite bars with persistence >= 1e-9 count.

Network rule: links are particle-particle contacts with force_n > 0 and/or
intact bonds with |force_n| (`both`: one link per pair, the larger force);
candidates have at least one end in the region; the force cut (`mean`: the
mean over candidates) keeps f >= cut; nodes are region particles with a kept
link (`nodes = all`: every region particle); edges are kept links with both
ends in the region. The region is its box at each frame (`region_frame =
space`) or the particles in its box at the log's first frame (`material`).
Rips: centres / mean node diameter, edges with distance <= threshold.
Force: flag complex, edge value -f/<f> (<f> = mean edge force), vertex birth
-f_max/<f> of its strongest kept link.

Usage: analyze_check.py LOG OUTDIR [--frames K] [--pairs K] [--rtol 1e-6]
Exit: 0 all match, 1 mismatch, 2 unreadable input.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_barcodes  # noqa: E402


def unshuffle(block, fields, n):
    a = np.frombuffer(block, "u1")
    if a.size != 4 * fields * n:
        raise ValueError(f"shuffled_f32 of {a.size} bytes does not hold {fields} fields of {n} floats")
    return a.reshape(4, -1).T.copy().view("<f4").reshape(fields, -1)


# Schema v1 layouts of shuffled_f32 (no `shuffled_fields`).
V1_FIELDS = {
    "ParticleFrame": ["x", "y", "vx", "vy", "theta", "omega"],
    "ContactFrame": ["force_n", "force_t", "overlap"],
    "BondFrame": ["force_n", "force_t", "moment", "tensile_ratio", "shear_ratio"],
}


def floats(msg, names):
    """The repeated float fields `names` of msg as arrays, un-shuffled when
    needed; a field the frame does not hold is None."""
    blk = bytes(msg.shuffled_f32)
    if not blk:
        return [np.asarray(getattr(msg, f), dtype=np.float32) for f in names]
    by_number = msg.DESCRIPTOR.fields_by_number
    held = [by_number[k].name for k in getattr(msg, "shuffled_fields", [])]  # none in schema v1
    if held:
        n = len(blk) // (4 * len(held))
    else:  # schema v1
        kind = msg.DESCRIPTOR.name
        if kind == "ParticleFrame":
            n = len(blk) // 24
        else:
            n = len(msg.i)
        held = V1_FIELDS[kind][: len(blk) // (4 * n) if n else 0]
    arr = unshuffle(blk, len(held), n)
    return [arr[held.index(f)] if f in held else None for f in names]


def bond_pairs(b, key):
    """(i, j) of the intact bonds of bond frame b; key = (step, i, j) of the
    last key frame read (schema v2: frames without pairs refer to it)."""
    if len(b.i) or (not len(bytes(b.shuffled_f32)) and not len(b.force_n) and not len(bytes(getattr(b, "intact", b"")))):
        return np.asarray(b.i, np.int64), np.asarray(b.j, np.int64)
    if key is None or key[0] != b.bond_set_step:
        raise ValueError(f"bond frame at step {b.step} refers to key frame {b.bond_set_step}, not read")
    ki, kj = key[1], key[2]
    bits = bytes(b.intact)
    if not bits:
        return ki, kj
    mask = np.unpackbits(np.frombuffer(bits, "u1"), bitorder="little")[: len(ki)].astype(bool)
    return ki[mask], kj[mask]


def read(log, want_ns):
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    scene, frames, key, first = None, {t: {} for t in want_ns}, None, None
    with open(log, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, ch, msg, obj in reader.iter_decoded_messages(
                topics=["/dem/scene", "/dem/particles", "/dem/contacts", "/dem/bonds"]):
            if ch.topic == "/dem/scene":
                scene = obj
                continue
            if ch.topic == "/dem/bonds":
                if len(obj.i) and getattr(obj, "bond_set_step", None) == obj.step and obj.bond_set_time == obj.time:
                    key = (obj.step, np.asarray(obj.i, np.int64), np.asarray(obj.j, np.int64))
                if msg.log_time in frames:
                    frames[msg.log_time]["bond_pairs"] = bond_pairs(obj, key)
            if ch.topic == "/dem/particles" and first is None:
                first = obj
            if msg.log_time in frames:
                frames[msg.log_time][ch.topic] = obj
    return scene, frames, first


def in_box(p, region):
    x, y = floats(p, ["x", "y"])
    x, y = x.astype(np.float64), y.astype(np.float64)
    (x0, x1), (y0, y1) = region
    if x0 is None:
        return np.ones(len(x), bool)
    return (x0 * 1e-3 <= x) & (x <= x1 * 1e-3) & (y0 * 1e-3 <= y) & (y <= y1 * 1e-3)


def network(fr, radius, region, links, cut_spec, members=None, nodes="loaded"):
    p = fr["/dem/particles"]
    x, y = floats(p, ["x", "y"])
    x, y = x.astype(np.float64), y.astype(np.float64)
    n = len(x)
    if members is None:
        inside = in_box(p, region)
    else:
        inside = np.zeros(n, bool)
        inside[: min(n, len(members))] = members[:n]
    link = {}

    def put(i, j, f):
        if i == j:
            return
        k = (min(i, j), max(i, j))
        link[k] = max(link.get(k, f), f)

    if links in ("contacts", "both"):
        c = fr.get("/dem/contacts")
        if c is None:
            raise ValueError("frame without /dem/contacts")
        m = len(c.i)
        fn = floats(c, ["force_n"])[0].astype(np.float64)
        kind = list(c.kind) if len(c.kind) else [0] * m
        for k in range(m):
            if kind[k] == 0 and fn[k] > 0:
                put(int(c.i[k]), int(c.j[k]), float(fn[k]))
    if links in ("bonds", "both"):
        b = fr.get("/dem/bonds")
        if b is not None:
            bi, bj = fr["bond_pairs"]
            fn = floats(b, ["force_n"])[0].astype(np.float64)
            if len(fn) != len(bi):
                raise ValueError(f"bond frame at step {b.step}: {len(fn)} forces for {len(bi)} pairs")
            for k in range(len(bi)):
                put(int(bi[k]), int(bj[k]), abs(float(fn[k])))
    cand = [(i, j, f) for (i, j), f in link.items() if i < n and j < n and (inside[i] or inside[j])]
    if cut_spec == "none":
        cut = 0.0
    elif cut_spec == "mean":
        cut = sum(f for _, _, f in cand) / len(cand) if cand else 0.0
    else:
        cut = float(cut_spec)
    kept = [l for l in cand if l[2] >= cut]
    strongest = {}
    for i, j, f in kept:
        for v in (i, j):
            if inside[v]:
                strongest[v] = max(strongest.get(v, -math.inf), f)
    if nodes == "all":
        for v in range(n):
            if inside[v] and v not in strongest:
                strongest[v] = 0.0
    ids = sorted(strongest)
    idx = {v: k for k, v in enumerate(ids)}
    edges = [(idx[i], idx[j], f) for i, j, f in kept if inside[i] and inside[j]]
    pos = np.array([[x[v], y[v]] for v in ids]).reshape(-1, 2)
    rad = np.array([radius[v] for v in ids])
    return ids, pos, rad, [strongest[v] for v in ids], edges


def barcode_rips(pos, rad, threshold, max_dim):
    """(barcode, simplex tree or None, {(u, v): value} of its edges, node indices)."""
    import gudhi

    if len(pos) == 0:
        return {k: [] for k in range(max_dim + 1)}, None, {}
    pts = pos / (2.0 * rad.mean())
    st = gudhi.RipsComplex(points=pts, max_edge_length=threshold).create_simplex_tree(max_dimension=max_dim + 1)
    values = {tuple(s): f for s, f in st.get_skeleton(1) if len(s) == 2}
    return intervals(st, max_dim), st, values


def barcode_force(strongest, edges, max_dim):
    import gudhi

    st = gudhi.SimplexTree()
    mean = sum(f for _, _, f in edges) / len(edges) if edges else max(strongest + [1e-300])
    for v, f in enumerate(strongest):
        st.insert([v], filtration=-f / mean)
    for u, v, f in edges:
        st.insert([u, v], filtration=-f / mean)
    st.expansion(max_dim + 1)
    values = {tuple(s): f for s, f in st.get_skeleton(1) if len(s) == 2}
    return intervals(st, max_dim), st, values


def check_located(st, values, ids, pos, fr):
    """The frame's h1_bars against GUDHI's flag_persistence_generators on the same
    complex (node k is particle ids[k]): the bars of dim1 in order, each birth
    edge's and death triangle's value the bar's, the birth midpoint the mean of
    the two centres; where every edge value is distinct (the pairing is unique,
    src/topo/located.rs) also the (birth edge, death edge) pairs exactly.
    Returns (ok, note)."""
    bars = fr.get("h1_bars")
    if bars is None:
        return False, "no h1_bars in barcodes.json"
    dim1 = [(b, d) for b, d in fr.get("dim1", [])]
    if [(b["birth"], b["death"]) for b in bars] != dim1:
        return False, "h1_bars are not the bars of dim1"
    node = {v: k for k, v in enumerate(ids)}
    val = lambda a, b: values.get((min(node[a], node[b]), max(node[a], node[b])))
    tol = lambda x, y: abs(x - y) <= 1e-9 * max(1.0, abs(x), abs(y))
    for b in bars:
        u, v = b["birth_edge"]
        if val(u, v) is None or not tol(val(u, v), b["birth"]):
            return False, f"birth edge {u}-{v} has value {val(u, v)}, not {b['birth']}"
        if b["death"] is not None:
            x, y, z = b["death_triangle"]
            sides = [val(x, y), val(x, z), val(y, z)]
            if None in sides or not tol(max(sides), b["death"]):
                return False, f"death triangle {x}-{y}-{z} has sides {sides}, not the death {b['death']}"
        mid = (pos[node[u]] + pos[node[v]]) * 0.5e3
        if np.abs(mid - np.array(b["birth_midpoint_mm"])).max() > 1e-9:
            return False, f"birth midpoint {b['birth_midpoint_mm']} is not {mid.tolist()}"
    if st is None:
        return True, "no complex"
    _, regular, _, essential = st.flag_persistence_generators()
    pid = lambda k: ids[k]
    fin, ess = [], []
    if len(regular) >= 1:
        for b0, b1, d0, d1 in np.asarray(regular[0]).tolist():
            bv, dv = values[(min(b0, b1), max(b0, b1))], values[(min(d0, d1), max(d0, d1))]
            if dv - bv > 1e-9 * max(1.0, abs(dv)):
                fin.append(sorted([pid(b0), pid(b1)]) + sorted([pid(d0), pid(d1)]))
    if len(essential) >= 1:
        ess = [sorted([pid(e0), pid(e1)]) for e0, e1 in np.asarray(essential[0]).tolist()]
    unique = len(set(values.values())) == len(values)
    if not unique:
        return True, f"{len(bars)} located bars, values checked (tied edge values: edges not unique)"
    ours_f = sorted(sorted(b["birth_edge"]) + sorted(b["death_edge"]) for b in bars if b["death"] is not None)
    ours_e = sorted(sorted(b["birth_edge"]) for b in bars if b["death"] is None)
    if (ours_f, ours_e) != (sorted(fin), sorted(ess)):
        return False, f"{len(ours_f)}+{len(ours_e)} located bars, GUDHI {len(fin)}+{len(ess)}: birth/death edges differ"
    return True, f"{len(bars)} located bars: birth and death edges equal GUDHI's generators (distinct values)"


def intervals(st, max_dim):
    st.persistence(homology_coeff_field=2, min_persistence=0, persistence_dim_max=True)
    out = {}
    for k in range(max_dim + 1):
        bars = []
        for b, d in st.persistence_intervals_in_dimension(k):
            if math.isfinite(d) and d - b <= 1e-9 * max(1.0, abs(d)):
                continue
            bars.append((float(b), float(d)))
        out[k] = bars
    return out


def finite(bars):
    return np.array([(b, d) for b, d in bars if d is not None and d - b >= 1e-9], dtype=float).reshape(-1, 2)


def check_distances(frames, csv_path, pairs, rtol):
    """GUDHI's bottleneck and W1 between consecutive frames against indicators.csv."""
    import csv

    import gudhi
    import gudhi.wasserstein

    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    if len(rows) != len(frames) or len(frames) < 2:
        print(f"distances: {len(frames)} frames, {len(rows)} csv rows: nothing to compare")
        return len(rows) == len(frames)
    k = min(pairs, len(frames) - 1)
    pick = sorted({1 + round(i * (len(frames) - 2) / max(k - 1, 1)) for i in range(k)})
    ok, worst = True, 0.0
    for i in pick:
        for dim in (0, 1):
            key = f"dim{dim}"
            if key not in frames[i] or f"h{dim}_w1_prev" not in rows[i]:
                continue
            a, b = finite(frames[i - 1][key]), finite(frames[i][key])
            ref = {
                "bottleneck": gudhi.bottleneck_distance(a, b, 0),
                "w1": gudhi.wasserstein.wasserstein_distance(a, b, order=1, internal_p=np.inf),
            }
            for name, r in ref.items():
                got = rows[i][f"h{dim}_{name}_prev"]
                if got == "":
                    print(f"t={frames[i]['time']:.6f} s H{dim} {name}: missing in indicators.csv")
                    ok = False
                    continue
                got = float(got)
                err = abs(got - r)
                worst = max(worst, err / max(abs(r), 1e-300))
                if err > rtol * abs(r) + 1e-12:
                    print(f"t={frames[i]['time']:.6f} s H{dim} {name}: slope-topo {got!r}, GUDHI {r!r}")
                    ok = False
    print(f"distances: {len(pick)} frame pairs x H0/H1 bottleneck and W1 against GUDHI: "
          + ("MATCH" if ok else "MISMATCH") + f" (largest relative difference {worst:.2e})")
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("outdir")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--rtol", type=float, default=1e-6)
    a = ap.parse_args()
    try:
        bj = json.load(open(os.path.join(a.outdir, "barcodes.json")))
        sm = json.load(open(os.path.join(a.outdir, "summary.json")))
    except (OSError, ValueError) as e:
        print(f"analyze_check: cannot read {a.outdir}: {e}", file=sys.stderr)
        return 2
    frames = bj["frames"]
    if not frames:
        print("analyze_check: barcodes.json has no frames", file=sys.stderr)
        return 1
    k = min(a.frames, len(frames))
    pick = sorted({round(i * (len(frames) - 1) / max(k - 1, 1)) for i in range(k)})
    chosen = {round(frames[i]["time"] * 1e9): frames[i] for i in pick}
    scene, logf, first = read(a.log, set(chosen))
    radius = list(scene.radius)
    reg = sm["region"]
    region = (tuple(reg["x_mm"]), tuple(reg["y_mm"]))
    # A material region: the particles in its box at the log's first frame.
    members = in_box(first, region) if sm.get("region_frame", "space") == "material" else None
    ok = True
    for t, fr in sorted(chosen.items()):
        got = logf.get(t, {})
        if "/dem/particles" not in got:
            print(f"frame at {t} ns: not found in the log")
            ok = False
            continue
        ids, pos, rad, strongest, edges = network(got, radius, region, sm["links"], str(sm["force_threshold"]),
                                                  members, sm.get("nodes", "loaded"))
        if (len(ids), len(edges)) != (fr["nodes"], fr["edges"]):
            print(f"t={fr['time']:.6f} s: network differs: python {len(ids)} nodes/{len(edges)} edges, "
                  f"slope-topo {fr['nodes']}/{fr['edges']}")
            ok = False
        if sm["filtration"] == "rips":
            ref, st, values = barcode_rips(pos, rad, sm["threshold"], sm["max_dim"])
        else:
            ref, st, values = barcode_force(strongest, edges, sm["max_dim"])
        cand = {int(key[3:]): [(b, math.inf if d is None else d) for b, d in v]
                for key, v in fr.items() if key.startswith("dim")}
        same, reps = compare_barcodes.compare(ref, cand, rtol=a.rtol)
        print(f"t={fr['time']:.6f} s ({len(ids)} nodes): {compare_barcodes.summary(same, reps)}")
        ok = ok and same
        if sm["max_dim"] >= 1:
            located, note = check_located(st, values, ids, pos, fr)
            print(f"t={fr['time']:.6f} s H1 places: {'MATCH' if located else 'MISMATCH'} {note}")
            ok = ok and located
    if sm.get("distances", True):
        ok = check_distances(frames, os.path.join(a.outdir, "indicators.csv"), a.pairs, a.rtol) and ok
    print("analyze_check: " + ("MATCH" if ok else "MISMATCH") + f" on {len(chosen)} frames")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
