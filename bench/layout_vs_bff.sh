#!/usr/bin/env bash
# The default layout against Boundary First Flattening and ABF++ (issue 22), on the discs of
# ../shared/meshes/disk: Unfold (the CLI, whole process), CGAL LSCM (parameterize() in
# cgal_parameterize) and Blender's Unwrap, angle based (ABF++: bench/abf_blender.py, when
# `blender` is installed; the unwrap operator's time), every output measured by one program,
# bench/layout_measure (angle error and area ratio as method.md section 8 defines them, flips,
# overlaps, triangles stretched more than 10:1). BFF is not packaged for Debian: its figures are
# the reference ones below, measured by the session that filed issue 22 (bff-command-line built
# from its public repository, free boundary, no cones) on this machine at commit 4f0ae5f; so are
# the ABF++ ones, kept beside this run's.
#
#   bench/layout_vs_bff.sh [MESH ...]      (default: the seven discs of the reference table)
#
# Environment: BUILD (bench build with layout_measure and cgal_parameterize, default
# build-bench: bench/run_bench.sh builds it), UNFOLD (default build/bin/unfold), UNFOLD_BASE (an
# older unfold CLI, timed in the same run: the issue judges time against 4f0ae5f's), OPTIONS
# (unfold --options JSON, default '{}': the default preset), BASE_OPTIONS (the options of the
# UNFOLD_BASE runs, default OPTIONS; UNFOLD_BASE=build/bin/unfold BASE_OPTIONS='{}' times a
# variant against the default preset in the same run), RUNS (unfold runs per mesh, the fastest
# kept, default 3), BLENDER (default blender; "-" skips it), MESH_DIR.
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=bench/common.sh
source "$ROOT/bench/common.sh"
BUILD="${BUILD:-$ROOT/build-bench}"
UNFOLD="${UNFOLD:-$ROOT/build/bin/unfold}"
UNFOLD_BASE="${UNFOLD_BASE:-}"
OPTIONS="${OPTIONS:-{\}}"
BASE_OPTIONS="${BASE_OPTIONS:-$OPTIONS}"
RUNS="${RUNS:-3}"
BLENDER="${BLENDER:-blender}"
MESH_DIR="${MESH_DIR:-$ROOT/../shared/meshes/disk}"
MEASURE="$BUILD/bin/layout_measure"
CGAL="$BUILD/bin/cgal_parameterize"
bench_require layout_vs_bff.sh "$MEASURE" "$CGAL" "$UNFOLD"
[[ -z "$UNFOLD_BASE" ]] || bench_require layout_vs_bff.sh "$UNFOLD_BASE"
if [[ "$BLENDER" != "-" ]] && ! command -v "$BLENDER" >/dev/null; then
  echo "layout_vs_bff.sh: no $BLENDER (apt-get install blender): ABF++ from the reference figures only" >&2
  BLENDER="-"
fi

# Reference figures of issue 22 (angle error, area ratio, seconds): BFF whole process, Blender
# 3.4 ABF++ the UV step inside Blender.
declare -A BFF=(
  [face]="0.0197 0.748 0.62" [hemisphere]="0.0113 0.845 0.07" [spothead]="0.0374 0.291 0.17"
  [lilium]="0.0064 0.930 0.13" [snail]="0.0087 0.920 0.04" [cat_head]="0.1507 0.518 0.02"
  [camel_b]="0.0620 0.855 0.08")
declare -A ABF=(
  [face]="0.0192 0.749 5.7" [hemisphere]="0.0113 0.845 0.18" [spothead]="0.0370 0.292 0.47"
  [lilium]="0.0063 0.929 0.29" [snail]="0.0085 0.922 0.04" [cat_head]="0.1262 0.506 0.01"
  [camel_b]="0.0568 0.837 0.14")

if [[ $# -gt 0 ]]; then
  meshes=("$@")
else
  meshes=()
  for n in face hemisphere spothead lilium snail cat_head camel_b; do meshes+=("$MESH_DIR/$n.obj"); done
fi
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

json() { python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(d.get(sys.argv[2], 'nan'))" "$1" "$2"; }
fmt() { python3 -c "import sys; print('%.4f / %.3f' % (float(sys.argv[1]), float(sys.argv[2])))" "$1" "$2"; }
# Best wall time of RUNS runs of an unfold CLI; the last run's output stays in $3.
time_unfold() {  # CLI MESH OUT.obj OPTIONS
  local best="" t0 t1 dt
  for ((r = 0; r < RUNS; ++r)); do
    t0=$(date +%s.%N)
    "$1" "$2" -o "$3" --quiet --options "$4" >/dev/null 2>"$WORK/err" || { echo "error"; return; }
    t1=$(date +%s.%N)
    dt=$(echo "$t1 - $t0" | bc)
    if [[ -z "$best" ]] || (($(echo "$dt < $best" | bc))); then best=$dt; fi
  done
  printf '%.3f' "$best"
}

echo "Options: $OPTIONS; unfold: $UNFOLD${UNFOLD_BASE:+; base: $UNFOLD_BASE, options $BASE_OPTIONS}; load $(cut -d' ' -f1-3 /proc/loadavg)"
echo
printf '| disc | BFF (ref) angle / area / s | ABF++ (ref) angle / area / s | Blender ABF++ here angle / area / UV step s | CGAL LSCM angle / area / ms | Unfold angle / area / wall s | base wall s | Unfold flips, overlaps, >10:1 | ahead of BFF and ABF++ |\n'
printf '|---|---|---|---|---|---|---|---|---|\n'
for mesh in "${meshes[@]}"; do
  name="$(basename "${mesh%.*}")"
  # Unfold
  t_unfold=$(time_unfold "$UNFOLD" "$mesh" "$WORK/$name.unfold.obj" "$OPTIONS")
  t_base="-"
  [[ -z "$UNFOLD_BASE" ]] || t_base=$(time_unfold "$UNFOLD_BASE" "$mesh" "$WORK/$name.base.obj" "$BASE_OPTIONS")
  u=$("$MEASURE" "$WORK/$name.unfold.obj" 2>/dev/null || echo '{}')
  # CGAL LSCM
  c=$("$CGAL" "$mesh" --method lscm --reps 3 --uv-out "$WORK/$name.cgal.obj" 2>/dev/null || echo '{}')
  cm=$("$MEASURE" "$WORK/$name.cgal.obj" 2>/dev/null || echo '{}')
  # Blender ABF++
  blender_cell="-"
  ba="" bar=""
  if [[ "$BLENDER" != "-" ]]; then
    if "$BLENDER" -b --factory-startup --python "$ROOT/bench/abf_blender.py" -- "$mesh" "$WORK/$name.abf.obj" \
      >"$WORK/$name.blender.log" 2>&1 && [[ -s "$WORK/$name.abf.obj" ]]; then
      b=$("$MEASURE" "$WORK/$name.abf.obj" 2>/dev/null || echo '{}')
      ba=$(json "$b" angle_error_mean_rad)
      bar=$(json "$b" area_ratio_mean)
      bt=$(awk '/^uv_step_s/ {printf "%.3f", $2}' "$WORK/$name.blender.log")
      blender_cell="$(fmt "$ba" "$bar") / $bt"
    else
      blender_cell="failed"
    fi
  fi
  ref_b=(${BFF[$name]:-nan nan nan})
  ref_a=(${ABF[$name]:-nan nan nan})
  ua=$(json "$u" angle_error_mean_rad)
  uar=$(json "$u" area_ratio_mean)
  verdict=$(python3 - "$ua" "$uar" "${ref_b[0]}" "${ref_b[1]}" "${ref_a[0]}" "${ref_a[1]}" "${ba:-nan}" "${bar:-nan}" <<'PY'
import math, sys
ua, uar, bffa, bffr, abfa, abfr, ha, hr = map(float, sys.argv[1:])
angles = [x for x in (bffa, abfa, ha) if not math.isnan(x)]
areas = [x for x in (bffr, abfr, hr) if not math.isnan(x)]
if math.isnan(ua) or not angles:
    print("-")
else:
    # Figures printed to 4 (angle) and 3 (area) places: equal to that precision counts as level.
    a_ok = round(ua, 4) <= round(min(angles), 4)
    r_ok = round(uar, 3) >= round(max(areas), 3)
    print({(True, True): "yes", (True, False): "angle only", (False, True): "area only", (False, False): "no"}[(a_ok, r_ok)])
PY
)
  printf '| %s | %s / %s | %s / %s | %s | %s / %s | %s / %s | %s | %s, %s, %s | %s |\n' "$name" \
    "$(fmt "${ref_b[0]}" "${ref_b[1]}")" "${ref_b[2]}" "$(fmt "${ref_a[0]}" "${ref_a[1]}")" "${ref_a[2]}" \
    "$blender_cell" "$(fmt "$(json "$cm" angle_error_mean_rad)" "$(json "$cm" area_ratio_mean)")" \
    "$(printf '%.2f' "$(json "$c" time_ms)")" "$(fmt "$ua" "$uar")" "$t_unfold" "$t_base" \
    "$(json "$u" flipped_faces)" "$(json "$u" overlapping_faces)" "$(json "$u" collapsed_triangles)" "$verdict"
done
