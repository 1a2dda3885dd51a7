# Shared by scripts/run, scripts/test, scripts/cluster, scripts/fuzz,
# scripts/image and docker/check.sh: the Debian packages, installing what is
# missing, building. Sourced, not run.
#
# These arrays are the one list of Debian packages: docker/Dockerfile's build
# stage installs BUILD_PACKAGES less TEST_ONLY_PACKAGES, its runtime stage
# RUNTIME_PACKAGES, and tests/docs/packages_test.cpp (in ctest) and
# docker/check.sh fail when the Dockerfile lacks one or has one more.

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

# Of BUILD_PACKAGES, those only the tests and benchmarks need (the image
# builds neither).
TEST_ONLY_PACKAGES=(libgtest-dev libgmock-dev libbenchmark-dev)

# The server's shared libraries, one package for each library `ldd roomcast`
# lists (docker/check.sh maps them with dpkg -S); libc6 is in every base.
RUNTIME_PACKAGES=(
  libstdc++6 libgcc-s1 zlib1g
  libboost-json1.81.0 libtbb12 libpng16-16 libturbojpeg0 libjpeg62-turbo libtinyobjloader2rc10 libtinygltf2d
  libspdlog1.10 libfmt9 libssl3
  libopenh264-7 libvpx7 libyuv0
  libbullet3.24
  libhiredis0.14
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

# Each line says the minutes and seconds since the first script began
# (scripts/test's stages and the scripts it runs share ROOMCAST_T0), so a long
# run shows what each stage cost.
: "${ROOMCAST_T0:=$(date +%s)}"
export ROOMCAST_T0
log() {
  local t=$(($(date +%s) - ROOMCAST_T0))
  printf '\033[1m==> [%d:%02d] %s\033[0m\n' $((t / 60)) $((t % 60)) "$*" >&2
}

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
