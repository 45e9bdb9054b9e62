#!/usr/bin/env bash
# What one factorisation of the default preset's system costs against CGAL's whole LSCM call:
# per disc, the first factorisation of the dual structure's Gauss-Newton system (V + F + boundary
# edges complex unknowns; the complex preconditioner's, or the real J^T J's on small discs), from
# UNFOLD_TRACE's timer in the last of 5 unfold::parameterize calls in one process, next to the
# best of CGAL LSCM's parameterize() calls in one process, both with the server's malloc settings
# (--tune-allocator). A ratio near or above 1 leaves the default preset's 3x goal about two CGAL
# LSCM calls for everything else (the LSCM start, CG, the energy).
#
#   bench/factorization_vs_cgal.sh [MESH...]   (default: the curved discs of ../shared/meshes/disk)
# Needs build-bench/bin/{unfold_parameterize,cgal_parameterize} (bench/run_bench.sh builds them).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=bench/common.sh
source "$ROOT/bench/common.sh"
BUILD="${BUILD:-$ROOT/build-bench}"
MESH_DIR="${MESH_DIR:-$ROOT/../shared/meshes/disk}"
HARNESS="$BUILD/bin/unfold_parameterize"
CGAL_TOOL="$BUILD/bin/cgal_parameterize"
bench_require factorization_vs_cgal.sh "$HARNESS" "$CGAL_TOOL"
MESHES=("$@")
if [[ ${#MESHES[@]} -eq 0 ]]; then
  for m in snail.obj hemisphere.obj lilium.obj spothead.obj face.obj camelhead.off cat_head.obj camel_b.obj; do
    MESHES+=("$MESH_DIR/$m")
  done
fi
echo "| mesh | unknowns | first factorisation ms | CGAL LSCM ms | ratio |"
echo "|---|---:|---:|---:|---:|"
for mesh in "${MESHES[@]}"; do
  trace="$(UNFOLD_TRACE=1 "$HARNESS" "$mesh" --preset abf_like --reps 5 --tune-allocator 2>&1 >/dev/null)"
  # The last call's lines: from its last "complex n"/"real n" line on.
  last="$(awk '/\[unfold\] (complex|real|two-level) n /{buf=""} {buf=buf $0 "\n"} END{printf "%s", buf}' <<<"$trace")"
  # The two-level preconditioner (the default from 4,000 vertices): its line names the whole
  # system's complex unknowns and the coarse (primal) ones it factorises.
  unknowns="$(grep -m1 -oE '(complex|real) n [0-9]+|two-level n [0-9]+ coarse [0-9]+' <<<"$last" |
              awk '$1 == "two-level" {print $3 " complex, two-level: " $5 " factorised"; next} {print $3 " " $1}')"
  fact="$(grep -m1 -E '\] (complex )?factorize ' <<<"$last" | awk '{print $(NF-1)}')"
  cgal="$("$CGAL_TOOL" "$mesh" --method lscm --reps 5 --min-time-ms 1000 --tune-allocator |
          python3 -c 'import json,sys; print("%.2f" % json.load(sys.stdin)["time_ms"])')"
  ratio="$(python3 -c "print('%.2f' % ($fact / $cgal))")"
  echo "| $(basename "$mesh") | $unknowns | $fact | $cgal | $ratio |"
done
