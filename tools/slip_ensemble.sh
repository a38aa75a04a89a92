#!/usr/bin/env bash
# The slip angle over an ensemble of packings: the same preset prepared from
# several rain seeds, each loaded at A-D, each log's slip surface measured at
# onset and at the last frame. One packing is one random realisation of a
# brittle bonded block; this says how much of a position's angle is the
# position and how much the packing.
# Usage: tools/slip_ensemble.sh OUT_DIR [SEEDS (default "1 2 3 4 5")] [DURATION (default 300ms)] [CREST_X (default: the preset's, -45mm)]
# Writes OUT_DIR/ensemble.csv (seed,position,onset_deg,onset_s,last_deg,last_formed_s,bonds_broken)
# and prints the per-position mean and spread (tools/slip_ensemble_summary.py).
set -euo pipefail
out=${1:?usage: tools/slip_ensemble.sh OUT_DIR [SEEDS] [DURATION] [CREST_X]}
seeds=${2:-"1 2 3 4 5"}
duration=${3:-300ms}
crest=()
[ -n "${4:-}" ] && crest=(--crest-x "$4")
root="$(cd "$(dirname "$0")/.." && pwd)"
cargo build --release --quiet --manifest-path "$root/Cargo.toml" --bin slope-sim --bin slope-topo
sim="$root/target/release/slope-sim"
topo="$root/target/release/slope-topo"
mkdir -p "$out"
for seed in $seeds; do
    dir="$out/seed$seed"
    mkdir -p "$dir"
    [ -f "$dir/packed.mcap" ] || "$sim" prepare --seed "$seed" "${crest[@]}" --out "$dir/packed.mcap" -q
    pids=()
    for p in A B C D; do
        if [ ! -f "$dir/$p.mcap" ]; then
            "$sim" record --from "$dir/packed.mcap" --load-position "$p" --duration "$duration" \
                --threads 1 --topics particles,bonds,plate,stats,events -q -o "$dir/$p.mcap" \
                > "$dir/$p.log" 2>&1 &
            pids+=($!)
        fi
    done
    # A run the watchdog stops still leaves a log up to the stop (its .log says why).
    for pid in "${pids[@]}"; do wait "$pid" || echo "seed $seed: a run stopped early (see $dir/*.log)"; done
    for p in A B C D; do
        "$topo" kinematics "$dir/$p.mcap" --out "$dir/$p-kin" -q
    done
    echo "seed $seed done"
done
python3 "$root/tools/slip_ensemble_summary.py" "$out" $seeds
