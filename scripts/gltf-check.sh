#!/usr/bin/env bash
# The service's glTF, GLB and portable BVH answers checked by clients
# nobody here wrote:
#  1. `cargo test --test gltf` writes every clip endpoint's GLB and glTF
#     answers (synthetic walker on both skeletons, every 25th real clip of
#     each folder when MOTIONSMITH_DATA is set) and the three.js cases into
#     a temporary folder (GLTF_CHECK_DIR);
#  2. the Khronos glTF-Validator (npm gltf-validator) must report 0 errors
#     and 0 warnings on each answer;
#  3. headless Chromium loads each case's GLB with three.js's GLTFLoader and
#     its portable BVH with BVHLoader (npm three, served from 127.0.0.1)
#     and every joint's world position at five frames must be within
#     1e-4 m of the service's forward kinematics.
# npm packages come from scripts/gltf-check/package-lock.json (npm ci);
# Debian's chromium and nodejs/npm are installed when missing (as root).
#
# Env: CHROMIUM (default /usr/bin/chromium), MOTIONSMITH_DATA, CARGO_TARGET_DIR.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -n "${MOTIONSMITH_DATA:-}" ] && [ -d "$MOTIONSMITH_DATA" ]; then
  MOTIONSMITH_DATA="$(cd "$MOTIONSMITH_DATA" && pwd)"
  export MOTIONSMITH_DATA
fi
cd "$root"

log() { echo "gltf-check: $*"; }

apt_install() {
  if [ "$(id -u)" != 0 ]; then
    log "missing $*; install it (apt-get install -y $*) or run as root"
    exit 1
  fi
  DEBIAN_FRONTEND=noninteractive apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q "$@" >/dev/null
}

chromium_bin="${CHROMIUM:-/usr/bin/chromium}"
if [ ! -x "$chromium_bin" ]; then
  log "installing chromium"
  apt_install chromium
fi
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  log "installing nodejs and npm"
  apt_install nodejs npm
fi

log "installing gltf-validator, three and playwright-core (npm ci)"
(cd scripts/gltf-check && npm ci --no-audit --no-fund --loglevel=error)

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

log "writing the answers (cargo test --test gltf)"
GLTF_CHECK_DIR="$work" cargo test --quiet --test gltf writes_the_client_check_fixtures_when_asked \
  -- --exact --nocapture

status=0
(cd scripts/gltf-check && node validate.mjs "$work/validate") || status=1
(cd scripts/gltf-check && CASES_DIR="$work/threejs" CHROMIUM="$chromium_bin" node threejs.test.mjs) || status=1
exit "$status"
