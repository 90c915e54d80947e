#!/usr/bin/env bash
# Bounded load test (a benchmark, not part of CI): the release server with the
# Bandai Namco walks preloaded, then wrk on loopback for $LOAD_SECONDS with
# $LOAD_CONNECTIONS connections on each of inspect, extract-cycle, emphasize
# and score (64 clients in all by default), every request carrying one of
# $LOAD_WALKS real walks. Prints per endpoint the requests, statuses and
# p50/p90/p99 latency, and the server's peak RSS (VmHWM). Fails on any status
# other than 200 and 503, on more than 1% 503, on socket errors, or on a peak
# RSS of 1 GiB or more.
#
# Then the heavy case: $LOAD_HEAVY_CLIENTS (32) clients at once each send a
# 30 MB clip (the 20,000-frame synthetic walk) to `POST /v1/loop?cycles=2`.
# Prints the 200s, 503s (each must carry Retry-After), wall time and the
# server's peak RSS against its memory budget (from /metrics). Fails on any
# other status, on a connection error, on a 503 without Retry-After, or on a
# peak RSS of 1.5 times the budget or more.
#
#   LOAD_CASES=heavy scripts/load.sh                       # only the heavy case
#
#   MOTIONSMITH_DATA=../shared/data scripts/load.sh
#   LOAD_SECONDS=10 LOAD_CONNECTIONS=4 scripts/load.sh     # a quick look
#   scripts/load.sh --concurrency-limit 32                 # extra server flags
#   MOTIONSMITH_BIN=/path/to/motionsmith scripts/load.sh   # no build
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_RUN="${LOAD_SECONDS:-30}"
CONNECTIONS="${LOAD_CONNECTIONS:-16}"   # per endpoint
WALK_COUNT="${LOAD_WALKS:-8}"
CASES="${LOAD_CASES:-light heavy}"
HEAVY_CLIENTS="${LOAD_HEAVY_CLIENTS:-32}"
TARGET="${CARGO_TARGET_DIR:-target}"
WORK="$TARGET/load"
DATA="${MOTIONSMITH_DATA:-../shared/data}/bandai-namco-2"
PYTHON="$(command -v python3)"

if [[ ! -d "$DATA/walk" ]]; then
    echo "error: $DATA/walk not found; set MOTIONSMITH_DATA to the folder holding bandai-namco-2/" >&2
    exit 1
fi

# --- wrk from Debian
if ! command -v wrk >/dev/null; then
    echo "installing wrk"
    SUDO=""
    if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; fi
    $SUDO apt-get install -y wrk >/dev/null 2>&1 || { $SUDO apt-get update -qq && $SUDO apt-get install -y wrk; }
fi

# --- the release server on a free loopback port
# MOTIONSMITH_BIN runs an already built binary instead (e.g. another checkout's).
BIN="${MOTIONSMITH_BIN:-}"
if [[ -z "$BIN" ]]; then
    cargo build --release --bin motionsmith
    BIN="$TARGET/release/motionsmith"
fi
PORT="${LOAD_PORT:-$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}"
BASE="http://127.0.0.1:$PORT"
rm -rf "$WORK" && mkdir -p "$WORK"
RUST_LOG="${RUST_LOG:-warn}" "$BIN" --addr "127.0.0.1:$PORT" --preload "$DATA" "$@" \
    >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
WRK_PIDS=()
cleanup() {
    for pid in "${WRK_PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
    kill "$SERVER_PID" 2>/dev/null || true
    wait "$SERVER_PID" 2>/dev/null || true
}
trap cleanup EXIT

MODEL_ID=""
for _ in $(seq 1 600); do
    if ! kill -0 "$SERVER_PID" 2>/dev/null; then
        echo "error: the server exited; its log:" >&2
        cat "$WORK/server.log" >&2
        exit 1
    fi
    MODEL_ID=$(curl -sf "$BASE/v1/models" | "$PYTHON" -c 'import json, sys; m = json.load(sys.stdin)["models"]; print(m[0]["model_id"] if m else "")' 2>/dev/null || true)
    [[ -n "$MODEL_ID" ]] && break
    sleep 0.5
done
if [[ -z "$MODEL_ID" ]]; then echo "error: no preloaded model" >&2; exit 1; fi
RSS_BEFORE=$(awk '/VmHWM/ {print $2}' "/proc/$SERVER_PID/status")

