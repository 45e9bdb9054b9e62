#!/usr/bin/env bash
# The page on a large result (issue 19: "large results stay responsive"): a 708 x 708 grid disc
# (999,698 faces) solved with preset lscm, then opened in the page at /#job=<id> in headless
# Chromium (SwiftShader: CPU WebGL, a pessimistic stand-in for a GPU). Prints how long until both
# views are drawn, the main thread's long tasks (> 50 ms) meanwhile, and the time to switch the
# 3D view to a heat map.
#   server/bench/page_large.sh [BUILD_DIR]      (default build)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:-$ROOT/build}"
source "$ROOT/server/bench/common.sh"
PIDS=()
WORK="$(mktemp -d)"
trap 'kill "${PIDS[@]}" 2>/dev/null || true; rm -rf "$WORK"' EXIT

python3 - "$WORK/grid.obj" <<'PY'
import math, sys
n = 708
with open(sys.argv[1], "w") as f:
    for j in range(n):
        for i in range(n):
            x, y = i / (n - 1) * 2 - 1, j / (n - 1) * 2 - 1
            f.write("v %.6f %.6f %.6f\n" % (x, y, 0.3 * math.sin(2 * x) * math.cos(2 * y)))
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i + 1
            f.write("f %d %d %d\nf %d %d %d\n" % (a, a + 1, a + n + 1, a, a + n + 1, a + n))
PY
start_server "$BUILD/bin/unfold-server" "$WORK/server.log" --workers 2
BASE="http://127.0.0.1:$PORT"
ID="$(curl -sf -F mesh=@"$WORK/grid.obj" -F 'options={"preset":"lscm"}' "$BASE/v1/jobs" | jq -r .id)"
for _ in $(seq 300); do
  STATUS="$(curl -sf "$BASE/v1/jobs/$ID" | jq -r .status)"
  [[ "$STATUS" == succeeded || "$STATUS" == failed ]] && break
  sleep 1
done
[[ "$STATUS" == succeeded ]] || { echo "job $ID: $STATUS" >&2; exit 1; }
node "$ROOT/server/bench/page_large.mjs" "$BASE/" "$ID"
