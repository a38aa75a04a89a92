#!/usr/bin/env bash
# Side-by-side DEM benchmark on the peer slope (1637 spheres, Hertz-Mindlin +
# CDT rolling, dt = 0.2 T_R): LIGGGHTS 3.8 (Debian `liggghts`) on 1 and 2 MPI
# ranks, then slope-sim on 1 and 2 threads, in one invocation so the ratios
# come from the same machine state (docs/benchmarks.md).
# PEER_DIR is the LIGGGHTS peer directory: run_bench.sh and its inputs
# (in.slope_hm.liggghts, slope.data, plate.stl).
set -euo pipefail
usage="usage: tools/bench_vs_liggghts.sh PEER_DIR [REPS] [NSETTLE] [NRUN]"
if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then
    echo "$usage"
    exit 0
fi
if [ $# -lt 1 ]; then
    echo "error: the LIGGGHTS peer directory is missing" >&2
    echo "$usage" >&2
    exit 2
fi
PEER=$(cd "$1" 2>/dev/null && pwd) || { echo "error: peer directory $1 does not exist" >&2; echo "$usage" >&2; exit 2; }
for f in run_bench.sh in.slope_hm.liggghts slope.data plate.stl; do
    [ -f "$PEER/$f" ] || { echo "error: $PEER has no $f: is it the LIGGGHTS peer directory?" >&2; echo "$usage" >&2; exit 2; }
done
REPS=${2:-1}; NSETTLE=${3:-200000}; NRUN=${4:-50000}
for n in "$REPS" "$NSETTLE" "$NRUN"; do
    [[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "error: REPS, NSETTLE and NRUN must be positive integers, got $n" >&2; echo "$usage" >&2; exit 2; }
done
cd "$(dirname "$0")/.."
command -v liggghts >/dev/null || { echo "error: LIGGGHTS is not installed: apt-get install liggghts" >&2; exit 2; }
cargo build --release --bin slope-sim
echo "## LIGGGHTS"
bash "$PEER/run_bench.sh" "$REPS" "$NSETTLE" "$NRUN"
echo "## slope-sim"
for r in $(seq 1 "$REPS"); do
    ./target/release/slope-sim bench --settle "$NSETTLE" --steps "$NRUN" --threads 1,2 --scaling 1000,4000,16000,64000
done
