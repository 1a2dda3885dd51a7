#!/bin/sh
# The stream as a remote client sees it: one walker at 1280x720 through
# roomcast-link's profiles (one-way delay in ms, Mbit/s each way), JPEG and
# H.264, measured by roomcast-latency (fps, key-to-frame p50/p99, Mbit/s, and
# the SSIM of every 4th received frame against a lossless render of its
# camera); then a link that changes mid-run (75 ms, 5 Mbit/s, lowered to LOW
# Mbit/s after 5 s and lifted again after 12 s), with how long the H.264
# bitrate took to follow each change (bench/latency/link_change.py); then a still
# camera on loopback (no input: what it costs after the join, and with it).
#
# The level is the default one with its sprites standing where they start
# (standing_level.sh says why).
#
#   bench/latency/remote.sh [BUILD_DIR] [SECONDS] [all|profiles|change|still] [LOW]
set -eu
build=${1:-build/release}
seconds=${2:-10}
what=${3:-all}
low=${4:-1.5}
here=$(cd "$(dirname "$0")/../.." && pwd)
port=18931
proxy=18932
token=remote-bench-token
streams=$(mktemp)
. "$here/bench/latency/standing_level.sh"
serve_standing_level $port $token
trap 'kill $server 2>/dev/null; rm -rf "$log" "$streams" "$site"' EXIT
sleep 2
latency() {
  "$build/bench/roomcast-latency" --url ws://127.0.0.1:$proxy/ws --token $token --clients 1 \
    --size 1280x720 "$@"
}
if [ "$what" = all ] || [ "$what" = profiles ]; then
  for profile in "0 0" "25 50" "50 10" "75 5"; do
    set -- $profile
    "$build/bench/roomcast-link" --listen $proxy --target 127.0.0.1:$port --delay "$1" --rate "$2" >/dev/null &
    link=$!
    sleep 0.5
    for format in jpeg h264; do
      echo "== $1 ms one way, ${2} Mbit/s (0: no limit), $format"
      latency --seconds "$seconds" --format $format --ssim 4 --ssim-level "$site/default.json"
    done
    kill $link
    wait $link 2>/dev/null || true
  done
fi
if [ "$what" = all ] || [ "$what" = change ]; then
  echo "== 75 ms one way, 5 Mbit/s, $low Mbit/s from 5 s to 12 s, h264"
  "$build/bench/roomcast-link" --listen $proxy --target 127.0.0.1:$port --delay 75 --rate 5 \
    --low-rate "$low" >/dev/null &
  link=$!
  sleep 0.5
  latency --seconds 24 --warmup 0 --format h264 --stream-log "$streams" >/dev/null &
  bench=$!
  sleep 6
  lowered=$(date +%s%3N)
  kill -USR1 $link
  sleep 7
  lifted=$(date +%s%3N)
  kill -USR2 $link
  wait $bench || true
  kill $link
  wait $link 2>/dev/null || true
  python3 "$here/bench/latency/link_change.py" "$streams" "$lowered" "$lifted" "$low"
fi
if [ "$what" = all ] || [ "$what" = still ]; then
  "$build/bench/roomcast-link" --listen $proxy --target 127.0.0.1:$port --delay 0 --rate 0 >/dev/null &
  link=$!
  sleep 0.5
  echo "== still camera, loopback, h264: after the join (1 s of warm-up), then from the join on"
  latency --seconds 10 --format h264 --input none
  latency --seconds 10 --warmup 0 --format h264 --input none
  kill $link
  wait $link 2>/dev/null || true
fi
