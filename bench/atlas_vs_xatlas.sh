#!/usr/bin/env bash
# Ours (the unfold CLI's atlas path) against xatlas (gltf-transform's unwrap(), npm watlas) on the
# glTF samples and the closed meshes, in one go, one asset after the other. Both outputs are
# measured from the written files by the same program (atlas_measure, built with the tests):
# charts = components of the UV mesh, mean angle error and area ratio from
# unfold::compute_metrics, packing efficiency = UV area / area of [0,1]^2, texel-density spread
# = max / min over charts of texels per unit surface length, min gap = smallest distance between
# two charts in texels, overlapping faces; wall time per tool.
#
# xatlas runs through bench/xatlas_unwrap.mjs: gltf-transform's unwrap() with its defaults, its
# layout written at one scale (unwrap() divides u by the atlas width and v by its height; here
# both by the longer side), so its efficiency is chart area over the square of the longer side;
# the stretched figure (what `gltf-transform unwrap` writes) is given beside it. Ours runs at
# xatlas' resolution: the longer side of the smallest of its atlases on that asset (one per glTF
# mesh), so that the same padding costs both the same share of the atlas.
#
#   bench/atlas_vs_xatlas.sh [ASSET.glb|.obj|.off|.ply ...]
# Without arguments: the glTF-Binary samples of ../shared/meshes/gltf (special/ included) and
# the closed meshes of ../shared/meshes/closed and tests/data/closed. A mesh file is first made
# a GLB of its positions and triangles (mesh_to_glb, cached in $BUILD_DIR/bench_glb) so that
# both tools read the same triangles; both weld by position and write TEXCOORD_0.
# Environment: BUILD_DIR (default build), PADDING (our packing.padding, default 1: xatlas'
# bilinear margin; ours defaults to 4), PRESET (default abf_like), THREADS (our --threads,
# default 0: one per core), ROWS (also write the measured rows, JSON lines, to this file).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
THREADS="${THREADS:-0}"
UNFOLD="$ROOT/$BUILD_DIR/bin/unfold"
MEASURE="$ROOT/$BUILD_DIR/bin/atlas_measure"
TO_GLB="$ROOT/$BUILD_DIR/bin/mesh_to_glb"
PADDING="${PADDING:-1}"
PRESET="${PRESET:-abf_like}"
MESHES="$ROOT/../shared/meshes"
for tool in "$UNFOLD" "$MEASURE" "$TO_GLB" "$ROOT/tools/node/node_modules/.bin/gltf-transform"; do
  [[ -x "$tool" ]] || { echo "missing $tool (build unfold, atlas_measure and mesh_to_glb; scripts/install-node-tools.sh)" >&2; exit 2; }
done
if [[ $# -gt 0 ]]; then
  samples=("$@")
else
  samples=()
  while IFS= read -r f; do samples+=("$f"); done < <(
    { find "$MESHES/gltf" -path '*glTF-Binary/*.glb'; find "$MESHES/gltf/special" -name '*.glb'; } | sort
    # (tests/data/closed copies some of ../shared/meshes/closed: each content once.)
    find "$MESHES/closed" "$ROOT/tests/data/closed" -maxdepth 1 \( -name '*.obj' -o -name '*.off' -o -name '*.ply' \) |
      xargs sha1sum | sort -s -k1,1 -u | awk '{print $2}' | sort)
fi
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
CACHE="$ROOT/$BUILD_DIR/bench_glb"
mkdir -p "$CACHE"

now() { date +%s.%N; }
rows="${ROWS:-$WORK/rows.jsonl}"
: >"$rows"
for src in "${samples[@]}"; do
  name="$(basename "${src%.*}")"
  case "$src" in
    *.glb | *.gltf) glb="$src" ;;
    *)
      # (Keyed by content: the same name can be two meshes.)
      glb="$CACHE/$name-$(sha1sum "$src" | cut -c1-8).glb"
      [[ -f "$glb" ]] || "$TO_GLB" "$src" "$glb"
      ;;
  esac
  t0=$(now)
  # (xatlas takes triangle lists only: strips and fans fail in its addMesh.)
  if ! sizes="$(node "$ROOT/bench/xatlas_unwrap.mjs" "$glb" "$WORK/$name.xatlas.glb" 2>"$WORK/$name.xatlas.err")"; then
    echo "{\"sample\": \"$name\", \"xatlas_error\": $(grep -m1 -o 'Error: .*' "$WORK/$name.xatlas.err" | python3 -c 'import json,sys; print(json.dumps(sys.stdin.read().strip()))')}" >>"$rows"
    continue
  fi
  t1=$(now)
  res="$(python3 -c 'import json,sys; print(min(max(w, h) for w, h in json.loads(sys.argv[1])["atlases"]))' "$sizes")"
  options="{\"preset\": \"$PRESET\", \"overwrite\": true, \"packing\": {\"padding\": $PADDING, \"resolution\": $res}}"
  t2=$(now)
  "$UNFOLD" "$glb" -o "$WORK/$name.unfold.glb" --options "$options" --threads "$THREADS" --quiet >/dev/null
  t3=$(now)
  x="$("$MEASURE" "$WORK/$name.xatlas.glb" 0 "$res")"
  u="$("$MEASURE" "$WORK/$name.unfold.glb" 0 "$res")"
  echo "{\"sample\": \"$name\", \"resolution\": $res, \"xatlas_sizes\": $sizes, \"xatlas\": $x, \"xatlas_s\": $(awk "BEGIN{print $t1 - $t0}"), \"unfold\": $u, \"unfold_s\": $(awk "BEGIN{print $t3 - $t2}")}" >>"$rows"
