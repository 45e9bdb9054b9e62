#!/usr/bin/env bash
# Integration test of unfold-server: starts the real binary on a free loopback port (--port 0,
# the port read back from the "listening" log line) and talks to it with real curl.
#   server_test.sh SERVER_BIN SOURCE_DIR MESH_DIR [CPP_CLIENT_BIN]
# Self-terminating: every curl has a timeout, every poll a deadline, and the servers are killed
# (by their pid) on exit.
set -uo pipefail

BIN="$1"; SRC="$2"; MESHES="$3"; CPP_CLIENT="${4:-}"
WORK="$(mktemp -d)"
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill -9 "$pid" 2>/dev/null || true; done
  rm -rf "$WORK"
}
trap cleanup EXIT

FAILURES=0
pass() { echo "ok   - $*"; }
fail() { echo "FAIL - $*"; FAILURES=$((FAILURES + 1)); }
check() {  # check NAME EXPECTED ACTUAL
  if [[ "$2" == "$3" ]]; then pass "$1"; else fail "$1: expected '$2', got '$3'"; fi
}

CURL=(curl -sS --max-time 20)
CAT="$MESHES/disk/cat_head.obj"
BIG="$MESHES/disk/maze.obj"
# A slow job (for cancel / queue / shutdown tests): many L-BFGS iterations on the largest disc.
SLOW_OPTIONS='{"solver": {"algorithm": "lbfgs", "max_iterations": 100000, "tolerance": 1e-15}}'

# start_server LOG ARGS... -> sets PORT and SERVER_PID
start_server() {
  local log="$1"; shift
  "$BIN" --port 0 "$@" >"$log" 2>"$log.stderr" &
  SERVER_PID=$!
  PIDS+=("$SERVER_PID")
  PORT=""
  for _ in $(seq 100); do
    PORT="$(grep -m1 '"msg":"listening"' "$log" 2>/dev/null | jq -r .port 2>/dev/null || true)"
    [[ -n "$PORT" && "$PORT" != "null" ]] && return 0
    sleep 0.05
  done
  echo "server did not start:"; cat "$log" "$log.stderr"; exit 1
}

# request METHOD URL [curl args...] -> STATUS, CTYPE, BODY (file $WORK/body), HEADERS ($WORK/headers)
request() {
  local method="$1" url="$2"; shift 2
  STATUS="$("${CURL[@]}" -X "$method" -o "$WORK/body" -D "$WORK/headers" -w '%{http_code}' "$@" "$url")"
  CTYPE="$(grep -i '^content-type:' "$WORK/headers" | tail -1 | cut -d' ' -f2- | tr -d '\r')"
  BODY="$(tr -d '\0' <"$WORK/body")"
}

# validate NAME SCHEMA: the last body against proto/schemas/SCHEMA.schema.json (when the
# Python jsonschema package is there; skipped otherwise).
validate() {
  python3 "$SRC/tests/server/validate_json.py" "$SRC/proto/schemas" "$2" "$WORK/body"
  case $? in 0) pass "$1: matches $2.schema.json" ;; 77) ;; *) fail "$1: does not match $2.schema.json" ;; esac
}

expect_problem() {  # expect_problem NAME STATUS  (after request)
  check "$1: status" "$2" "$STATUS"
  check "$1: problem+json" "application/problem+json" "$CTYPE"
  check "$1: problem status field" "$2" "$(jq -r .status <<<"$BODY" 2>/dev/null)"
  validate "$1" problem
}

# wait_final URL_BASE ID SECONDS -> STATUS_FINAL
wait_final() {
  local base="$1" id="$2" deadline=$((SECONDS + $3))
  JOB_STATUS=""
  while ((SECONDS < deadline)); do
    JOB_STATUS="$("${CURL[@]}" "$base/v1/jobs/$id" | jq -r .status)"
    case "$JOB_STATUS" in succeeded | failed | canceled | null | "") return 0 ;; esac
    sleep 0.1
  done
}

