#!/usr/bin/env bash
# Integration test of unfold-server: starts the real binary on a free loopback port (--port 0,
# the port read back from the "listening" log line) and talks to it with real curl.
#   server_test.sh SERVER_BIN SOURCE_DIR MESH_DIR [CPP_CLIENT_BIN]   (MESH_DIR: tests/data)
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
# A flat OFF disc: a 12 x 12 grid of squares, each split in two (169 vertices).
GRID="$WORK/grid.off"
awk 'BEGIN { n = 12; print "OFF"; print (n + 1) * (n + 1), 2 * n * n, 0
  for (j = 0; j <= n; j++) for (i = 0; i <= n; i++) print i / n, j / n, 0
  for (j = 0; j < n; j++) for (i = 0; i < n; i++) { a = j * (n + 1) + i
    print 3, a, a + 1, a + n + 2; print 3, a, a + n + 2, a + n + 1 } }' >"$GRID"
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

# validate NAME SCHEMA: the last body against proto/schemas/SCHEMA.schema.json with Python's
# jsonschema, run by the first of python3 (PATH) and /usr/bin/python3 that has it (a pyenv
# python3 first on PATH may lack it; scripts/install-deps.sh installs Debian's
# python3-jsonschema for /usr/bin/python3). Without it (validate_json.py exits 77) every check
# fails under CI=true, as a missing glTF-Validator does; otherwise they are skipped, with a note.
SCHEMA_PYTHON=""
for py in python3 /usr/bin/python3; do
  if command -v "$py" >/dev/null && "$py" -c 'import jsonschema' 2>/dev/null; then SCHEMA_PYTHON="$py"; break; fi
done
SCHEMA_SKIPPED=0
validate() {
  local rc=77
  if [[ -n "$SCHEMA_PYTHON" ]]; then
    "$SCHEMA_PYTHON" "$SRC/tests/server/validate_json.py" "$SRC/proto/schemas" "$2" "$WORK/body"
    rc=$?
  fi
  case $rc in
    0) pass "$1: matches $2.schema.json" ;;
    77)
      if [[ "${CI:-}" == true ]]; then
        fail "$1: not checked against $2.schema.json: Python's jsonschema is missing (scripts/install-deps.sh)"
      else
        [[ $SCHEMA_SKIPPED -eq 0 ]] && echo "# Python's jsonschema not installed (scripts/install-deps.sh): JSON bodies not checked against proto/schemas"
        SCHEMA_SKIPPED=$((SCHEMA_SKIPPED + 1))
      fi
      ;;
    *) fail "$1: does not match $2.schema.json" ;;
  esac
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

