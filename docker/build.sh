#!/bin/sh
# build.sh SRC BUILD PREFIX: builds the roomcast server in Release from the checkout
# SRC in the folder BUILD and installs PREFIX/bin/roomcast, PREFIX/web and
# PREFIX/levels. docker/Dockerfile runs it; docker/check.sh runs it here to replay
# the image's build without a Docker engine.
set -eu
src=$1
build=$2
prefix=$3

# Warnings stay errors in CI; an image is built from whatever is checked out, on the
# same g++, so -Werror would only turn a warning into a failed image.
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release \
  -DROOMCAST_BUILD_TESTS=OFF -DROOMCAST_BUILD_BENCH=OFF -DROOMCAST_WERROR=OFF
cmake --build "$build" --parallel "$(nproc)" --target roomcast

install -D -m 0755 -s "$build/server/roomcast" "$prefix/bin/roomcast"
cp -R "$src/web" "$prefix/web"
cp -R "$src/levels" "$prefix/levels"