wait_status() {  # wait_status BASE ID WANTED SECONDS
  local deadline=$((SECONDS + $4))
  while ((SECONDS < deadline)); do
    [[ "$("${CURL[@]}" "$1/v1/jobs/$2" | jq -r .status)" == "$3" ]] && return 0
    sleep 0.05
  done
  return 1
}

# ---------------------------------------------------------------- flags
"$BIN" --help >/dev/null; check "--help exits 0" 0 "$?"
"$BIN" --port nope >/dev/null 2>&1; check "bad flag value exits 2" 2 "$?"
UNFOLD_WORKERS=x "$BIN" >/dev/null 2>&1; check "bad environment value exits 2" 2 "$?"

# ---------------------------------------------------------------- main server
start_server "$WORK/server.log" --workers 2 --queue 32 --max-upload-mb 1 --job-timeout-s 60 \
  --cors-origins http://example.test
BASE="http://127.0.0.1:$PORT"
echo "# server on $BASE"

request GET "$BASE/healthz"; check "healthz" 200 "$STATUS"
request GET "$BASE/readyz"; check "readyz" 200 "$STATUS"
request GET "$BASE/v1/openapi.json"
check "openapi.json" "3.1.0" "$(jq -r .openapi <<<"$BODY")"
request GET "$BASE/v1/capabilities"
check "capabilities lists obj" "true" "$(jq '.input_formats | index("obj") != null' <<<"$BODY")"

# Async job: multipart submit, poll, download.
python3 "$SRC/proto/assemble.py" --check && pass "proto/openapi.json up to date" || fail "proto/openapi.json out of date"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F "options=<$SRC/proto/examples/options.json"
check "submit: 202" 202 "$STATUS"
validate "submit" job
LOCATION="$(grep -i '^location:' "$WORK/headers" | cut -d' ' -f2 | tr -d '\r')"
ID="$(jq -r .id <<<"$BODY")"
check "submit: Location" "/v1/jobs/$ID" "$LOCATION"
check "submit: job status" "true" "$(jq '.status == "queued" or .status == "running"' <<<"$BODY")"
wait_final "$BASE" "$ID" 20
check "job succeeded" succeeded "$JOB_STATUS"
request GET "$BASE/v1/jobs/$ID"
check "job has stats.faces" 248 "$(jq .stats.faces <<<"$BODY")"
validate "succeeded job" job
check "job has timestamps" "true" "$(jq '.created_at != null and .started_at != null and .finished_at != null' <<<"$BODY")"
request GET "$BASE/v1/jobs/$ID/result"
check "result: 200" 200 "$STATUS"
check "result: model/obj" "model/obj" "$CTYPE"
check "result: one vt per vertex" 131 "$(grep -c '^vt ' "$WORK/body")"
request GET "$BASE/v1/jobs/$ID/result?format=ply"
check "result as ply" "ply" "$(head -c 3 "$WORK/body")"
request GET "$BASE/v1/jobs/$ID/stats"
check "stats: termination" "true" "$(jq 'has("termination") and has("qc_mean")' <<<"$BODY")"
validate "stats" stats
request GET "$BASE/v1/jobs/$ID/events"
check "events: final job event" "true" "$(grep '^data: ' "$WORK/body" | tail -1 | cut -c7- | jq '.status == "succeeded"')"

# Raw body with a Content-Type and options in the query; OFF input gives an OBJ result.
request POST "$BASE/v1/jobs?options=%7B%22preset%22%3A%22lscm%22%7D" \
  -H "Content-Type: model/x-off" --data-binary "@$MESHES/disk/grid.off"
check "raw submit: 202" 202 "$STATUS"
RAW_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$RAW_ID" 20
check "raw job succeeded" succeeded "$JOB_STATUS"
request GET "$BASE/v1/jobs/$RAW_ID/result"
check "raw result: obj with vt" 145 "$(grep -c '^vt ' "$WORK/body")"

