#!/usr/bin/env bash
# A sensitivity experiment, not a default: the slip angle over an ensemble of
# packings with the bond strengths (sigma_c, tau_c of Tab. 2) scaled by a
# factor. The packings come from tools/slip_ensemble.sh (PACKED_DIR/seedN/
# packed.mcap), so a factor of 1 is that ensemble.
# Usage: tools/bond_scale_ensemble.sh PACKED_DIR OUT_DIR SCALES POSITIONS SEEDS [DURATION_S (default 0.3)]
#   e.g. tools/bond_scale_ensemble.sh /tmp/ens /tmp/scale "0.3 0.1 0.03" "A" "1 2 3 4 5 6 7 8"
# Writes OUT_DIR/x<scale>/seed<N>/<P>.mcap and <P>-kin/, and prints the table of
# tools/slip_ensemble_summary.py for each factor. Two runs at once, one thread each.
set -euo pipefail
packed=${1:?usage: tools/bond_scale_ensemble.sh PACKED_DIR OUT_DIR SCALES POSITIONS SEEDS [DURATION_S]}
out=${2:?OUT_DIR}
scales=${3:?SCALES}
positions=${4:?POSITIONS}
seeds=${5:?SEEDS}
duration=${6:-0.3}
root="$(cd "$(dirname "$0")/.." && pwd)"
cargo build --release --quiet --manifest-path "$root/Cargo.toml" --bin slope-topo --example bond_strength_scale
export example="$root/target/release/examples/bond_strength_scale"
export topo="$root/target/release/slope-topo"
export packed out duration
one() {
    local s=$1 seed=$2 p=$3
    local dir="$out/x$s/seed$seed"
    mkdir -p "$dir"
    if [ ! -f "$dir/$p-kin/kinematics.json" ]; then
        # A run the watchdog stops still leaves its log up to the stop.
        "$example" "$p" "$s" "$duration" "$dir/$p.mcap" "$packed/seed$seed/packed.mcap" \
            > "$dir/$p.log" 2>&1 || echo "x$s seed $seed $p: the run failed (see $dir/$p.log)"
        "$topo" kinematics "$dir/$p.mcap" --out "$dir/$p-kin" -q >> "$dir/$p.log" 2>&1 ||
            echo "x$s seed $seed $p: kinematics failed (see $dir/$p.log)"
        rm -f "$dir/$p.mcap"  # 10-30 MB each; the kinematics keep what the summary reads
    fi
    echo "x$s seed $seed $p done"
}
export -f one
for s in $scales; do for seed in $seeds; do for p in $positions; do echo "$s $seed $p"; done; done; done |
    xargs -P 2 -L 1 bash -c 'one $0 $1 $2'
for s in $scales; do
    echo "## bond strengths x$s"
    # shellcheck disable=SC2086
    python3 "$root/tools/slip_ensemble_summary.py" "$out/x$s" $seeds 2>/dev/null
done
