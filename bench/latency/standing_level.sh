# Sourced by bench/latency/remote.sh and still_key.sh (which set $here and
# $build): serve_standing_level PORT TOKEN starts the server of $build on
# PORT with TOKEN, on the default level with its sprites standing where they
# start (no target), in a folder of its own ($site), its output in $log, its
# pid in $server. A frame header carries the camera but not where a walking
# sprite was, so only such a level has a lossless render to compare with,
# and only there does a still camera send nothing.
serve_standing_level() {
  log=$(mktemp)
  site=$(mktemp -d)
  cp -r "$here/levels/assets" "$site/assets"
  python3 - "$here/levels/default.json" "$site/default.json" <<'PY'
import json, sys
level = json.load(open(sys.argv[1]))
for sprite in level["sprites"]:
    sprite["target"] = None
json.dump(level, open(sys.argv[2], "w"))
PY
  "$build/server/roomcast" --port "$1" --levels "$site" --level default --web "$here/web" \
    --no-state --token "$2" >"$log" 2>&1 &
  server=$!
}
