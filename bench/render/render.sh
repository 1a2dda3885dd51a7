#!/usr/bin/env bash
# Renderer benchmark: roomcast-render against glref (OpenGL on Mesa llvmpipe)
# on the same scenes, size, camera and thread counts.  See bench/README.md.
#
#   bench/render/render.sh              # everything, 200 timed frames a run
#   bench/render/render.sh --frames 50  # quicker
#   bench/render/render.sh --scenes bunny,default --threads 1
#   bench/render/render.sh --scenes textured,spot  # the textured scenes
#
# Prints a table and writes build/bench/render.csv (logs in build/bench/logs/).
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
MODELS="$REPO/tests/models"
OUT="$REPO/build/bench"
BUILD_DIR="$REPO/build/release"
SIZE=1280x720

FRAMES=200
SCENES=bunny,gallery,default,textured,spot
THREADS=1,2
BUILD=1

usage() {
  cat <<EOF
Usage: bench/render/render.sh [--frames N] [--scenes a,b] [--threads t1,t2] [--no-build]
                              [--build-dir DIR] [--out DIR]

  --frames N       timed frames per run (default 200; each tool adds 3 warm-up frames)
  --scenes a,b     scenes to run, from: bunny, gallery, default, textured, spot
                   (default: all five; textured: the checker floor at eye height,
                   spot: Spot with its texture, both bare-OBJ views)
  --threads t1,t2  thread counts (default 1,2)
  --no-build       use the existing roomcast build and glref binaries as they are
                   (glref: \$GLREF_BUILD/glref, default /tmp/glref-build/glref)
  --build-dir DIR  roomcast's CMake build folder (default build/release)
  --out DIR        where the CSV, logs, binaries and the gallery go (default build/bench)

Writes OUT/render.csv; logs in OUT/logs/.
EOF
}

while [ $# -gt 0 ]; do
  case "$1" in
    --frames) FRAMES=${2:?--frames needs a value}; shift 2 ;;
    --frames=*) FRAMES=${1#*=}; shift ;;
    --scenes) SCENES=${2:?--scenes needs a value}; shift 2 ;;
    --scenes=*) SCENES=${1#*=}; shift ;;
    --threads) THREADS=${2:?--threads needs a value}; shift 2 ;;
    --threads=*) THREADS=${1#*=}; shift ;;
    --no-build) BUILD=0; shift ;;
    --build-dir) BUILD_DIR=$(realpath -m "${2:?--build-dir needs a value}"); shift 2 ;;
    --build-dir=*) BUILD_DIR=$(realpath -m "${1#*=}"); shift ;;
    --out) OUT=$(realpath -m "${2:?--out needs a value}"); shift 2 ;;
    --out=*) OUT=$(realpath -m "${1#*=}"); shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "render.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
  esac
done

case "$FRAMES" in ''|*[!0-9]*|0) echo "render.sh: --frames wants a positive integer" >&2; exit 2 ;; esac
IFS=, read -r -a SCENE_LIST <<<"$SCENES"
IFS=, read -r -a THREAD_LIST <<<"$THREADS"
for s in "${SCENE_LIST[@]}"; do
  case "$s" in bunny|gallery|default|textured|spot) ;; *) echo "render.sh: unknown scene '$s' (bunny, gallery, default, textured, spot)" >&2; exit 2 ;; esac
done
for t in "${THREAD_LIST[@]}"; do
  case "$t" in ''|*[!0-9]*) echo "render.sh: bad thread count '$t'" >&2; exit 2 ;; esac
done

LOGS="$OUT/logs"
CSV="$OUT/render.csv"
mkdir -p "$LOGS"

# step NAME LOG CMD...: runs CMD with its output in LOG; on failure shows the tail.
step() {
  local name=$1 log=$2; shift 2
  printf '%s ... ' "$name" >&2
  if "$@" >"$log" 2>&1; then
    echo "ok" >&2
  else
    echo "FAILED (log: $log)" >&2
    tail -n 30 "$log" >&2
    exit 1
  fi
}

# 1. Build roomcast (Release) and glref.
cd "$REPO"
if [ "$BUILD" = 1 ]; then
  step "configure roomcast (Release)" "$LOGS/cmake-configure.log" \
    cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
  step "build roomcast" "$LOGS/cmake-build.log" \
    cmake --build "$BUILD_DIR" --target roomcast-render --parallel "$(nproc)"
  printf 'build glref ... ' >&2
  # build.sh prints the binary's path on stdout.
  if GLREF=$("$REPO/tools/glref/build.sh" 2>"$LOGS/glref-build.log"); then
    GLREF=$(tail -n 1 <<<"$GLREF"); echo "ok ($GLREF)" >&2
  else
    echo "FAILED (log: $LOGS/glref-build.log)" >&2; tail -n 30 "$LOGS/glref-build.log" >&2; exit 1
  fi
