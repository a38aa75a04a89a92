#!/usr/bin/env bash
# Checks a slope log with an independent reader (the upstream Python `mcap`
# package, not our Rust code): CRCs, statistics, chunk and message indexes,
# and decoding of every message with only the schemas embedded in the file.
# Every slope topic present must decode, and frames in plain floats must be
# full. Exit 0 = clean, 1 = problems.
#
# Usage: tools/check_log.sh LOG [extra check_mcap.py args: --require-plain for
#        a default log (compact frames are problems), --window START END]
# Needs .venv at the repo root: python3 -m venv .venv && .venv/bin/pip install -r tools/requirements-mcap.txt
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
py="$root/.venv/bin/python"
log="${1:?usage: tools/check_log.sh LOG [check_mcap.py args]}"
shift
if [[ ! -x "$py" ]]; then
    echo "check_log.sh: $py not found; create it: python3 -m venv .venv && .venv/bin/pip install -r tools/requirements-mcap.txt" >&2
    exit 2
fi
report="$(mktemp)"
trap 'rm -f "$report"' EXIT
filtered=0
for a in "$@"; do [[ $a == --window || $a == --topic ]] && filtered=1; done
status=0
"$py" "$root/tools/check_mcap.py" "$log" --decode "$@" >"$report" || status=$?
# Every slope topic in the file must have decoded (first_per_topic lists the decoded ones).
"$py" - "$report" "$status" "$filtered" <<'PY'
import json, sys
report, status = json.load(open(sys.argv[1])), int(sys.argv[2])
problems = list(report.get("problems", []))
topics = report.get("structure", {}).get("topics", {})
decoded = report.get("decode", {}).get("first_per_topic", {})
windowed = sys.argv[3] == "1"
for topic, count in topics.items():
    if topic.startswith("/dem/") and count and topic not in decoded and not windowed:
        problems.append(f"{topic}: {count} messages but none decoded with the embedded schema")
s = report.get("structure", {})
print(f"{report['file']}: {s.get('messages')} messages, {s.get('chunks')} chunks, "
      f"{report.get('decode', {}).get('decoded_messages')} decoded, schemas {[n for n, _ in s.get('schemas', [])]}")
for p in problems:
    print(f"  problem: {p}")
sys.exit(1 if problems or status else 0)
PY