# submit_and_wait NAME SECONDS CURL_ARGS...: POST /v1/jobs with the multipart parts given, checks the
# 202, waits for the job to end and checks that it succeeded; leaves the job's JSON (validated
# against the schema) in BODY and its id in JOB_ID.
submit_and_wait() {
  local name="$1" seconds="$2"
  shift 2
  request POST "$BASE/v1/jobs" "$@"
  check "$name: 202" 202 "$STATUS"
  JOB_ID="$(jq -r .id <<<"$BODY")"
  wait_final "$BASE" "$JOB_ID" "$seconds"
  check "$name: succeeded" succeeded "$JOB_STATUS"
  request GET "$BASE/v1/jobs/$JOB_ID"
  validate "$name job" job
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
check "capabilities: stl in, not out" "true" "$(jq '(.input_formats | index("stl") != null) and (.output_formats | index("stl") == null)' <<<"$BODY")"
check "capabilities: glb and gltf in and out" "true" "$(jq '[.input_formats, .output_formats] | map(index("glb") != null and index("gltf") != null) | all' <<<"$BODY")"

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
# Every event carries the job's progress: a fraction in [0, 1], the estimate of the time left
# (null once finished) and the atlas counts; the final one at fraction 1.
check "events: progress fraction and eta_s" "true" "$(grep '^data: ' "$WORK/body" | cut -c7- | jq -s 'length > 0 and all(.[]; (.progress.fraction | type == "number" and . >= 0 and . <= 1) and (.progress | has("eta_s") and has("faces_done") and has("faces_total") and has("charts_done") and has("charts_queued")))')"
check "events: final fraction 1" "1" "$(grep '^data: ' "$WORK/body" | tail -1 | cut -c7- | jq '.progress.fraction')"

# Raw body with a Content-Type and options in the query; OFF input gives an OBJ result.
request POST "$BASE/v1/jobs?options=%7B%22preset%22%3A%22lscm%22%7D" \
  -H "Content-Type: model/x-off" --data-binary "@$GRID"
check "raw submit: 202" 202 "$STATUS"
RAW_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$RAW_ID" 20
check "raw job succeeded" succeeded "$JOB_STATUS"
request GET "$BASE/v1/jobs/$RAW_ID/result"
check "raw result: obj with vt" 169 "$(grep -c '^vt ' "$WORK/body")"

# Synchronous.
request POST "$BASE/v1/parameterize" -H "Content-Type: model/obj" --data-binary "@$CAT"
check "sync: 200" 200 "$STATUS"
check "sync: vt lines" 131 "$(grep -c '^vt ' "$WORK/body")"
# A mesh that decodes but has no usable face (collinear corners) fails in both paths.
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n' >"$WORK/degenerate.obj"
request POST "$BASE/v1/parameterize" -F "mesh=@$WORK/degenerate.obj"
expect_problem "sync: no usable face" 422
check "sync: no usable face: invalid-mesh" "urn:unfold:problem:invalid-mesh" "$(jq -r .type <<<"$BODY")"

# ---------------------------------------------------------------- glTF / GLB / Draco
CLI="$(dirname "$BIN")/unfold"
GLTF="$MESHES/gltf"
VALIDATOR="$SRC/tools/node/node_modules/gltf-validator"
if command -v node >/dev/null && [[ -d "$VALIDATOR" ]]; then
  HAVE_VALIDATOR=1
elif [[ "${CI:-}" == true ]]; then
  fail "the Khronos glTF-Validator is missing ($VALIDATOR; run scripts/install-node-tools.sh)"
  HAVE_VALIDATOR=""
else
  echo "# glTF-Validator not installed (scripts/install-node-tools.sh): results not validated"
  HAVE_VALIDATOR=""
fi
gltf_valid() {  # gltf_valid NAME FILE: the Khronos glTF-Validator reports no error
  [[ -n "$HAVE_VALIDATOR" ]] || return 0
  local report
  report="$(node "$SRC/tests/gltf/validate.js" "$VALIDATOR" "$2" 2>&1)"
  check "$1: Khronos glTF-Validator errors" 0 "$(jq -r .errors <<<"$report" 2>/dev/null || echo "$report")"
}
header() { grep -i "^$1:" "$WORK/headers" | tail -1 | cut -d' ' -f2- | tr -d '\r'; }
glb_bin() { python3 -c 'import struct,sys; b=open(sys.argv[1],"rb").read(); n=struct.unpack("<I",b[12:16])[0]; sys.stdout.buffer.write(b[20+n:])' "$1"; }

# OBJ in, GLB / glTF out (one primitive with TEXCOORD_0): a disc asset for the tests below.
request POST "$BASE/v1/parameterize?format=glb" -F "mesh=@$CAT"
check "obj -> glb (sync): 200" 200 "$STATUS"
check "obj -> glb: model/gltf-binary" "model/gltf-binary" "$CTYPE"
cp "$WORK/body" "$WORK/disc.glb"
gltf_valid "obj -> glb" "$WORK/disc.glb"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT"
OBJ_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$OBJ_ID" 20
request GET "$BASE/v1/jobs/$OBJ_ID/result?format=gltf"
check "obj -> gltf (async): 200" 200 "$STATUS"
cp "$WORK/body" "$WORK/disc.gltf"
check "obj -> gltf: one file, data URIs only" true "$(jq '[.buffers[].uri | startswith("data:")] | all' "$WORK/disc.gltf")"
gltf_valid "obj -> gltf" "$WORK/disc.gltf"

# GLB in (async): parameterized, valid, the same geometry and UVs as the CLI's on the same file.
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/disc.glb"
check "glb submit: 202" 202 "$STATUS"
check "glb job: input format" glb "$(jq -r .input.format <<<"$BODY")"
check "glb job: input faces" 248 "$(jq .input.faces <<<"$BODY")"
GLB_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$GLB_ID" 20
check "glb job succeeded" succeeded "$JOB_STATUS"
request GET "$BASE/v1/jobs/$GLB_ID"
validate "glb job" job
check "glb job: one primitive parameterized" 1 "$(jq .stats.asset.parameterized_primitives <<<"$BODY")"
check "glb job: result.formats" '["obj","ply","glb","gltf"]' "$(jq -c .result.formats <<<"$BODY")"
request GET "$BASE/v1/jobs/$GLB_ID/result"
check "glb result: model/gltf-binary" "model/gltf-binary" "$CTYPE"
check "glb result: Unfold-Parameterized-Primitives" 1 "$(header Unfold-Parameterized-Primitives)"
cp "$WORK/body" "$WORK/disc_out.glb"
gltf_valid "glb -> glb (async)" "$WORK/disc_out.glb"
if [[ -x "$CLI" ]]; then
  "$CLI" "$WORK/disc.glb" -o "$WORK/disc_cli.glb" --quiet >/dev/null
  # The whole file, extras.unfold included (its stats carry no timings), must match exactly.
  if cmp -s <(glb_bin "$WORK/disc_out.glb") <(glb_bin "$WORK/disc_cli.glb"); then
    pass "glb result: binary chunk identical to the CLI's"
  else
    fail "glb result: binary chunk differs from the CLI's"
  fi
  if cmp -s "$WORK/disc_out.glb" "$WORK/disc_cli.glb"; then
    pass "glb result: file identical to the CLI's"
  else
    fail "glb result: file differs from the CLI's"
  fi
fi
request GET "$BASE/v1/jobs/$GLB_ID/result?format=gltf"
check "glb -> gltf: model/gltf+json" "model/gltf+json" "$CTYPE"
cp "$WORK/body" "$WORK/disc_out.gltf"
gltf_valid "glb -> gltf" "$WORK/disc_out.gltf"
request GET "$BASE/v1/jobs/$GLB_ID/result?format=obj"
check "glb -> obj: model/obj" "model/obj" "$CTYPE"
check "glb -> obj: one vt per vertex" "$(grep -c '^v ' "$WORK/body")" "$(grep -c '^vt ' "$WORK/body")"
check "glb -> obj: the mesh's faces" 248 "$(grep -c '^f ' "$WORK/body")"
request GET "$BASE/v1/jobs/$GLB_ID/result?format=off"
expect_problem "glb -> off" 400
request GET "$BASE/v1/jobs/$GLB_ID/stats"
validate "glb stats" stats

# Raw bodies: model/gltf-binary, and model/gltf+json with data URIs (sync).
request POST "$BASE/v1/parameterize" -H "Content-Type: model/gltf-binary" --data-binary "@$WORK/disc.glb"
check "raw glb (sync): 200" 200 "$STATUS"
check "raw glb (sync): parameterized" 1 "$(header Unfold-Parameterized-Primitives)"
cp "$WORK/body" "$WORK/raw_out.glb"; gltf_valid "raw glb (sync)" "$WORK/raw_out.glb"
request POST "$BASE/v1/parameterize" -H "Content-Type: model/gltf+json" --data-binary "@$WORK/disc.gltf"
check "raw gltf (sync): model/gltf+json" "model/gltf+json" "$CTYPE"
cp "$WORK/body" "$WORK/raw_out.gltf"; gltf_valid "raw gltf (sync)" "$WORK/raw_out.gltf"

# Samples: Box and a morphing sphere (closed: each becomes an atlas, as in the CLI), Draco inside
# a GLB, a Draco .gltf with its .bin and texture as further parts.
for sample in Box/glTF-Binary/Box.glb AnimatedMorphSphere/glTF-Binary/AnimatedMorphSphere.glb \
              Box/glTF-Draco-Binary/Box_Draco.glb; do
  name="$(basename "$sample")"
  request POST "$BASE/v1/parameterize" -F "mesh=@$GLTF/$sample"
  check "$name (sync): 200" 200 "$STATUS"
  check "$name (sync): parameterized (atlas)" 1 "$(header Unfold-Parameterized-Primitives)"
  cp "$WORK/body" "$WORK/out_$name"; gltf_valid "$name (sync)" "$WORK/out_$name"
  submit_and_wait "$name (async)" 20 -F "mesh=@$GLTF/$sample"
  sid="$JOB_ID"
  request GET "$BASE/v1/jobs/$sid/result"
  cp "$WORK/body" "$WORK/async_$name"; gltf_valid "$name (async)" "$WORK/async_$name"
done
check "Box_Draco: Draco out when Draco came in" true \
  "$(glb_json() { python3 -c 'import struct,sys; b=open(sys.argv[1],"rb").read(); n=struct.unpack("<I",b[12:16])[0]; sys.stdout.write(b[20:20+n].decode())' "$1"; }; glb_json "$WORK/out_Box_Draco.glb" | jq '.extensionsUsed | index("KHR_draco_mesh_compression") != null')"
request GET "$BASE/v1/jobs/$sid/result?format=obj"
check "atlas glTF -> obj: 200" 200 "$STATUS"
check "atlas glTF -> obj: model/obj" "model/obj" "$CTYPE"
check "atlas glTF -> obj: has texture coordinates" true "$(grep -q '^vt ' "$WORK/body" && echo true || echo false)"
# A glTF with nothing to parameterize (one POINTS primitive) is refused at once, naming why.
python3 - "$WORK/points.gltf" <<'PY'
import base64, json, struct, sys
data = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "scene": 0, "nodes": [{"mesh": 0}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 0}]}],
       "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
       "bufferViews": [{"buffer": 0, "byteLength": len(data)}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}]}
open(sys.argv[1], "w").write(json.dumps(doc))
PY
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/points.gltf"
expect_problem "points-only glTF" 422
check "points-only glTF: says why" "gltf: the asset has no triangles" "$(jq -r .detail <<<"$BODY")"
TRUCK="$GLTF/CesiumMilkTruck/glTF-Draco"
submit_and_wait "Draco .gltf + parts (async)" 60 -F "mesh=@$TRUCK/CesiumMilkTruck.gltf" -F "buffer=@$TRUCK/0.bin" \
  -F "texture=@$TRUCK/CesiumMilkTruck.png"
sid="$JOB_ID"
request GET "$BASE/v1/jobs/$sid/result"
check "Draco .gltf + parts: gltf result" "model/gltf+json" "$CTYPE"
check "Draco .gltf + parts: result is one file" true "$(jq '[.buffers[].uri, .images[].uri | startswith("data:")] | all' "$WORK/body")"
cp "$WORK/body" "$WORK/duck_out.gltf"; gltf_valid "Draco .gltf + parts (async)" "$WORK/duck_out.gltf"
request GET "$BASE/v1/jobs/$sid/result?format=glb"
cp "$WORK/body" "$WORK/duck_out.glb"; gltf_valid "Draco .gltf + parts -> glb" "$WORK/duck_out.glb"
request POST "$BASE/v1/parameterize" -F "mesh=@$TRUCK/CesiumMilkTruck.gltf" -F "buffer=@$TRUCK/0.bin" \
  -F "texture=@$TRUCK/CesiumMilkTruck.png"
check "Draco .gltf + parts (sync): 200" 200 "$STATUS"
cp "$WORK/body" "$WORK/duck_sync.gltf"; gltf_valid "Draco .gltf + parts (sync)" "$WORK/duck_sync.gltf"
# options.overwrite (glTF only): the new UVs become TEXCOORD_0 on every primitive, the truck's
# own TEXCOORD_0 moved aside (its textures follow it); without it the primitives that had a
# TEXCOORD_0 get theirs in the next free set.
TRUCK_GLB="$GLTF/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb"
for overwrite in true false; do
  submit_and_wait "truck overwrite=$overwrite" 60 -F "mesh=@$TRUCK_GLB" -F "options={\"overwrite\": $overwrite}"
  sid="$JOB_ID"
  check "truck overwrite=$overwrite: result.formats" '["obj","ply","glb","gltf"]' "$(jq -c .result.formats <<<"$BODY")"
  TEXCOORDS="$(jq -c '[.stats.meshes[].primitives[] | select(.status == "parameterized") | .texcoord]' <<<"$BODY")"
  if [[ $overwrite == true ]]; then
    check "truck overwrite: every parameterized primitive's UVs in TEXCOORD_0" true \
      "$(jq 'length > 0 and all(. == 0)' <<<"$TEXCOORDS")"
  else
    check "truck without overwrite: some primitive's UVs not in TEXCOORD_0 (it had one)" true \
      "$(jq 'any(. != 0)' <<<"$TEXCOORDS")"
  fi
  request GET "$BASE/v1/jobs/$sid/result"
  check "truck overwrite=$overwrite: glb result" "model/gltf-binary" "$CTYPE"
  cp "$WORK/body" "$WORK/truck_$overwrite.glb"; gltf_valid "truck overwrite=$overwrite" "$WORK/truck_$overwrite.glb"
done
# options.bake (needs overwrite): the truck's textures re-sampled onto the new UVs, one PNG of
# packing.resolution squared texels per glTF mesh and texture, the old image dropped; valid.
submit_and_wait "truck bake" 120 -F "mesh=@$TRUCK_GLB" \
  -F 'options={"overwrite": true, "bake": true, "packing": {"resolution": 512}}'
check "truck bake: textures baked at packing.resolution" true \
  "$(jq '.stats.baked_textures >= 2 and .stats.bake_resolution == 512 and .stats.bake.dropped_images == 1' <<<"$BODY")"
request GET "$BASE/v1/jobs/$JOB_ID/result"
check "truck bake: glb result" "model/gltf-binary" "$CTYPE"
cp "$WORK/body" "$WORK/truck_bake.glb"; gltf_valid "truck bake" "$WORK/truck_bake.glb"
request POST "$BASE/v1/jobs" -F "mesh=@$TRUCK_GLB" -F 'options={"bake": true}'
expect_problem "bake without overwrite" 422
check "bake without overwrite: key" "options.bake" "$(jq -r .key <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={"bake": true, "overwrite": true}'
expect_problem "bake on an OBJ" 422
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={"overwrite": true}'
expect_problem "overwrite on an OBJ" 422
check "overwrite on an OBJ: key" "options.overwrite" "$(jq -r .key <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$TRUCK_GLB" -F 'options={"overwrite": "yes"}'
expect_problem "overwrite not a boolean" 422
check "overwrite not a boolean: key" "options.overwrite" "$(jq -r .key <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$TRUCK/CesiumMilkTruck.gltf" -F "texture=@$TRUCK/CesiumMilkTruck.png"
expect_problem ".gltf without its .bin part" 422
check ".gltf without its .bin part: names the file" true "$(jq '.detail | contains("0.bin")' <<<"$BODY")"

# "mode": "repack" (the CLI's --repack): spot.obj's own vt islands packed again, the stats the
# repack's; the truck's TEXCOORD_0 repacked into a new set, valid; a mesh without vt refused.
SPOT="$MESHES/closed/spot.obj"
submit_and_wait "repack spot" 60 -F "mesh=@$SPOT" -F 'options={"mode": "repack", "packing": {"padding": 2}}'
sid="$JOB_ID"
check "repack spot: stats are the repack's" repack "$(jq -r .stats.mode <<<"$BODY")"
check "repack spot: islands, shapes kept, packed" true \
  "$(jq '.stats.islands > 1 and .stats.max_shape_error < 1e-9 and .stats.packing_efficiency > 0.3 and .stats.padding == 2' <<<"$BODY")"
check "repack spot: result.formats" '["obj","ply","glb","gltf"]' "$(jq -c .result.formats <<<"$BODY")"
request GET "$BASE/v1/jobs/$sid/result"
check "repack spot: obj result" "model/obj" "$CTYPE"
check "repack spot: every vt in [0,1]" 0 "$(awk '$1 == "vt" && ($2 < 0 || $2 > 1 || $3 < 0 || $3 > 1)' "$WORK/body" | wc -l)"
check "repack spot: the v lines kept" "$(grep -c '^v ' "$SPOT")" "$(grep -c '^v ' "$WORK/body")"
submit_and_wait "repack truck" 60 -F "mesh=@$TRUCK_GLB" -F 'options={"mode": "repack", "keep_stacked": false}'
sid="$JOB_ID"
check "repack truck: the textured primitives repacked, the glass passed through" true \
  "$(jq '.stats.asset.repacked_primitives == 2 and .stats.asset.passed_through_primitives == 2' <<<"$BODY")"
request GET "$BASE/v1/jobs/$sid/result"
cp "$WORK/body" "$WORK/truck_repack.glb"; gltf_valid "repack truck" "$WORK/truck_repack.glb"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={"mode": "repack"}'
expect_problem "repack of a mesh without vt" 422
check "repack of a mesh without vt: says so" true "$(jq '.detail | contains("no texture coordinates to repack")' <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={"keep_stacked": true}'
expect_problem "keep_stacked without repack" 422
check "keep_stacked without repack: key" "options.keep_stacked" "$(jq -r .key <<<"$BODY")"

# STL (binary and ASCII, corners welded by position): spot.obj's triangles as STL files, by
# extension, by media type and sniffed from the bytes; an atlas with a valid glTF result; no STL
# output (it cannot hold UVs).
python3 - "$SPOT" "$WORK/spot.stl" "$WORK/spot_ascii.stl" <<'PY'
import struct, sys
v, f = [], []
for line in open(sys.argv[1]):
    t = line.split()
    if t and t[0] == "v": v.append(tuple(map(float, t[1:4])))
    if t and t[0] == "f":
        i = [int(x.split("/")[0]) - 1 for x in t[1:]]
        f += [(i[0], i[k], i[k + 1]) for k in range(1, len(i) - 1)]
with open(sys.argv[2], "wb") as out:
    out.write(b"solid (a binary STL whose header says solid)".ljust(80) + struct.pack("<I", len(f)))
    for tri in f:
        out.write(struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *v[k]) for k in tri) + b"\0\0")
with open(sys.argv[3], "w") as out:
    out.write("solid spot\n")
    for tri in f:
        out.write("facet normal 0 0 0\nouter loop\n" + "".join("vertex %.9g %.9g %.9g\n" % v[k] for k in tri) + "endloop\nendfacet\n")
    out.write("endsolid spot\n")
PY
SPOT_FACES="$(grep -c '^f ' "$SPOT")"
submit_and_wait "binary STL" 60 -F "mesh=@$WORK/spot.stl"
check "binary STL: input format" stl "$(jq -r .input.format <<<"$BODY")"
check "binary STL: every triangle, an atlas" true "$(jq --argjson n "$SPOT_FACES" '.stats.faces == $n and .stats.charts > 1 and .stats.flipped_faces == 0' <<<"$BODY")"
check "binary STL: result.formats" '["obj","ply","glb","gltf"]' "$(jq -c .result.formats <<<"$BODY")"
sid="$JOB_ID"
request GET "$BASE/v1/jobs/$sid/result?format=glb"
check "binary STL: glb result" "model/gltf-binary" "$CTYPE"
cp "$WORK/body" "$WORK/spot_stl.glb"; gltf_valid "binary STL -> glb" "$WORK/spot_stl.glb"
request GET "$BASE/v1/jobs/$sid/result?format=stl"
check "binary STL: no STL result" true "$([[ $STATUS == 4* ]] && echo true || echo false)"
request POST "$BASE/v1/jobs" -H "Content-Type: model/stl" --data-binary "@$WORK/spot_ascii.stl"
check "ASCII STL by media type: 202" 202 "$STATUS"
check "ASCII STL by media type: input format" stl "$(jq -r .input.format <<<"$BODY")"
request POST "$BASE/v1/jobs" -H "Content-Type: application/octet-stream" --data-binary "@$WORK/spot.stl"
check "binary STL sniffed: 202" 202 "$STATUS"
check "binary STL sniffed: input format" stl "$(jq -r .input.format <<<"$BODY")"
head -c 1000 "$WORK/spot.stl" >"$WORK/truncated.stl"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/truncated.stl"
expect_problem "truncated binary STL" 422
check "truncated binary STL: says why" true "$(jq '.detail | contains("triangles, which take")' <<<"$BODY")"

# Disc assets through the Draco and external-file paths, parameterized.
if [[ -x "$CLI" ]]; then
  "$CLI" "$WORK/disc.glb" -o "$WORK/disc_draco.glb" --draco --quiet >/dev/null
  mkdir -p "$WORK/ext"
  "$CLI" "$WORK/disc.glb" -o "$WORK/ext/disc.gltf" --quiet >/dev/null
  submit_and_wait "Draco disc glb (async)" 20 -F "mesh=@$WORK/disc_draco.glb"
  sid="$JOB_ID"
  check "Draco disc glb (async): parameterized" 1 "$(jq .stats.asset.parameterized_primitives <<<"$BODY")"
  check "Draco disc glb (async): draco_input" true "$(jq .stats.asset.draco_input <<<"$BODY")"
  request GET "$BASE/v1/jobs/$sid/result"
  cp "$WORK/body" "$WORK/draco_out.glb"; gltf_valid "Draco disc glb (async)" "$WORK/draco_out.glb"
  request POST "$BASE/v1/parameterize" -F "mesh=@$WORK/disc_draco.glb"
  check "Draco disc glb (sync): parameterized" 1 "$(header Unfold-Parameterized-Primitives)"
  cp "$WORK/body" "$WORK/draco_sync.glb"; gltf_valid "Draco disc glb (sync)" "$WORK/draco_sync.glb"
  submit_and_wait ".gltf + external .bin (async)" 20 -F "mesh=@$WORK/ext/disc.gltf" -F "bin=@$WORK/ext/disc.bin"
  sid="$JOB_ID"
  check ".gltf + external .bin (async): parameterized" 1 "$(jq .stats.asset.parameterized_primitives <<<"$BODY")"
  request GET "$BASE/v1/jobs/$sid/result"
  cp "$WORK/body" "$WORK/ext_out.gltf"; gltf_valid ".gltf + external .bin (async)" "$WORK/ext_out.gltf"
  request POST "$BASE/v1/parameterize?format=glb" -F "mesh=@$WORK/ext/disc.gltf" -F "bin=@$WORK/ext/disc.bin"
  check ".gltf + external .bin (sync) -> glb" "model/gltf-binary" "$CTYPE"
  cp "$WORK/body" "$WORK/ext_sync.glb"; gltf_valid ".gltf + external .bin (sync) -> glb" "$WORK/ext_sync.glb"
fi

# Corrupt glTF: 422 naming the defect.
head -c 1000 "$GLTF/Box/glTF-Binary/Box.glb" >"$WORK/truncated.glb"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/truncated.glb"
expect_problem "truncated GLB" 422
check "truncated GLB: says so" true "$(jq '.detail | contains("truncated")' <<<"$BODY")"
python3 - "$GLTF/Box/glTF-Draco-Binary/Box_Draco.glb" "$WORK/bad_draco.glb" <<'PY'
import json, struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
n = struct.unpack("<I", b[12:16])[0]
doc = json.loads(b[20:20 + n])
view = doc["bufferViews"][doc["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"]]
at = 20 + n + 8 + view.get("byteOffset", 0)
for i in range(8, view["byteLength"]):  # keep the Draco header, scramble the payload
    b[at + i] = 0xFF if i % 2 else 0x13
open(sys.argv[2], "wb").write(b)
PY
request POST "$BASE/v1/parameterize" -F "mesh=@$WORK/bad_draco.glb"
expect_problem "corrupt Draco" 422
check "corrupt Draco: names Draco and the primitive" true "$(jq '.detail | contains("Draco") and contains("primitive 0")' <<<"$BODY")"
printf '{"asset": {"version": "2.0"}, "meshes": [' >"$WORK/broken.gltf"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/broken.gltf"
expect_problem "broken glTF JSON" 422

# ---------------------------------------------------------------- atlas (OBJ / OFF / PLY not a disc)
# A closed OBJ gets the CLI's atlas: charts packed into [0,1]^2, one vt per chart corner.
SPHERE="$MESHES/closed/icosphere.obj"  # 1,280 faces, genus 0
uv_in_unit() {  # uv_in_unit FILE: every vt of an OBJ in [0,1]^2 (and at least one)
  awk '$1 == "vt" { n++; if ($2 < 0 || $2 > 1 || $3 < 0 || $3 > 1) bad++ } END { print (n > 0 && bad == 0) ? "true" : "false" }' "$1"
}
glb_texcoord_in_unit() {  # glb_texcoord_in_unit FILE: every TEXCOORD_0 value of a GLB in [0,1]
  python3 -c '
import json, struct, sys
b = open(sys.argv[1], "rb").read()
n = struct.unpack("<I", b[12:16])[0]
d = json.loads(b[20:20 + n])
bin_chunk = b[20 + n + 8:]
values = []
for m in d["meshes"]:
    for p in m["primitives"]:
        a = d["accessors"][p["attributes"]["TEXCOORD_0"]]
        if a["componentType"] != 5126:
            continue  # normalized integers are in [0,1] by construction
        v = d["bufferViews"][a["bufferView"]]
        start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        stride = v.get("byteStride", 8)
        for i in range(a["count"]):
            values += struct.unpack_from("<2f", bin_chunk, start + i * stride)
print("true" if values and all(0 <= x <= 1 for x in values) else "false")' "$1"
}
request POST "$BASE/v1/jobs" -F "mesh=@$SPHERE"
check "closed obj: 202" 202 "$STATUS"
ATLAS_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$ATLAS_ID" 30
check "closed obj: job succeeded" succeeded "$JOB_STATUS"
request GET "$BASE/v1/jobs/$ATLAS_ID"
validate "closed obj job" job
check "closed obj: stats.charts > 1" true "$(jq '.stats.charts > 1' <<<"$BODY")"
check "closed obj: atlas stats keys" true \
  "$(jq '.stats | has("seam_length_ratio") and has("packing_efficiency") and (.chart_stats | length) == .charts and (.repairs | type) == "array"' <<<"$BODY")"
request GET "$BASE/v1/jobs/$ATLAS_ID/stats"
validate "closed obj stats" stats
cp "$WORK/body" "$WORK/atlas_stats.json"
request GET "$BASE/v1/jobs/$ATLAS_ID/result"
check "closed obj -> obj: model/obj" "model/obj" "$CTYPE"
cp "$WORK/body" "$WORK/atlas.obj"
check "closed obj -> obj: one vt per chart corner (more vt than v)" true \
  "$([[ $(grep -c '^vt ' "$WORK/atlas.obj") -gt $(grep -c '^v ' "$WORK/atlas.obj") ]] && echo true || echo false)"
check "closed obj -> obj: faces f v/vt" 1280 "$(grep -cE '^f [0-9]+/[0-9]+ [0-9]+/[0-9]+ [0-9]+/[0-9]+$' "$WORK/atlas.obj")"
check "closed obj -> obj: every vt in [0,1]" true "$(uv_in_unit "$WORK/atlas.obj")"
if [[ -x "$CLI" ]]; then
  "$CLI" "$SPHERE" -o "$WORK/atlas_cli.obj" --stats "$WORK/atlas_cli.json" --quiet
  if cmp -s "$WORK/atlas.obj" "$WORK/atlas_cli.obj"; then pass "closed obj -> obj: identical to the CLI's"; else fail "closed obj -> obj: differs from the CLI's"; fi
  check "closed obj: stats as the CLI prints them (times aside)" \
    "$(jq -S 'del(.time_ms, .chart_stats[].time_ms)' "$WORK/atlas_cli.json")" \
    "$(jq -S 'del(.time_ms, .chart_stats[].time_ms)' "$WORK/atlas_stats.json")"
fi
request GET "$BASE/v1/jobs/$ATLAS_ID/result?format=glb"
check "closed obj -> glb: model/gltf-binary" "model/gltf-binary" "$CTYPE"
cp "$WORK/body" "$WORK/atlas.glb"; gltf_valid "closed obj -> glb" "$WORK/atlas.glb"
check "closed obj -> glb: TEXCOORD_0 in [0,1]" true "$(glb_texcoord_in_unit "$WORK/atlas.glb")"
request GET "$BASE/v1/jobs/$ATLAS_ID/result?format=gltf"
check "closed obj -> gltf: model/gltf+json" "model/gltf+json" "$CTYPE"
cp "$WORK/body" "$WORK/atlas.gltf"; gltf_valid "closed obj -> gltf" "$WORK/atlas.gltf"
request GET "$BASE/v1/jobs/$ATLAS_ID/result?format=ply"
check "closed obj -> ply" "ply" "$(head -c 3 "$WORK/body")"
request GET "$BASE/v1/jobs/$ATLAS_ID/result?format=off"
expect_problem "closed obj -> off" 400
# A closed PLY, synchronous, as GLB.
request POST "$BASE/v1/parameterize?format=glb" -F "mesh=@$MESHES/closed/fox.ply"
check "closed ply -> glb (sync): 200" 200 "$STATUS"
cp "$WORK/body" "$WORK/fox.glb"; gltf_valid "closed ply -> glb (sync)" "$WORK/fox.glb"

# charts / packing options: parsed as the CLI parses them; they change the atlas.
request POST "$BASE/v1/parameterize" -F "mesh=@$SPHERE" -F 'options={"packing": {"resolution": 64, "padding": 1}}'
check "packing.resolution 64: 200" 200 "$STATUS"
cp "$WORK/body" "$WORK/atlas_64.obj"
check "packing.resolution 64: every vt in [0,1]" true "$(uv_in_unit "$WORK/atlas_64.obj")"
if cmp -s "$WORK/atlas.obj" "$WORK/atlas_64.obj"; then fail "packing.resolution changes the result"; else pass "packing.resolution changes the result"; fi
submit_and_wait "charts.max_angle_error" 30 -F "mesh=@$SPHERE" -F 'options={"charts": {"max_angle_error": 0.005}}'
sid="$JOB_ID"
request GET "$BASE/v1/jobs/$sid/stats"
check "charts.max_angle_error 0.005: more charts than the default 0.12" true \
  "$(jq --argjson d "$(jq .charts "$WORK/atlas_stats.json")" '.charts > $d' <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$SPHERE" -F 'options={"packing": {"padding": 65}}'
expect_problem "packing.padding 65" 422
check "packing.padding 65: key" "options.packing.padding" "$(jq -r .key <<<"$BODY")"
request POST "$BASE/v1/parameterize" -F "mesh=@$SPHERE" -F 'options={"packing": {"padding": "4"}}'
expect_problem "packing.padding not an integer" 422
check "packing.padding not an integer: key" "options.packing.padding" "$(jq -r .key <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$SPHERE" -F 'options={"charts": {"max_angel": 0.1}}'
expect_problem "charts unknown key" 422
check "charts unknown key: key" "options.charts.max_angel" "$(jq -r .key <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT" -F 'options={"open_floor": true}'
expect_problem "open_floor on a mesh" 422
check "open_floor on a mesh: key" "options.open_floor" "$(jq -r .key <<<"$BODY")"

# ---------------------------------------------------------------- voxels (.vox / .vol)
# A small MagicaVoxel model written here (a 4x3x2 block with a 2x1x1 bump, three palette
# colours): the shared models' atlases take tens of seconds in the sanitizer build.
# Without UNFOLD_SMALL_TESTS tests/data's robot.vox is used.
VOX="$WORK/block.vox"
python3 - "$VOX" <<'PY'
import struct, sys
voxels = [(x, y, z, 1 + (x + y + z) % 3) for x in range(4) for y in range(3) for z in range(2)]
voxels += [(1, 1, 2, 2), (2, 1, 2, 3)]
def chunk(tag, content, children=b""):
    return tag + struct.pack("<ii", len(content), len(children)) + content + children
size = chunk(b"SIZE", struct.pack("<iii", 4, 3, 3))
xyzi = chunk(b"XYZI", struct.pack("<i", len(voxels)) + b"".join(struct.pack("<BBBB", *v) for v in voxels))
palette = [(200, 40, 40, 255), (40, 200, 40, 255), (40, 40, 200, 255)] + [(128, 128, 128, 255)] * 253
rgba = chunk(b"RGBA", b"".join(struct.pack("<BBBB", *c) for c in palette))
open(sys.argv[1], "wb").write(b"VOX " + struct.pack("<i", 150) + chunk(b"MAIN", b"", size + xyzi + rgba))
PY
if [[ -z "${UNFOLD_SMALL_TESTS:-}" ]]; then VOX="$MESHES/voxel/robot.vox"; fi
glb_has_texture() {
  python3 -c '
import json, struct, sys
b = open(sys.argv[1], "rb").read()
n = struct.unpack("<I", b[12:16])[0]
d = json.loads(b[20:20 + n])
print("true" if d.get("images") and d.get("textures") and d.get("materials") else "false")' "$1"
}
request POST "$BASE/v1/parameterize" -F "mesh=@$VOX;type=application/octet-stream"
check "vox (sync): 200" 200 "$STATUS"
check "vox: default result glb" "model/gltf-binary" "$CTYPE"
cp "$WORK/body" "$WORK/vox.glb"; gltf_valid "vox -> glb" "$WORK/vox.glb"
check "vox -> glb: has an image and a texture" true "$(glb_has_texture "$WORK/vox.glb")"
check "vox -> glb: TEXCOORD_0 in [0,1]" true "$(glb_texcoord_in_unit "$WORK/vox.glb")"
if [[ -x "$CLI" ]]; then
  "$CLI" "$VOX" -o "$WORK/vox_cli.glb" --quiet >/dev/null
  if cmp -s "$WORK/vox.glb" "$WORK/vox_cli.glb"; then pass "vox -> glb: identical to the CLI's"; else fail "vox -> glb: differs from the CLI's"; fi
fi
# Raw body without a name: recognised by its "VOX " magic; async, then other formats.
request POST "$BASE/v1/jobs" -H "Content-Type: application/octet-stream" --data-binary "@$VOX"
check "raw vox: 202" 202 "$STATUS"
check "raw vox: input format" vox "$(jq -r .input.format <<<"$BODY")"
sid="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$sid" 30
check "raw vox: succeeded" succeeded "$JOB_STATUS"
request GET "$BASE/v1/jobs/$sid/stats"
validate "vox stats" stats
check "vox stats: an atlas" true "$(jq '.charts >= 1 and has("packing_efficiency")' <<<"$BODY")"
request GET "$BASE/v1/jobs/$sid/result?format=obj"
check "vox -> obj: model/obj" "model/obj" "$CTYPE"
check "vox -> obj: every vt in [0,1]" true "$(uv_in_unit "$WORK/body")"
request GET "$BASE/v1/jobs/$sid/result?format=gltf"
expect_problem "vox -> gltf" 400
# A DGtal .vol: a 2x2x2 cube in a 4^3 grid.
python3 - "$WORK/cube.vol" "$WORK/truncated.vol" <<'PY'
import sys
header = b"Version: 2\nX: 4\nY: 4\nZ: 4\n.\n"
cells = bytearray(64)
for z in (1, 2):
    for y in (1, 2):
        for x in (1, 2):
            cells[x + 4 * (y + 4 * z)] = 255
open(sys.argv[1], "wb").write(header + bytes(cells))
open(sys.argv[2], "wb").write(header + bytes(cells[:20]))
PY
request POST "$BASE/v1/parameterize" -F "mesh=@$WORK/cube.vol"
check "vol (sync): 200" 200 "$STATUS"
cp "$WORK/body" "$WORK/vol.glb"; gltf_valid "vol -> glb" "$WORK/vol.glb"
request POST "$BASE/v1/parameterize" -F "mesh=@$WORK/truncated.vol"
expect_problem "truncated vol" 422
check "truncated vol: says so" true "$(jq '.detail | startswith("vol: ") and contains("truncated")' <<<"$BODY")"
# Truncated and empty .vox: 422 naming the defect; the server keeps serving.
head -c 300 "$MESHES/voxel/robot.vox" >"$WORK/truncated.vox"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/truncated.vox"
expect_problem "truncated vox" 422
check "truncated vox: invalid-mesh naming the defect" true \
  "$(jq '.type == "urn:unfold:problem:invalid-mesh" and (.detail | startswith("vox: ") and contains("exceed"))' <<<"$BODY")"
head -c 10 "$MESHES/voxel/robot.vox" >"$WORK/stub.vox"
request POST "$BASE/v1/parameterize" -H "Content-Type: application/octet-stream" --data-binary "@$WORK/stub.vox"
expect_problem "10-byte vox (raw)" 422
check "10-byte vox: truncated" true "$(jq '.detail | contains("truncated")' <<<"$BODY")"
request GET "$BASE/healthz"; check "healthz after the bad uploads" 200 "$STATUS"
request POST "$BASE/v1/parameterize" -H "Content-Type: model/obj" --data-binary "@$CAT"
check "a good request after the bad uploads: 200" 200 "$STATUS"

# 20 concurrent jobs (cat_head and hemisphere, alternating): all succeed, each result byte-identical
# to the CLI's. With a thread-safe BLAS (openblas-pthread, linked when installed) the two workers
# solve side by side by default (--concurrent-solves auto): the jobs must overlap in time.
POOL="$(grep -m1 '"msg":"listening"' "$WORK/server.log" | jq -c .solver_pool)"
echo "# solver pool: $POOL"
check "solver pool: concurrent solves exactly when the BLAS is thread-safe" \
  "$(jq .blas.thread_safe <<<"$POOL")" "$(jq .concurrent_solves <<<"$POOL")"
check "solver pool: reports its malloc settings" true "$(jq '.allocator | has("tuned")' <<<"$POOL")"
if [[ -x "$CLI" ]]; then
  SECOND="$MESHES/disk/hemisphere.obj"
  # One BLAS thread, as in the server (where the system BLAS is a threaded OpenBLAS).
  OPENBLAS_NUM_THREADS=1 "$CLI" "$CAT" -o "$WORK/cli_0.obj" --quiet >/dev/null
  OPENBLAS_NUM_THREADS=1 "$CLI" "$SECOND" -o "$WORK/cli_1.obj" --quiet >/dev/null
  SUBMITS=()
  for i in $(seq 20); do
    mesh="$CAT"; ((i % 2)) && mesh="$SECOND"
    "${CURL[@]}" -o "$WORK/sub$i.json" -F "mesh=@$mesh" "$BASE/v1/jobs" &
    SUBMITS+=($!)
  done
  wait "${SUBMITS[@]}"
  SAME=0
  : >"$WORK/intervals"
  for i in $(seq 20); do
    id="$(jq -r .id "$WORK/sub$i.json")"
    wait_final "$BASE" "$id" 30
    [[ "$JOB_STATUS" == succeeded ]] || continue
    "${CURL[@]}" "$BASE/v1/jobs/$id" | jq -r '[.started_at, .finished_at] | @tsv' >>"$WORK/intervals"
    "${CURL[@]}" -o "$WORK/res$i.obj" "$BASE/v1/jobs/$id/result"
    cmp -s "$WORK/res$i.obj" "$WORK/cli_$((i % 2)).obj" && SAME=$((SAME + 1))
  done
  check "20 concurrent jobs identical to the CLI's result" 20 "$SAME"
  if [[ "$(jq .concurrent_solves <<<"$POOL")" == true ]]; then
    # Some job started before the previous one (in start order) finished.
    OVERLAP="$(sort "$WORK/intervals" | awk -F'\t' 'NR > 1 && $1 < prev { o = 1 } { prev = $2 } END { print o + 0 }')"
    check "20 concurrent jobs: solves overlapped" 1 "$OVERLAP"
  fi
fi
SERIAL_BLAS="/usr/lib/$(gcc -print-multiarch 2>/dev/null)/openblas-serial"
if [[ -f "$SERIAL_BLAS/libopenblas.so.0" ]]; then
  # The same binary on openblas-serial (ahead of its own RUNPATH): auto must serialise solves.
  LD_LIBRARY_PATH="$SERIAL_BLAS" "$BIN" --port 0 >"$WORK/serial.log" 2>&1 &
  SERIAL_PID=$!
  PIDS+=("$SERIAL_PID")
  for _ in $(seq 100); do grep -q '"msg":"listening"' "$WORK/serial.log" && break; sleep 0.05; done
  kill -TERM "$SERIAL_PID"; wait "$SERIAL_PID"
  check "openblas-serial: detected" openblas-serial "$(grep -m1 '"msg":"listening"' "$WORK/serial.log" | jq -r .solver_pool.blas.blas)"
  check "openblas-serial: solves serialised" false "$(grep -m1 '"msg":"listening"' "$WORK/serial.log" | jq -r .solver_pool.concurrent_solves)"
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

# The clients with a GLB: the result is a valid GLB.
if UNFOLD_URL="$BASE" "$SRC/client_examples/curl.sh" "$WORK/disc.glb" "$WORK/curl_out.glb" >/dev/null 2>"$WORK/curl_err"; then
  gltf_valid "curl.sh with a GLB" "$WORK/curl_out.glb"
else
  fail "curl.sh (GLB) exited non-zero: $(cat "$WORK/curl_err")"
fi
if python3 "$SRC/client_examples/python_client.py" "$WORK/disc.glb" "$WORK/py_out.glb" --url "$BASE" >/dev/null 2>"$WORK/py_err"; then
  gltf_valid "python_client with a GLB" "$WORK/py_out.glb"
else
  fail "python_client (GLB) exited non-zero: $(cat "$WORK/py_err")"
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
request POST "$BASE/v1/jobs" -H "Idempotency-Key: k1" -F "mesh=@$GRID"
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
expect_problem "STL without triangles" 422
check "STL without triangles: says so" true "$(jq '.detail | contains("no triangle")' <<<"$BODY")"
printf 'ACIS sat\n' >"$WORK/thing.sat"  # ACIS: read neither natively nor by assimp
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/thing.sat"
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

# A bad job (no usable face) beside a good one: the bad one fails alone.
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/degenerate.obj"
BAD_ID="$(jq -r .id <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT"
GOOD_ID="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$BAD_ID" 20; check "bad job failed" failed "$JOB_STATUS"
request GET "$BASE/v1/jobs/$BAD_ID"
validate "failed job" job
check "bad job: error is a problem" "urn:unfold:problem:invalid-mesh" "$(jq -r .error.type <<<"$BODY")"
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
# Both answers are taken first, then checked: the schema checks take a Python start each, which
# on a loaded machine can outlast the 3 s of grace.
request GET "$BASE/readyz"
cp "$WORK/body" "$WORK/readyz_body"; READYZ=("$STATUS" "$CTYPE" "$BODY")
request POST "$BASE/v1/jobs" -F "mesh=@$CAT"
expect_problem "new job while shutting down" 503
cp "$WORK/readyz_body" "$WORK/body"; STATUS="${READYZ[0]}" CTYPE="${READYZ[1]}" BODY="${READYZ[2]}"
expect_problem "readyz while shutting down" 503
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

# ---------------------------------------------------------------- --data-dir: jobs survive restarts
DATA="$WORK/data"
start_server "$WORK/data1.log" --workers 1 --data-dir "$DATA" --shutdown-grace-s 0.5
BASE="http://127.0.0.1:$PORT"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT"
D_DONE="$(jq -r .id <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$WORK/disc.glb"
D_GLB="$(jq -r .id <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$SPHERE"
D_ATLAS="$(jq -r .id <<<"$BODY")"
request POST "$BASE/v1/jobs" -F "mesh=@$VOX"
D_VOX="$(jq -r .id <<<"$BODY")"
wait_final "$BASE" "$D_DONE" 20; wait_final "$BASE" "$D_GLB" 20
wait_final "$BASE" "$D_ATLAS" 30; wait_final "$BASE" "$D_VOX" 30
"${CURL[@]}" -o "$WORK/d_done.obj" "$BASE/v1/jobs/$D_DONE/result"
"${CURL[@]}" -o "$WORK/d_atlas.glb" "$BASE/v1/jobs/$D_ATLAS/result?format=glb"
"${CURL[@]}" -o "$WORK/d_vox.ply" "$BASE/v1/jobs/$D_VOX/result?format=ply"
request POST "$BASE/v1/jobs" -F "mesh=@$BIG" -F "options=$SLOW_OPTIONS"
D_SLOW="$(jq -r .id <<<"$BODY")"
wait_status "$BASE" "$D_SLOW" running 10 || fail "data-dir: slow job never ran"
request POST "$BASE/v1/jobs" -F "mesh=@$MESHES/disk/hemisphere.obj" -H "Idempotency-Key: dd1"
D_QUEUED="$(jq -r .id <<<"$BODY")"
check "data-dir: job queued behind the slow one" queued "$(jq -r .status <<<"$BODY")"
kill -KILL "$SERVER_PID"; wait "$SERVER_PID" 2>/dev/null
mkdir -p "$DATA/jobs/jinterrupted" && echo x >"$DATA/jobs/jinterrupted/input.bin"  # no job.json

start_server "$WORK/data2.log" --workers 1 --data-dir "$DATA" --shutdown-grace-s 0.5
BASE="http://127.0.0.1:$PORT"
check "data-dir after SIGKILL: restore logged" "4 2" \
  "$(grep -m1 'jobs restored' "$WORK/data2.log" | jq -r '"\(.finished) \(.queued_again)"')"
check "data-dir: interrupted folder skipped and removed" "1 no" \
  "$(grep -c 'job skipped' "$WORK/data2.log") $([[ -e "$DATA/jobs/jinterrupted" ]] && echo yes || echo no)"
request GET "$BASE/v1/jobs/$D_DONE"
check "data-dir after SIGKILL: finished job kept" succeeded "$(jq -r .status <<<"$BODY")"
validate "restored job" job
"${CURL[@]}" -o "$WORK/d_done2.obj" "$BASE/v1/jobs/$D_DONE/result"
cmp -s "$WORK/d_done.obj" "$WORK/d_done2.obj" && pass "data-dir: same result after the restart" || fail "data-dir: result changed after the restart"
request GET "$BASE/v1/jobs/$D_DONE/result?format=glb"
cp "$WORK/body" "$WORK/d_done.glb"; gltf_valid "data-dir: restored OBJ job -> glb" "$WORK/d_done.glb"
request GET "$BASE/v1/jobs/$D_GLB/result?format=obj"
check "data-dir: restored glb job -> obj" 131 "$(grep -c '^vt ' "$WORK/body")"
"${CURL[@]}" -o "$WORK/d_atlas2.glb" "$BASE/v1/jobs/$D_ATLAS/result?format=glb"
cmp -s "$WORK/d_atlas.glb" "$WORK/d_atlas2.glb" && pass "data-dir: restored atlas job -> glb unchanged" || fail "data-dir: restored atlas job -> glb changed"
request GET "$BASE/v1/jobs/$D_ATLAS/result"
check "data-dir: restored atlas job -> obj" true "$(uv_in_unit "$WORK/body")"
"${CURL[@]}" -o "$WORK/d_vox2.ply" "$BASE/v1/jobs/$D_VOX/result?format=ply"
cmp -s "$WORK/d_vox.ply" "$WORK/d_vox2.ply" && pass "data-dir: restored vox job -> ply unchanged" || fail "data-dir: restored vox job -> ply changed"
request GET "$BASE/v1/jobs/$D_VOX/result"
check "data-dir: restored vox job: glb result" "model/gltf-binary" "$CTYPE"
request POST "$BASE/v1/jobs" -F "mesh=@$MESHES/disk/hemisphere.obj" -H "Idempotency-Key: dd1"
check "data-dir: idempotency key survives" "$D_QUEUED" "$(jq -r .id <<<"$BODY")"
request GET "$BASE/v1/jobs/$D_QUEUED"
check "data-dir: queued job queued again" queued "$(jq -r .status <<<"$BODY")"
wait_status "$BASE" "$D_SLOW" running 10 && pass "data-dir: running job runs again" || fail "data-dir: running job did not run again"
request DELETE "$BASE/v1/jobs/$D_SLOW"
wait_final "$BASE" "$D_QUEUED" 30
check "data-dir: re-queued job finishes after SIGKILL" succeeded "$JOB_STATUS"

# SIGTERM with a job running and one queued: both come back after the restart.
request POST "$BASE/v1/jobs" -F "mesh=@$BIG" -F "options=$SLOW_OPTIONS"
D_SLOW2="$(jq -r .id <<<"$BODY")"
wait_status "$BASE" "$D_SLOW2" running 10 || fail "data-dir: second slow job never ran"
request POST "$BASE/v1/jobs" -F "mesh=@$CAT"
D_QUEUED2="$(jq -r .id <<<"$BODY")"
kill -TERM "$SERVER_PID"; wait "$SERVER_PID"
start_server "$WORK/data3.log" --workers 1 --data-dir "$DATA" --result-ttl-s 2
BASE="http://127.0.0.1:$PORT"
request GET "$BASE/v1/jobs/$D_SLOW"
check "data-dir: job canceled before the restart stays canceled" canceled "$(jq -r .status <<<"$BODY")"
wait_status "$BASE" "$D_SLOW2" running 10 && pass "data-dir after SIGTERM: running job runs again" || fail "data-dir after SIGTERM: running job lost"
request DELETE "$BASE/v1/jobs/$D_SLOW2"
wait_final "$BASE" "$D_QUEUED2" 30
check "data-dir after SIGTERM: queued job finishes" succeeded "$JOB_STATUS"
# The TTL applies to restored results too, on disk as well.
sleep 3.2
request GET "$BASE/v1/jobs/$D_DONE"
expect_problem "data-dir: restored job evicted after the TTL" 404
[[ -e "$DATA/jobs/$D_DONE" ]] && fail "data-dir: evicted job still on disk" || pass "data-dir: evicted job removed from disk"
kill -TERM "$SERVER_PID"; wait "$SERVER_PID"
mkdir -p "$WORK/ro" && chmod 500 "$WORK/ro"
if [[ "$(id -u)" != 0 ]]; then
  "$BIN" --port 0 --data-dir "$WORK/ro/data" >/dev/null 2>&1; check "unwritable --data-dir exits 2" 2 "$?"
fi

# ---------------------------------------------------------------- assimp formats, decoder sandbox
# FBX and COLLADA through the sandboxed decoder child (unfold-decode beside the server binary);
# its test hook (UNFOLD_DECODE_TEST_FAULT=marker: an upload whose first line names a fault) makes
# it abort, allocate without bound or hang; each is a 422 naming the format, and the server and
# the next job are fine. The deadline leaves the unbounded allocation time to reach the memory
# limit at load (touching 512 MiB took more than 2 s at load 7-9).
if [[ -x "$(dirname "$BIN")/unfold-decode" ]]; then
  UNFOLD_DECODE_TEST_FAULT=marker start_server "$WORK/assimp.log" --workers 1 \
    --decoder-timeout-s 5 --decoder-memory-mb 512
  BASE="http://127.0.0.1:$PORT"
  request POST "$BASE/v1/parameterize" -F "mesh=@$MESHES/assimp/box.fbx"
  check "fbx: 200" 200 "$STATUS"
  check "fbx: glb by default" model/gltf-binary "$CTYPE"
  cp "$WORK/body" "$WORK/box_fbx.glb"
  gltf_valid "fbx result" "$WORK/box_fbx.glb"
  request POST "$BASE/v1/parameterize?format=obj" -F "mesh=@$MESHES/assimp/cube_triangulate.dae"
  check "dae as obj: 200" 200 "$STATUS"
  check "dae as obj: has vt" 1 "$([[ $(grep -c '^vt ' "$WORK/body") -gt 0 ]] && echo 1)"
  request POST "$BASE/v1/parameterize" -F "mesh=@$MESHES/assimp/cube_triangulate.dae;type=model/vnd.collada+xml;filename=upload.bin"
  check "dae by media type: 200" 200 "$STATUS"
  submit_and_wait "dae job" 30 -F "mesh=@$MESHES/assimp/cube_triangulate.dae"
  check "dae job: dropped cameras in the stats" 2 "$(jq -r .stats.converted.dropped.cameras <<<"$BODY")"
  request GET "$BASE/v1/capabilities"
  check "capabilities list fbx as an input" true "$(jq -r '[.formats[] | select(.name == "fbx")][0].input' <<<"$BODY")"
  declare -A FAULT_DETAIL=(
    [abort]="the FBX decoder failed: killed by signal 6 (SIGABRT)"
    [alloc]="the FBX decoder failed: exceeded its memory limit of 512 MiB"
    [hang]="the FBX decoder failed: timed out after 5 s")
  for fault in abort alloc hang; do
    printf 'unfold-decode-test-fault: %s\n' "$fault" >"$WORK/fault_$fault.fbx"
    request POST "$BASE/v1/parameterize" -F "mesh=@$WORK/fault_$fault.fbx"
    expect_problem "decoder $fault" 422
    check "decoder $fault: invalid-mesh" "urn:unfold:problem:invalid-mesh" "$(jq -r .type <<<"$BODY")"
    check "decoder $fault: detail" "${FAULT_DETAIL[$fault]}" "$(jq -r .detail <<<"$BODY")"
  done
  request GET "$BASE/healthz"; check "server alive after decoder failures" 200 "$STATUS"
  request POST "$BASE/v1/parameterize" -F "mesh=@$MESHES/assimp/box.fbx"
  check "next fbx job fine" 200 "$STATUS"
  request POST "$BASE/v1/parameterize" -F "mesh=@$CAT"
  check "next obj job fine" 200 "$STATUS"
  kill -TERM "$SERVER_PID"; wait "$SERVER_PID"
else
  echo "# unfold-decode not built (no assimp): assimp formats not tested"
fi

if ((FAILURES > 0)); then
  echo "# $FAILURES failure(s); server log:"; tail -20 "$WORK/server.log"
  exit 1
fi
echo "# all passed"
