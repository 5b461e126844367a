#!/usr/bin/env bash
# Shared by tools/race.sh and tools/test.sh: installs the Debian packages
# that are missing (apt-get), configures and builds. Idempotent: a second run
# installs nothing and rebuilds only what changed.
#   BUILD_DIR  build folder (default: build)
#   JOBS       parallel compile jobs (default: nproc)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
JOBS="${JOBS:-$(nproc)}"

PACKAGES=(
  g++ make cmake pkg-config
  libeigen3-dev libbox2d-dev cyclonedds-dev cyclonedds-tools
  libprotobuf-dev protobuf-compiler libspdlog-dev doctest-dev libcli11-dev
  libcpp-httplib-dev  # pitwall-view's HTTP server (tools/view/)
  chromium nodejs     # the browser test of the page (tests/browser/)
  libprotobuf-c-dev protobuf-c-compiler  # the C example agent (examples/c-agent/)
  libssl-dev          # SHA-256 of replays and records (common/integrity.h)
  openssl             # tools/keys/pitwall-keys: DDS Security keystores
  iproute2            # tools/netns.sh: races across network namespaces
  time                # /usr/bin/time: tools/bad-files.sh measures each refusal
  clang libclang-rt-dev  # the libFuzzer targets (tests/fuzz/, tools/fuzz.sh)
  ${EXTRA_PACKAGES:-}
)

install_missing() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  # npm comes with nodejs from some sources; Debian's own nodejs needs the npm package.
  command -v npm > /dev/null || missing+=(npm)
  if [ ${#missing[@]} -gt 0 ]; then
    echo "== installing: ${missing[*]}"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

build() {
  echo "== configuring and building in $BUILD_DIR"
  mkdir -p "$BUILD_DIR"
  cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$BUILD_DIR/configure.log" 2>&1 \
    || { cat "$BUILD_DIR/configure.log"; exit 1; }
  cmake --build "$BUILD_DIR" -j "$JOBS" "$@"
}

# The browser test's npm packages, exactly as pinned by package-lock.json
# (npm ci), again only when the lock file's content changed.
install_npm() {
  local dir="$ROOT/tests/browser" stamp="$ROOT/tests/browser/node_modules/.installed-lock.sha256"
  local want
  want="$(sha256sum < "$dir/package-lock.json")"
  if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "== npm ci in tests/browser"
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
    echo "$want" > "$stamp"
  fi
}

install_missing
install_npm
