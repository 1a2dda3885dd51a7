#!/usr/bin/env bash
# Runs the browser tests on Debian 12's own Node 18 on a machine whose node is
# another one (20 from elsewhere), without installing Debian's nodejs over it:
# apt-get download fetches nodejs, libnode108 and the JavaScript packages its
# build links from /usr/share/nodejs (undici for fetch, acorn,
# cjs-module-lexer); they are unpacked into a folder, and node 18 runs from
# there in a mount namespace of its own where that folder's /usr/share/nodejs
# is bind-mounted (an empty /usr/share/nodejs is made on the machine when there
# is none, for the mount to land on). Needs root (unshare -m, mount).
#
#   tests/browser/node18.sh [FILE.test.mjs...]   # default: every test file
#
# ROOMCAST_BIN names the server as for `node --test`; npm ci must have run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
work="${ROOMCAST_NODE18_DIR:-/tmp/roomcast-node18}"
mkdir -p "$work/debs"
chmod 777 "$work/debs" # apt-get download writes as _apt where it can
if [ ! -x "$work/root/usr/bin/node" ]; then
  # Debian's 18.x, whatever the machine's own nodejs package is.
  version=""
  while read -r _ _ v _; do
    if [[ "$v" == 18.* ]]; then version="$v" && break; fi
  done <<<"$(apt-cache madison nodejs)"
  [ -n "$version" ] || { echo "node18.sh: apt knows no nodejs 18 (run apt-get update?)" >&2; exit 1; }
  (cd "$work/debs" && apt-get download "nodejs=$version" libnode108 node-undici node-acorn node-cjs-module-lexer)
  for d in "$work"/debs/*.deb; do dpkg-deb -x "$d" "$work/root"; done
fi
node18="$work/root/usr/bin/node"
export LD_LIBRARY_PATH="$work/root/usr/lib/x86_64-linux-gnu"
"$node18" --version
mkdir -p /usr/share/nodejs
cd "$here"
((${#@})) || set -- *.test.mjs
exec unshare -m bash -c 'mount --bind "$1/root/usr/share/nodejs" /usr/share/nodejs && shift && exec "$@"' \
  _ "$work" "$node18" --import "$here/node18_globals.mjs" --test "$@"
