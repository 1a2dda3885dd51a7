#!/usr/bin/env bash
# Renders every view of views.txt with glref, the reference renderer, into
# tests/golden/NAME.png. These PNGs are what tests/renderer/golden_test.cpp
# compares the project's renderer against, so only rerun this when the views
# or glref change, and look at the new images before committing them.
#
#   tests/golden/regenerate.sh           # every view
#   tests/golden/regenerate.sh NAME...   # only these views
#
# The output is deterministic: glref on Mesa's llvmpipe rasterises the same
# pixels on every run, and its PNGs carry no time or gamma chunk.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
manifest=$here/views.txt

# tools/glref/build.sh installs the GL packages glref needs when they are
# missing and prints the binary's path.
glref=$("$repo/tools/glref/build.sh")
# glref picks llvmpipe itself unless told otherwise; insist, since the images
# must come from the same rasteriser everywhere.
export LIBGL_ALWAYS_SOFTWARE=1

declare -A wanted=()
for name in "$@"; do wanted[$name]=1; done
declare -A seen=()

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

count=0
line_no=0
while IFS= read -r line || [[ -n $line ]]; do
  line_no=$((line_no + 1))
  line=${line%%#*}
  read -r name level size camera extra <<<"$line" || true
  [[ -z ${name:-} ]] && continue
  where="$manifest:$line_no"
  if [[ -z ${size:-} || -n ${extra:-} ]]; then
    echo "$where: expected: name level WxH [camera]" >&2
    exit 2
  fi
  seen[$name]=1
  if ((${#wanted[@]} > 0)) && [[ -z ${wanted[$name]:-} ]]; then continue; fi

  shadows=()
  if [[ $level == *+shadows ]]; then
    level=${level%+shadows}
    shadows=(--shadows)
  fi
  case $level in
    models:*) level_file=$repo/tests/models/${level#models:} ;;
    repo:*) level_file=$repo/${level#repo:} ;;
    *)
      echo "$where: level must start with models: or repo:, got \"$level\"" >&2
      exit 2
      ;;
  esac
  if [[ ! -f $level_file ]]; then
    echo "$where: $level_file: no such file" >&2
    exit 2
  fi

  args=(render "$level_file" --size "$size" --threads 0 "${shadows[@]}" --out "$tmp/$name.png")
  if [[ -n ${camera:-} && $camera != - ]]; then args+=(--camera "$camera"); fi
  # glref notes that it leaves the default level's sprites out; that is intended.
  report=$("$glref" "${args[@]}" 2> >(grep -v 'drawn only with --sprites' >&2))
  if [[ $report != *'"renderer":"llvmpipe'* ]]; then
    echo "$where: glref did not render with llvmpipe: $report" >&2
    exit 2
  fi
  mv "$tmp/$name.png" "$here/$name.png"
  echo "wrote tests/golden/$name.png ($size, $(stat -c %s "$here/$name.png") bytes, ${camera:--})"
  count=$((count + 1))
done <"$manifest"

for name in "$@"; do
  if [[ -z ${seen[$name]:-} ]]; then
    echo "no view named \"$name\" in $manifest" >&2
    exit 2
  fi
done
for png in "$here"/*.png; do
  [[ -e $png ]] || continue
  name=$(basename "$png" .png)
  if [[ -z ${seen[$name]:-} ]]; then echo "note: tests/golden/$name.png is in no view of views.txt" >&2; fi
done
echo "$count view(s) rendered with $glref"