# Synchronous.
request POST "$BASE/v1/parameterize" -H "Content-Type: model/obj" --data-binary "@$CAT"
check "sync: 200" 200 "$STATUS"
check "sync: vt lines" 131 "$(grep -c '^vt ' "$WORK/body")"
request POST "$BASE/v1/parameterize" -F "mesh=@$MESHES/closed/sphere.obj"
expect_problem "sync: not a disc" 422

# 20 concurrent jobs: all succeed, each result byte-identical to the CLI's.
CLI="$(dirname "$BIN")/unfold"
if [[ -x "$CLI" ]]; then
  "$CLI" "$CAT" -o "$WORK/cli.obj" --quiet >/dev/null
  SUBMITS=()
  for i in $(seq 20); do
    "${CURL[@]}" -o "$WORK/sub$i.json" -F "mesh=@$CAT" "$BASE/v1/jobs" &
    SUBMITS+=($!)
  done
  wait "${SUBMITS[@]}"
  SAME=0
  for i in $(seq 20); do
    id="$(jq -r .id "$WORK/sub$i.json")"
    wait_final "$BASE" "$id" 30
    [[ "$JOB_STATUS" == succeeded ]] || continue
    "${CURL[@]}" -o "$WORK/res$i.obj" "$BASE/v1/jobs/$id/result"
    cmp -s "$WORK/res$i.obj" "$WORK/cli.obj" && SAME=$((SAME + 1))
  done
  check "20 concurrent jobs identical to the CLI's result" 20 "$SAME"
fi

# The curl client example.
if UNFOLD_URL="$BASE" "$SRC/client_examples/curl.sh" "$CAT" "$WORK/curl_out.obj" >"$WORK/curl_stats.json" 2>"$WORK/curl_err"; then
  check "curl.sh: result has vt" 131 "$(grep -c '^vt ' "$WORK/curl_out.obj")"
  check "curl.sh: stats printed" 248 "$(jq .faces "$WORK/curl_stats.json")"
else
  fail "curl.sh exited non-zero: $(cat "$WORK/curl_err")"
fi

# The Python (standard library) and Node (fetch) clients.
if python3 "$SRC/client_examples/python_client.py" "$CAT" "$WORK/py_out.obj" --url "$BASE" >"$WORK/py_stats.json" 2>"$WORK/py_err"; then
  check "python_client: result has vt" 131 "$(grep -c '^vt ' "$WORK/py_out.obj")"
else
  fail "python_client exited non-zero: $(cat "$WORK/py_err")"
fi
if command -v node >/dev/null; then
  if UNFOLD_URL="$BASE" node "$SRC/client_examples/node_client.mjs" "$CAT" "$WORK/node_out.obj" >"$WORK/node_stats.json" 2>"$WORK/node_err"; then
    check "node_client: result has vt" 131 "$(grep -c '^vt ' "$WORK/node_out.obj")"
  else
    fail "node_client exited non-zero: $(cat "$WORK/node_err")"
  fi
fi

if [[ -n "$CPP_CLIENT" && -x "$CPP_CLIENT" ]]; then
  if UNFOLD_URL="$BASE" "$CPP_CLIENT" "$CAT" "$WORK/cpp_out.obj" >"$WORK/cpp_stats.json" 2>"$WORK/cpp_err"; then
    check "cpp client: result has vt" 131 "$(grep -c '^vt ' "$WORK/cpp_out.obj")"
  else
    fail "cpp client exited non-zero: $(cat "$WORK/cpp_err")"
  fi
fi

# Idempotency-Key: same key and payload -> the same job; another payload -> 422.
request POST "$BASE/v1/jobs" -H "Idempotency-Key: k1" -F "mesh=@$CAT"
IDEM_ID="$(jq -r .id <<<"$BODY")"
request POST "$BASE/v1/jobs" -H "Idempotency-Key: k1" -F "mesh=@$CAT"
check "idempotency: same job" "$IDEM_ID" "$(jq -r .id <<<"$BODY")"
request POST "$BASE/v1/jobs" -H "Idempotency-Key: k1" -F "mesh=@$MESHES/disk/grid.off"
expect_problem "idempotency: other payload" 422

