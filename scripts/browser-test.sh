#!/usr/bin/env bash
# End-to-end test of the preview page in headless Chromium.
#
# Installs what it needs (Debian's chromium and nodejs/npm when missing, as
# root; playwright-core from web/e2e/package-lock.json), builds the debug
# binary, starts it on 127.0.0.1 with a free port, runs the page's unit tests
# and the browser test, and stops the server.
#
#   scripts/browser-test.sh                   # screenshot to a temp file
#   UPDATE_SCREENSHOT=1 scripts/browser-test.sh   # rewrite docs/preview.png and docs/preview-scene.png
#
# Env: MOTIONSMITH_BIN (a built binary; default: cargo build, target/debug),
# CHROMIUM (default /usr/bin/chromium), MOTIONSMITH_DATA (real-data unit test).
set -euo pipefail

log() { echo "browser-test: $*"; }
# shellcheck source=scripts/chromium-node.sh
source "$(dirname "${BASH_SOURCE[0]}")/chromium-node.sh"

log "installing playwright-core (npm ci)"
(cd web/e2e && npm ci --no-audit --no-fund --loglevel=error)

bin="${MOTIONSMITH_BIN:-}"
if [ -z "$bin" ]; then
  cargo build --quiet --bin motionsmith
  bin="${CARGO_TARGET_DIR:-$root/target}/debug/motionsmith"
fi

work="$(mktemp -d)"
server_pid=""
cleanup() {
  if [ -n "$server_pid" ] && kill -0 "$server_pid" 2>/dev/null; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

# A free port: bind port 0 and read what the kernel gave.
port="$(node -e 'const s=require("net").createServer();s.listen(0,"127.0.0.1",()=>{console.log(s.address().port);s.close();});')"
base="http://127.0.0.1:$port"
log "starting $bin on $base"
"$bin" --addr "127.0.0.1:$port" >"$work/server.log" 2>&1 &
server_pid=$!

up=""
for _ in $(seq 1 100); do
  if ! kill -0 "$server_pid" 2>/dev/null; then break; fi
  if node -e 'fetch(process.argv[1]).then(r=>process.exit(r.ok?0:1),()=>process.exit(1))' "$base/healthz"; then
    up=1
    break
  fi
  sleep 0.1
done
if [ -z "$up" ]; then
  log "the server did not come up; its log:"
  cat "$work/server.log"
  exit 1
fi

if [ -n "${UPDATE_SCREENSHOT:-}" ]; then
  shot="$root/docs/preview.png"
  mkdir -p "$root/docs"
else
  shot="$work/preview.png"
fi

status=0
(cd web/e2e && node --test bvh.test.mjs scene.test.mjs) || status=1
(cd web/e2e && BASE_URL="$base" SCREENSHOT="$shot" CHROMIUM="$chromium_bin" node preview.test.mjs) || status=1
if [ "$status" != 0 ]; then
  log "failed; server log:"
  tail -n 50 "$work/server.log"
fi
exit "$status"
