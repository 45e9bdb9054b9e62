#!/usr/bin/env bash
# Peak memory of unfold-server for one upload (issue 21): starts the server on a free loopback
# port with one worker, uploads MESH as a raw body (POST /v1/jobs), waits for the job, and prints
# the job's own figures (memory.peak_bytes: the worker thread's allocations during the job;
# memory.decode_peak_bytes: the request thread's during the decode; the estimate the admission
# check used) and the whole process's peak RSS (VmHWM of /proc/PID/status: the idle server, the
# body httplib read, the decode and the job), each also per face.
#
#   bench/server_memory.sh MESH [PRESET]            (PRESET: abf_like (default), lscm, ...)
#   SERVER=/path/to/unfold-server bench/server_memory.sh MESH lscm
#
# Environment: SERVER (default <repo>/build/bin/unfold-server), TIMEOUT seconds for the job
# (default 600).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SERVER="${SERVER:-$ROOT/build/bin/unfold-server}"
TIMEOUT="${TIMEOUT:-600}"
MESH="${1:?usage: bench/server_memory.sh MESH [PRESET]}"
PRESET="${2:-abf_like}"
for tool in curl jq; do
  command -v "$tool" >/dev/null || { echo "server_memory.sh: $tool missing" >&2; exit 1; }
done
[[ -x "$SERVER" ]] || { echo "server_memory.sh: $SERVER missing (build the tree first)" >&2; exit 1; }

WORK="$(mktemp -d)"
PID=""
cleanup() {
  [[ -n "$PID" ]] && kill "$PID" 2>/dev/null && wait "$PID" 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT

"$SERVER" --port 0 --workers 1 --max-upload-mb 128 --job-timeout-s "$TIMEOUT" \
  >"$WORK/log" 2>"$WORK/stderr" &
PID=$!
PORT=""
for _ in $(seq 100); do
  PORT="$(grep -m1 '"msg":"listening"' "$WORK/log" 2>/dev/null | jq -r .port 2>/dev/null || true)"
  [[ -n "$PORT" ]] && break
  sleep 0.1
done
[[ -n "$PORT" ]] || { echo "server_memory.sh: the server did not start" >&2; cat "$WORK/stderr" >&2; exit 1; }
hwm() { awk '/^VmHWM/ {print $2 * 1024}' "/proc/$PID/status"; }
idle="$(hwm)"

faces="$(grep -c '^f ' "$MESH" || true)"
bytes="$(stat -c %s "$MESH")"
options="$(jq -rn --arg p "$PRESET" '{preset: $p} | tojson | @uri')"
job="$(curl -sS --fail-with-body -X POST -H 'Content-Type: model/obj' \
  --data-binary @"$MESH" "http://127.0.0.1:$PORT/v1/jobs?options=$options")"
id="$(jq -r .id <<<"$job")"
deadline=$((SECONDS + TIMEOUT))
status=""
while ((SECONDS < deadline)); do
  doc="$(curl -sS "http://127.0.0.1:$PORT/v1/jobs/$id")"
  status="$(jq -r .status <<<"$doc")"
  [[ "$status" == succeeded || "$status" == failed || "$status" == canceled ]] && break
  sleep 0.5
done
peak="$(hwm)"
python3 - "$doc" "$MESH" "$PRESET" "$faces" "$bytes" "$idle" "$peak" <<'PY'
import json, sys
doc = json.loads(sys.argv[1])
mesh, preset = sys.argv[2], sys.argv[3]
faces, size, idle, peak = (int(x) for x in sys.argv[4:8])
m = doc.get("memory", {})
def row(name, v):
    if v is None:
        return "| %s | - | - |" % name
    return "| %s | %.3f | %.0f |" % (name, v / 1e9, v / max(faces, 1))
print("mesh %s (%d faces, %d bytes), preset %s, job %s" % (mesh, faces, size, preset, doc.get("status")))
print("| figure | GB | bytes per face |")
print("|---|---:|---:|")
print(row("process peak RSS (VmHWM)", peak))
print(row("process RSS before the upload", idle))
print(row("job: worker's allocations (memory.peak_bytes)", m.get("peak_bytes")))
print(row("decode: request thread's allocations (memory.decode_peak_bytes)", m.get("decode_peak_bytes")))
print(row("admission estimate (memory.estimate_bytes)", m.get("estimate_bytes")))
PY
[[ "$status" == succeeded ]]
