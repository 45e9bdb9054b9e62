#!/usr/bin/env bash
# Overhead of the service against the CLI on the same small meshes: N sequential runs of
# `unfold MESH -o out.obj` versus N sequential `POST /v1/parameterize` with curl (the service's
# cost includes HTTP, multipart parsing, the queue hop and encoding; the CLI's includes process
# start and file I/O). Prints per-mesh mean milliseconds and the ratio service / CLI, measured in
# the same script run; no pass/fail.
#   server/bench/service_overhead.sh BUILD_DIR [MESH_DIR] [N]
set -euo pipefail

BUILD="${1:?usage: service_overhead.sh BUILD_DIR [MESH_DIR] [N]}"
MESHES="${2:-$(cd "$(dirname "$0")/../../.." && pwd)/shared/meshes}"
N="${3:-20}"
WORK="$(mktemp -d)"
"$BUILD/bin/unfold-server" --port 0 --workers 1 >"$WORK/server.log" 2>&1 &
PID=$!
trap 'kill "$PID" 2>/dev/null || true; rm -rf "$WORK"' EXIT
for _ in $(seq 100); do
  PORT="$(grep -m1 '"msg":"listening"' "$WORK/server.log" 2>/dev/null | jq -r .port 2>/dev/null || true)"
  [[ -n "$PORT" ]] && break
  sleep 0.05
done

now_ms() { date +%s%N | awk '{printf "%.3f", $1 / 1e6}'; }
printf '%-16s %10s %12s %8s\n' mesh cli_ms service_ms ratio
for mesh in disk/cat_head.obj disk/grid.off disk/hemisphere.obj disk/planexy.off; do
  path="$MESHES/$mesh"
  [[ -f "$path" ]] || continue
  t0=$(now_ms)
  for _ in $(seq "$N"); do "$BUILD/bin/unfold" "$path" -o "$WORK/cli.obj" --quiet >/dev/null; done
  t1=$(now_ms)
  for _ in $(seq "$N"); do
    curl -sS -f -o "$WORK/svc.obj" -F "mesh=@$path" "http://127.0.0.1:$PORT/v1/parameterize"
  done
  t2=$(now_ms)
  awk -v a="$t0" -v b="$t1" -v c="$t2" -v n="$N" -v m="$(basename "$mesh")" \
    'BEGIN { cli = (b - a) / n; svc = (c - b) / n; printf "%-16s %10.2f %12.2f %8.2f\n", m, cli, svc, svc / cli }'
done
