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

log() { echo "gltf-check: $*"; }
# shellcheck source=scripts/chromium-node.sh
source "$(dirname "${BASH_SOURCE[0]}")/chromium-node.sh"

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
