#!/usr/bin/env bash
# Our repack (unfold --repack) against Blender's UV > Pack Islands on the same OBJ files, same
# margin, both outputs measured by one script (repack_measure.py: UV area of the faces over
# [0,1]^2, the islands' gap in texels, UVs outside the square).
#
#   bench/repack_vs_blender.sh [MESH.obj ...]    (default: spot.obj's own UVs, and the CLI's
#                                                 atlas of spot.obj)
# Environment: BUILD_DIR (default build), RESOLUTION (default 1024), PADDING (texels, default 4;
# Blender's margin is PADDING / RESOLUTION of the square), BLENDER (default blender).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
UNFOLD="$ROOT/$BUILD_DIR/bin/unfold"
BLENDER="${BLENDER:-blender}"
RESOLUTION="${RESOLUTION:-1024}"
PADDING="${PADDING:-4}"
[[ -x "$UNFOLD" ]] || { echo "missing $UNFOLD (build first)" >&2; exit 2; }
command -v "$BLENDER" >/dev/null || { echo "missing blender (apt-get install blender)" >&2; exit 2; }
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

if [[ $# -gt 0 ]]; then
  inputs=("$@")
else
  cp "$ROOT/tests/data/closed/spot.obj" "$WORK/spot_own_uvs.obj"
  "$UNFOLD" "$ROOT/tests/data/closed/spot.obj" -o "$WORK/spot_cli_atlas.obj" --quiet >/dev/null
  inputs=("$WORK/spot_own_uvs.obj" "$WORK/spot_cli_atlas.obj")
fi
MARGIN="$(python3 -c "print($PADDING / $RESOLUTION)")"
printf '%-22s %-8s %10s %10s %9s %9s %8s\n' mesh tool islands efficiency min_gap outside time_s
for src in "${inputs[@]}"; do
  name="$(basename "$src" .obj)"
  t0=$(date +%s.%N)
  "$UNFOLD" "$src" -o "$WORK/$name.unfold.obj" --repack --quiet \
    --options "{\"packing\": {\"resolution\": $RESOLUTION, \"padding\": $PADDING}}" >"$WORK/$name.stats.json"
  t1=$(date +%s.%N)
  "$BLENDER" -b --factory-startup --python "$ROOT/bench/repack_blender.py" -- "$src" "$WORK/$name.blender.obj" "$MARGIN" \
    >"$WORK/$name.blender.log" 2>&1 || { tail -20 "$WORK/$name.blender.log"; exit 1; }
  t2=$(date +%s.%N)
  for tool in unfold blender; do
    dt=$([[ $tool == unfold ]] && echo "$t1 - $t0" || echo "$t2 - $t1")
    python3 "$ROOT/bench/repack_measure.py" "$WORK/$name.$tool.obj" "$RESOLUTION" |
      awk -v n="$name" -v t="$tool" -v dt="$(echo "$dt" | bc)" '{printf "%-22s %-8s %10s %10s %9s %9s %8.2f\n", n, t, $1, $2, $3, $4, dt}'
  done
  python3 "$ROOT/bench/repack_measure.py" "$src" "$RESOLUTION" | awk -v n="$name" '{printf "%-22s %-8s %10s %10s (input: UV area over its bounding square)\n", n, "input", $1, $5}'
done
