#!/usr/bin/env python3
"""Independent check of `slope-topo export` against the log it was made from.

The log is read with the upstream `mcap` + `mcap-protobuf-support` packages
and only the schemas embedded in it (none of our Rust code). Frames in the
compact encoding are unshuffled with analyze_check.floats and schema-v2 bond
frames get their pairs from their key frame (analyze_check.bond_pairs); a
default log needs neither.

--vtk DIR: DIR/frames.pvd is parsed with VTK's XML parser (vtkXMLUtilities:
VTK has no .pvd reader of its own, ParaView's is built on this parser) and
every .vtp it lists is read with vtkXMLPolyDataReader. Per frame: the time;
the particle, contact, bond and broken-bond counts (cells of `kind` 0, 1, 2,
3); every particle's position, velocity, speed, omega and radius; every
line's end points, i, j, partner and forces; every broken bond's point, time
and mode, all equal to the log's float32 values.

--csv DIR: particles.csv, links.csv and broken_bonds.csv are read with
pandas.read_csv and no options, and checked the same way (np.float32 of each
column equals the log's values).

--log-snippet DOC: runs the ```python block of DOC (docs/log-format.md) as a
script on the log, then checks that its particle_frames() gives full numpy
arrays (one value per particle per frame of x, y, vx, vy, omega) equal to
the log's; it must be a default (plain) log.

--csv-snippet DOC: runs the ```python block of DOC (docs/export.md) as a
script on the --csv DIR, then checks the cloud.csv it writes (the last
frame's x, y) and its `last` table against the log.

The exported frames must be every --every'th frame of the whole log (the
default window), as `slope-topo export LOG --every N` writes them.

Usage: check_export.py LOG [--vtk DIR] [--csv DIR [--csv-snippet DOC]] [--log-snippet DOC] [--every N]
Exit: 0 all match, 1 mismatch, 2 unreadable input.
"""
import argparse
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from analyze_check import bond_pairs, floats  # noqa: E402

PARTICLE_FIELDS = ["x", "y", "vx", "vy", "omega"]
KIND = {"particle": 0, "contact": 1, "bond": 2, "broken": 3}
PARTNER = {0: "particle", 1: "wall", 2: "plate"}
MODE = {1: "tension", 2: "shear"}


class Mismatch(Exception):
    pass


def expect(ok, what):
    if not ok:
        raise Mismatch(what)


def same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    expect(a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}")
    expect(np.array_equal(a, b), f"{what}: {int(np.sum(a != b))} values differ")


