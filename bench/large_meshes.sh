#!/usr/bin/env bash
# Large meshes (issue 21): wall time, peak RSS and stage times of CGAL LSCM, `unfold --preset lscm`,
# the default preset and the atlas on generated bumpy discs of 100k, 400k and 1M faces and the 1M
# bumpy torus, one process per run, as a Markdown table.
#
#   bench/large_meshes.sh                      (everything: ~6 min on a 2-core machine)
#   SIZES="100k" RUNS="cgal lscm" bench/large_meshes.sh    (a quick subset)
#
# Environment:
#   SIZES     disc sizes, any of "100k 400k 1m" (default all three); "none" for no disc
#   TORUS     1 (default): also the 1M torus atlas; 0: not
#   RUNS      any of "cgal lscm default" on the discs (default all three); the torus gets the atlas
#   THREADS   --threads of the atlas run (default 2)
#   BUILD     build tree with bin/unfold (default <repo>/build)
#   UNFOLD    the CLI measured (default $BUILD/bin/unfold)
#   UNFOLD_BASE  a second CLI (an older build): every unfold run is then made with it too, right
#             before, in rows marked "(base)", so before/after come from the same machine state
#   CGAL_TOOL bin/cgal_parameterize (default: $BUILD/bin, else <repo>/build-bench/bin; built with
#             -DUNFOLD_BUILD_BENCH=ON, as bench/run_bench.sh does); the cgal run is skipped with a
#             note when it is missing
#   MESHES    where the generated meshes are kept between runs (default $BUILD/large_meshes)
#   OUT       where outputs, stats and /usr/bin/time logs go (default $MESHES/out)
#   TIMEOUT   seconds per run (default 600)
#
# Columns: wall time, CPU time (user + system) and peak RSS of the whole process (/usr/bin/time -v:
# reading the mesh, the solve, writing the OBJ; on a loaded machine the CPU time moves less than
# the wall time), the peak RSS per face (bytes: what a service plans a job's memory by),
# unfold's per-stage time_ms from --stats (validate, structure, initialize,
# solve, metrics; the atlas: repair, charts, parameterize, pack, metrics), the wall ratio to CGAL
# LSCM's whole process on the same mesh, and the growth exponent of the wall time against the
# previous disc size (log(t2/t1) / log(f2/f1)), and the 1-minute load average when the run
# started (the machine is shared: compare rows of similar load). Quality per run: flipped faces and angle error
# from the stats (CGAL: from unfold::compute_metrics on its layout).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"
MESHES="${MESHES:-$BUILD/large_meshes}"
OUT="${OUT:-$MESHES/out}"
SIZES="${SIZES:-100k 400k 1m}"
TORUS="${TORUS:-1}"
RUNS="${RUNS:-cgal lscm default}"
THREADS="${THREADS:-2}"
TIMEOUT="${TIMEOUT:-600}"
UNFOLD="${UNFOLD:-$BUILD/bin/unfold}"
UNFOLD_BASE="${UNFOLD_BASE:-}"
if [[ -z "${CGAL_TOOL:-}" ]]; then
  CGAL_TOOL="$BUILD/bin/cgal_parameterize"
  [[ -x "$CGAL_TOOL" ]] || CGAL_TOOL="$ROOT/build-bench/bin/cgal_parameterize"
fi
for tool in "$UNFOLD" ${UNFOLD_BASE:+"$UNFOLD_BASE"}; do
  [[ -x "$tool" ]] || { echo "large_meshes.sh: $tool missing (build the tree first)" >&2; exit 1; }
done
[[ -x /usr/bin/time ]] || { echo "large_meshes.sh: /usr/bin/time missing (scripts/install-deps.sh installs it)" >&2; exit 1; }
mkdir -p "$MESHES" "$OUT"
[[ "$SIZES" == none ]] && SIZES=""
for size in $SIZES; do
  case "$size" in 100k|400k|1m) ;; *) echo "large_meshes.sh: unknown size '$size' (100k, 400k, 1m)" >&2; exit 2 ;; esac
done
for run in $RUNS; do
  case "$run" in cgal|lscm|default) ;; *) echo "large_meshes.sh: unknown run '$run' (cgal, lscm, default)" >&2; exit 2 ;; esac
