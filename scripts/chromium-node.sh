# Sourced by the scripts that drive headless Chromium from node
# (browser-test.sh, gltf-check.sh) after they define `log`: makes a
# relative MOTIONSMITH_DATA absolute (it is relative to where the script
# was called from; the tests run in subfolders), moves to the repository
# root, installs Debian's chromium and nodejs/npm when missing (as root)
# and sets `chromium_bin` (CHROMIUM, default /usr/bin/chromium).

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -n "${MOTIONSMITH_DATA:-}" ] && [ -d "$MOTIONSMITH_DATA" ]; then
  MOTIONSMITH_DATA="$(cd "$MOTIONSMITH_DATA" && pwd)"
  export MOTIONSMITH_DATA
fi
cd "$root"

apt_install() {
  if [ "$(id -u)" != 0 ]; then
    log "missing $*; install it (apt-get install -y $*) or run as root"
    exit 1
  fi
  if [ -z "${apt_updated:-}" ]; then
    DEBIAN_FRONTEND=noninteractive apt-get update -q >/dev/null
    apt_updated=1
  fi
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