def read_log(path):
    """Scene, frames (by log time, in order) and bond breaks of the log."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    scene, frames, breaks, key = None, {}, [], None
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = ["/dem/scene", "/dem/particles", "/dem/contacts", "/dem/bonds", "/dem/events"]
        for _, ch, msg, obj in reader.iter_decoded_messages(topics=topics):
            if ch.topic == "/dem/scene":
                scene = obj
                continue
            if ch.topic == "/dem/events":
                if obj.kind == 3:  # BOND_BROKEN
                    breaks.append((msg.log_time, obj.time, obj.i, obj.j, obj.mode, obj.x, obj.y))
                continue
            fr = frames.setdefault(msg.log_time, {"time": obj.time})
            if ch.topic == "/dem/particles":
                fr["particles"] = dict(zip(PARTICLE_FIELDS, floats(obj, PARTICLE_FIELDS)))
            elif ch.topic == "/dem/contacts":
                fn, ft = floats(obj, ["force_n", "force_t"])
                fr["contacts"] = dict(i=np.asarray(obj.i), j=np.asarray(obj.j),
                                      kind=np.asarray(obj.kind), force_n=fn, force_t=ft)
            else:
                if len(obj.i) and getattr(obj, "bond_set_step", None) == obj.step and obj.bond_set_time == obj.time:
                    key = (obj.step, np.asarray(obj.i, np.int64), np.asarray(obj.j, np.int64))
                i, j = bond_pairs(obj, key)
                fn, ft = floats(obj, ["force_n", "force_t"])
                fr["bonds"] = dict(i=i, j=j, force_n=fn, force_t=ft)
    frames = {t: fr for t, fr in sorted(frames.items()) if "particles" in fr}
    breaks.sort()
    return scene, frames, breaks


def links(fr):
    """(i, j, partner kind or 'bond', force_n, force_t) of a frame, contacts then bonds."""
    c = fr.get("contacts")
    b = fr.get("bonds")
    parts = []
    if c is not None:
        parts.append((c["i"], c["j"], np.array([PARTNER[k] for k in c["kind"]], dtype=object),
                      c["force_n"], c["force_t"]))
    if b is not None:
        parts.append((b["i"], b["j"], np.array(["bond"] * len(b["i"]), dtype=object),
                      b["force_n"], b["force_t"]))
    if not parts:
        return (np.zeros(0, np.int64),) * 2 + (np.zeros(0, object),) + (np.zeros(0, np.float32),) * 2
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(5))


def exported_frames(frames, every):
    times = list(frames)
    return times[::every]


def check_vtk(scene, frames, breaks, directory, every):
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    root = vtk.vtkXMLUtilities.ReadElementFromFile(os.path.join(directory, "frames.pvd"))
    expect(root is not None and root.GetName() == "VTKFile" and root.GetAttribute("type") == "Collection",
           "frames.pvd is not a VTK Collection file")
    coll = root.FindNestedElementWithName("Collection")
    sets = [coll.GetNestedElement(k) for k in range(coll.GetNumberOfNestedElements())]
    want = exported_frames(frames, every)
    expect(len(sets) == len(want), f"frames.pvd lists {len(sets)} data sets, the log has {len(want)} frames to export")
    n = len(scene.radius)
    radius = np.asarray(scene.radius, np.float32)
    for ds, t in zip(sets, want):
        fr = frames[t]
        where = f"{ds.GetAttribute('file')} (t = {fr['time']})"
        expect(float(ds.GetAttribute("timestep")) == fr["time"], f"{where}: timestep {ds.GetAttribute('timestep')}")
        reader = vtk.vtkXMLPolyDataReader()
        reader.SetFileName(os.path.join(directory, ds.GetAttribute("file")))
        reader.Update()
        pd = reader.GetOutput()
        expect(pd.GetNumberOfPoints() > 0, f"{where}: VTK read no points")
        time_value = vtk_to_numpy(pd.GetFieldData().GetArray("TimeValue"))
        expect(time_value[0] == fr["time"], f"{where}: TimeValue {time_value[0]}")
        points = vtk_to_numpy(pd.GetPoints().GetData())
        pdata, cdata = pd.GetPointData(), pd.GetCellData()
        arr = lambda data, name: vtk_to_numpy(data.GetArray(name))  # noqa: E731
        kind = arr(cdata, "kind")
        p = fr["particles"]
        i, j, partner, fn, ft = links(fr)
        nb = sum(1 for b in breaks if b[0] <= t)
        n_contacts = len(fr["contacts"]["i"]) if "contacts" in fr else 0
        n_bonds = len(fr["bonds"]["i"]) if "bonds" in fr else 0
        # Counts.
        expect(int(np.sum(kind == KIND["particle"])) == n == len(p["x"]), f"{where}: particle count")
        expect(int(np.sum(kind == KIND["contact"])) == n_contacts, f"{where}: {int(np.sum(kind == 1))} contacts, the log has {n_contacts}")
        expect(int(np.sum(kind == KIND["bond"])) == n_bonds, f"{where}: {int(np.sum(kind == 2))} bonds, the log has {n_bonds}")
        expect(int(np.sum(kind == KIND["broken"])) == nb, f"{where}: {int(np.sum(kind == 3))} broken bonds, the log has {nb}")
        # Particles: point k = particle k.
        same(points[:n, 0], p["x"], f"{where}: x")
        same(points[:n, 1], p["y"], f"{where}: y")
        same(points[:, 2], np.zeros(len(points), np.float32), f"{where}: z")
        vel = arr(pdata, "velocity")
        same(vel[:n, 0], p["vx"], f"{where}: vx")
        same(vel[:n, 1], p["vy"], f"{where}: vy")
        same(arr(pdata, "omega")[:n], p["omega"], f"{where}: omega")
        same(arr(pdata, "radius")[:n], radius, f"{where}: radius")
        speed = np.hypot(p["vx"].astype(np.float64), p["vy"].astype(np.float64)).astype(np.float32)
        same(arr(pdata, "speed")[:n], speed, f"{where}: speed")
        same(arr(pdata, "id")[:n], np.arange(n), f"{where}: id")
        # Cells: vertices (particles, broken bonds), then lines (contacts, bonds).
        same(kind, np.concatenate([np.zeros(n), np.full(nb, 3), np.ones(n_contacts), np.full(n_bonds, 2)]).astype(np.int32),
             f"{where}: cell order")
        first_line = n + nb
        same(arr(cdata, "i")[first_line:], i, f"{where}: link i")
        same(arr(cdata, "j")[first_line:], j, f"{where}: link j")
        same(arr(cdata, "force_n")[first_line:], fn, f"{where}: force_n")
        same(arr(cdata, "force_t")[first_line:], ft, f"{where}: force_t")
        codes = {"particle": 0, "wall": 1, "plate": 2, "bond": -1}
        same(arr(cdata, "partner")[first_line:], np.array([codes[k] for k in partner], np.int32), f"{where}: partner")
        conn = vtk_to_numpy(pd.GetLines().GetConnectivityArray()).reshape(-1, 2)
        same(conn[:, 0], i, f"{where}: line starts")
        to_particle = partner != "wall"
        to_particle &= partner != "plate"
        same(conn[to_particle, 1], j[to_particle], f"{where}: line ends at particles")
        expect(np.all(conn[~to_particle, 1] >= n), f"{where}: wall/plate lines end at their contact points")
        # Broken bonds.
        mine = breaks[:nb]
        same(arr(cdata, "break_time")[n:first_line], [b[1] for b in mine], f"{where}: break_time")
        same(arr(cdata, "break_mode")[n:first_line], [b[4] for b in mine], f"{where}: break_mode")
        vconn = vtk_to_numpy(pd.GetVerts().GetConnectivityArray())
        bpts = points[vconn[n:]]
        same(bpts[:, 0], np.float32([b[5] for b in mine]), f"{where}: broken bond x")
        same(bpts[:, 1], np.float32([b[6] for b in mine]), f"{where}: broken bond y")
    return f"vtk: {len(sets)} frames of {n} particles, contacts, bonds and {nb} broken bonds equal to the log"


def check_csv(scene, frames, breaks, directory, every):
    import pandas as pd

    want = exported_frames(frames, every)
    n = len(scene.radius)
    parts = pd.read_csv(os.path.join(directory, "particles.csv"))
    expect(list(parts.columns) == ["t", "id", "x", "y", "vx", "vy", "omega"], f"particles.csv columns {list(parts.columns)}")
    expect(len(parts) == n * len(want), f"particles.csv has {len(parts)} rows, want {n} x {len(want)}")
    lk = pd.read_csv(os.path.join(directory, "links.csv"))
    expect(list(lk.columns) == ["t", "i", "j", "kind", "force_n", "force_t"], f"links.csv columns {list(lk.columns)}")
    total_links = 0
    for t in want:
        fr = frames[t]
        rows = parts[parts.t == fr["time"]]
        where = f"particles.csv t = {fr['time']}"
        same(rows.id.to_numpy(), np.arange(n), f"{where}: id")
        for name in PARTICLE_FIELDS:
            same(rows[name].to_numpy().astype(np.float32), fr["particles"][name], f"{where}: {name}")
        i, j, kind, fn, ft = links(fr)
        rows = lk[lk.t == fr["time"]]
        where = f"links.csv t = {fr['time']}"
        same(rows.i.to_numpy(), i, f"{where}: i")
        same(rows.j.to_numpy(), j, f"{where}: j")
        same(rows.kind.to_numpy().astype(object), kind, f"{where}: kind")
        same(rows.force_n.to_numpy().astype(np.float32), fn, f"{where}: force_n")
        same(rows.force_t.to_numpy().astype(np.float32), ft, f"{where}: force_t")
        total_links += len(i)
    expect(len(lk) == total_links, f"links.csv has {len(lk)} rows, the frames {total_links} links")
    br = pd.read_csv(os.path.join(directory, "broken_bonds.csv"))
    expect(list(br.columns) == ["t", "i", "j", "mode", "x", "y"], f"broken_bonds.csv columns {list(br.columns)}")
    mine = [b for b in breaks if b[0] <= want[-1]]
    expect(len(br) == len(mine), f"broken_bonds.csv has {len(br)} rows, the log {len(mine)} breaks")
    same(br.t.to_numpy(), np.array([b[1] for b in mine], np.float64), "broken_bonds.csv t")
    same(br.i.to_numpy(), np.array([b[2] for b in mine], np.int64), "broken_bonds.csv i")
    same(br["mode"].to_numpy().astype(object), np.array([MODE.get(b[4], "unknown") for b in mine], object), "broken_bonds.csv mode")
    return f"csv: {len(want)} frames, {len(parts)} particle rows, {len(lk)} link rows, {len(br)} broken bonds equal to the log"


def run_snippet(doc, arg):
    """Runs the one ```python block of doc as a script with argv [doc, arg]; its globals."""
    text = open(doc).read()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    expect(len(blocks) == 1, f"{doc}: {len(blocks)} python blocks, expected 1")
    ns = {"__name__": "__main__"}
    argv, sys.argv = sys.argv, [doc, arg]
    try:
        exec(compile(blocks[0], doc, "exec"), ns)
    finally:
        sys.argv = argv
    return ns


def check_log_snippet(doc, log, frames, n):
    ns = run_snippet(doc, log)
    t, p = ns["particle_frames"](log)
    want = list(frames)
    same(t, np.array([frames[k]["time"] for k in want]), f"{doc}: frame times")
    for name in PARTICLE_FIELDS:
        expect(p[name].shape == (len(want), n), f"{doc}: {name} has shape {p[name].shape}, want {(len(want), n)} (full arrays)")
        same(p[name], np.stack([frames[k]["particles"][name] for k in want]), f"{doc}: {name}")
    return f"{doc}: {len(want)} frames x {n} particles of x, y, vx, vy, omega, full and equal to the log"


def check_csv_snippet(doc, directory, frames, every):
    import pandas as pd

    ns = run_snippet(doc, directory)
    last = frames[exported_frames(frames, every)[-1]]["particles"]
    cloud = pd.read_csv(os.path.join(directory, "cloud.csv"))
    expect(list(cloud.columns) == ["x", "y"], f"{doc}: cloud.csv columns {list(cloud.columns)}")
    for name in ("x", "y"):
        same(cloud[name].to_numpy().astype(np.float32), last[name], f"{doc}: cloud.csv {name}")
        same(ns["last"][name].to_numpy().astype(np.float32), last[name], f"{doc}: last.{name}")
    return f"{doc}: cloud.csv holds the last frame's {len(cloud)} centres"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("log")
    ap.add_argument("--vtk")
    ap.add_argument("--csv")
    ap.add_argument("--log-snippet")
    ap.add_argument("--csv-snippet")
    ap.add_argument("--every", type=int, default=1)
    a = ap.parse_args()
    if a.csv_snippet and not a.csv:
        ap.error("--csv-snippet needs --csv DIR")
    try:
        scene, frames, breaks = read_log(a.log)
    except Exception as e:  # unreadable log
        print(f"check_export: cannot read {a.log}: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(2)
    if scene is None or not frames:
        print(f"check_export: {a.log} has no scene or no particle frames", file=sys.stderr)
        sys.exit(2)
    every = max(a.every, 1)
    ok = True
    for flag, check in [(a.vtk, check_vtk), (a.csv, check_csv)]:
        if flag:
            try:
                print(check(scene, frames, breaks, flag, every))
            except Mismatch as e:
                print(f"MISMATCH {flag}: {e}")
                ok = False
    snippets = [(a.log_snippet, lambda d: check_log_snippet(d, a.log, frames, len(scene.radius))),
                (a.csv_snippet, lambda d: check_csv_snippet(d, a.csv, frames, every))]
    for doc, check in snippets:
        if doc:
            try:
                print(check(doc))
            except Mismatch as e:
                print(f"MISMATCH {doc}: {e}")
                ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