done

grid_of() {  # size -> N of make_bumpy_disc.py (2 N^2 faces)
  case "$1" in
    100k) echo 224 ;; 400k) echo 447 ;; 1m) echo 708 ;;
    *) echo "large_meshes.sh: unknown size '$1' (100k, 400k, 1m)" >&2; exit 2 ;;
  esac
}

mesh_for() {  # disc size | torus -> path, generated once
  local name="$1" path
  if [[ "$name" == torus ]]; then
    path="$MESHES/torus_1m.obj"
    [[ -s "$path" ]] || python3 "$ROOT/bench/make_bumpy_torus.py" "$path" 1000 500
  else
    path="$MESHES/disc_$name.obj"
    [[ -s "$path" ]] || python3 "$ROOT/bench/make_bumpy_disc.py" "$path" "$(grid_of "$name")"
  fi
  echo "$path"
}

# Runs CMD... under /usr/bin/time -v into LOG; prints "wall_s rss_gb rc".
timed() {  # LOG CMD...
  local log="$1" rc=0 load
  load="$(cut -d' ' -f1 /proc/loadavg)"
  shift
  timeout "$TIMEOUT" /usr/bin/time -v "$@" >"$log.stdout" 2>"$log" || rc=$?
  python3 - "$log" "$rc" "$load" <<'PY'
import re, sys
text = open(sys.argv[1], errors="replace").read()
wall = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", text)
rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
w = (int(wall.group(1) or 0) * 3600 + int(wall.group(2)) * 60 + float(wall.group(3))) if wall else float("nan")
r = int(rss.group(1)) / 1e6 if rss else float("nan")
user = re.search(r"User time \(seconds\): ([\d.]+)", text)
syst = re.search(r"System time \(seconds\): ([\d.]+)", text)
cpu = float(user.group(1)) + float(syst.group(1)) if user and syst else float("nan")
print("%.2f %.3f %s %s/%.1f" % (w, r, sys.argv[2], sys.argv[3], cpu))
PY
}

# Stage times and quality from a stats JSON: "validate 0.12, ..." and "flips N, angle X".
stats_summary() {  # STATS.json
  python3 - "$1" <<'PY'
import json, sys
try:
    s = json.load(open(sys.argv[1]))
except Exception as e:
    print("-\t-"); sys.exit(0)
t = s.get("time_ms", {})
order = ["validate", "structure", "initialize", "solve", "repair", "charts", "parameterize", "pack", "metrics"]
stages = ", ".join("%s %.2f" % (k, t[k] / 1e3) for k in order if k in t)
m = s.get("metrics", s)
flips = m.get("flipped_faces", "?")
angle = m.get("angle_error_mean_rad", "?")
area = m.get("area_ratio_mean", "?")
fmt = lambda x: ("%.5g" % x) if isinstance(x, float) else str(x)
extra = ""
charts = s.get("charts")
if isinstance(charts, (int, float)):
    extra = ", charts %d" % charts
elif isinstance(charts, list):
    extra = ", charts %d" % len(charts)
print("%s\tflips %s, angle %s, area %s%s" % (stages, flips, fmt(angle), fmt(area), extra))
PY
}

declare -A CGAL_WALL
echo "unfold: $UNFOLD${UNFOLD_BASE:+, base: $UNFOLD_BASE}"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%FT%TZ), $(git -C "$ROOT" rev-parse --short HEAD)"
echo
echo "| mesh | faces | run | wall s | cpu s | peak RSS GB | bytes / face | stages s (stats time_ms) | quality | / CGAL | growth | load |"
echo "|---|---:|---|---:|---:|---:|---:|---|---|---:|---:|---:|"
prev_faces=""
declare -A PREV_WALL
row() {  # mesh faces run wall rss stages quality (and $load from the caller)
  local mesh="$1" faces="$2" run="$3" wall="$4" rss="$5" stages="$6" quality="$7" ratio="-" growth="-"
  if [[ -n "${CGAL_WALL[$mesh]:-}" && "$run" != cgal* ]]; then
    ratio="$(python3 -c "print('%.2f' % ($wall / ${CGAL_WALL[$mesh]}))")"
  fi
  if [[ -n "$prev_faces" && -n "${PREV_WALL[$run]:-}" && "$mesh" != torus ]]; then
    growth="$(python3 -c "import math; print('%.2f' % (math.log($wall / ${PREV_WALL[$run]}) / math.log($faces / $prev_faces)))")"
  fi
  # Memory per unknown, as the service plans it (per face: a disc has about 1.5 complex unknowns
  # per face): the whole process's peak RSS over the faces.
  local per_face
  per_face="$(python3 -c "import math; r = float('$rss') * 1e9 / $faces; print('-' if math.isnan(r) else '%.0f' % r)")"
  echo "| $mesh | $faces | $run | $wall | ${load#*/} | $rss | $per_face | $stages | $quality | $ratio | $growth | ${load%/*} |"
}

