#!/bin/sh
# The stream as a remote client sees it: one walker at 1280x720 through
# roomcast-link's profiles (one-way delay in ms, Mbit/s each way), JPEG and
# H.264, measured by roomcast-latency (fps, key-to-frame p50/p99).
#
#   bench/remote.sh [BUILD_DIR] [SECONDS]
set -eu
build=${1:-build/release}
seconds=${2:-10}
here=$(cd "$(dirname "$0")/.." && pwd)
port=18931
proxy=18932
token=remote-bench-token
log=$(mktemp)
"$build/server/roomcast" --port $port --levels "$here/levels" --level default --web "$here/web" \
  --no-state --token $token >"$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; rm -f "$log"' EXIT
sleep 2
for profile in "0 0" "25 50" "50 10" "75 5"; do
  set -- $profile
  "$build/bench/roomcast-link" --listen $proxy --target 127.0.0.1:$port --delay "$1" --rate "$2" >/dev/null &
  link=$!
  sleep 0.5
  for format in jpeg h264; do
    echo "== $1 ms one way, ${2} Mbit/s (0: no limit), $format"
    "$build/bench/roomcast-latency" --url ws://127.0.0.1:$proxy/ws --token $token --clients 1 \
      --size 1280x720 --seconds "$seconds" --format $format
  done
  kill $link
  wait $link 2>/dev/null || true
done