# Errors, all problem+json.
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F "options=<$SRC/proto/examples/options-unknown-key.json"
expect_problem "unknown option key" 422
check "unknown option key: names the key" "$(jq -r .key "$SRC/proto/examples/problem-invalid-options.json")" "$(jq -r .key <<<"$BODY")"
check "unknown option key: golden problem" "$(jq -cS 'del(.detail)' "$SRC/proto/examples/problem-invalid-options.json")" "$(jq -cS 'del(.detail)' <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={"solver": {"max_iterations": -3}}'
expect_problem "out-of-range option" 422
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={not json'
expect_problem "options not JSON" 400
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={"pins": [{"vertex": 5000, "uv": [0, 0]}]}'
expect_problem "pin past the last vertex" 422
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' >"$WORK/broken.obj"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/broken.obj"
expect_problem "corrupt mesh" 422
printf 'solid x\nendsolid x\n' >"$WORK/thing.stl"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/thing.stl"
expect_problem "unsupported extension" 415
request POST "$BASE/v1/jobs" -H "Content-Type: image/png" --data-binary "@$CAT"
expect_problem "unsupported media type" 415
request POST "$BASE/v1/jobs" -F "other=@$CAT"
expect_problem "no mesh part" 400
head -c 1200000 /dev/zero | tr '\0' 'x' >"$WORK/big.obj"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/big.obj"
expect_problem "over the upload limit" 413
request POST "$BASE/v1/jobs" -H "Transfer-Encoding: chunked" -H "Content-Type: model/obj" --data-binary "@$CAT"
expect_problem "chunked upload" 411
request GET "$BASE/healthz"; check "healthy after the chunked upload" 200 "$STATUS"
request GET "$BASE/v1/jobs/jdoesnotexist"
expect_problem "unknown job" 404
request GET "$BASE/nope"
expect_problem "unknown path" 404
request DELETE "$BASE/healthz"
expect_problem "wrong method" 405
check "405 has Allow" "1" "$(grep -ci '^allow:' "$WORK/headers")"
request OPTIONS "$BASE/v1/jobs" -H "Origin: http://example.test" -H "Access-Control-Request-Method: POST"
check "CORS preflight" 204 "$STATUS"
check "CORS allow origin" "1" "$(grep -ci '^access-control-allow-origin: http://example.test' "$WORK/headers")"

# A bad job (not a disc) beside a good one: the bad one fails alone.
request POST "$BASE/v1/jobs" -F "mesh=@$MESHES/closed/sphere.obj"
BAD_ID="$(jq -r .id <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT"
GOOD_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$BAD_ID" 20; check "bad job failed" failed "$JOB_STATUS"
request GET "$BASE/v1/jobs/$BAD_ID"
validate "failed job" job
check "bad job: error is a problem" "urn:unfold:problem:not-a-disc" "$(jq -r .error.type <<<"$BODY")"
request GET "$BASE/v1/jobs/$BAD_ID/result"
expect_problem "result of a failed job" 409
wait_final "$BASE" "$GOOD_ID" 20; check "good job beside it succeeded" succeeded "$JOB_STATUS"

# Cancel a long job while it runs; its worker is free again afterwards.
request POST "$BASE/v1/jobs" -F "mesh=@$BIG" -F "options=$SLOW_OPTIONS"
SLOW_ID="$(jq -r .id <<<"$BODY")"
wait_status "$BASE" "$SLOW_ID" running 10 || fail "slow job never ran"
request GET "$BASE/v1/jobs/$SLOW_ID/result"
expect_problem "result while running" 409
request DELETE "$BASE/v1/jobs/$SLOW_ID"
check "cancel: 202" 202 "$STATUS"
wait_final "$BASE" "$SLOW_ID" 10; check "canceled job reported canceled" canceled "$JOB_STATUS"
request POST "$BASE/v1/parameterize" -F "mesh=@$CAT"
check "worker free after cancel" 200 "$STATUS"

request GET "$BASE/metrics"
check "metrics: jobs gauge" "1" "$(grep -c '^unfold_jobs{status="succeeded"}' "$WORK/body")"
check "metrics: chunked rejection counted" "1" "$(grep -c '^unfold_requests_rejected_total{reason="chunked"} 1' "$WORK/body")"

kill -TERM "$SERVER_PID"; wait "$SERVER_PID"; RC=$?
check "SIGTERM: exit 0" 0 "$RC"
grep -q '"msg":"request"' "$WORK/server.log" && pass "JSON access log lines" || fail "no access log"
if jq -e . "$WORK/server.log" >/dev/null; then
  pass "every log line is JSON"
else
  fail "non-JSON log line: $(grep -v '^{' "$WORK/server.log" | head -3)"
fi

# ---------------------------------------------------------------- queue full, SIGTERM mid-job
start_server "$WORK/small.log" --workers 1 --queue 1 --shutdown-grace-s 3 --token s3cret
BASE="http://127.0.0.1:$PORT"
request GET "$BASE/v1/capabilities"
expect_problem "no bearer token" 401
request GET "$BASE/healthz"; check "healthz needs no token" 200 "$STATUS"
CURL+=(-H "Authorization: Bearer s3cret")
request POST "$BASE/v1/jobs" -F "mesh=@$BIG" -F "options=$SLOW_OPTIONS"
A="$(jq -r .id <<<"$BODY")"
wait_status "$BASE" "$A" running 10 || fail "job A never ran"
request POST "$BASE/v1/jobs" -F "mesh=@$BIG" -F "options=$SLOW_OPTIONS"
check "second job queued" 202 "$STATUS"
check "queue position 0" 0 "$(jq .queue_position <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$BIG" -F "options=$SLOW_OPTIONS"
expect_problem "queue full" 429
check "429 has Retry-After" "1" "$(grep -ci '^retry-after:' "$WORK/headers")"
START=$SECONDS
kill -TERM "$SERVER_PID"
sleep 0.3  # within the grace period: still answering, taking no work
request GET "$BASE/readyz"
expect_problem "readyz while shutting down" 503
request POST "$BASE/v1/jobs" -F "mesh=@$CAT"
expect_problem "new job while shutting down" 503
wait "$SERVER_PID"; RC=$?
check "SIGTERM mid-job: exit 0" 0 "$RC"
((SECONDS - START <= 5)) && pass "SIGTERM mid-job: prompt exit" || fail "SIGTERM took $((SECONDS - START)) s"

# ---------------------------------------------------------------- job timeout, result TTL
start_server "$WORK/timeout.log" --workers 1 --job-timeout-s 0.5 --result-ttl-s 1
BASE="http://127.0.0.1:$PORT"
CURL=(curl -sS --max-time 20)
request POST "$BASE/v1/jobs" -F "mesh=@$BIG" -F "options=$SLOW_OPTIONS"
T_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$T_ID" 15
check "job over the timeout failed" failed "$JOB_STATUS"
request GET "$BASE/v1/jobs/$T_ID"
check "timeout error type" "urn:unfold:problem:job-timeout" "$(jq -r .error.type <<<"$BODY")"
sleep 2.2  # past --result-ttl-s: the finished job is evicted
request GET "$BASE/v1/jobs/$T_ID"
expect_problem "finished job evicted after the TTL" 404
kill -TERM "$SERVER_PID"; wait "$SERVER_PID"

if ((FAILURES > 0)); then
  echo "# $FAILURES failure(s); server log:"; tail -20 "$WORK/server.log"
  exit 1
fi
echo "# all passed"
