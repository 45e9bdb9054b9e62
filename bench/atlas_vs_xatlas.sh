#!/usr/bin/env bash
# Ours (the unfold CLI's atlas path) against xatlas (gltf-transform unwrap, watlas) on the glTF
# samples, in one go. Both outputs are measured by the same program (atlas_measure, built with the
# tests): charts = components of the UV mesh, mean angle error and area ratio from
# unfold::compute_metrics, packing efficiency = UV area / area of [0,1]^2, wall time per tool.
#
#   bench/atlas_vs_xatlas.sh [SAMPLE.glb ...]
# Environment: BUILD_DIR (default build), PADDING (our packing.padding, default 1: xatlas'
# bilinear margin; ours defaults to 4), PRESET (default abf_like), THREADS (our --threads, default
# 0: one per core).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
THREADS="${THREADS:-0}"
UNFOLD="$ROOT/$BUILD_DIR/bin/unfold"
MEASURE="$ROOT/$BUILD_DIR/bin/atlas_measure"
XATLAS="$ROOT/tools/node/node_modules/.bin/gltf-transform"
PADDING="${PADDING:-1}"
PRESET="${PRESET:-abf_like}"
MESHES="$ROOT/../shared/meshes/gltf"
for tool in "$UNFOLD" "$MEASURE" "$XATLAS"; do
  [[ -x "$tool" ]] || { echo "missing $tool (build unfold and atlas_measure; scripts/install-node-tools.sh)" >&2; exit 2; }
done
if [[ $# -gt 0 ]]; then
  samples=("$@")
else
  samples=("$MESHES/Duck/glTF-Binary/Duck.glb" "$MESHES/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb"
           "$MESHES/BoxTextured/glTF-Binary/BoxTextured.glb"
           "$MESHES/AnimatedMorphSphere/glTF-Binary/AnimatedMorphSphere.glb"
           "$MESHES/2CylinderEngine/glTF-Binary/2CylinderEngine.glb")
fi
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
OPTIONS="{\"preset\": \"$PRESET\", \"overwrite\": true, \"packing\": {\"padding\": $PADDING}}"

now() { date +%s.%N; }
rows="$WORK/rows.jsonl"
for src in "${samples[@]}"; do
  name="$(basename "$src" .glb)"
  t0=$(now)
  "$XATLAS" unwrap "$src" "$WORK/$name.xatlas.glb" --overwrite >/dev/null 2>"$WORK/$name.xatlas.err" ||
    { echo "xatlas failed on $src" >&2; cat "$WORK/$name.xatlas.err" >&2; exit 1; }
  t1=$(now)
  "$UNFOLD" "$src" -o "$WORK/$name.unfold.glb" --options "$OPTIONS" --threads "$THREADS" --quiet >/dev/null
  t2=$(now)
  x="$("$MEASURE" "$WORK/$name.xatlas.glb" 0)"
  u="$("$MEASURE" "$WORK/$name.unfold.glb" 0)"
  echo "{\"sample\": \"$name\", \"xatlas\": $x, \"xatlas_s\": $(awk "BEGIN{print $t1 - $t0}"), \"unfold\": $u, \"unfold_s\": $(awk "BEGIN{print $t2 - $t1}")}" >>"$rows"
done

python3 - "$rows" "$PADDING" "$PRESET" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print(f"unfold: preset {sys.argv[3]}, packing.padding {sys.argv[2]} texels at 1024; xatlas: gltf-transform unwrap defaults")
head = f"| sample | triangles | charts (ours / xatlas) | mean angle error, rad | area ratio | packing efficiency | flipped | time, s |"
print(head)
print("|---|---|---|---|---|---|---|---|")
tot = {"u_charts": 0, "x_charts": 0, "u_s": 0.0, "x_s": 0.0, "tri": 0}
acc = {k: 0.0 for k in ["ua", "xa", "ur", "xr", "ue", "xe"]}
for r in rows:
    u, x = r["unfold"], r["xatlas"]
    n = u["triangles"]
    tot["tri"] += n; tot["u_charts"] += u["charts"]; tot["x_charts"] += x["charts"]
    tot["u_s"] += r["unfold_s"]; tot["x_s"] += r["xatlas_s"]
    for k, key in [("a", "angle_error_mean_rad"), ("r", "area_ratio_mean"), ("e", "packing_efficiency")]:
        acc["u" + k] += u[key] * n; acc["x" + k] += x[key] * n
    print(f"| {r['sample']} | {n} | {u['charts']} / {x['charts']} | {u['angle_error_mean_rad']:.4f} / {x['angle_error_mean_rad']:.4f} "
          f"| {u['area_ratio_mean']:.3f} / {x['area_ratio_mean']:.3f} | {u['packing_efficiency']:.3f} / {x['packing_efficiency']:.3f} "
          f"| {u['flipped_faces']} / {x['flipped_faces']} | {r['unfold_s']:.1f} / {r['xatlas_s']:.1f} |")
w = max(tot["tri"], 1)
print(f"| **all** (triangle-weighted means) | {tot['tri']} | {tot['u_charts']} / {tot['x_charts']} | {acc['ua']/w:.4f} / {acc['xa']/w:.4f} "
      f"| {acc['ur']/w:.3f} / {acc['xr']/w:.3f} | {acc['ue']/w:.3f} / {acc['xe']/w:.3f} | | {tot['u_s']:.1f} / {tot['x_s']:.1f} |")
print()
print("targets: charts < 0.5x xatlas: %.2fx; angle error <= 1.5x: %.2fx; area ratio >= 0.9 or xatlas': %.3f vs %.3f; "
      "packing >= xatlas': %.3f vs %.3f; time < xatlas': %.2fx" % (
      tot["u_charts"] / max(tot["x_charts"], 1), (acc["ua"] / w) / max(acc["xa"] / w, 1e-12), acc["ur"] / w, acc["xr"] / w,
      acc["ue"] / w, acc["xe"] / w, tot["u_s"] / max(tot["x_s"], 1e-9)))
PY
