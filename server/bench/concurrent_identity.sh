#!/usr/bin/env bash
# concurrent_identity.sh BUILD_DIR MESH [N] [SERVER FLAGS...]: submits N (default 20) jobs of MESH
# at once to a fresh unfold-server (free loopback port) and prints how many results are
# byte-identical to the CLI's result for the same mesh, e.g.
#   server/bench/concurrent_identity.sh build ../shared/meshes/disk/woody.obj 20 --workers 2
#   LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-serial \
#     server/bench/concurrent_identity.sh build ../shared/meshes/disk/woody.obj 20 --concurrent-solves 1
# (the second: concurrent solves forced on the serial BLAS, which is not thread-safe).
set -euo pipefail
BUILD="$(cd "$1" && pwd)"; MESH="$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"; N="${3:-20}"
shift $(($# >= 3 ? 3 : 2))
WORK="$(mktemp -d)"
SERVER_PID=""
cleanup() { [[ -n "$SERVER_PID" ]] && kill "$SERVER_PID" 2>/dev/null; rm -rf "$WORK"; }
trap cleanup EXIT
ext="${MESH##*.}"; [[ "$ext" == off ]] && ext=obj
OPENBLAS_NUM_THREADS=1 "$BUILD/bin/unfold" "$MESH" -o "$WORK/cli.$ext" --quiet >/dev/null
"$BUILD/bin/unfold-server" --port 0 "$@" >"$WORK/log" 2>&1 &
SERVER_PID=$!
PORT=""
for _ in $(seq 200); do
  PORT="$(grep -m1 '"msg":"listening"' "$WORK/log" 2>/dev/null | jq -r .port || true)"
  [[ -n "$PORT" ]] && break
  sleep 0.05
done
[[ -n "$PORT" ]] || { echo "server did not start"; cat "$WORK/log"; exit 1; }
BASE="http://127.0.0.1:$PORT"
subs=()
for i in $(seq "$N"); do
  curl -sS --max-time 60 -o "$WORK/sub$i.json" -F "mesh=@$MESH" "$BASE/v1/jobs" &
  subs+=($!)
done
wait "${subs[@]}"
same=0
for i in $(seq "$N"); do
  id="$(jq -r .id "$WORK/sub$i.json")"
  for _ in $(seq 1200); do
    st="$(curl -sS --max-time 10 "$BASE/v1/jobs/$id" | jq -r .status)"
    [[ "$st" == succeeded || "$st" == failed || "$st" == canceled ]] && break
    sleep 0.1
  done
  curl -sS --max-time 60 -o "$WORK/res$i" "$BASE/v1/jobs/$id/result"
  cmp -s "$WORK/res$i" "$WORK/cli.$ext" && same=$((same + 1))
done
echo "$(basename "$MESH"): $same of $N identical to the CLI's result; solver pool: $(grep -m1 '"msg":"listening"' "$WORK/log" | jq -c .solver_pool)"
