#!/usr/bin/env bash
# Throughput of the Redis Streams replicas (--redis) against the in-process queue, measured in the
# same run on the same batch; prints jobs/s and ratios, no pass/fail.
#   server/bench/redis_throughput.sh BUILD_DIR [MESH_DIR] [N] [CLIENTS] [ROUNDS]
# The batch: N small synchronous jobs (POST /v1/parameterize, cat_head.obj and hemisphere.obj
# alternating, a few milliseconds of solve each: the case where a queue's overhead shows most),
# CLIENTS concurrent curl clients. Three set-ups:
#   in-process    one replica (--role all, the default queue), --workers 2
#   redis-all     one replica --role all --workers 2 on Redis: the Redis round trips alone
#   redis-split   one --role api replica and two --role worker replicas of --workers 1 each
# redis-server runs on a free loopback port in a temporary folder, AOF on (appendfsync everysec,
# the documented production setting). The rounds alternate the three; every result is compared
# with the in-process one (the "differing" column counts those of the last round that differ).
set -euo pipefail

BUILD="$(cd "${1:?usage: redis_throughput.sh BUILD_DIR [MESH_DIR] [N] [CLIENTS]}" && pwd)"
MESHES="${2:-$(cd "$(dirname "$0")/../../tests/data" && pwd)}"
N="${3:-200}"
CLIENTS="${4:-8}"
ROUNDS="${5:-3}"
WORK="$(mktemp -d)"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
# shellcheck source=common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
wait_ready() {  # wait_ready PORT: /readyz 200 (Redis reached)
  for _ in $(seq 200); do
    [[ "$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$1/readyz")" == 200 ]] && return 0
    sleep 0.05
  done
  echo "replica on port $1 not ready" >&2
  exit 1
}

RPORT="$(free_port)"
redis-server --port "$RPORT" --bind 127.0.0.1 --dir "$WORK" --appendonly yes \
  --appendfsync everysec --save "" --maxmemory-policy noeviction --daemonize no \
  >"$WORK/redis.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do redis-cli -p "$RPORT" ping >/dev/null 2>&1 && break; sleep 0.05; done
REDIS="redis://127.0.0.1:$RPORT"

MESH_A="$MESHES/disk/cat_head.obj"
MESH_B="$MESHES/disk/hemisphere.obj"
# run_batch PORT NAME -> jobs/s on stdout; results in $WORK/NAME_i.obj
run_batch() {
  local port="$1" name="$2" t0 t1
  # warm-up: one of each
  curl -sS -f -o /dev/null -F "mesh=@$MESH_A" "http://127.0.0.1:$port/v1/parameterize"
  curl -sS -f -o /dev/null -F "mesh=@$MESH_B" "http://127.0.0.1:$port/v1/parameterize"
  t0=$(now_ms)
  seq "$N" | xargs -P "$CLIENTS" -I{} sh -c '
    i=$1; if [ $((i % 2)) -eq 0 ]; then m="$2"; else m="$3"; fi
    curl -sS -f -o "$4/$5_$i.obj" -F "mesh=@$m" "http://127.0.0.1:$6/v1/parameterize"' \
    _ {} "$MESH_A" "$MESH_B" "$WORK" "$name" "$port"
  t1=$(now_ms)
  awk -v a="$t0" -v b="$t1" -v n="$N" 'BEGIN { printf "%.1f", n / ((b - a) / 1000) }'
}
same_as() {  # same_as NAME: results identical to the in-process ones
  local diff=0
  for i in $(seq "$N"); do cmp -s "$WORK/local_$i.obj" "$WORK/$1_$i.obj" || diff=$((diff + 1)); done
  echo "$diff"
}

start_server "$BUILD/bin/unfold-server" "$WORK/local.log" --workers 2 --queue 10000
P_LOCAL="$PORT"
start_server "$BUILD/bin/unfold-server" "$WORK/all.log" --workers 2 --queue 10000 --redis "$REDIS" --redis-prefix all
P_ALL="$PORT"
start_server "$BUILD/bin/unfold-server" "$WORK/api.log" --queue 10000 --redis "$REDIS" --redis-prefix split --role api
P_SPLIT="$PORT"
start_server "$BUILD/bin/unfold-server" "$WORK/w1.log" --workers 1 --redis "$REDIS" --redis-prefix split --role worker
start_server "$BUILD/bin/unfold-server" "$WORK/w2.log" --workers 1 --redis "$REDIS" --redis-prefix split --role worker
wait_ready "$P_ALL"
wait_ready "$P_SPLIT"

# Rounds interleave the set-ups so that the machine's drift hits them alike; the median of each.
median() { tr ' ' '\n' | sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
L=() A=() S=()
for round in $(seq "$ROUNDS"); do
  L+=("$(run_batch "$P_LOCAL" local)")
  A+=("$(run_batch "$P_ALL" all)")
  S+=("$(run_batch "$P_SPLIT" split)")
done
LOCAL=$(echo "${L[*]}" | median)
ALL=$(echo "${A[*]}" | median)
SPLIT=$(echo "${S[*]}" | median)

echo "Throughput, $N synchronous jobs a round (cat_head.obj / hemisphere.obj alternating), $CLIENTS clients,"
echo "2 solver threads in all, median of $ROUNDS rounds (each round: ${L[*]} / ${A[*]} / ${S[*]} jobs/s):"
printf '%-40s %10s %10s %12s\n' setup jobs/s "vs local" "differing"
printf '%-40s %10s %10s %12s\n' "in-process, 1 replica --workers 2" "$LOCAL" "1.00" "-"
for row in "redis, 1 replica --role all --workers 2:$ALL:all" \
           "redis, 1 api + 2 workers --workers 1:$SPLIT:split"; do
  IFS=: read -r label rate name <<<"$row"
  awk -v l="$label" -v r="$rate" -v base="$LOCAL" -v d="$(same_as "$name")" \
    'BEGIN { printf "%-40s %10.1f %10.2f %12d\n", l, r, r / base, d }'
done
awk -v base="$LOCAL" -v a="$ALL" -v s="$SPLIT" 'BEGIN {
  printf "Redis overhead on small jobs: %.1f%% (1 replica), %.1f%% (api + 2 workers)\n",
         (base / a - 1) * 100, (base / s - 1) * 100 }'
