#!/usr/bin/env bash
# Fleet scale-out benchmark (docs/scale-out.md): one session with N walkers
# (default 20) at 640x360, served by two roomcast nodes behind nginx (each
# node pinned to one core with taskset, nginx's max_conns 10 so the session
# spills onto the second node, the nodes sharing the session through Redis),
# against the same walkers on one node pinned to one core. Prints the total
# frames per second of each and their ratio (the issue's target: >= 1.7).
# roomcast-latency is the load client: it never decodes a frame.
#
#   bench/fleet/fleet.sh                      # 20 walkers, 10 measured seconds a run
#   bench/fleet/fleet.sh --clients 10 --seconds 5 --size 1280x720
#   bench/fleet/fleet.sh --build-dir build/x  # another build tree (its server/roomcast and bench/roomcast-latency)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"

clients=20 seconds=10 size=640x360 max_conns=10 build="$root/build/release"
while (($#)); do
  (($# >= 2)) || {
    sed -n '2,13s/^# \{0,1\}//p' "$0" >&2
    exit 2
  }
  case "$1" in
    --clients) clients="$2" ;;
    --seconds) seconds="$2" ;;
    --size) size="$2" ;;
    --max-conns) max_conns="$2" ;;
    --build-dir) build="$(cd "$2" && pwd)" ;;
    *)
      echo "fleet.sh: unknown option $1" >&2
      exit 2
      ;;
  esac
  shift 2
done
bin="$build/server/roomcast" latency="$build/bench/roomcast-latency"
for f in "$bin" "$latency" /usr/bin/redis-server /usr/sbin/nginx /usr/bin/taskset; do
  [ -x "$f" ] || {
    echo "fleet.sh: $f is missing (build roomcast and roomcast-latency; apt-get install redis-server nginx)" >&2
    exit 1
  }
done

