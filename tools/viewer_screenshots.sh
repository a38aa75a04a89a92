#!/usr/bin/env bash
# Screenshots of the viewer topics in a real Lichtblick web build (docs/viewer.md):
# records the soil condition at A from the committed packing (a face slip forms at
# about 9 ms), reads it with `slope-topo kinematics` and `analyze`, exports the
# viewer topics with the located H1 bars and the layout, and shoots one picture per
# topic group at 12 ms in Debian's Chromium (tools/viewer-shots/shoot.mjs).
#
# usage: tools/viewer_screenshots.sh LICHTBLICK_WEB_BUILD [OUT_DIR]   (default docs/viewer)
#   LICHTBLICK_WEB_BUILD: the directory `yarn web:build:prod` of a Lichtblick checkout
#   writes (web/.webpack). How that build was made here, from the npm registry alone:
#     git checkout v1.24.3; corepack (yarn 3.6.3 from the npm registry:
#     COREPACK_NPM_REGISTRY); package.json "resolutions" add "@lichtblick/tsconfig":
#     "1.0.0", "@foxglove/schemas": "1.12.0", "@electron/node-gyp": "10.2.0-electron.1"
#     (the versions the lockfile names are not all on that registry);
#     YARN_NPM_REGISTRY_SERVER=<the npm registry> ELECTRON_SKIP_BINARY_DOWNLOAD=1
#     yarn install; yarn web:build:prod.
# Needs: /usr/bin/chromium (apt-get install chromium), node, and
#   npm ci --prefix tools/viewer-shots   (playwright-core, no browser download).
# Heavy (the Lichtblick build takes many minutes): not part of .ci/run.
set -euo pipefail
app="$(realpath "${1:?usage: tools/viewer_screenshots.sh LICHTBLICK_WEB_BUILD [OUT_DIR]}")"
cd "$(dirname "$0")/.."
out="${2:-docs/viewer}"
[ -f "$app/index.html" ] || { echo "error: $app/index.html not found: give the web build's directory (web/.webpack)" >&2; exit 2; }
[ -d tools/viewer-shots/node_modules/playwright-core ] || npm ci --prefix tools/viewer-shots --no-audit --no-fund
[ -x target/release/slope-topo ] && [ -x target/release/slope-sim ] || cargo build --release --bins
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
./target/release/slope-sim record --from recordings/paper-packed/packed.mcap --load-position A --condition soil \
    --duration 15ms --frame-interval 0.5ms --out "$work/run.mcap" -q
./target/release/slope-topo kinematics "$work/run.mcap" --out "$work/kin" -q
./target/release/slope-topo analyze "$work/run.mcap" --out "$work/analysis" --no-distances -q
./target/release/slope-topo export-viz "$work/run.mcap" "$work/viz.mcap" --every 1 --analysis "$work/analysis" \
    --h1-min-persistence 0.5 --layout-out "$work/layout.json"
node tools/viewer-shots/shoot.mjs --app "$app" --mcap "$work/viz.mcap" --layout "$work/layout.json" --time 0.012 --out "$out"
