#!/usr/bin/env bash
# Do the machine's two cores deliver twice one core? Runs the same short
# recording (20 ms at B from the committed packing) alone on 1 thread, two
# copies at once on 1 thread each, and once on 2 threads, and prints the wall
# times. Two copies at once as fast as one alone: the cores are independent,
# so what a 2-thread run loses is the parallel step's own cost.
# Usage: tools/two_cores.sh [DURATION] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
DUR=${1:-20ms}; ROUNDS=${2:-2}
cargo build --release --quiet --bin slope-sim
SIM=./target/release/slope-sim
PACKED=recordings/paper-packed/packed.mcap
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
one() { # name threads
    /usr/bin/time -f "%e" -o "$OUT/$1.t" "$SIM" record --from "$PACKED" --load-position B \
        --duration "$DUR" --threads "$2" -o "$OUT/$1.mcap" -q >/dev/null 2>&1
    echo "$(cat "$OUT/$1.t")"
}
echo "| round | alone, 1 thread | two at once, 1 thread each | 2 threads |"
echo "|---|---|---|---|"
for r in $(seq 1 "$ROUNDS"); do
    alone=$(one alone 1)
    one pa 1 >"$OUT/pa.out" & one pb 1 >"$OUT/pb.out"; wait
    two=$(one two 2)
    echo "| $r | $alone s | $(cat "$OUT/pa.out") s, $(cat "$OUT/pb.out") s | $two s |"
done
