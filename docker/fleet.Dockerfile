# The fleet's other parts for docker/compose.yaml, from Debian 12 packages (the
# versions scripts/cluster and the tests run): nginx with the fleet's
# configuration generator, and redis-server. Built with the repository root as
# the context, by compose.
#
#   docker build -f docker/fleet.Dockerfile --target nginx -t roomcast-fleet-nginx .

# ---- nginx 1.22 and scripts/fleet-nginx-conf, which writes its configuration ---
FROM debian:bookworm-slim AS nginx
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nginx \
 && rm -rf /var/lib/apt/lists/*
COPY scripts/fleet-nginx-conf /usr/local/bin/fleet-nginx-conf
EXPOSE 8080

# ---- redis-server 7.0 ---------------------------------------------------------
FROM debian:bookworm-slim AS redis
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends redis-server \
 && rm -rf /var/lib/apt/lists/* \
 && mkdir -p /data && chown redis:redis /data
VOLUME /data
USER redis
EXPOSE 6379
# The op log is the journal of record in fleet mode: every write reaches the disk.
CMD ["redis-server", "--bind", "0.0.0.0", "--protected-mode", "no", "--dir", "/data", \
     "--appendonly", "yes", "--appendfsync", "always", "--save", ""]
