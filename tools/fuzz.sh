#!/usr/bin/env bash
# Bounded fuzz run of the scene parser and the log reader (cargo-fuzz, libFuzzer).
#
#   tools/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
#
# Default: 600 s per target, targets scene_parser and log_reader, one after the
# other, at nice 10 (the machine is shared). Needs a nightly toolchain and
# cargo-fuzz (`cargo install cargo-fuzz`). The committed seed corpus in
# fuzz/corpus/<target>/ is read; new inputs go to fuzz/corpus-run/<target>/ and
# crashes to fuzz/artifacts/<target>/ (both ignored by git). A crash makes the
# script exit 1; add its input as a regression test in the normal test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-600}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene_parser log_reader)
status=0
for t in "${targets[@]}"; do
    mkdir -p "fuzz/corpus-run/$t"
    echo "== $t: ${secs} s"
    # -rss_limit_mb: the default 2 GB; -timeout: an input slower than 10 s is a hang.
    if ! nice -n 10 cargo +nightly fuzz run -O "$t" "fuzz/corpus-run/$t" "fuzz/corpus/$t" -- \
        -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        2>&1 | tee "fuzz/$t.log" | grep -E '^(#[0-9]+[[:space:]]+(DONE|INITED)|stat::|==[0-9]+==|SUMMARY|artifact_prefix|Test unit written)'; then
        :
    fi
    if grep -q -E 'Test unit written|SUMMARY: libFuzzer' "fuzz/$t.log"; then
        echo "!! $t: crash, see fuzz/$t.log and fuzz/artifacts/$t/"
        status=1
    fi
done
exit $status
