#!/usr/bin/env bash
# The flip experiment: N single-bit flips spread evenly over a log (default
# 27 over recordings/paper-b-short/run.mcap), each read by every reader:
# info, analyze, kinematics, export-viz, record --from, study --from and
# verify. Every reader must refuse every damaged copy (exit 2; verify exits
# 1); with --allow-damaged the readers either read the intact parts (exit 0,
# with a warning) or refuse. Prints one row per flip and exits 1 if any
# reader accepted a damaged file silently.
#
#   tools/flip_readers.sh [LOG] [N]
set -euo pipefail
cd "$(dirname "$0")/.."
log=${1:-recordings/paper-b-short/run.mcap}
n=${2:-27}
sim=./target/release/slope-sim
topo=./target/release/slope-topo
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
size=$(stat -c %s "$log")
# The readers, each as a command on the file $f (outputs under $work/out).
readers=(
    "info:$topo info \$f"
    "analyze:$topo analyze \$f --out $work/out/an -q"
    "kinematics:$topo kinematics \$f --out $work/out/kin -q"
    "export-viz:$topo export-viz \$f $work/out/viz.mcap"
    "record:$sim record --from \$f --duration 0.1ms -q --out $work/out/rec.mcap"
    "study:$sim study paper --from \$f --duration 1ms --positions B --out $work/out/study"
)
printf '%-5s %-9s' flip byte
for r in "${readers[@]}"; do printf ' %-10s' "${r%%:*}"; done
printf ' %-7s %s\n' verify "allow-damaged (info, analyze)"
silent=0
for ((k = 0; k < n; k++)); do
    at=$(( (2 * k + 1) * size / (2 * n) ))
    f=$work/flip$k.mcap
    python3 - "$log" "$f" "$at" "$((k % 8))" <<'EOF'
import sys
src, dst, at, bit = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
b = bytearray(open(src, 'rb').read())
b[at] ^= 1 << bit
open(dst, 'wb').write(b)
EOF
    printf '%-5s %-9s' "$k" "$at"
    for r in "${readers[@]}"; do
        rm -rf "$work/out"
        mkdir -p "$work/out"
        rc=0
        eval "${r#*:}" > "$work/stdout" 2> "$work/stderr" || rc=$?
        if [ "$rc" -eq 2 ] && grep -q "damaged\|truncated" "$work/stderr"; then
            printf ' %-10s' refused
        else
            printf ' %-10s' "ACCEPTED($rc)"
            silent=1
        fi
    done
    rc=0
    $topo verify "$f" > /dev/null 2>&1 || rc=$?
    if [ "$rc" -eq 1 ]; then printf ' %-7s' flagged; else printf ' %-7s' "OK($rc)"; silent=1; fi
    allowed=""
    for cmd in "info \$f" "analyze \$f --out $work/out/an2 -q"; do
        rm -rf "$work/out/an2"
        rc=0
        eval "$topo --allow-damaged $cmd" > /dev/null 2> "$work/stderr" || rc=$?
        if [ "$rc" -eq 0 ]; then
            grep -q "is damaged: skipped" "$work/stderr" && allowed+=" read-intact" || { allowed+=" SILENT"; silent=1; }
        else
            allowed+=" refused"
        fi
    done
    printf '%s\n' "$allowed"
done
if [ "$silent" -ne 0 ]; then
    echo "FAIL: a reader accepted a damaged file without saying so" >&2
    exit 1
fi
echo "every reader refused all $n damaged copies of $log"
