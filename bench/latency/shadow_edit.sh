#!/bin/sh
# How soon an edit's new shadows show (docs/performance.md "Shadows"): the
# default level with shadows on, four walkers at 1280x720 on H.264 walking
# through it while an editor moves the hall's column m2 beside its lamp (an
# edit every 33 ms, a 0.25 m circle, so the column crosses the lamp's light
# and its shadow moves) and one viewer looks at it, all against one server;
# then the server's roomcast_shadow_lag_seconds: from each edit's snapshot to
# the first frame drawn with its own shadows. Prints the walkers' and the
# viewer's lines as roomcast-latency prints them, and the lag's share under
# each bound, its mean and its median (by linear interpolation in the bucket
# that holds it).
#
#   bench/latency/shadow_edit.sh [BUILD_DIR] [SECONDS] [WALKERS]
set -eu
build=${1:-build/release}
seconds=${2:-10}
walkers=${3:-4}
here=$(cd "$(dirname "$0")/../.." && pwd)
port=18951
token=shadow-edit-bench-token
log=$(mktemp)
site=$(mktemp -d)
walk_out=$(mktemp)
cp -r "$here/levels/assets" "$site/assets"
python3 - "$here/levels/default.json" "$site/default.json" <<'PY'
import json, sys
level = json.load(open(sys.argv[1]))
level["shadows"] = True
json.dump(level, open(sys.argv[2], "w"))
PY
"$build/server/roomcast" --port $port --levels "$site" --level default --web "$here/web" \
  --no-state --token $token >"$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; rm -rf "$log" "$site" "$walk_out"' EXIT
for _ in $(seq 50); do
  grep -q "viewer link" "$log" && break
  sleep 0.2
done
viewer=$(sed -n 's/.*viewer link: .*#token=\(.*\)$/\1/p' "$log")
[ -n "$viewer" ] || { echo "the server printed no viewer link" >&2; cat "$log" >&2; exit 1; }
# The walkers first, so that they walk for all of the editor's seconds.
"$build/bench/roomcast-latency" --url ws://127.0.0.1:$port/ws --token $token --clients "$walkers" \
  --size 1280x720 --format h264 --seconds $((seconds + 4)) >"$walk_out" 2>&1 &
walking=$!
sleep 2
"$build/bench/roomcast-latency" --url ws://127.0.0.1:$port/ws --token $token --viewer-token "$viewer" \
  --scenario edit --viewers 1 --model m2 --size 1280x720 --format h264 --seconds "$seconds"
wait $walking || true
echo "== the walkers"
cat "$walk_out"
echo "== roomcast_shadow_lag_seconds"
python3 - "$port" <<'PY'
import re, sys, urllib.request
text = urllib.request.urlopen(f"http://127.0.0.1:{sys.argv[1]}/metrics").read().decode()
buckets = [(float("inf") if m.group(1) == "+Inf" else float(m.group(1)), int(m.group(2)))
           for m in re.finditer(r'roomcast_shadow_lag_seconds_bucket\{le="([^"]+)"\} (\d+)', text)]
total = sum_s = 0
for line in text.splitlines():
    if line.startswith("roomcast_shadow_lag_seconds_count"): total = int(line.split()[1])
    if line.startswith("roomcast_shadow_lag_seconds_sum"): sum_s = float(line.split()[1])
if not total:
    print("no edit's shadows were shown"); sys.exit(1)
for bound, count in buckets:
    if bound != float("inf"):
        print(f"  under {bound * 1000:6.1f} ms: {100.0 * count / total:5.1f}%")
print(f"  samples {total}, mean {1000 * sum_s / total:.1f} ms", end="")
lower, below = 0.0, 0
for bound, count in buckets:
    if count >= total / 2:
        if bound == float("inf"):
            print(", median above the last bound")
        else:
            share = (total / 2 - below) / max(count - below, 1)
            print(f", median about {1000 * (lower + share * (bound - lower)):.1f} ms")
        break
    lower, below = bound, count
PY
