#!/usr/bin/env bash
# Load figures for unfold-server (a benchmark, not a test): requests per second and p50 / p99
# latency measured with wrk on loopback, without and then with 200 slow-header + 40 slow-body
# connections held open (server/bench/slow_clients.py):
#   - GET /healthz and GET /v1/jobs, wrk -c50 (keep-alive);
#   - POST /v1/parameterize of cat_head.obj (a small synchronous job), wrk -c8.
#   server/bench/load.sh BUILD_DIR [MESH_DIR] [SECONDS]
# BASELINE_BIN=path/to/another/unfold-server runs the same against it in the same run (e.g. a
# build of an earlier commit) and prints the ratios new / baseline.
# Needs wrk (Debian: apt-get install wrk), jq and python3.
set -euo pipefail

BUILD="$(cd "${1:?usage: load.sh BUILD_DIR [MESH_DIR] [SECONDS]}" && pwd)"
HERE="$(cd "$(dirname "$0")" && pwd)"
MESHES="${2:-$(cd "$HERE/../../.." && pwd)/shared/meshes}"
SECONDS_EACH="${3:-10}"
for tool in wrk jq python3; do
  command -v "$tool" >/dev/null || { echo "load.sh: needs $tool (apt-get install $tool)" >&2; exit 1; }
done
WORK="$(mktemp -d)"
PIDS=()
trap 'for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$WORK"' EXIT

cat >"$WORK/post.lua" <<LUA
local f = io.open("$MESHES/disk/cat_head.obj", "rb")
wrk.method = "POST"
wrk.body = f:read("*a")
f:close()
wrk.headers["Content-Type"] = "model/obj"
LUA

# shellcheck source=common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

# run_wrk NAME CONNECTIONS URL [ARGS] -> prints "NAME req/s p50 p99 errors"
run_wrk() {
  local name="$1" conns="$2" url="$3"
  shift 3
  wrk -t2 -c"$conns" -d"${SECONDS_EACH}s" --timeout 10s --latency "$@" "$url" >"$WORK/wrk.txt" 2>&1 || true
  local rps p50 p99 errors
  rps="$(awk '/^Requests\/sec:/ {print $2}' "$WORK/wrk.txt")"
  p50="$(awk '$1 == "50%" {print $2}' "$WORK/wrk.txt")"
  p99="$(awk '$1 == "99%" {print $2}' "$WORK/wrk.txt")"
  errors="$(awk '/Socket errors|Non-2xx/ {printf "%s ", $0}' "$WORK/wrk.txt")"
  printf "%-34s %10s %10s %10s  %s\n" "$name" "${rps:-0}" "${p50:--}" "${p99:--}" "${errors:-}"
  echo "$name ${rps:-0}" >>"$WORK/rps-$LABEL.txt"
}

measure() {  # measure LABEL BIN
  LABEL="$1"
  start_server "$2" "$WORK/server-$1.log" --workers 2
  local base="http://127.0.0.1:$PORT"
  echo "== $1 ($2)"
  printf "%-34s %10s %10s %10s\n" "case" "req/s" "p50" "p99"
  run_wrk "healthz c50" 50 "$base/healthz"
  run_wrk "GET /v1/jobs c50" 50 "$base/v1/jobs"
  run_wrk "sync cat_head.obj c8" 8 "$base/v1/parameterize" -s "$WORK/post.lua"
  python3 "$HERE/slow_clients.py" "$PORT" $((3 * SECONDS_EACH + 8)) 200 40 >"$WORK/slow.txt" &
  local slow=$!
  sleep 3
  run_wrk "healthz c50, 240 slow clients" 50 "$base/healthz"
  run_wrk "GET /v1/jobs c50, 240 slow clients" 50 "$base/v1/jobs"
  run_wrk "sync c8, 240 slow clients" 8 "$base/v1/parameterize" -s "$WORK/post.lua"
  wait "$slow" || true
  cat "$WORK/slow.txt"
  kill "$SERVER" 2>/dev/null || true
  wait "$SERVER" 2>/dev/null || true
}

echo "# $(nproc) cores, ${SECONDS_EACH} s per case, wrk -t2"
measure new "$BUILD/bin/unfold-server"
if [[ -n "${BASELINE_BIN:-}" ]]; then
  measure baseline "$BASELINE_BIN"
  echo "== ratio new / baseline (req/s)"
  join -j1 <(sed 's/ \([0-9.]*\)$/|\1/' "$WORK/rps-new.txt" | sort) \
    <(sed 's/ \([0-9.]*\)$/|\1/' "$WORK/rps-baseline.txt" | sort) -t'|' |
    awk -F'|' '{ printf "%-34s %s\n", $1, ($3 > 0 ? sprintf("%.2fx", $2 / $3) : "baseline 0 req/s") }'
fi
