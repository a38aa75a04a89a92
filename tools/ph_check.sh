#!/usr/bin/env bash
# Regenerate the GUDHI reference barcodes into a temp dir, run `slope-topo ph` on
# every case and compare with tools/compare_barcodes.py (rtol 1e-6, atol 1e-9);
# then locate the H1 bars of the generator cases (`ph --generators`) and check
# them against GUDHI's flag_persistence_generators with tools/compare_generators.py
# (edges exactly where every edge value is distinct, values where they tie), and
# show that its broken copies (a vertex off by one, ...) are caught.
# Needs the Python venv:  python3 -m venv .venv && .venv/bin/python -m pip install -r tools/requirements-ph.txt
# Usage: tools/ph_check.sh [PYTHON] [SLOPE_TOPO]
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${1:-.venv/bin/python}
if [ ! -x "$PY" ] && [ "$PY" = .venv/bin/python ]; then
    python3 -m venv .venv
    .venv/bin/python -m pip install -q -r tools/requirements-ph.txt
fi
BIN=${2:-target/release/slope-topo}
[ -x "$BIN" ] || cargo build --release --bin slope-topo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$PY" tools/gen_ph_refs.py "$tmp"
fail=0
for ref in "$tmp"/*.gudhi.json; do
    case=$(basename "$ref" .gudhi.json)
    read -r t dim < <("$PY" -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["threshold"] if d["threshold"] is not None else "none", d["max_dim"])' "$ref")
    args=(ph --points "$tmp/$case.points.csv" --max-dim "$dim" --out "$tmp/$case.ours.json")
    [ "$t" = none ] || args+=(--threshold "$t")
    "$BIN" "${args[@]}"
    "$PY" tools/compare_barcodes.py "$tmp/$case.ours.json" "$ref" || fail=1
done
mutated=0
for ref in "$tmp"/*.gudhi-gen.json; do
    case=$(basename "$ref" .gudhi-gen.json)
    read -r kind t dim unique < <("$PY" -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["input"], d["threshold"] if d["threshold"] is not None else "none", d["max_dim"], d["unique"])' "$ref")
    out="$tmp/$case.located.json"
    if [ "$kind" = points ]; then
        args=(ph --points "$tmp/$case.points.csv")
        check=("$tmp/$case.points.csv")
    else
        args=(ph --edges "$tmp/$case.edges.csv" --vertex-births "$tmp/$case.births.csv")
        check=("$tmp/$case.edges.csv" --births "$tmp/$case.births.csv")
        "$BIN" "${args[@]}" --max-dim "$dim" --out "$tmp/$case.ours.json"
        "$PY" tools/compare_barcodes.py "$tmp/$case.ours.json" "$ref" || fail=1
    fi
    args+=(--max-dim "$dim" --generators --out "$out")
    [ "$t" = none ] || args+=(--threshold "$t")
    "$BIN" "${args[@]}"
    # broken copies must be caught where the pairing is unique
    extra=()
    if [ "$unique" = True ]; then extra=(--mutants); mutated=$((mutated + 1)); fi
    "$PY" tools/compare_generators.py "$out" "$ref" "${check[@]}" "${extra[@]}" || fail=1
done
[ $mutated -ge 5 ] || { echo "only $mutated generator cases with unique values" >&2; fail=1; }
exit $fail
