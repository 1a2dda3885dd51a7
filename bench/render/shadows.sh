#!/usr/bin/env bash
# What shadows cost the renderer on the default level (docs/performance.md
# "Shadows"): for each camera of a walk through its rooms, the median frame
# time with shadows and without them, in the same run, one after the other,
# and their ratio; the first frame of the scene, which builds the shadow
# maps, and what building them took; the maps' memory.
#
#   bench/render/shadows.sh [--frames 20] [--size 1280x720] [--threads 2] [--no-build]
#
# Run it on an otherwise idle machine: the two columns of a line come from
# runs seconds apart, so their ratio holds even where the machine is busy,
# but the times themselves do not.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
frames=20
size=1280x720
threads=2
build=1
while (($#)); do
  case $1 in
    --frames) frames=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    *) echo "usage: $0 [--frames N] [--size WxH] [--threads T] [--no-build]" >&2; exit 2 ;;
  esac
done

if ((build)); then cmake --build "$root/build/release" --target roomcast-render >/dev/null; fi
tool=$root/build/release/tools/roomcast-render
level=$root/levels/default.json

# A walk: the spawn, the hall, the store, the gallery, the study, the stairs.
cameras=(
  -4,1.7,7,0,-6
  -6.5,1.7,4,-90,-5
  1,1.7,1.2,-135,-10
  -7.5,1.7,-3.5,-90,-5
  0.8,1.7,-0.8,-42,-10
  4.5,1.7,2.0,142,-15
)

field() { grep -o "\"$1\":[0-9.]*" <<<"$2" | head -1 | cut -d: -f2; }

printf '%-22s %10s %10s %6s %10s %10s %9s\n' camera off_ms on_ms ratio first_ms build_ms maps_MiB
for cam in "${cameras[@]}"; do
  common=("$level" --size "$size" --camera "$cam" --frames "$frames" --threads "$threads" --stages)
  off=$("$tool" "${common[@]}" --no-shadows 2>&1)
  on=$("$tool" "${common[@]}" --shadows 2>&1)
  off_ms=$(field ms_median "$off")
  on_ms=$(field ms_median "$on")
  bytes=$(field shadow_map_bytes "$on")
  printf '%-22s %10s %10s %6.2f %10s %10s %9.1f\n' "$cam" "$off_ms" "$on_ms" \
    "$(awk "BEGIN{print $on_ms / $off_ms}")" "$(field first_frame_ms "$on")" "$(field shadow_build_ms "$on")" \
    "$(awk "BEGIN{print $bytes / 1048576}")"
done
