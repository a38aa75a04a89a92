#!/usr/bin/env bash
# Checks a study report in headless Chromium (tools/report-check/check.js):
# no console errors, every image rendered with a non-zero size, a screenshot.
# Installs nothing: .ci/run installs Debian's chromium and the driver's npm
# dependencies (npm ci --prefix tools/report-check) before calling this.
#
# usage: tools/report_check.sh STUDY_DIR [SCREENSHOT.png]   (default STUDY_DIR/screenshot.png)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dir="${1:?usage: tools/report_check.sh STUDY_DIR [SCREENSHOT.png]}"
shot="${2:-$dir/screenshot.png}"
chromium="${CHROMIUM:-/usr/bin/chromium}"
[ -x "$chromium" ] || { echo "error: $chromium not found; install Debian's chromium (apt-get install -y chromium) or set CHROMIUM" >&2; exit 2; }
command -v node >/dev/null || { echo "error: node not found" >&2; exit 2; }
[ -d "$here/report-check/node_modules/playwright-core" ] || { echo "error: the driver's dependencies are missing; run: npm ci --prefix tools/report-check" >&2; exit 2; }
[ -f "$dir/index.html" ] || { echo "error: $dir/index.html not found; run slope-sim study paper --out $dir first" >&2; exit 2; }
# The page has at least the overview figure; each position adds its own.
CHROMIUM="$chromium" node "$here/report-check/check.js" "$dir/index.html" --screenshot "$shot" --min-images "${MIN_IMAGES:-1}"
