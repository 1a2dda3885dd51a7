#!/usr/bin/env bash
# check.sh: what can be checked of docker/Dockerfile on a Debian 12 machine without a
# Docker engine. It
#   1. checks that the build stage installs exactly scripts/lib.sh's BUILD_PACKAGES
#      less TEST_ONLY_PACKAGES and the runtime stage exactly RUNTIME_PACKAGES, and
#      asks apt for every package the Dockerfile installs (each must have a candidate);
#   2. replays the builder stage: copies the checkout as the build context would
#      (less Dockerfile.dockerignore's patterns) and runs docker/build.sh on it;
#   3. maps every library `ldd` lists for the built binary to its Debian package
#      (dpkg -S) and checks that the runtime stage installs it;
#   4. starts the installed tree with the image's CMD (paths moved from /opt/roomcast
#      to the copy, port 8080 to a free one, host 0.0.0.0 to 127.0.0.1, as an
#      unprivileged user when run as root), runs the HEALTHCHECK command against it,
#      and stops it with SIGTERM.
# Usage: docker/check.sh [WORKDIR]  (default: a new folder under /tmp, kept for a look)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
dockerfile="$here/Dockerfile"
work="${1:-$(mktemp -d /tmp/roomcast-docker-check.XXXXXX)}"
mkdir -p "$work"
chmod 755 "$work"
failures=0
ok() { printf '  ok    %s\n' "$*"; }
bad() { printf '  FAIL  %s\n' "$*"; failures=$((failures + 1)); }
step() { printf '\n== %s\n' "$*"; }
command -v python3 >/dev/null || { echo "check.sh needs python3 (to read the Dockerfile's JSON forms)" >&2; exit 2; }

# The packages after `apt-get install ... --no-install-recommends` in stage N (1, 2).
packages_of_stage() {
  awk -v want="$1" '
    /^FROM / { stage++ }
    stage == want && /apt-get install/ { grab = 1; sub(/.*--no-install-recommends/, "") }
    grab { line = $0; if (line ~ /&&/) { sub(/&&.*/, "", line); grab = 0 }
           gsub(/\\/, "", line); n = split(line, w, /[ \t]+/); for (i = 1; i <= n; i++) if (w[i] != "") print w[i] }
  ' "$dockerfile"
}
# The JSON array of the Dockerfile's instruction $1 (CMD, HEALTHCHECK), one element a line.
json_form() {
  python3 - "$dockerfile" "$1" <<'PY'
import json, re, sys
text = open(sys.argv[1]).read().replace("\\\n", " ")
m = re.search(r"^\s*" + sys.argv[2] + r"\b[^\[\n]*(\[.*\])\s*$", text, re.M)
print("\0".join(json.loads(m.group(1))), end="")
PY
}

mapfile -t build_pkgs < <(packages_of_stage 1)
mapfile -t run_pkgs < <(packages_of_stage 2)

# The one list: scripts/lib.sh's arrays (sourced for them alone).
# shellcheck source=../scripts/lib.sh
source "$root/scripts/lib.sh"
# Whether word $1 is one of the rest.
listed() {
  local want="$1" p
  shift
  for p in "$@"; do [ "$p" = "$want" ] && return 0; done
  return 1
}
# compare STAGE-NAME "lib.sh's list..." -- "the stage's packages...": each in both.
compare() {
  local stage="$1" want=() got=() p
  shift
  while [ "$1" != -- ]; do want+=("$1") && shift; done
  shift
  got=("$@")
  for p in "${want[@]}"; do listed "$p" "${got[@]}" || bad "the $stage stage lacks $p (scripts/lib.sh lists it)"; done
  for p in "${got[@]}"; do listed "$p" "${want[@]}" || bad "the $stage stage installs $p, which scripts/lib.sh does not list"; done
}
image_build=()
for p in "${BUILD_PACKAGES[@]}"; do listed "$p" "${TEST_ONLY_PACKAGES[@]}" || image_build+=("$p"); done

step "1. packages (scripts/lib.sh, apt-cache policy)"
echo "  build:   ${build_pkgs[*]}"
echo "  runtime: ${run_pkgs[*]}"
before=$failures
compare build "${image_build[@]}" -- "${build_pkgs[@]}"
compare runtime "${RUNTIME_PACKAGES[@]}" -- "${run_pkgs[@]}"
((failures > before)) || ok "both stages install exactly scripts/lib.sh's lists"
for p in "${build_pkgs[@]}" "${run_pkgs[@]}"; do
  cand="$(apt-cache policy "$p" 2>/dev/null | awk '/Candidate:/ { print $2 }')"
  if [ -n "$cand" ] && [ "$cand" != "(none)" ]; then ok "$p $cand"; else bad "$p: no candidate (run apt-get update?)"; fi
done

step "2. the builder stage, replayed in $work"
rm -rf "$work/src" "$work/build" "$work/opt"
mkdir -p "$work/src"
# Docker's patterns are anchored at the context root unless they start with **/.
excludes=()
while IFS= read -r pat; do
  pat="${pat%%#*}"; pat="${pat%"${pat##*[![:space:]]}"}"
  [ -n "$pat" ] || continue
  case "$pat" in
    '**/'*) excludes+=(--no-anchored "--exclude=${pat#\*\*/}") ;;
    *) excludes+=(--anchored "--exclude=${pat#/}") ;;
  esac
