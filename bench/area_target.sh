#!/usr/bin/env bash
# The area-ratio target of bench/run_bench.sh seen from the energy: for every disc, the area
# ratio (method.md section 8) of CGAL's LSCM, of the default preset (abf_like, E = 100 H + A, with
# its injectivity safeguards) and of the default energy's own minimum without them
# (solver.prevent_flips false: Gauss-Newton from the same LSCM start, tolerance 1e-8, up to 500
# iterations), with flips and E of each. Where that unconstrained minimum is injective and
# still below CGAL's area ratio, no minimiser of E = 100 H + A can reach CGAL's figure there.
#
#   bench/area_target.sh [MESH...]        (default: every disc of ../shared/meshes/disk)
# Needs build-bench/bin/{unfold,cgal_parameterize} (bench/run_bench.sh builds them) or BUILD.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=bench/common.sh
source "$ROOT/bench/common.sh"
BUILD="${BUILD:-$ROOT/build-bench}"
MESH_DIR="${MESH_DIR:-$ROOT/../shared/meshes/disk}"
UNFOLD="$BUILD/bin/unfold"
CGAL_TOOL="$BUILD/bin/cgal_parameterize"
bench_require area_target.sh "$UNFOLD" "$CGAL_TOOL"
MESHES=("$@")
[[ ${#MESHES[@]} -gt 0 ]] || mapfile -t MESHES < <(bench_default_discs "$MESH_DIR")
WORK="$(mktemp -d "${TMPDIR:-/tmp}/unfold-area.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
UNCONSTRAINED='{"solver":{"prevent_flips":false,"tolerance":1e-8,"max_iterations":500}}'

echo "| mesh | CGAL LSCM area (flips) | default area (flips) | default E | minimum of E without safeguards: area (flips) | its E | its termination |"
echo "|---|---:|---:|---:|---:|---:|---|"
for mesh in "${MESHES[@]}"; do
  name="$(basename "$mesh")"
  "$CGAL_TOOL" "$mesh" --method lscm --reps 1 >"$WORK/cgal.json" 2>/dev/null || echo '{}' >"$WORK/cgal.json"
  "$UNFOLD" "$mesh" -o "$WORK/a.obj" --quiet --stats "$WORK/default.json" 2>/dev/null || echo '{}' >"$WORK/default.json"
  "$UNFOLD" "$mesh" -o "$WORK/b.obj" --quiet --options "$UNCONSTRAINED" --stats "$WORK/free.json" 2>/dev/null \
    || echo '{}' >"$WORK/free.json"
  python3 - "$name" "$WORK/cgal.json" "$WORK/default.json" "$WORK/free.json" <<'PY'
import json, sys
name, paths = sys.argv[1], sys.argv[2:]
docs = []
for p in paths:
    text = open(p).read().strip()
    try:
        docs.append(json.loads(text))  # unfold --stats: one document
    except ValueError:
        try:
            docs.append(json.loads(text.splitlines()[-1]))  # cgal_parameterize: its last line
        except (ValueError, IndexError):
            docs.append({})
def area(d):
    if "area_ratio_mean" not in d:
        return "failed"
    return f"{d['area_ratio_mean']:.4f} ({d.get('flipped_faces', '?')})"
def energy(d):
    e = d.get("energy", {}).get("total")
    return f"{e:.6g}" if e is not None else ""
cgal, default, free = docs
print(f"| {name} | {area(cgal)} | {area(default)} | {energy(default)} | {area(free)} | {energy(free)} | {free.get('termination', '')} |")
PY
done
