#!/usr/bin/env bash
# Side-by-side DEM benchmark on the peer slope (1637 spheres, Hertz-Mindlin +
# CDT rolling, dt = 0.2 T_R): LIGGGHTS 3.8 (Debian `liggghts`) on 1 and 2 MPI
# ranks, then slope-sim on 1 and 2 threads, in one invocation so the ratios
# come from the same machine state. Needs ../shared/peers/liggghts.
# Usage: tools/bench_vs_liggghts.sh [REPS] [NSETTLE] [NRUN]
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${1:-1}; NSETTLE=${2:-200000}; NRUN=${3:-50000}
PEER=${PEER:-../shared/peers/liggghts}
command -v liggghts >/dev/null || { echo "install LIGGGHTS first: apt-get install liggghts" >&2; exit 2; }
cargo build --release --bin slope-sim
echo "## LIGGGHTS"
bash "$PEER/run_bench.sh" "$REPS" "$NSETTLE" "$NRUN"
echo "## slope-sim"
for r in $(seq 1 "$REPS"); do
    ./target/release/slope-sim bench --settle "$NSETTLE" --steps "$NRUN" --threads 1,2 --scaling 1000,4000,16000,64000
done
