#!/usr/bin/env bash
# Run `slope-topo analyze` on LOG into a temp dir, then check it independently
# with tools/analyze_check.py (mcap + GUDHI).  Extra args go to `analyze`.
# Usage: tools/analyze_check.sh LOG [ANALYZE ARGS...]
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 LOG [analyze args...]" >&2; exit 2; }
LOG=$(realpath "$1"); shift
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
if ! "$PY" -c 'import gudhi, mcap, mcap_protobuf' 2>/dev/null; then
    [ -x "$PY" ] || python3 -m venv .venv
    .venv/bin/python -m pip install -q -r tools/requirements-ph.txt -r tools/requirements-mcap.txt
    PY=.venv/bin/python
fi
BIN=${SLOPE_TOPO:-target/release/slope-topo}
[ -x "$BIN" ] || cargo build --release --bin slope-topo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$BIN" analyze "$LOG" --out "$tmp" -q "$@"
"$PY" tools/analyze_check.py "$LOG" "$tmp" --frames "${CHECK_FRAMES:-4}" --pairs "${CHECK_PAIRS:-4}"
