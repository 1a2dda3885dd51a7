# The roomcast server as a container image. Build it with the repository root as
# the context (docker/Dockerfile.dockerignore keeps build trees and .git out):
#
#   docker build -f docker/Dockerfile -t roomcast .
#   docker run --rm -p 8080:8080 roomcast
#
# docker/README.md says how to run it; docker/check.sh checks this file without a
# Docker engine.

# ---- build: the Debian 12 toolchain and -dev packages, a Release build ----------
FROM debian:bookworm-slim AS build

# scripts/lib.sh's BUILD_PACKAGES less its TEST_ONLY_PACKAGES (GoogleTest,
# Google Benchmark): the image builds neither. tests/docs/packages_test.cpp
# fails when this list and lib.sh's differ.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      g++ cmake make pkg-config \
      libboost1.81-dev libboost-json1.81-dev \
      libtinyobjloader-dev libtinygltf-dev libpng-dev libturbojpeg0-dev \
      libglm-dev libtbb-dev libcli11-dev libspdlog-dev \
      libssl-dev \
      libopenh264-dev libvpx-dev libyuv-dev \
      libbullet-dev \
      libhiredis-dev \
 && rm -rf /var/lib/apt/lists/*

COPY . /src
RUN sh /src/docker/build.sh /src /build /opt/roomcast

# ---- runtime: the shared libraries the binary links, nothing else ---------------
FROM debian:bookworm-slim

# scripts/lib.sh's RUNTIME_PACKAGES: one package per library that `ldd roomcast`
# lists (docker/check.sh maps them); libc6 comes with the base image.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libstdc++6 libgcc-s1 zlib1g \
      libboost-json1.81.0 libtbb12 libpng16-16 libturbojpeg0 libjpeg62-turbo libtinyobjloader2rc10 libtinygltf2d \
      libspdlog1.10 libfmt9 libssl3 \
      libopenh264-7 libvpx7 libyuv0 \
      libbullet3.24 \
      libhiredis0.14 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --user-group --uid 10001 --home-dir /opt/roomcast --no-create-home \
      --shell /usr/sbin/nologin roomcast

COPY --from=build /opt/roomcast/bin /opt/roomcast/bin
COPY --from=build /opt/roomcast/web /opt/roomcast/web
# The server saves levels into its levels folder, so that one belongs to its user.
COPY --from=build --chown=roomcast:roomcast /opt/roomcast/levels /opt/roomcast/levels
# Sessions' journals and snapshots (docs/durability.md): a volume, so that
# edits outlive the container as they outlive the server.
RUN mkdir -p /var/lib/roomcast && chown roomcast:roomcast /var/lib/roomcast
VOLUME /var/lib/roomcast

USER roomcast
WORKDIR /opt/roomcast
ENV PATH=/opt/roomcast/bin:$PATH \
    ROOMCAST_LEVEL=default \
    ROOMCAST_TOKEN=""
EXPOSE 8080

# No curl in the image: bash's /dev/tcp asks /healthz.
HEALTHCHECK --interval=30s --timeout=5s --start-period=15s \
  CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\nHost: localhost\\r\\n\\r\\n' >&3 && head -n 1 <&3 | grep -q ' 200 '"]

# Listens on every interface of the container. ROOMCAST_TOKEN fixes the editor
# token (empty: the server makes one and prints the links); ROOMCAST_LEVEL picks
# the level loaded first. exec makes the server PID 1, so `docker stop` reaches it.
CMD ["/bin/sh", "-c", "exec roomcast --host 0.0.0.0 --port 8080 --levels /opt/roomcast/levels --level \"$ROOMCAST_LEVEL\" --web /opt/roomcast/web --state-dir /var/lib/roomcast/state ${ROOMCAST_TOKEN:+--token \"$ROOMCAST_TOKEN\"}"]
