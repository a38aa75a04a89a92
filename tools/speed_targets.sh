#!/usr/bin/env bash
# The two speed targets on this machine, measured side by side, and what
# each would need from the second core:
# - the 1 s loaded paper slope at B on 2 threads in at most TARGET_S (50 s):
#   records DURATION (1s) on 1 and on 2 threads with --phases and prints the
#   speed-up two threads must give over one, and the time a perfect split of
#   one thread's step would take;
# - 3x LIGGGHTS on 2 threads (only with LIGGGHTS installed and --liggghts):
#   runs tools/bench_vs_liggghts.sh once and prints the 2-thread / 1-thread
#   gain 3x would need at this invocation's ratios.
# Usage: tools/speed_targets.sh [--liggghts] [DURATION] [TARGET_S]
set -euo pipefail
cd "$(dirname "$0")/.."
LIG=0
if [ "${1:-}" = "--liggghts" ]; then LIG=1; shift; fi
DUR=${1:-1s}; TARGET=${2:-50}
cargo build --release --quiet --bin slope-sim
SIM=./target/release/slope-sim
PACKED=recordings/paper-packed/packed.mcap
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
for t in 1 2; do
    echo "# $DUR at B on $t thread(s), $(date -u +%H:%M:%S) UTC" >&2
    "$SIM" record --from "$PACKED" --load-position B --duration "$DUR" --threads "$t" \
        --phases -q -o "$OUT/b$t.mcap" >"$OUT/b$t.txt" 2>&1 || { cat "$OUT/b$t.txt" >&2; exit 1; }
done
if [ "$LIG" = 1 ]; then
    tools/bench_vs_liggghts.sh 1 >"$OUT/lig.txt" 2>&1 || { tail -20 "$OUT/lig.txt" >&2; exit 1; }
fi
python3 - "$OUT" "$TARGET" <<'EOF'
import re, sys, pathlib
out, target = pathlib.Path(sys.argv[1]), float(sys.argv[2])

def phases(t):
    # | threads | steps | step | kick | rebuilds | force | members | serial | rest | outside |
    for line in (out / f"b{t}.txt").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 10 and cells[0] == str(t):
            return int(cells[1]), float(cells[2]), float(cells[9])
    sys.exit(f"no --phases row in the {t}-thread run:\n" + (out / f"b{t}.txt").read_text())

(_, step1, out1), (_, step2, out2) = phases(1), phases(2)
# Steps per simulated second from the run's own time step (its scene line).
m = re.search(r"dt = ([0-9.eE+-]+) s", (out / "b1.txt").read_text())
if not m:
    sys.exit("no `dt = ... s` in the 1-thread run's output:\n" + (out / "b1.txt").read_text())
steps_1s = 1.0 / float(m.group(1))
need = target / steps_1s * 1e6  # µs per step, frames included
print(f"## {target:g} s for 1 s of loading at B ({steps_1s:,.0f} steps)")
print(f"- needs {need:.1f} µs per step, frames included")
print(f"- 1 thread: {step1:.1f} µs per step + {out1:.1f} outside the steps "
      f"({(step1 + out1) * steps_1s * 1e-6:.1f} s for 1 s)")
print(f"- 2 threads: {step2:.1f} + {out2:.1f} "
      f"({(step2 + out2) * steps_1s * 1e-6:.1f} s for 1 s): {step1 / step2:.2f}x one thread")
if need > out2:
    print(f"- two threads must run the steps {step1 / (need - out2):.2f}x faster than one")
print(f"- one thread's step split perfectly: {(step1 / 2 + out2) * steps_1s * 1e-6:.1f} s")

lig = out / "lig.txt"
if lig.exists():
    text = lig.read_text()
    peer = {}
    for line in text.splitlines():
        f = line.split()
        if len(f) == 6 and f[2] in ("A_gravity", "B_plate"):
            peer[(int(f[0]), f[2][0])] = float(f[5])
    ours = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0] in ("1", "2") and cells[4].endswith(" M"):
            ours[(int(cells[0]), cells[1][0])] = float(cells[4][:-2]) * 1e6
    print("\n## 3x LIGGGHTS on 2 threads (one invocation)")
    for seg in "AB":
        try:
            l1, l2, o1, o2 = peer[(1, seg)], peer[(2, seg)], ours[(1, seg)], ours[(2, seg)]
        except KeyError:
            sys.exit("could not read both codes' segment " + seg + " from bench_vs_liggghts.sh")
        print(f"- {seg}: LIGGGHTS {l1 / 1e6:.2f} / {l2 / 1e6:.2f} M particle-steps/s on 1 / 2 ranks, "
              f"slope-sim {o1 / 1e6:.2f} / {o2 / 1e6:.2f} M on 1 / 2 threads")
        print(f"  1 thread {o1 / l1:.2f}x, 2 threads {o2 / l2:.2f}x LIGGGHTS; "
              f"ours gain {o2 / o1:.2f}x from the second thread, LIGGGHTS {l2 / l1:.2f}x; "
              f"3x needs {3 * l2 / o1:.2f}x")
EOF
