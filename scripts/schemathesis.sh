#!/usr/bin/env bash
# API property testing: schemathesis generates requests from the committed
# openapi/openapi.json and checks every answer against it. Fails unless at
# least $SCHEMATHESIS_MIN_REQUESTS requests were sent and none failed a check.
#
#   scripts/schemathesis.sh                    # what .ci/run does
#   SCHEMATHESIS_EXAMPLES=100 scripts/schemathesis.sh   # longer
#   SCHEMATHESIS_SEED=random scripts/schemathesis.sh    # a fresh seed
#
# It installs schemathesis (pinned) into a venv, builds the debug server,
# starts it on a free loopback port (with the Bandai Namco walks preloaded
# when $MOTIONSMITH_DATA has them, so model ids resolve), runs and stops it.
set -euo pipefail
cd "$(dirname "$0")/.."

SCHEMATHESIS_VERSION=4.32.5
EXAMPLES="${SCHEMATHESIS_EXAMPLES:-30}"        # per operation and phase
MIN_REQUESTS="${SCHEMATHESIS_MIN_REQUESTS:-500}"
SEED="${SCHEMATHESIS_SEED:-1}"                 # fixed: CI runs are reproducible
TIME_LIMIT="${SCHEMATHESIS_TIME_LIMIT:-600}"   # seconds; a hard stop, not a target
TARGET="${CARGO_TARGET_DIR:-target}"
VENV="$TARGET/schemathesis-venv"
WORK="$TARGET/schemathesis"
PYTHON="${PYTHON:-$(command -v python3.11 || command -v python3)}"

# --- schemathesis in a venv (reused while the pinned version matches)
if [[ "$("$VENV/bin/schemathesis" --version 2>/dev/null)" != *"$SCHEMATHESIS_VERSION"* ]]; then
    echo "installing schemathesis $SCHEMATHESIS_VERSION into $VENV"
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV"
    "$VENV/bin/pip" install --quiet --disable-pip-version-check "schemathesis==$SCHEMATHESIS_VERSION"
fi

# --- the server
cargo build --bin motionsmith
PORT="${SCHEMATHESIS_PORT:-$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}"
BASE="http://127.0.0.1:$PORT"
rm -rf "$WORK" && mkdir -p "$WORK"
SERVER_ARGS=(--addr "127.0.0.1:$PORT")
WALK=""
if [[ -n "${MOTIONSMITH_DATA:-}" && -d "$MOTIONSMITH_DATA/bandai-namco-2/walk" ]]; then
    SERVER_ARGS+=(--preload "$MOTIONSMITH_DATA/bandai-namco-2")
    walks=("$MOTIONSMITH_DATA"/bandai-namco-2/walk/*.bvh)   # sorted by the glob
    WALK="${walks[0]}"
else
    echo "note: MOTIONSMITH_DATA has no bandai-namco-2/walk; no preloaded model, so model ids stay unknown (404)"
fi
RUST_LOG="${RUST_LOG:-warn}" "$TARGET/debug/motionsmith" "${SERVER_ARGS[@]}" >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
trap 'kill "$SERVER_PID" 2>/dev/null || true; wait "$SERVER_PID" 2>/dev/null || true' EXIT

# Ready when /v1/models answers (and lists the preloaded model, if any).
for _ in $(seq 1 600); do
    if ! kill -0 "$SERVER_PID" 2>/dev/null; then
        echo "error: the server exited; its log:" >&2
        cat "$WORK/server.log" >&2
        exit 1
    fi
    if models=$(curl -sf "$BASE/v1/models") && { [[ -z "$WALK" ]] || [[ "$models" == *model_id* ]]; }; then
        break
    fi
    sleep 0.2
done
curl -sf "$BASE/v1/models" >/dev/null || { echo "error: the server did not come up" >&2; exit 1; }

# --- the run
# Checks: every answer has a documented status (status_code_conformance), a
# documented content type (content_type_conformance), a body matching its
# schema (response_schema_conformance) and documented headers
# (response_headers_conformance); no 5xx (not_a_server_error); requests that
# break the schema are refused with a 4xx (negative_data_rejection), so the
# document's constraints are the server's; methods a path does not document get
# 405 (unsupported_method); a model answered by analyze or import can be read
# (ensure_resource_availability) and one that was deleted is gone
# (use_after_free).
# Not checked: positive_data_acceptance, because the schema types BVH text as a
# plain string, so most schema-valid requests carry text that is not BVH and
# rightly get 400 (the hooks send real clips in a share of requests to reach
# the success paths); missing_required_header and ignored_auth, because no
# operation documents a header or a security scheme (the token is optional
# and off here).
CHECKS=not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance,response_headers_conformance,negative_data_rejection,unsupported_method,ensure_resource_availability,use_after_free
if [[ "$SEED" == random ]]; then SEED=$RANDOM$RANDOM; fi
echo "--- schemathesis $SCHEMATHESIS_VERSION against $BASE (seed $SEED, $EXAMPLES examples per operation)"
status=0
# One worker: schemathesis 4.32 with several worker threads sometimes dies in
# hypothesis' lambda description (`SystemError: AST constructor recursion
# depth mismatch`, CPython 3.11), an error of the tool, not of the API.
MOTIONSMITH_URL="$BASE" MOTIONSMITH_WALK="$WALK" SCHEMATHESIS_HOOKS=scripts/schemathesis_hooks.py \
    timeout "$TIME_LIMIT" "$VENV/bin/schemathesis" run openapi/openapi.json \
    --url "$BASE" \
    --checks "$CHECKS" \
    --max-examples "$EXAMPLES" \
    --seed "$SEED" \
    --workers 1 \
    --request-timeout 60 \
    --generation-database none \
    --no-color \
    --report ndjson --report-ndjson-path "$WORK/report.ndjson" \
    || status=$?

echo "--- summary"
"$PYTHON" scripts/schemathesis_summary.py "$WORK/report.ndjson" "$MIN_REQUESTS" || status=1
if grep -qiE 'panicked|ERROR' "$WORK/server.log"; then
    echo "error: the server logged errors:" >&2
    grep -iE 'panicked|ERROR' "$WORK/server.log" | head -20 >&2 || true
    status=1
fi
exit "$status"
