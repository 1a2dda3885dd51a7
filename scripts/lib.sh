# Shared by scripts/run and scripts/test: installing what is missing, building.
# Sourced, not run.

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# Debian 12 packages the build and the tests need.
BUILD_PACKAGES=(
  g++ cmake make pkg-config
  libboost1.81-dev libboost-json1.81-dev
  libtinyobjloader-dev libtinygltf-dev libpng-dev libturbojpeg0-dev
  libglm-dev libtbb-dev libcli11-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libssl-dev
  libopenh264-dev libvpx-dev libyuv-dev
  # collision/: walking's collision world
  libbullet-dev
  # server/fleet/: fleet mode's Redis client
  libhiredis-dev
)

# Programs the tests run: openssl makes the TLS tests' certificates, nginx
# stands in front of the server (terminating TLS, and routing a fleet),
# redis-server holds a fleet's shared state.
TEST_TOOL_PACKAGES=(openssl nginx redis-server)

# What scripts/fuzz needs besides: clang and its libFuzzer and sanitizer
# runtimes, and the JSON header tinygltf's implementation is compiled with.
FUZZ_PACKAGES=(clang libclang-rt-14-dev nlohmann-json3-dev)

# The browser tests: Debian's chromium (never a downloaded browser); Node and
# npm for playwright-core, from Debian where the machine has none of its own.
install_browser_test_tools() {
  install_missing chromium
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    install_missing nodejs npm
  fi
}

log() { printf '\033[1m==> %s\033[0m\n' "$*" >&2; }

# Installs the packages that `dpkg -s` says are missing, and nothing else.
install_missing() {
  local missing=() p
  for p in "$@"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  log "installing missing packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  if ! $sudo apt-get install -y --no-install-recommends "${missing[@]}" </dev/null; then
    $sudo apt-get update </dev/null
    $sudo apt-get install -y --no-install-recommends "${missing[@]}" </dev/null
  fi
}

jobs() { nproc 2>/dev/null || echo 2; }

# build DIR [cmake options...]: configure and build everything.
build() {
  local dir="$1"
  shift
  cmake -S "$ROOT" -B "$dir" "$@" >/dev/null
  cmake --build "$dir" --parallel "$(jobs)"
}

# build_target DIR TARGET [cmake options...]: configure and build one target
# and what it links, nothing else (no tests, no benchmarks).
build_target() {
  local dir="$1" target="$2"
  shift 2
  cmake -S "$ROOT" -B "$dir" "$@" >/dev/null
  cmake --build "$dir" --parallel "$(jobs)" --target "$target"
}