else
  GLREF="${GLREF_BUILD:-/tmp/glref-build}/glref"
fi
ROOMCAST="$BUILD_DIR/tools/roomcast-render"
[ -x "$ROOMCAST" ] || { echo "render.sh: $ROOMCAST not built" >&2; exit 1; }
[ -x "$GLREF" ] || { echo "render.sh: glref not built (run without --no-build)" >&2; exit 1; }
# Run copies, so that a rebuild in build/release during the benchmark cannot
# swap the binary under it (or fail with "text file busy").
mkdir -p "$OUT/bin"
cp -f "$ROOMCAST" "$OUT/bin/roomcast-render"
cp -f "$GLREF" "$OUT/bin/glref"
ROOMCAST="$OUT/bin/roomcast-render"
GLREF="$OUT/bin/glref"

# 2. The gallery level (only if it is asked for).
ROOT=
for s in "${SCENE_LIST[@]}"; do
  if [ "$s" = gallery ]; then
    step "generate the gallery" "$LOGS/make_gallery.log" python3 "$HERE/make_gallery.py" "$OUT"
    ROOT=$(sed -n 's/^root: //p' "$LOGS/make_gallery.log")
    echo "  $(grep '^triangles:' "$LOGS/make_gallery.log") (root for roomcast-render: $ROOT)" >&2
  fi
done

# 3. Run both renderers on each scene and thread count.
scene_level() {
  case "$1" in
    bunny) echo "$MODELS/stanford-bunny.obj" ;;
    gallery) echo "$OUT/gallery.json" ;;
    default) echo "$REPO/levels/default.json" ;;
    textured) echo "$MODELS/textured-floor.obj" ;;
    spot) echo "$MODELS/spot-textured.obj" ;;
  esac
}

# Turns two JSON lines (glref, roomcast) into a CSV row and a table row.
ROW_PY='
import csv, json, sys
scene, threads, load1, g, r, csv_path = sys.argv[1:7]
g, r = json.loads(g), json.loads(r)
ratio = r["ms_median"] / g["ms_median"] if g["ms_median"] > 0 else float("nan")
ratio90 = r["ms_p90"] / g["ms_p90"] if g["ms_p90"] > 0 else float("nan")
row = [scene, threads, r["frames"], r["width"], r["height"], r["triangles"],
       g["ms_median"], g["ms_p90"], g["ms_min"], r["ms_median"], r["ms_p90"], r["ms_min"],
       "%.3f" % ratio, "%.3f" % ratio90, g["renderer"], r["renderer"], load1]
with open(csv_path, "a", newline="") as f:
    csv.writer(f, lineterminator="\n").writerow(row)
print("%-8s %7s %10.2f %12.2f %8.2f %10.2f %12.2f %10d" % (
    scene, threads, g["ms_median"], r["ms_median"], ratio, g["ms_p90"], r["ms_p90"], r["triangles"]))
'

echo "scene,threads,frames,width,height,triangles,glref_ms_median,glref_ms_p90,glref_ms_min,roomcast_ms_median,roomcast_ms_p90,roomcast_ms_min,ratio_median,ratio_p90,glref_renderer,roomcast_renderer,load1" >"$CSV"

echo >&2
echo "$SIZE, $FRAMES timed frames a run, $(nproc) CPUs; ratio = roomcast / glref (below 1: roomcast is faster)"
printf '%-8s %7s %10s %12s %8s %10s %12s %10s\n' \
  scene threads "glref ms" "roomcast ms" ratio "glref p90" "roomcast p90" triangles
for s in "${SCENE_LIST[@]}"; do
  level=$(scene_level "$s")
  [ -f "$level" ] || { echo "render.sh: $level not found" >&2; exit 1; }
  rc_extra=()
  case "$s" in
    gallery) rc_extra=(--root "$ROOT") ;;
    default) rc_extra=(--no-sprites) ;;   # glref draws no sprites
  esac
  for t in "${THREAD_LIST[@]}"; do
    load1=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo "")
    common=(--size "$SIZE" --frames "$FRAMES" --threads "$t")
    glog="$LOGS/$s-t$t-glref.log"
    rlog="$LOGS/$s-t$t-roomcast.log"
    if ! g=$("$GLREF" render "$level" "${common[@]}" 2>"$glog"); then
      echo "render.sh: glref failed on $s (log: $glog)" >&2; cat "$glog" >&2; exit 1
    fi
    if ! r=$("$ROOMCAST" "$level" "${common[@]}" "${rc_extra[@]}" 2>"$rlog"); then
      echo "render.sh: roomcast-render failed on $s (log: $rlog)" >&2; cat "$rlog" >&2; exit 1
    fi
    python3 -c "$ROW_PY" "$s" "$t" "$load1" "$(tail -n 1 <<<"$g")" "$(tail -n 1 <<<"$r")" "$CSV"
  done
done
echo
echo "CSV: $CSV"
