#!/usr/bin/env bash
# Throughput of POST /v1/inspect against the bare-axum yardstick (a benchmark,
# not part of CI): wrk with $CONNECTIONS connections for $SECONDS_PER_RUN
# seconds, each request carrying the same real walk (360 KB by default) as a
# raw body, first to examples/bare_ingest (reads the body, answers its length),
# then to the motionsmith release server. Prints both rates and their ratio.
#
#   MOTIONSMITH_DATA=../shared/data scripts/inspect-throughput.sh
#   MOTIONSMITH_BIN=/path/to/motionsmith scripts/inspect-throughput.sh   # another build
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_RUN="${LOAD_SECONDS:-15}"
CONNECTIONS="${LOAD_CONNECTIONS:-16}"
TARGET="${CARGO_TARGET_DIR:-target}"
DATA="${MOTIONSMITH_DATA:-../shared/data}/bandai-namco-2"
export INSPECT_BODY="${INSPECT_BODY:-$DATA/walk/dataset-2_walk_normal_001.bvh}"
command -v wrk >/dev/null || { echo "error: wrk not found (apt-get install -y wrk)" >&2; exit 1; }

cargo build --release --example bare_ingest
BIN="${MOTIONSMITH_BIN:-}"
if [[ -z "$BIN" ]]; then
    cargo build --release --bin motionsmith
    BIN="$TARGET/release/motionsmith"
fi
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

PIDS=()
cleanup() { for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done; }
trap cleanup EXIT

# rate NAME PORT: requests per second of one wrk run (after a 2 s warm-up).
rate() {
    for _ in $(seq 1 100); do curl -s -o /dev/null "http://127.0.0.1:$2/" && break; sleep 0.1; done
    wrk -t2 -c"$CONNECTIONS" -d2s -s scripts/inspect-post.lua "http://127.0.0.1:$2/v1/inspect" >/dev/null
    wrk -t2 -c"$CONNECTIONS" -d"${SECONDS_PER_RUN}s" -s scripts/inspect-post.lua \
        "http://127.0.0.1:$2/v1/inspect" | tee "/tmp/inspect-throughput-$1.txt" >&2
    awk '/Requests\/sec/ {print $2}' "/tmp/inspect-throughput-$1.txt"
}

BARE_PORT=$(free_port)
"$TARGET/release/examples/bare_ingest" "127.0.0.1:$BARE_PORT" & PIDS+=($!)
BARE=$(rate bare "$BARE_PORT")
kill "${PIDS[0]}"

PORT=$(free_port)
RUST_LOG=warn "$BIN" --addr "127.0.0.1:$PORT" & PIDS+=($!)
SERVICE=$(rate motionsmith "$PORT")

echo "body: $INSPECT_BODY ($(stat -c %s "$INSPECT_BODY") bytes), $CONNECTIONS connections, ${SECONDS_PER_RUN} s"
echo "bare axum ingest: $BARE req/s"
echo "motionsmith inspect: $SERVICE req/s"
python3 -c "print(f'ratio: {float(\"$SERVICE\") / float(\"$BARE\"):.3f}')"
