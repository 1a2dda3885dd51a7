#!/usr/bin/env bash
# Soak: 16 walkers and 4 editors in one session for 60 s against a server it
# starts on loopback; prints the server's peak memory, the errors seen, the ops
# every client saw applied and confirmed, frames per second, and a JSON line.
# See bench/soak/soak.md. Exits as roomcast-soak does: 0 when every invariant holds,
# 1 when one fails, 2 when it could not run.
#
#   bench/soak/soak.sh                               # build what is missing, 60 s
#   bench/soak/soak.sh --seconds 300 --walkers 8 --editors 2
#   bench/soak/soak.sh --no-build --json soak.jsonl  # with the build as it is
#
# Every other option goes to roomcast-soak (bench/soak/soak.sh --help lists them).
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
BUILD_DIR="$REPO/build/release"
BUILD=1
ARGS=()
SERVER_GIVEN=0

while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) BUILD=0; shift ;;
    --build-dir) BUILD_DIR=$(realpath -m "${2:?--build-dir needs a value}"); shift 2 ;;
    --build-dir=*) BUILD_DIR=$(realpath -m "${1#*=}"); shift ;;
    --server|--server=*) SERVER_GIVEN=1; ARGS+=("$1"); shift ;;
    *) ARGS+=("$1"); shift ;;
  esac
done

if [ "$BUILD" = 1 ]; then
  # Only the two targets the soak runs; a configured tree is left as it is.
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    echo "soak.sh: configuring $BUILD_DIR (Release)" >&2
    cmake -S "$REPO" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  echo "soak.sh: building roomcast and roomcast-soak in $BUILD_DIR" >&2
  cmake --build "$BUILD_DIR" --target roomcast roomcast-soak --parallel "$(nproc 2>/dev/null || echo 2)" >/dev/null
fi

SOAK="$BUILD_DIR/bench/roomcast-soak"
[ -x "$SOAK" ] || { echo "soak.sh: $SOAK is missing (run without --no-build)" >&2; exit 2; }
# The server of the same build, unless --server names another.
if [ "$SERVER_GIVEN" = 0 ]; then
  SERVER="$BUILD_DIR/server/roomcast"
  [ -x "$SERVER" ] || { echo "soak.sh: $SERVER is missing (run without --no-build)" >&2; exit 2; }
  ARGS=(--server "$SERVER" ${ARGS[@]+"${ARGS[@]}"})
fi
exec "$SOAK" "${ARGS[@]}"
