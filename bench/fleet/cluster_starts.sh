#!/usr/bin/env bash
# scripts/cluster started N times in a row (default 20): each time the fleet
# must come up, a kill -9 of its second node must leave nginx and the other
# two nodes answering /healthz, and the killed node must answer again (its
# supervisor restarts it after 2 s); prints how long each took to come back.
# Exits 1 unless every run passes.
#
#   bench/fleet/cluster_starts.sh [RUNS] [PORT]
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
runs="${1:-20}" port="${2:-9300}"
ok=0
for i in $(seq "$runs"); do
  st="$(mktemp -d)"
  scripts/cluster --port "$port" --state "$st" >"$st/out" 2>"$st/err" &
  cpid=$!
  up=0
  for _ in $(seq 600); do grep -q "^admin token:" "$st/out" && { up=1; break; }; sleep 0.1; done
  if ((up == 0)); then
    echo "run $i: no fleet"; tail -5 "$st/err"; kill -TERM $cpid; wait $cpid; rm -rf "$st"; continue
  fi
  ports=$(grep -o 'rc[123] on 127.0.0.1:[0-9]*' "$st/err" | grep -o '[0-9]*$')
  victim_port=$(echo "$ports" | sed -n 2p)
  vpid=$(pgrep -f -- "--port $victim_port " | head -1)
  t0=$(date +%s.%N)
  kill -9 "$vpid"
  others=1
  for p in $(echo "$ports" | sed -n '1p;3p'); do curl -fsS -m 2 http://127.0.0.1:$p/healthz >/dev/null || others=0; done
  curl -fsS -m 2 "http://127.0.0.1:$port/healthz" >/dev/null || others=0
  back=0
  for _ in $(seq 100); do curl -fsS -m 1 http://127.0.0.1:$victim_port/healthz >/dev/null 2>&1 && { back=1; break; }; sleep 0.1; done
  t1=$(date +%s.%N)
  echo "run $i: fleet up, others serving=$others, killed node back=$back after $(awk "BEGIN{printf \"%.2f\", $t1-$t0}") s"
  ((others && back)) && ok=$((ok+1))
  kill -TERM $cpid; wait $cpid 2>/dev/null
  rm -rf "$st"
  sleep 0.5
done
echo "$ok of $runs runs: fleet up, two nodes serving through a kill -9, the killed node back"
((ok == runs))
