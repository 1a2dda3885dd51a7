#!/bin/sh
# The first input after a still view against one during motion (docs/performance.md
# "The first input after a still view"): one client at 1280x720 on H.264
# through roomcast-link (50 ms each way, 10 Mbit/s), turning by `look`, with
# the next turn 0..50 ms after the frame that answered the last (the view
# keeps moving) and then 600..800 ms after it (still first, long enough for
# the sharper still frame to go out); the same with a step (KeyW, then KeyS,
# held until the frame that answers it); key-to-frame p50/p99 (the table's
# columns as roomcast-latency prints them) and the size of the frames that
# answered, in one run against one server.
#
#   bench/latency/still_key.sh [BUILD_DIR] [SECONDS]
set -eu
build=${1:-build/release}
seconds=${2:-20}
here=$(cd "$(dirname "$0")/../.." && pwd)
port=18941
proxy=18942
token=still-key-bench-token
. "$here/bench/latency/standing_level.sh"
serve_standing_level $port $token
"$build/bench/roomcast-link" --listen $proxy --target 127.0.0.1:$port --delay 50 --rate 10 >/dev/null &
link=$!
trap 'kill $server $link 2>/dev/null; rm -rf "$log" "$site"' EXIT
sleep 2
for input in look press; do
  for gaps in "0 50" "600 800"; do
    set -- $gaps
    echo "== $input: the next one $1..$2 ms after the frame that answered the last"
    "$build/bench/roomcast-latency" --url ws://127.0.0.1:$proxy/ws --token $token --clients 1 \
      --size 1280x720 --format h264 --input "$input" --min-gap "$1" --gap "$2" --seconds "$seconds" |
      grep -E '^ +1 |answered'
  done
done
