#!/usr/bin/env bash
# Coverage-guided fuzzing with cargo-fuzz (libFuzzer; needs the nightly
# toolchain, which this machine has). Usage:
#   scripts/fuzz.sh bvh_parse 600        # target, seconds
#   scripts/fuzz.sh json_requests 300
# Seeds come from fuzz/seeds/<target>/ plus, for bvh_parse, the real clips
# under $MOTIONSMITH_DATA when it is set. The working corpus and any crash
# artifacts go to fuzz/corpus/ and fuzz/artifacts/ (not committed): add a
# crashing input to the regression tests, then fix the bug.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${1:?usage: scripts/fuzz.sh TARGET SECONDS}"
seconds="${2:-60}"

if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi

corpus="fuzz/corpus/$target"
mkdir -p "$corpus"
cp -n fuzz/seeds/"$target"/* "$corpus"/ 2>/dev/null || true
if [[ "$target" == bvh_parse ]]; then
    cp -n tests/fixtures/*.bvh "$corpus"/ 2>/dev/null || true
    if [[ -n "${MOTIONSMITH_DATA:-}" ]]; then
        # A handful of real clips: enough to reach every parser path.
        find "$MOTIONSMITH_DATA" -name '*.bvh' | sort | awk 'NR % 25 == 1' | while read -r f; do
            cp -n "$f" "$corpus"/ || true
        done
    fi
fi

cd fuzz
exec cargo +nightly fuzz run "$target" "corpus/$target" -- \
    -max_total_time="$seconds" -max_len="${MAX_LEN:-65536}" -rss_limit_mb=4096 -print_final_stats=1