done

python3 - "$rows" "$PADDING" "$PRESET" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print(f"unfold: preset {sys.argv[3]}, packing.padding {sys.argv[2]}, packing.resolution = xatlas' (res); "
      "xatlas: gltf-transform unwrap() defaults, written at one scale")
print("| asset | triangles | res | charts (ours / xatlas) | mean angle error, rad | area ratio | packing efficiency "
      "(xatlas stretched) | texel-density spread | min gap, texels | overlapping faces | time, s |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
tot = {"u_charts": 0, "x_charts": 0, "u_s": 0.0, "x_s": 0.0, "tri": 0}
acc = {k: 0.0 for k in ["ua", "xa", "ur", "xr", "ue", "xe"]}
missed = {"packing": [], "charts": [], "angle": [], "area": [], "overlap": []}
failed = [r for r in rows if "xatlas_error" in r]
rows = [r for r in rows if "xatlas_error" not in r]
for r in rows:
    u, x = r["unfold"], r["xatlas"]
    n = u["triangles"]
    # The stretched efficiency: over w h instead of the square of the longer side (one atlas per
    # glTF mesh: for several, the triangle-weighted mean is not recovered, so none is shown).
    sizes = r["xatlas_sizes"]["atlases"]
    stretched = f" ({x['packing_efficiency'] * max(sizes[0]) ** 2 / (sizes[0][0] * sizes[0][1]):.3f})" if len(sizes) == 1 else ""
    tot["tri"] += n; tot["u_charts"] += u["charts"]; tot["x_charts"] += x["charts"]
    tot["u_s"] += r["unfold_s"]; tot["x_s"] += r["xatlas_s"]
    for k, key in [("a", "angle_error_mean_rad"), ("r", "area_ratio_mean"), ("e", "packing_efficiency")]:
        acc["u" + k] += u[key] * n; acc["x" + k] += x[key] * n
    if u["packing_efficiency"] < x["packing_efficiency"]: missed["packing"].append(r["sample"])
    if u["overlapping_faces"] > 0: missed["overlap"].append(r["sample"])
    if x["charts"] > 100:
        if not u["charts"] < 0.5 * x["charts"]: missed["charts"].append(r["sample"])
        if u["angle_error_mean_rad"] > 1.5 * x["angle_error_mean_rad"]: missed["angle"].append(r["sample"])
        if u["area_ratio_mean"] < x["area_ratio_mean"]: missed["area"].append(r["sample"])
    print(f"| {r['sample']} | {n} | {r['resolution']} | {u['charts']} / {x['charts']} "
          f"| {u['angle_error_mean_rad']:.4f} / {x['angle_error_mean_rad']:.4f} "
          f"| {u['area_ratio_mean']:.3f} / {x['area_ratio_mean']:.3f} "
          f"| {u['packing_efficiency']:.3f} / {x['packing_efficiency']:.3f}{stretched} "
          f"| {u['texel_density_spread']:.2f} / {x['texel_density_spread']:.2f} "
          f"| {u['min_gap_texels']:.2f} / {x['min_gap_texels']:.2f} "
          f"| {u['overlapping_faces']} / {x['overlapping_faces']} | {r['unfold_s']:.1f} / {r['xatlas_s']:.1f} |")
w = max(tot["tri"], 1)
print(f"| **all** (triangle-weighted means) | {tot['tri']} | | {tot['u_charts']} / {tot['x_charts']} "
      f"| {acc['ua']/w:.4f} / {acc['xa']/w:.4f} | {acc['ur']/w:.3f} / {acc['xr']/w:.3f} "
      f"| {acc['ue']/w:.3f} / {acc['xe']/w:.3f} | | | | {tot['u_s']:.1f} / {tot['x_s']:.1f} |")
for r in failed:
    print(f"| {r['sample']} | xatlas fails ({r['xatlas_error']}): not compared |||||||||")
print()
print("targets (per asset): packing >= xatlas' on every asset, missed on: %s; where xatlas makes > 100 charts, "
      "charts < 0.5x xatlas' missed on: %s, angle error <= 1.5x missed on: %s, area ratio >= xatlas' missed on: %s; "
      "overlaps on: %s; time: %.2fx xatlas' in all" % (
      ", ".join(missed["packing"]) or "none", ", ".join(missed["charts"]) or "none", ", ".join(missed["angle"]) or "none",
      ", ".join(missed["area"]) or "none", ", ".join(missed["overlap"]) or "none", tot["u_s"] / max(tot["x_s"], 1e-9)))
PY
