#!/usr/bin/env bash
# Runs the CLI over the shared meshes and hashes what it writes, so that two builds (before and
# after a refactor) can be compared output for output:
#   scripts/same_outputs.sh BIN OUTDIR [MESH_DIR]      (MESH_DIR default: <repo>/../shared/meshes)
#   diff before/SHA256SUMS after/SHA256SUMS
# Runs: every disc of disk/ with every preset; the default run (an atlas where the mesh is not a
# disc) of every mesh in closed/, multi_component/, boundary_multi/, quad/ and bad/; every glTF
# sample under gltf/ (-> .glb); every voxel/*.vox (-> .glb).
# OUTDIR/SHA256SUMS holds, sorted, one line per output file: the mesh written, the exit code
# (NAME.rc), stderr (NAME.err) and the statistics with every timing key dropped (NAME.stats).
# Environment: JOBS (default 2) runs side by side; SKIP (default none; kitten_hires, the largest,
# takes about 30 s) is an extended regex of input names to leave out.
set -euo pipefail

if [[ "${1:-}" == "--one" ]]; then
  # One run: --one BIN OUTDIR NAME INPUT OUTPUT_EXT OPTIONS_JSON
  bin="$2" out="$3" name="$4" input="$5" ext="$6" options="$7"
  args=("$input" -o "$out/$name.$ext" -q --stats "$out/$name.stats.json")
  [[ -n "$options" ]] && args+=(--options "$options")
  rc=0
  "$bin" "${args[@]}" >/dev/null 2>"$out/$name.err" || rc=$?
  echo "$rc" >"$out/$name.rc"
  if [[ -f "$out/$name.stats.json" ]]; then
    python3 - "$out/$name.stats.json" "$out/$name.stats" <<'EOF' || echo "unreadable" >"$out/$name.stats"
import json, sys
def drop_times(v):
    if isinstance(v, dict):
        return {k: drop_times(x) for k, x in v.items() if "time" not in k and not k.endswith("_ms")}
    if isinstance(v, list):
        return [drop_times(x) for x in v]
    return v
with open(sys.argv[1]) as f:
    doc = json.load(f)
with open(sys.argv[2], "w") as f:
    json.dump(drop_times(doc), f, indent=1, sort_keys=True)
EOF
    rm -f "$out/$name.stats.json"
  fi
  exit 0
fi

if [[ $# -lt 2 || $# -gt 3 ]]; then
  echo "usage: $0 BIN OUTDIR [MESH_DIR]" >&2
  exit 2
fi
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$(realpath "$1")"
OUT="$2"
MESHES="$(realpath "${3:-$ROOT/../shared/meshes}")"
JOBS="${JOBS:-2}"
SKIP="${SKIP:-}"
[[ -x "$BIN" ]] || { echo "$BIN: not an executable" >&2; exit 2; }
[[ -d "$MESHES/disk" ]] || { echo "$MESHES: no disk/ folder" >&2; exit 2; }
mkdir -p "$OUT"
OUT="$(realpath "$OUT")"
# Only what an earlier run of this script left there.
rm -f "$OUT"/*.{obj,glb,rc,err,stats,stats.json} "$OUT/SHA256SUMS" "$OUT/SKIPPED" "$OUT/jobs.txt"

# The presets the binary knows, from its --help ("--preset NAME  a, b, c").
presets="$("$BIN" --help | sed -n 's/^ *--preset NAME *//p' | tr -d ' ' | tr ',' ' ')"
[[ -n "$presets" ]] || presets="abf_like conformal_natural authalic riemann lscm harmonic"

jobs="$OUT/jobs.txt"
: >"$jobs"
add() {  # NAME INPUT EXT OPTIONS
  if [[ -n "$SKIP" ]] && [[ "$(basename "$2")" =~ $SKIP ]]; then
    echo "skipped: $2" >>"$OUT/SKIPPED"
    return
  fi
  printf '%s\0%s\0%s\0%s\0' "$1" "$2" "$3" "$4" >>"$jobs"
}
shopt -s nullglob
for m in "$MESHES"/disk/*.{obj,off,ply}; do
  stem="$(basename "${m%.*}")_${m##*.}"
  for p in $presets; do add "disk__${stem}__$p" "$m" obj "{\"preset\": \"$p\"}"; done
done
for dir in closed multi_component boundary_multi quad bad; do
  for m in "$MESHES"/$dir/*.{obj,off,ply}; do
    add "${dir}__$(basename "${m%.*}")_${m##*.}" "$m" obj ""
  done
done
while IFS= read -r -d '' g; do
  rel="${g#"$MESHES"/gltf/}"
  add "gltf__$(echo "$rel" | tr '/.' '__')" "$g" glb ""
done < <(find "$MESHES/gltf" -type f \( -name '*.gltf' -o -name '*.glb' \) -print0 | sort -z)
for v in "$MESHES"/voxel/*.vox; do
  add "voxel__$(basename "${v%.*}")" "$v" glb ""
done

start=$SECONDS
xargs -0 -n4 -P"$JOBS" "$0" --one "$BIN" "$OUT" <"$jobs"
rm -f "$jobs"
(cd "$OUT" && find . -maxdepth 1 -type f ! -name SHA256SUMS ! -name SKIPPED -printf '%f\0' |
   sort -z | xargs -0 sha256sum) >"$OUT/SHA256SUMS"
runs="$(ls "$OUT"/*.rc | wc -l)"
failed="$(grep -LxF 0 "$OUT"/*.rc | wc -l)"
echo "$runs runs ($failed with a non-zero exit), $(wc -l <"$OUT/SHA256SUMS") files hashed" \
     "in $((SECONDS - start)) s: $OUT/SHA256SUMS"
[[ -f "$OUT/SKIPPED" ]] && cat "$OUT/SKIPPED"
exit 0