status=0
if [[ " $CASES " == *" light "* ]]; then
# --- request bodies from real walks (spread over the sorted folder)
curl -sf "$BASE/v1/models/$MODEL_ID" >"$WORK/model.json"
"$PYTHON" - "$DATA/walk" "$WALK_COUNT" "$MODEL_ID" "$WORK" <<'EOF'
import json, os, sys
folder, count, model_id, work = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
files = sorted(f for f in os.listdir(folder) if f.endswith(".bvh"))
step = max(1, len(files) // count)
walks = [open(os.path.join(folder, f), encoding="utf-8").read() for f in files[::step][:count]]
# A feature the model names, moved one standard deviation toward its group.
features = json.load(open(os.path.join(work, "model.json")))["features"]
attribute = sorted(features)[0]
shift = [{"attribute": attribute, "toward": features[attribute]["toward"], "amount": 1}]
bodies = {
    "inspect": lambda w: w,
    "extract-cycle": lambda w: w,
    "emphasize": lambda w: json.dumps({"model_id": model_id, "bvh": w, "features": shift}),
    "score": lambda w: json.dumps({"model_id": model_id, "bvh": w}),
}
for name, make in bodies.items():
    os.makedirs(os.path.join(work, name), exist_ok=True)
    for i, walk in enumerate(walks, 1):
        with open(os.path.join(work, name, f"{i}.body"), "w", encoding="utf-8") as f:
            f.write(make(walk))
print(f"{len(walks)} walks of {folder}; emphasize moves `{attribute}` toward `{shift[0]['toward']}`")
EOF

# One request of each first: a failure here is a setup problem, not load.
for spec in "inspect /v1/inspect text/plain" "extract-cycle /v1/extract-cycle text/plain" \
    "emphasize /v1/emphasize application/json" "score /v1/score application/json"; do
    read -r name path type <<<"$spec"
    code=$(curl -s -o "$WORK/$name.first" -w '%{http_code}' -H "Content-Type: $type" --data-binary "@$WORK/$name/1.body" "$BASE$path")
    if [[ "$code" != 200 ]]; then
        echo "error: $path answered $code: $(head -c 300 "$WORK/$name.first")" >&2
        exit 1
    fi
done

# --- the load: one wrk per endpoint, all at once
echo "--- wrk: $CONNECTIONS connections x 4 endpoints for ${SECONDS_PER_RUN}s against $BASE"
for spec in "inspect /v1/inspect text/plain" "extract-cycle /v1/extract-cycle text/plain" \
    "emphasize /v1/emphasize application/json" "score /v1/score application/json"; do
    read -r name path type <<<"$spec"
    wrk --threads 1 --connections "$CONNECTIONS" --duration "${SECONDS_PER_RUN}s" --timeout 60s \
        --script scripts/load.lua "$BASE" -- "$name" "$path" "$type" "$WORK/$name" \
        >"$WORK/$name.wrk" 2>&1 &
    WRK_PIDS+=($!)
done
for pid in "${WRK_PIDS[@]}"; do wait "$pid" || status=1; done
WRK_PIDS=()
RSS_PEAK=$(awk '/VmHWM/ {print $2}' "/proc/$SERVER_PID/status")
RSS_NOW=$(awk '/VmRSS/ {print $2}' "/proc/$SERVER_PID/status")

# --- report and verdict
"$PYTHON" - "$WORK" "$RSS_BEFORE" "$RSS_PEAK" "$RSS_NOW" "$CONNECTIONS" "$SECONDS_PER_RUN" <<'EOF' || status=1
import re, sys
work, rss_before, rss_peak, rss_now = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
connections, seconds = sys.argv[5], sys.argv[6]
ok = True
print(f"| endpoint | requests | req/s | 200 | 503 | other | p50 ms | p90 ms | p99 ms | max ms |")
print(f"| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
total = total_503 = 0
for name in ["inspect", "extract-cycle", "emphasize", "score"]:
    text = open(f"{work}/{name}.wrk").read()
    m = re.search(r"^RESULT (\S+) (.*)$", text, re.M)
    if not m:
        print(f"error: no result from wrk for {name}:\n{text}", file=sys.stderr)
        ok = False
        continue
    fields = dict(kv.split("=", 1) for kv in m.group(2).split())
    statuses = {int(s): int(n) for s, n in (p.split(":") for p in fields["statuses"].split(",") if p)}
    errors = {k: int(v) for k, v in (p.split(":") for p in fields["errors"].split(","))}
    requests = int(fields["requests"])
    n200, n503 = statuses.get(200, 0), statuses.get(503, 0)
    other = {s: n for s, n in statuses.items() if s not in (200, 503)}
    total += requests
    total_503 += n503
    rate = requests / float(fields["duration_s"])
    print(f"| {name} | {requests} | {rate:.1f} | {n200} | {n503} | {sum(other.values())} | "
          f"{float(fields['p50_ms']):.0f} | {float(fields['p90_ms']):.0f} | {float(fields['p99_ms']):.0f} | {float(fields['max_ms']):.0f} |")
    if other:
        print(f"error: {name}: statuses other than 200 and 503: {other}", file=sys.stderr)
        ok = False
    if any(errors.values()):
        print(f"error: {name}: socket errors {errors}", file=sys.stderr)
        ok = False
share = 100.0 * total_503 / total if total else 100.0
print(f"\n{total} requests in {seconds} s from {4 * int(connections)} clients; 503: {total_503} ({share:.2f}%)")
print(f"server RSS: {rss_before / 1024:.0f} MiB after the preload, peak (VmHWM) {rss_peak / 1024:.0f} MiB, "
      f"{rss_now / 1024:.0f} MiB at the end")
if share > 1.0:
    print("error: more than 1% 503", file=sys.stderr)
    ok = False
if rss_peak >= 1024 * 1024:
    print("error: peak RSS is 1 GiB or more", file=sys.stderr)
    ok = False
sys.exit(0 if ok else 1)
EOF
fi

# --- the heavy case: big bodies against the memory budget
if [[ " $CASES " == *" heavy "* ]]; then
echo "--- heavy: $HEAVY_CLIENTS clients at once, each a 30 MB clip to /v1/loop?cycles=2"
"$PYTHON" - "$BASE" "$SERVER_PID" "$HEAVY_CLIENTS" <<'EOF' || status=1
import http.client, sys, threading, time, urllib.parse
base, pid, clients = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
host = urllib.parse.urlsplit(base)
def proc(field):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith(field):
            return int(line.split()[1]) * 1024
def call(method, path, body=None):
    conn = http.client.HTTPConnection(host.hostname, host.port, timeout=300)
    conn.request(method, path, body=body, headers={"Content-Type": "text/plain"})
    answer = conn.getresponse()
    data = answer.read()
    conn.close()
    return answer, data
_, clip = call("GET", "/v1/synth?frames=20000")
results = []
def client():
    try:
        answer, _ = call("POST", "/v1/loop?cycles=2", clip)
        results.append((answer.status, answer.getheader("Retry-After")))
    except OSError as e:
        results.append(("error", repr(e)))
before = proc("VmHWM:")
started = time.time()
threads = [threading.Thread(target=client) for _ in range(clients)]
for t in threads: t.start()
for t in threads: t.join()
seconds = time.time() - started
peak, now = proc("VmHWM:"), proc("VmRSS:")
_, metrics = call("GET", "/metrics")
budget = None
for line in metrics.decode().splitlines():
    if line.startswith("motionsmith_memory_budget_bytes "):
        budget = float(line.split()[1])
served = sum(1 for s, _ in results if s == 200)
shed = [r for s, r in results if s == 503]
other = [(s, r) for s, r in results if s not in (200, 503)]
mib = lambda b: f"{b / 2**20:.0f} MiB"
print(f"{len(clip) / 1e6:.1f} MB clip: {served} x 200, {len(shed)} x 503, {len(other)} other in {seconds:.1f} s")
against = f"{peak / budget:.2f} x the budget of {mib(budget)}" if budget else "no memory budget reported"
print(f"server RSS: peak (VmHWM) {mib(peak)} (before the case {mib(before)}), {mib(now)} at the end; {against}")
ok = True
if other:
    print(f"error: statuses other than 200 and 503, or connection errors: {other[:5]}", file=sys.stderr)
    ok = False
if any(r is None for r in shed):
    print("error: a 503 without Retry-After", file=sys.stderr)
    ok = False
if budget and peak >= 1.5 * budget:
    print("error: peak RSS is 1.5 times the memory budget or more", file=sys.stderr)
    ok = False
sys.exit(0 if ok else 1)
EOF
fi
if grep -q panicked "$WORK/server.log"; then
    echo "error: the server panicked" >&2
    status=1
fi
exit "$status"
