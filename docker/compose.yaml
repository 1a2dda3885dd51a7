# A fleet in containers, the topology of scripts/cluster (docs/scale-out.md):
# Redis, three roomcast nodes rc1..rc3 and nginx in front, which routes each
# session to its node with the configuration scripts/fleet-nginx-conf writes.
# From the repository root:
#
#   ROOMCAST_ADMIN_TOKEN=$(openssl rand -hex 16) docker compose -f docker/compose.yaml up --build
#
# then open http://localhost:8080 (ROOMCAST_PORT and ROOMCAST_PUBLIC_URL change
# it). ROOMCAST_REDIS= (empty) starts the nodes without shared state.
# Each part restarts when it exits; the nodes start once Redis answers PING
# (and wait up to --redis-wait for it anyway), nginx once the nodes' own
# HEALTHCHECK (GET /healthz) passes. Untested where no container engine runs;
# see docker/README.md "A fleet".
name: roomcast-fleet

x-node: &node
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: roomcast
  restart: unless-stopped
  depends_on:
    redis: {condition: service_healthy, restart: true}
  environment:
    ROOMCAST_ADMIN_TOKEN: ${ROOMCAST_ADMIN_TOKEN:?set ROOMCAST_ADMIN_TOKEN, the admin token every node shares}
    ROOMCAST_PUBLIC_URL: ${ROOMCAST_PUBLIC_URL:-http://localhost:8080}
    ROOMCAST_REDIS: ${ROOMCAST_REDIS-redis://redis:6379}
  # Every node: its own state volume, the shared levels volume, nginx (its
  # fixed address) as the one trusted proxy, links naming nginx. The node id
  # is the container's host name (rc1..rc3), roomcast's default.
  command:
    - /bin/sh
    - -c
    - >-
      exec roomcast --host 0.0.0.0 --port 8080 --levels /opt/roomcast/levels --level default
      --web /opt/roomcast/web --state-dir /var/lib/roomcast/state
      --admin-token "$$ROOMCAST_ADMIN_TOKEN" --trusted-proxy 172.28.0.10
      --public-url "$$ROOMCAST_PUBLIC_URL" $${ROOMCAST_REDIS:+--redis "$$ROOMCAST_REDIS" --redis-wait 120}

services:
  redis:
    build:
      context: ..
      dockerfile: docker/fleet.Dockerfile
      target: redis
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 5
      start_period: 10s
    volumes: [redis:/data]
    networks: [fleet]

  rc1:
    <<: *node
    hostname: rc1
    volumes: [levels:/opt/roomcast/levels, rc1:/var/lib/roomcast]
    networks: [fleet]
  rc2:
    <<: *node
    hostname: rc2
    volumes: [levels:/opt/roomcast/levels, rc2:/var/lib/roomcast]
    networks: [fleet]
  rc3:
    <<: *node
    hostname: rc3
    volumes: [levels:/opt/roomcast/levels, rc3:/var/lib/roomcast]
    networks: [fleet]

  nginx:
    build:
      context: ..
      dockerfile: docker/fleet.Dockerfile
      target: nginx
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080"]
      interval: 10s
      timeout: 3s
      retries: 3
    depends_on:
      rc1: {condition: service_healthy}
      rc2: {condition: service_healthy}
      rc3: {condition: service_healthy}
    command:
      - /bin/sh
      - -c
      - >-
        fleet-nginx-conf --listen 0.0.0.0:8080 --user www-data rc1:8080 rc2:8080 rc3:8080
        > /etc/nginx/nginx.conf && exec nginx -c /etc/nginx/nginx.conf
    ports: ["${ROOMCAST_PORT:-8080}:8080"]
    networks:
      fleet: {ipv4_address: 172.28.0.10}

networks:
  fleet:
    ipam:
      config: [{subnet: 172.28.0.0/24}]

volumes:
  redis:
  levels:
  rc1:
  rc2:
  rc3:
