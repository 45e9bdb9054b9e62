#!/usr/bin/env bash
# Benchmark unfold against CGAL's LSCM and ARAP on disc meshes; prints a Markdown table.
#
#   bench/run_bench.sh [options] [MESH...]
#
# Builds a Release tree with -DUNFOLD_BUILD_BENCH=ON (tests off) into $BUILD (default
# <repo>/build-bench), then for every mesh runs
#   cgal_parameterize MESH --method lscm     (best of --reps)
#   cgal_parameterize MESH --method arap     (best of --arap-reps; "skipped" above --arap-max-faces)
#   unfold_parameterize MESH --preset P --reps N  (unfold::parameterize N times in one process,
#                                                  as cgal_parameterize calls CGAL; best call)
#   $BUILD/bin/unfold MESH -o OUT.obj --preset P --stats STATS.json --quiet   (once: wall time)
# for each preset, each under a per-run timeout. Both sides are timed the same way: the best of N
# calls in one process (code, page tables and allocator warm, as in a server), the first call
# shown beside it.
#
# Default meshes: every file in <repo>/../shared/meshes/disk (or $MESH_DIR) except the tiny
# 2triangles.off and planexy.off.
#
# Options (environment variable in brackets):
#   --build DIR            build directory [BUILD]
#   --no-build             use the existing build, do not configure/build
#   --jobs N               parallel build jobs, default 1 (CGAL is heavy) [JOBS]
#   --reps N               CGAL LSCM and unfold calls (best of N), default 3 [REPS]
#   --min-time-ms T        ... and more calls, up to 200, until they took T ms together, default
#                          500: small meshes get enough calls to see through the noise [MIN_TIME_MS]
#   --arap-reps N          CGAL ARAP repetitions, default 1 [ARAP_REPS]
#   --arap-max-faces N     skip ARAP on meshes with more faces, default 0 = never skip [ARAP_MAX_FACES]
#   --no-arap              skip ARAP everywhere
#   --timeout S            per-run timeout in seconds, default 300 [TIMEOUT]
#   --presets "A B"        unfold presets, default "lscm abf_like" [PRESETS]
#   --unfold PATH          unfold CLI, default $BUILD/bin/unfold [UNFOLD]
#   --results FILE         raw JSON lines, default $BUILD/bench-results.jsonl [RESULTS]
#   --tune-allocator       both harnesses (CGAL's and unfold's) run with glibc malloc set as
#                          unfold-server sets it (solver/platform/include/unfold/platform/
#                          allocator.h); default: glibc's own settings on both sides [TUNE_ALLOCATOR=1]
#   --unfold-args "..."    extra arguments for every unfold run; unfold is then timed by its
#                          CLI's single run (the harness takes no options) [UNFOLD_ARGS]
#   (UNFOLD_TARGET: CMake target of the CLI, default "unfold")
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=bench/common.sh
source "$ROOT/bench/common.sh"
BUILD="${BUILD:-$ROOT/build-bench}"
JOBS="${JOBS:-1}"
REPS="${REPS:-3}"
MIN_TIME_MS="${MIN_TIME_MS:-500}"
ARAP_REPS="${ARAP_REPS:-1}"
ARAP_MAX_FACES="${ARAP_MAX_FACES:-0}"
TIMEOUT="${TIMEOUT:-300}"
PRESETS="${PRESETS:-lscm abf_like}"
MESH_DIR="${MESH_DIR:-$ROOT/../shared/meshes/disk}"
UNFOLD="${UNFOLD:-}"
RESULTS="${RESULTS:-}"
UNFOLD_ARGS="${UNFOLD_ARGS:-}"
UNFOLD_TARGET="${UNFOLD_TARGET:-unfold}"
TUNE_ALLOCATOR="${TUNE_ALLOCATOR:-0}"
DO_BUILD=1
NO_ARAP=0
MESHES=()

usage() { sed -n '2,30p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }

while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) BUILD="$2"; shift 2 ;;
    --no-build) DO_BUILD=0; shift ;;
    --jobs) JOBS="$2"; shift 2 ;;
    --reps) REPS="$2"; shift 2 ;;
    --min-time-ms) MIN_TIME_MS="$2"; shift 2 ;;
    --arap-reps) ARAP_REPS="$2"; shift 2 ;;
    --arap-max-faces) ARAP_MAX_FACES="$2"; shift 2 ;;
    --no-arap) NO_ARAP=1; shift ;;
    --timeout) TIMEOUT="$2"; shift 2 ;;
    --presets) PRESETS="$2"; shift 2 ;;
    --unfold) UNFOLD="$2"; shift 2 ;;
    --results) RESULTS="$2"; shift 2 ;;
    --unfold-args) UNFOLD_ARGS="$2"; shift 2 ;;
    --tune-allocator) TUNE_ALLOCATOR=1; shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; MESHES+=("$@"); break ;;
    -*) echo "run_bench.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) MESHES+=("$1"); shift ;;
  esac
done
UNFOLD="${UNFOLD:-$BUILD/bin/unfold}"
RESULTS="${RESULTS:-$BUILD/bench-results.jsonl}"

for tool in python3 timeout; do
  command -v "$tool" >/dev/null || { echo "run_bench.sh: $tool not found" >&2; exit 1; }
done

log() { echo "[bench] $*" >&2; }

if [[ ${#MESHES[@]} -eq 0 ]]; then
  mapfile -t MESHES < <(bench_default_discs "$MESH_DIR")
  if [[ ${#MESHES[@]} -eq 0 ]]; then
    echo "run_bench.sh: no meshes found in $MESH_DIR" >&2
    exit 1
  fi
fi

# ---------------------------------------------------------------------------------------------
# Build.
if [[ $DO_BUILD -eq 1 ]]; then
  log "configuring $BUILD (Release, UNFOLD_BUILD_BENCH=ON, tests off)"
  mkdir -p "$BUILD"
  cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DUNFOLD_BUILD_BENCH=ON \
    -DUNFOLD_BUILD_TESTS=OFF >"$BUILD/bench-configure.log" 2>&1 \
    || { cat "$BUILD/bench-configure.log" >&2; echo "run_bench.sh: configure failed" >&2; exit 1; }
  log "building cgal_parameterize (-j$JOBS)"
  cmake --build "$BUILD" -j"$JOBS" --target cgal_parameterize >&2 \
    || { echo "run_bench.sh: building cgal_parameterize failed" >&2; exit 1; }
  # The CLI target may not exist yet (or be mid-rewrite): failing to build it only drops the
  # unfold rows.
  log "building $UNFOLD_TARGET and unfold_parameterize (-j$JOBS)"
  cmake --build "$BUILD" -j"$JOBS" --target "$UNFOLD_TARGET" unfold_parameterize >"$BUILD/bench-unfold-build.log" 2>&1 \
    || log "building the unfold CLI (target $UNFOLD_TARGET) failed: see $BUILD/bench-unfold-build.log"
fi
CGAL_TOOL="$BUILD/bin/cgal_parameterize"
[[ -x "$CGAL_TOOL" ]] || { echo "run_bench.sh: $CGAL_TOOL missing" >&2; exit 1; }
HARNESS="$BUILD/bin/unfold_parameterize"
HAVE_UNFOLD=1
if [[ ! -x "$UNFOLD" || ! -x "$HARNESS" ]]; then
  HAVE_UNFOLD=0
  log "unfold CLI ($UNFOLD) or $HARNESS not found: skipping the unfold rows"
fi

HARNESS_ARGS=()
[[ "$TUNE_ALLOCATOR" == 1 ]] && HARNESS_ARGS=(--tune-allocator)

# ---------------------------------------------------------------------------------------------
# Runs. Each run appends one JSON line {mesh, method, status, wall_ms, rc, result} to $RESULTS.
WORK="$(mktemp -d "${TMPDIR:-/tmp}/unfold-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
mkdir -p "$(dirname "$RESULTS")"
: >"$RESULTS"

now_ns() { date +%s%N; }
ms_between() {  # T0_NS T1_NS -> milliseconds with 3 decimals
  local us=$(( ($2 - $1) / 1000 ))
  printf '%d.%03d' $((us / 1000)) $((us % 1000))
}

# record MESH METHOD STATUS WALL_MS RC RESULT_FILE|""  -> one JSON line
record() {
  python3 - "$@" >>"$RESULTS" <<'EOF'
import json, sys
mesh, method, status, wall, rc, path = sys.argv[1:7]
result = None
if path:
    try:
        with open(path) as f:
            text = f.read().strip()
        # cgal_parameterize prints one line; take the last JSON object line to be safe.
        lines = [l for l in text.splitlines() if l.strip().startswith("{")]
        result = json.loads(lines[-1] if lines and path.endswith(".out") else text)
    except Exception as e:  # unreadable or invalid output
        if status == "ok":
            status = "bad output"
        result = {"error": str(e)}
print(json.dumps({"mesh": mesh, "method": method, "status": status,
                  "wall_ms": float(wall) if wall else None, "rc": int(rc) if rc else None,
                  "result": result}))
EOF
}

# json_field FILE KEY -> value or empty
json_field() {
  python3 - "$1" "$2" <<'EOF' 2>/dev/null
import json, sys
try:
    d = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
    v = d.get(sys.argv[2])
    print("" if v is None else v)
except Exception:
    pass
EOF
}

run_cgal() {  # MESH METHOD REPS MIN_TIME_MS
  local mesh="$1" method="$2" reps="$3" min_time="$4" out="$WORK/cgal.out" t0 t1 rc status
  t0=$(now_ns)
  timeout "$TIMEOUT" "$CGAL_TOOL" "$mesh" --method "$method" --reps "$reps" --min-time-ms "$min_time" \
    "${HARNESS_ARGS[@]}" >"$out" 2>"$WORK/cgal.err"
  rc=$?
  t1=$(now_ns)
  case $rc in
    0) status=ok ;;
    124|137) status=timeout ;;
    *) status="failed (rc $rc)" ;;
  esac
  [[ $rc -eq 0 ]] || log "cgal_$method on $(basename "$mesh"): $status $(tail -c 300 "$WORK/cgal.err" | tr '\n' ' ')"
  record "$mesh" "cgal_$method" "$status" "$(ms_between "$t0" "$t1")" "$rc" \
    "$([[ -s $out ]] && echo "$out")"
}

run_unfold() {  # MESH PRESET
  # Timed as CGAL is: unfold_parameterize calls unfold::parameterize $REPS times in one process
  # (best call, stats JSON of that call). The CLI runs once too, for the wall time of a whole
  # fresh process (file IO, start-up and metrics included) and to check that it succeeds.
  local mesh="$1" preset="$2" out="$WORK/unfold.out" t0 t1 rc status wall
  rm -f "$out"
  t0=$(now_ns)
  # shellcheck disable=SC2086
  timeout "$TIMEOUT" "$UNFOLD" "$mesh" -o "$WORK/uv.obj" --preset "$preset" --stats "$WORK/try.json" \
    --quiet $UNFOLD_ARGS >"$WORK/unfold.log" 2>&1
  rc=$?
  t1=$(now_ns)
  wall="$(ms_between "$t0" "$t1")"
  if [[ $rc -eq 0 && -z "$UNFOLD_ARGS" ]]; then
    timeout "$TIMEOUT" "$HARNESS" "$mesh" --preset "$preset" --reps "$REPS" --min-time-ms "$MIN_TIME_MS" \
      "${HARNESS_ARGS[@]}" >"$out" 2>>"$WORK/unfold.log"
    rc=$?
  elif [[ $rc -eq 0 ]]; then
    cp "$WORK/try.json" "$out"  # extra CLI arguments: the CLI's own single run
  fi
  case $rc in
    0) status=ok ;;
    124|137) status=timeout ;;
    *) status="failed (rc $rc)" ;;
  esac
  [[ $rc -eq 0 ]] || log "unfold $preset on $(basename "$mesh"): $status $(tail -c 300 "$WORK/unfold.log" | tr '\n' ' ')"
  record "$mesh" "unfold_$preset" "$status" "$wall" "$rc" "$([[ -s $out ]] && echo "$out")"
}

for mesh in "${MESHES[@]}"; do
  if [[ ! -f "$mesh" ]]; then
    log "no such mesh: $mesh"
    record "$mesh" "cgal_lscm" "missing file" "" "" ""
    continue
  fi
  log "$(basename "$mesh"): cgal lscm"
  run_cgal "$mesh" lscm "$REPS" "$MIN_TIME_MS"
  faces="$(json_field "$WORK/cgal.out" faces)"
  if [[ $NO_ARAP -eq 1 ]]; then
    record "$mesh" "cgal_arap" "skipped" "" "" ""
  elif [[ "$ARAP_MAX_FACES" -gt 0 && -n "$faces" && "$faces" -gt "$ARAP_MAX_FACES" ]]; then
    log "$(basename "$mesh"): cgal arap skipped ($faces faces > $ARAP_MAX_FACES)"
    record "$mesh" "cgal_arap" "skipped" "" "" ""
  else
    log "$(basename "$mesh"): cgal arap"
    run_cgal "$mesh" arap "$ARAP_REPS" 0
  fi
  if [[ $HAVE_UNFOLD -eq 1 ]]; then
    for preset in $PRESETS; do
      log "$(basename "$mesh"): unfold $preset"
      run_unfold "$mesh" "$preset"
    done
  fi
done

# ---------------------------------------------------------------------------------------------
# Table.
python3 - "$RESULTS" "$HAVE_UNFOLD" "$UNFOLD" "$REPS" "$MIN_TIME_MS" "$TUNE_ALLOCATOR" <<'EOF'
import json, os, sys

path, have_unfold, unfold = sys.argv[1], sys.argv[2] == "1", sys.argv[3]
reps, min_time_ms = sys.argv[4], sys.argv[5]
tuned_allocator = sys.argv[6] == "1"
rows = [json.loads(l) for l in open(path) if l.strip()]

def metric(res, key):
    """A metric from cgal_parameterize output or unfold stats (top level or under 'metrics')."""
    if not isinstance(res, dict):
        return None
    if key in res:
        return res[key]
    for sub in ("metrics", "stats"):
        if isinstance(res.get(sub), dict) and key in res[sub]:
            return res[sub][key]
    return None

def times(row):
    """(time_ms, solve_ms) for a row: CGAL's best parameterize() call; unfold's time_ms.total less
    time_ms.metrics (CGAL's time has no metrics either), and time_ms.solve."""
    res = row.get("result") or {}
    if row["method"].startswith("cgal_"):
        t = res.get("time_ms") if isinstance(res, dict) else None
        return t, t
    tm = metric(res, "time_ms")
    if isinstance(tm, dict):
        total = tm.get("total")
        if total is not None:
            total -= tm.get("metrics", 0) or 0
        return total, tm.get("solve")
    if isinstance(tm, (int, float)):
        return tm, None
    return None, None

def fmt(x, digits=4):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int):
        return f"{x:,}"
    if isinstance(x, float):
        if x != x:
            return "nan"
        return f"{x:.{digits}g}" if abs(x) < 1e6 else f"{x:.3e}"
    return str(x)

def fmt_ms(x):
    if x is None:
        return "-"
    return f"{x:.2f}" if x < 10 else (f"{x:.1f}" if x < 1e5 else f"{x:,.0f}")

base = {}
for r in rows:
    if r["method"] == "cgal_lscm" and r["status"] == "ok":
        base[r["mesh"]] = times(r)[0]

faces_by_mesh = {}
for r in rows:
    f = metric(r.get("result"), "faces")
    if isinstance(f, int) and r["mesh"] not in faces_by_mesh:
        faces_by_mesh[r["mesh"]] = f

def first_call(row):
    runs = (row.get("result") or {}).get("time_ms_runs") if isinstance(row.get("result"), dict) else None
    return runs[0] if isinstance(runs, list) and runs else None

head = ["mesh", "faces", "method", "time ms", "x CGAL LSCM", "1st call ms", "solve ms", "wall ms",
        "angle err", "area ratio", "length ratio", "flips", "overlaps"]
print("| " + " | ".join(head) + " |")
print("|" + "|".join(["---"] * 3 + ["---:"] * (len(head) - 3)) + "|")
for r in rows:
    name = os.path.basename(r["mesh"])
    faces = faces_by_mesh.get(r["mesh"])
    if r["status"] != "ok":
        status = r["status"]
        err = (r.get("result") or {}).get("error") if isinstance(r.get("result"), dict) else None
        if err:
            status += ": " + str(err).replace("|", "/")[:80]
        cells = [name, fmt(faces), r["method"], status] + [""] * (len(head) - 4)
        print("| " + " | ".join(cells) + " |")
        continue
    res = r["result"]
    t, solve = times(r)
    b = base.get(r["mesh"])
    ratio = f"{t / b:.2f}" if (t is not None and b) else "-"
    cells = [name, fmt(faces), r["method"], fmt_ms(t), ratio, fmt_ms(first_call(r)), fmt_ms(solve),
             fmt_ms(r.get("wall_ms")),
             fmt(metric(res, "angle_error_mean_rad")), fmt(metric(res, "area_ratio_mean")),
             fmt(metric(res, "length_ratio_mean")), fmt(metric(res, "flipped_faces")),
             fmt(metric(res, "overlapping_faces"))]
    print("| " + " | ".join(cells) + " |")
print()
print(f"time ms: best of {reps} or more calls in one process (more, up to 200, until they took {min_time_ms} ms)."
      " CGAL: parameterize()"
      " (Surface_mesh_parameterization, default solvers); unfold: unfold::parameterize, its stats"
      " time_ms.total less time_ms.metrics (validation, structure, start layout, solve)."
      " 1st call ms: the first of those calls. solve ms: unfold time_ms.solve."
      " wall ms: the whole process: one unfold CLI run for unfold rows (start-up, file IO and metrics included), the cgal_parameterize run with all its calls for CGAL rows. x CGAL LSCM: time ms /"
      " CGAL LSCM time ms on the same mesh. Metrics per method.md section 8 (unfold::compute_metrics).")
print()
print("allocator: glibc malloc as unfold-server sets it (--tune-allocator), on both sides." if tuned_allocator else
      "allocator: glibc malloc's default settings on both sides (unfold-server's: --tune-allocator).")
if not have_unfold:
    print()
    print(f"unfold rows skipped: no CLI at {unfold} (not built yet?).")
EOF