done <"$here/Dockerfile.dockerignore"
(cd "$root" && ls -A) | tar -C "$root" "${excludes[@]}" -cf - -T - | tar -C "$work/src" -xf -
echo "  context: $(du -sh "$work/src" | cut -f1), top level: $(cd "$work/src" && ls -A | tr '\n' ' ')"
if sh "$work/src/docker/build.sh" "$work/src" "$work/build" "$work/opt/roomcast" >"$work/build.log" 2>&1; then
  ok "docker/build.sh (log: $work/build.log)"
else
  bad "docker/build.sh failed; the end of $work/build.log:"
  tail -n 30 "$work/build.log" | sed 's/^/        /'
  printf '\n%d check(s) failed\n' "$failures"
  exit 1
fi
bin="$work/opt/roomcast/bin/roomcast"
for d in bin/roomcast web levels; do
  [ -e "$work/opt/roomcast/$d" ] && ok "/opt/roomcast/$d" || bad "/opt/roomcast/$d missing"
done

step "3. ldd $bin -> Debian packages"
needed=()
while read -r name arrow path _; do
  [ "$arrow" = "=>" ] || continue
  if [ "$path" = "not" ]; then bad "$name: not found"; continue; fi
  pkg=""
  for candidate in "$path" "$(readlink -f "$path")" "/usr$path" "${path#/usr}"; do
    # No pipe into head: under pipefail a SIGPIPE would read as a failure.
    pkg="$(dpkg -S "$candidate" 2>/dev/null)" || pkg=""
    pkg="${pkg%%:*}"
    [ -n "$pkg" ] && break
  done
  if [ -z "$pkg" ]; then bad "$name ($path): no package owns it"; continue; fi
  needed+=("$pkg")
  if [ "$pkg" = libc6 ] || listed "$pkg" "${run_pkgs[@]}"; then
    ok "$name -> $pkg"
  else
    bad "$name -> $pkg, which the runtime stage does not install"
  fi
done < <(ldd "$bin")
for p in "${run_pkgs[@]}"; do
  listed "$p" "${needed[@]}" || echo "  note  $p is installed but no library of it is linked directly"
done

step "4. the image's CMD and HEALTHCHECK on the installed tree"
port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
mapfile -d '' -t cmd < <(json_form CMD)
mapfile -d '' -t health < <(json_form HEALTHCHECK)
# Move the image's paths to the copy, its port to a free one and its host to loopback
# (this machine is not a container: nothing here listens beyond it); nothing else changes.
for i in "${!cmd[@]}"; do
  cmd[i]="${cmd[i]//\/opt\/roomcast/$work/opt/roomcast}"
  cmd[i]="${cmd[i]//\/var\/lib\/roomcast/$work/var/lib/roomcast}"
  cmd[i]="${cmd[i]//8080/$port}"
  cmd[i]="${cmd[i]//0.0.0.0/127.0.0.1}"
done
for i in "${!health[@]}"; do health[i]="${health[i]//8080/$port}"; done
as_user=()
mkdir -p "$work/var/lib/roomcast"
if [ "$(id -u)" -eq 0 ]; then
  # Like the image: everything root's and read-only to the server but its levels.
  chown -R nobody:nogroup "$work/opt/roomcast/levels" "$work/var/lib/roomcast"
  as_user=(setpriv --reuid=nobody --regid=nogroup --clear-groups)
fi
echo "  CMD: ${cmd[*]}"
(cd "$work/opt/roomcast" && exec env -i PATH="$work/opt/roomcast/bin:/usr/bin:/bin" ROOMCAST_LEVEL=default \
  ROOMCAST_TOKEN=check-token "${as_user[@]}" "${cmd[@]}") >"$work/server.log" 2>&1 &
pid=$!
for _ in $(seq 100); do grep -q 'editor link:' "$work/server.log" && break; kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
if grep -q 'editor link:.*#token=check-token' "$work/server.log"; then
  ok "started as $(ps -o user= -p "$pid"), $(grep -m1 'editor link:' "$work/server.log")"
else
  bad "no editor link with ROOMCAST_TOKEN's token; server output:"; sed 's/^/        /' "$work/server.log"
fi
if "${health[@]}"; then ok "HEALTHCHECK passes"; else bad "HEALTHCHECK fails: ${health[*]}"; fi
if command -v curl >/dev/null; then
  code="$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/")"
  [ "$code" = 200 ] && ok "GET / -> 200" || bad "GET / -> $code"
fi
t0=$(date +%s%N)
kill -TERM "$pid" 2>/dev/null || true
for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$pid" 2>/dev/null; then
  bad "still running 10 s after SIGTERM (docker stop would SIGKILL it)"; kill -KILL "$pid"
else
  wait "$pid" && rc=0 || rc=$?
  ok "SIGTERM: exited with $rc after $(( ($(date +%s%N) - t0) / 1000000 )) ms"
fi

printf '\n%s\n' "$([ "$failures" -eq 0 ] && echo "all checks passed" || echo "$failures check(s) failed") (work folder: $work)"
[ "$failures" -eq 0 ]
