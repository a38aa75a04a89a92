#!/usr/bin/env bash
# Regenerates the small committed recordings (each ≤ 2 MB):
#   recordings/paper-packed/packed.mcap  the prepared, bonded paper slope (checkpoint)
#   recordings/paper-b-short/run.mcap    50 ms of loading at position B, 5 ms frames
# The run is kept in the compact float encoding (small, and the fixture of
# the readers of compact logs; docs/log-format.md); prepare writes the default.
# Usage: tools/record.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin slope-sim
./target/release/slope-sim prepare --preset paper --out recordings/paper-packed/packed.mcap -q
./target/release/slope-sim record --from recordings/paper-packed/packed.mcap --load-position B \
    --duration 50ms --frame-interval 5ms --compact --out recordings/paper-b-short/run.mcap -q
ls -l recordings/*/*.mcap
