#!/usr/bin/env bash
# What a thumbnail costs (docs/http-api.md "GET /api/assets/thumbnail"): for
# each model and image of the levels folder, and a big model of 1M
# triangles written for the run: what making its thumbnail took on the
# server (its Server-Timing: loading, drawing at 128x128, encoding the PNG,
# in ms) and the first and second (kept) request as curl measures them.
#
#   bench/render/thumbnails.sh [--triangles 1000000] [--no-build]
#
# The first request's time includes loading the model when no session had
# it loaded (the default level's models are loaded by its session at start).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
triangles=1000000
build=1
while (($#)); do
  case $1 in
    --triangles) triangles=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    *) echo "usage: $0 [--triangles N] [--no-build]" >&2; exit 2 ;;
  esac
done
if ((build)); then cmake --build "$root/build/release" --target roomcast >/dev/null; fi

work=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
cp -r "$root/levels" "$work/levels"
# A grid of n/2 quads, as two triangles each, in a 10 m square.
python3 - "$work/levels/big.obj" "$triangles" <<'PY'
import math, sys
path, n = sys.argv[1], int(sys.argv[2])
side = max(1, int(math.sqrt(n / 2)))
with open(path, "w") as f:
    for j in range(side + 1):
        for i in range(side + 1):
            x, z = 10 * i / side - 5, 10 * j / side - 5
            f.write(f"v {x:.4f} {0.5 * math.sin(x) * math.cos(z):.4f} {z:.4f}\n")
    for j in range(side):
        for i in range(side):
            a = j * (side + 1) + i + 1
            f.write(f"f {a} {a + 1} {a + side + 2}\nf {a} {a + side + 2} {a + side + 1}\n")
PY
token=bench-thumbnails-token
"$root/build/release/server/roomcast" --port 0 --levels "$work/levels" --level default --token "$token" \
  --max-asset-triangles 20000000 --web "$root/web" >"$work/log" 2>&1 &
pid=$!
port=
for _ in $(seq 300); do
  port=$(grep -o 'http://127.0.0.1:[0-9]*' "$work/log" | head -1 | sed 's/.*://') || true
  [[ -n $port ]] && break
  sleep 0.1
done
[[ -n $port ]] || { cat "$work/log" >&2; exit 1; }
assets=$(curl -sf -H "Authorization: Bearer $token" "http://127.0.0.1:$port/api/assets" |
  python3 -c 'import json,sys; d=json.load(sys.stdin); print("\n".join(d["models"]+d["textures"]))')
printf '%-28s %8s %8s %8s %8s %8s %6s\n' asset load draw png first kept status
for a in $assets; do
  url="http://127.0.0.1:$port/api/assets/thumbnail?path=$a"
  first=$(curl -s -o /dev/null -D "$work/headers" -w '%{http_code} %{time_total}' -H "Authorization: Bearer $token" "$url")
  kept=$(curl -s -o /dev/null -w '%{time_total}' -H "Authorization: Bearer $token" "$url")
  read -r code t1 <<<"$first"
  # Server-Timing: load;dur=A, draw;dur=B, png;dur=C
  read -r load draw png < <(grep -i '^server-timing:' "$work/headers" | grep -o 'dur=[0-9.]*' | cut -d= -f2 | tr '\n' ' '; echo)
  printf '%-28s %8s %8s %8s %8.1f %8.1f %6s\n' "$a" "${load:--}" "${draw:--}" "${png:--}" \
    "$(awk "BEGIN{print $t1*1000}")" "$(awk "BEGIN{print $kept*1000}")" "$code"
done
