#!/usr/bin/env bash
# Overhead of the service against the CLI on the same small meshes, measured in the same run;
# prints numbers and ratios, no pass/fail.
#   server/bench/service_overhead.sh BUILD_DIR [MESH_DIR] [N] [CLIENTS]
# 1. Latency: N sequential `unfold MESH -o out` versus N sequential `POST /v1/parameterize` with
#    curl, one worker (the service pays HTTP, multipart parsing, the queue hop and encoding; the
#    CLI pays process start and file I/O). Mean milliseconds and the ratio service / CLI.
# 2. Throughput: N runs of cat_head.obj by CLIENTS concurrent curl clients against a server with
#    --workers CLIENTS, versus N CLI processes CLIENTS at a time (xargs -P); jobs per second and
#    the ratio. With `wrk` installed, also its requests per second for raw-body POSTs over
#    keep-alive connections (no curl process per request).
set -euo pipefail

BUILD="$(cd "${1:?usage: service_overhead.sh BUILD_DIR [MESH_DIR] [N] [CLIENTS]}" && pwd)"
MESHES="${2:-$(cd "$(dirname "$0")/../../.." && pwd)/shared/meshes}"
N="${3:-20}"
CLIENTS="${4:-$(nproc)}"
WORK="$(mktemp -d)"
PIDS=()
trap 'for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$WORK"' EXIT

# shellcheck source=common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

# The glTF row uses a GLB made from cat_head by the service itself.
start_server "$BUILD/bin/unfold-server" "$WORK/server.log" --workers 1
BASE="http://127.0.0.1:$PORT"
curl -sS -f -o "$WORK/cat_head.glb" -F "mesh=@$MESHES/disk/cat_head.obj" "$BASE/v1/parameterize?format=glb"

echo "Latency, $N sequential runs each, one worker:"
printf '%-18s %10s %12s %8s\n' mesh cli_ms service_ms ratio
for path in "$MESHES/disk/cat_head.obj" "$MESHES/disk/grid.off" "$MESHES/disk/hemisphere.obj" \
            "$MESHES/disk/planexy.off" "$WORK/cat_head.glb"; do
  [[ -f "$path" ]] || continue
  out="$WORK/cli.obj"
  [[ "$path" == *.glb ]] && out="$WORK/cli.glb"
  t0=$(now_ms)
  for _ in $(seq "$N"); do "$BUILD/bin/unfold" "$path" -o "$out" --quiet >/dev/null; done
  t1=$(now_ms)
  for _ in $(seq "$N"); do
    curl -sS -f -o "$WORK/svc.out" -F "mesh=@$path" "$BASE/v1/parameterize"
  done
  t2=$(now_ms)
  awk -v a="$t0" -v b="$t1" -v c="$t2" -v n="$N" -v m="$(basename "$path")" \
    'BEGIN { cli = (b - a) / n; svc = (c - b) / n; printf "%-18s %10.2f %12.2f %8.2f\n", m, cli, svc, svc / cli }'
done

start_server "$BUILD/bin/unfold-server" "$WORK/pool.log" --workers "$CLIENTS" --queue 1000
BASE="http://127.0.0.1:$PORT"
CAT="$MESHES/disk/cat_head.obj"
echo
echo "Throughput, $N runs of cat_head.obj, $CLIENTS at a time ($CLIENTS workers):"
t0=$(now_ms)
seq "$N" | xargs -P "$CLIENTS" -I{} "$BUILD/bin/unfold" "$CAT" -o "$WORK/tp_{}.obj" --quiet >/dev/null
t1=$(now_ms)
seq "$N" | xargs -P "$CLIENTS" -I{} curl -sS -f -o "$WORK/tps_{}.obj" -F "mesh=@$CAT" "$BASE/v1/parameterize"
t2=$(now_ms)
awk -v a="$t0" -v b="$t1" -v c="$t2" -v n="$N" \
  'BEGIN { cli = n / ((b - a) / 1000); svc = n / ((c - b) / 1000);
           printf "%-18s %10s %12s %8s\n%-18s %10.1f %12.1f %8.2f\n", "", "cli_jobs/s", "service_jobs/s", "ratio", "cat_head.obj", cli, svc, svc / cli }'
if command -v wrk >/dev/null; then
  cat >"$WORK/post.lua" <<LUA
wrk.method = "POST"
wrk.headers["Content-Type"] = "model/obj"
local f = assert(io.open("$CAT", "rb"))
wrk.body = f:read("*a")
f:close()
LUA
  echo
  echo "wrk, 10 s, $CLIENTS connections, raw-body POST /v1/parameterize of cat_head.obj:"
  wrk -t "$CLIENTS" -c "$CLIENTS" -d 10s -s "$WORK/post.lua" "$BASE/v1/parameterize" |
    grep -E 'Requests/sec|Latency|requests in'
fi