for size in $SIZES; do
  mesh="$(mesh_for "$size")"
  faces="$(grep -c '^f ' "$mesh")"
  declare -A NEW_WALL=()
  for run in $RUNS; do
    log="$OUT/disc_${size}_$run"
    case "$run" in
      cgal)
        if [[ ! -x "$CGAL_TOOL" ]]; then
          echo "| disc_$size | $faces | cgal_lscm | skipped: $CGAL_TOOL missing | | | | | | | | |"
          continue
        fi
        read -r wall rss rc load < <(timed "$log.time" "$CGAL_TOOL" "$mesh" --method lscm --reps 1)
        quality="$(python3 -c "
import json,sys
try:
  j=json.loads(open('$log.time.stdout').read().strip().splitlines()[-1])
  print('parameterize() %.2f\tflips %s, angle %.5g, area %.5g' % (j['time_ms']/1e3, j.get('flipped_faces','?'), j.get('angle_error_mean_rad', float('nan')), j.get('area_ratio_mean', float('nan'))))
except Exception as e: print('-\tfailed')")"
        CGAL_WALL[disc_$size]="$wall"
        row "disc_$size" "$faces" cgal_lscm "$wall" "$rss" "${quality%%$'\t'*}" "${quality#*$'\t'}"
        NEW_WALL[cgal_lscm]="$wall"
        ;;
      lscm|default)
        args=()
        [[ "$run" == lscm ]] && args=(--preset lscm)
        for which in ${UNFOLD_BASE:+base} new; do
          tool="$UNFOLD" name="$run" l="$log"
          [[ "$which" == base ]] && tool="$UNFOLD_BASE" name="$run (base)" l="$log.base"
          read -r wall rss rc load < <(timed "$l.time" "$tool" "$mesh" -o "$l.obj" "${args[@]}" --stats "$l.json" --quiet)
          s="$(stats_summary "$l.json")"
          [[ "$rc" == 0 ]] || s="exit $rc	-"
          row "disc_$size" "$faces" "$name" "$wall" "$rss" "${s%%$'\t'*}" "${s#*$'\t'}"
          NEW_WALL[$name]="$wall"
        done
        ;;
      *) echo "large_meshes.sh: unknown run '$run' (cgal, lscm, default)" >&2; exit 2 ;;
    esac
  done
  for k in "${!NEW_WALL[@]}"; do PREV_WALL[$k]="${NEW_WALL[$k]}"; done
  prev_faces="$faces"
  unset NEW_WALL
done

if [[ "$TORUS" == 1 ]]; then
  mesh="$(mesh_for torus)"
  faces="$(grep -c '^f ' "$mesh")"
  for which in ${UNFOLD_BASE:+base} new; do
    tool="$UNFOLD" name="atlas ($THREADS threads)" l="$OUT/torus_1m_atlas"
    [[ "$which" == base ]] && tool="$UNFOLD_BASE" name="atlas ($THREADS threads, base)" l="$l.base"
    read -r wall rss rc load < <(timed "$l.time" "$tool" "$mesh" -o "$l.obj" --threads "$THREADS" --stats "$l.json" --quiet)
    s="$(stats_summary "$l.json")"
    [[ "$rc" == 0 ]] || s="exit $rc	-"
    row torus "$faces" "$name" "$wall" "$rss" "${s%%$'\t'*}" "${s#*$'\t'}"
  done
fi