work="$(mktemp -d /tmp/roomcast-fleet-bench.XXXXXX)"
pids=()
stop_all() {
  ((${#pids[@]})) && kill -TERM "${pids[@]}" 2>/dev/null || true
  wait 2>/dev/null || true
  pids=()
}
trap 'stop_all; rm -rf "$work"' EXIT

free_port() {
  local p="$1"
  while (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; do p=$((p + 1)); done
  echo "$p"
}

token="fleet-bench-editor"
declare -A node_pid
# CPU seconds (user + system) a process has used so far.
cpu_of() { awk -v hz="$(getconf CLK_TCK)" '{ printf "%.2f", ($14 + $15) / hz }' "/proc/$1/stat"; }
# cpu_share PID BEFORE SINCE: the share of one core PID used since BEFORE
# CPU seconds at wall-clock time SINCE ($EPOCHREALTIME).
cpu_share() { awk -v a="$2" -v b="$(cpu_of "$1")" -v t0="$3" -v t1="$EPOCHREALTIME" 'BEGIN { printf "%.2f", (b - a) / (t1 - t0) }'; }
# cpu_report TOTAL SHARE...: the nodes' CPU and the frames per second of CPU.
cpu_report() {
  awk -v total="$1" 'BEGIN {
    for (i = 2; i < ARGC; ++i) { sum += ARGV[i]; list = list sprintf("%s%.0f%%", i > 2 ? " + " : "", 100 * ARGV[i]) }
    printf "node CPU over the run (warm-up included): %s of a core; %.0f frames per CPU second\n", list, total / sum }' "$@"
}
# node NAME CORE [roomcast options...]: starts a node pinned to CORE; sets node_port.
node() {
  local name="$1" core="$2"
  shift 2
  mkdir -p "$work/$name"
  taskset -c "$core" "$bin" --host 127.0.0.1 --port 0 --levels "$root/levels" --level default \
    --web "$root/web" --state-dir "$work/$name" --token "$token" --threads 1 --log-level warn "$@" \
    >"$work/$name.out" 2>"$work/$name.log" &
  pids+=($!)
  node_pid["$name"]=$!
  node_port=""
  for _ in $(seq 300); do
    node_port="$(sed -n 's|^roomcast listening on http://127.0.0.1:\([0-9]*\).*|\1|p' "$work/$name.out")"
    [ -n "$node_port" ] && grep -q '^admin token:' "$work/$name.out" && return 0
    sleep 0.1
  done
  echo "fleet.sh: $name did not start; its log:" >&2
  tail -n 20 "$work/$name.log" >&2
  exit 1
}

# run LABEL URL: the walkers against URL; prints and sets `total` (frames/s of all clients).
run() {
  local label="$1" url="$2"
  rm -f "$work/run.csv"
  "$latency" --url "$url" --token "$token" --clients "$clients" --size "$size" --seconds "$seconds" \
    --csv "$work/run.csv" >"$work/$label.txt" 2>&1 || {
    echo "fleet.sh: roomcast-latency failed ($label):" >&2
    tail -n 20 "$work/$label.txt" >&2
    exit 1
  }
  # clients,width,height,input,seconds,samples,p50_ms,p99_ms,max_ms,fps_mean,fps_min,...
  read -r total line < <(awk -F, 'NR == 2 { printf "%.1f %s\n", $1 * $10, $0 }' "$work/run.csv")
  awk -F, -v label="$label" 'NR == 2 {
    printf "%-30s %3d clients %sx%s: %.1f fps each (slowest %.1f), %.1f frames/s in all, latency p50 %.1f ms p99 %.1f ms; load client CPU %.0f%%\n",
      label, $1, $2, $3, $10, $11, $1 * $10, $7, $8, 100 * $18 }' "$work/run.csv"
}

# Two nodes sharing the session through Redis, behind nginx.
redis_port="$(free_port 16379)"
mkdir -p "$work/redis"
redis-server --bind 127.0.0.1 --port "$redis_port" --dir "$work/redis" --appendonly yes --appendfsync always \
  --save "" --daemonize no --logfile "$work/redis/redis.log" &
pids+=($!)
for _ in $(seq 100); do
  [ "$(redis-cli -p "$redis_port" ping 2>/dev/null)" = PONG ] && break
  sleep 0.1
done
node rc1 0 --redis "redis://127.0.0.1:$redis_port" --node-id rc1
rc1="127.0.0.1:$node_port"
node rc2 1 --redis "redis://127.0.0.1:$redis_port" --node-id rc2
rc2="127.0.0.1:$node_port"
nginx_port="$(free_port 18080)"
mkdir -p "$work/nginx"
user=()
[ "$(id -u)" -ne 0 ] || user=(--user root)
"$root/scripts/fleet-nginx-conf" --listen "127.0.0.1:$nginx_port" --prefix "$work/nginx" --workers 1 \
  --max-conns "$max_conns" "${user[@]}" "$rc1" "$rc2" >"$work/nginx/nginx.conf"
nginx -p "$work/nginx/" -c "$work/nginx/nginx.conf" -e stderr 2>>"$work/nginx/error.log" &
pids+=($!)
for _ in $(seq 100); do
  (exec 3<>"/dev/tcp/127.0.0.1/$nginx_port") 2>/dev/null && break
  sleep 0.1
done
rc1_cpu="$(cpu_of "${node_pid[rc1]}")" rc2_cpu="$(cpu_of "${node_pid[rc2]}")" started=$EPOCHREALTIME
# Halfway through the run: how many of the walkers each node has.
clients_on() { curl -fsS "http://$1/metrics" | sed -n 's/^roomcast_clients \([0-9]*\)$/\1/p'; }
(
  sleep "$(awk -v s="$seconds" 'BEGIN { print s / 2 + 2 }')"
  echo "walkers per node: rc1 $(clients_on "$rc1"), rc2 $(clients_on "$rc2")" >"$work/spread.txt"
) &
run "two nodes (1 core each), nginx" "ws://127.0.0.1:$nginx_port/ws?session=lobby"
fleet_total="$total"
cat "$work/spread.txt" 2>/dev/null || true
cpu_report "$total" "$(cpu_share "${node_pid[rc1]}" "$rc1_cpu" "$started")" \
  "$(cpu_share "${node_pid[rc2]}" "$rc2_cpu" "$started")"
stop_all

# The same walkers on one node on one core, alone (no Redis).
node solo 0
solo_cpu="$(cpu_of "${node_pid[solo]}")" started=$EPOCHREALTIME
run "one node (1 core)" "ws://127.0.0.1:$node_port/ws?session=lobby"
solo_total="$total"
cpu_report "$total" "$(cpu_share "${node_pid[solo]}" "$solo_cpu" "$started")"
stop_all

awk -v f="$fleet_total" -v s="$solo_total" 'BEGIN {
  if (s > 0) printf "ratio: %.2f (two nodes %.1f frames/s / one node %.1f frames/s; target >= 1.7)\n", f / s, f, s
  else print "ratio: none (the one-node run measured nothing)" }'
