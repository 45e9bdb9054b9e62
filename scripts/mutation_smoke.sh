#!/usr/bin/env bash
# Mutation smoke test: deliberate one-line bugs in the solver, metrics, digital normals, atlas
# packing, boundary placement and the server's validation, each applied in a scratch worktree
# of HEAD; the test that guards that code is rebuilt and run there, and must FAIL. Prints which
# mutations survived (their test still passed) and exits 1 if any did. Not part of CI's time
# budget (each mutation rebuilds one library file and one test target): run it before resolving
# an issue that touches an algorithm, and name the mutations you ran in the note.
#
#   scripts/mutation_smoke.sh            every mutation
#   scripts/mutation_smoke.sh NAME...    only these (see --list)
#   scripts/mutation_smoke.sh --list     the table
#   BASELINE=1 scripts/mutation_smoke.sh first checks that each test passes unmutated
# MUTATION_WORKTREE (default /tmp/unfold-mutants) holds the worktree and its build; JOBS (2).
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WT="${MUTATION_WORKTREE:-/tmp/unfold-mutants}"
JOBS="${JOBS:-2}"
MESHES="$(cd "$ROOT/.." && pwd)/shared/meshes"

# m NAME FILE SED-EXPRESSION TARGETS TEST: the expression must change the file; TEST runs in the
# worktree's build dir and must fail; ${WT} and ${MESHES} are expanded when it runs.
NAMES=() FILES=() EXPRS=() TARGETS=() TESTS=()
m() { NAMES+=("$1"); FILES+=("$2"); EXPRS+=("$3"); TARGETS+=("$4"); TESTS+=("$5"); }
HOSTILE='python3 ${WT}/tests/server/hostile_test.py bin/unfold-server ${WT}/tests/data --quick'

# Solver: the default preset stops after 2 iterations (results far from the minimum).
m solver-two-iterations solver/src/options.cc \
  's|^  ParameterizeOptions d;  // library defaults = abf_like$|&\n  d.solver.max_iterations = 2;|' \
  disk_meshes_test 'bin/disk_meshes_test --gtest_filter=*DiskMeshes.*'
# Boundary placement: the harmonic circle spaced uniformly instead of by arc length.
m boundary-uniform-spacing solver/src/start/initialization.cc \
  's|std::polar(radius, 2 \* M_PI \* s\[k\] / s\[n\])|std::polar(radius, 2 * M_PI * k / n)|' \
  proposition1_test 'bin/proposition1_test'
# Energies: the mirror-image residual of the triangle structure collapses.
m energy-mirror solver/src/structure/conformal_structure.cc \
  's/r.var = {v2, v1, v0, 0};/r.var = {v0, v0, v0, 0};/' \
  energy_gradient_test 'bin/energy_gradient_test'
# glTF: no primitive gets new UVs.
m gltf-no-primitive solver/gltf/src/unwrap.cc \
  's/        if (tp.corners.empty()) {/        if (true) {/' \
  gltf_test 'bin/gltf_test --gtest_filter=Samples/GltfSample.*'
# Atlas repair: small meshes refused instead of repaired.
m repair-refuses-small solver/src/mesh/repair.cc \
  's/  if (m.num_faces() == 0) return InvalidMesh("no face with a positive area");/  if (m.num_faces() <= 2) return InvalidMesh("no face with a positive area");/' \
  atlas_test 'bin/atlas_test --gtest_filter=Bad/AtlasBadMeshes.*'
# The long stages (charting, packing, baking) stop listening to the cancel.
m ticker-ignores-cancel solver/src/options.cc \
  's/  if (!progress_({stage_, items, 0})) cancelled_ = true;/  progress_({stage_, items, 0});/' \
  atlas_test 'bin/atlas_test --gtest_filter=AtlasCancel.*'
# Digital normals: the convolution cut to a tenth of its steps.
m normals-tenth-steps solver/src/digital/digital_normals.cc \
  's|num_surfels) / 76.0;|num_surfels) / 760.0;|' \
  digital_surface_test 'bin/digital_surface_test'
# Digital surfaces: one direction's surfels dropped (the surface is no longer closed, chi != 2).
m surfels-drop-direction solver/include/unfold/digital.h \
  's/unsigned direction_mask = 0x3f;/unsigned direction_mask = 0x1f;/' \
  digital_surface_test 'bin/digital_surface_test --gtest_filter=Surfels.*'
# Quad structure: every rho 1% off.
m quad-rho-scaled solver/src/structure/conformal_structure.cc \
  's|const cplx rho = cplx(b.dot(e1), b.dot(e2)) / la;|const cplx rho = cplx(b.dot(e1), b.dot(e2)) / (1.01 * la);|' \
  quad_meshes_test 'bin/quad_meshes_test'
# Packing: a needle chart's width is not checked (the fuzzer's out-of-memory regression).
m pack-needle-oom solver/src/atlas/pack.cc \
  's/  if (!(std::floor(w) + 1 + 2 \* pad <= max_width) || !(std::floor(h) + 1 + 2 \* pad <= max_width)) {/  if (w < 0 \&\& h < 0) {/' \
  gltf_fuzz_replay 'ctest -R ^gltf_fuzz_replay$'
# Service tests: the JSON schema checks silently skipped (jsonschema "missing") under CI.
m schema-checks-skipped tests/server/validate_json.py \
  's/^    import jsonschema$/    import jsonschema_is_missing/' \
  unfold-server 'CI=true ctest -R ^server_test$'
# Server: authorisation on the raw path again (the //v1 bypass).
m server-auth-raw-path server/src/http_api.cc \
  's/m.route->needs_token()/req.path.rfind("\/v1\/", 0) == 0/' unfold-server "$HOSTILE"
# Server: options JSON depth unbounded again (the stack-overflow crash).
m server-json-depth solver/json/include/unfold/json/bounded_json.h \
  's/constexpr int kMaxOptionsDepth = 64;/constexpr int kMaxOptionsDepth = 100000000;/' \
  unfold-server "$HOSTILE"
# Server: the voxel surfel count is not checked before the decode (the voxel bomb).
m server-no-cost-pass server/src/mesh_codec.cc \
  's/    cost.faces = digital::count_surfels(model->volume);/    cost.faces = 0;/' \
  unfold-server "${HOSTILE% --quick} --only=voxel_bomb"
# Server: slow header blocks are never timed out.
m server-no-header-deadline server/src/http_server.cc \
  's/if (c->has_first_byte \&\& seconds_since(c->first_byte, now) > limits.header_timeout_s) {/if (false) {/' \
  unfold-server "${HOSTILE% --quick} --only=deadlines"
# Server: a duplicate Content-Length is accepted.
m server-duplicate-length server/src/http_api.cc \
  's/req.get_header_value_count("Content-Length") > 1 /false /' unfold-server "$HOSTILE"

if [[ "${1:-}" == "--list" ]]; then
  for i in "${!NAMES[@]}"; do printf "%-28s %-46s %s\n" "${NAMES[$i]}" "${FILES[$i]}" "${TARGETS[$i]}"; done
  exit 0
fi

selected=("$@")
wanted() {
  [[ ${#selected[@]} -eq 0 ]] && return 0
  local n
  for n in "${selected[@]}"; do [[ "$n" == "$1" ]] && return 0; done
  return 1
}

if [[ ! -d "$WT/.git" && ! -f "$WT/.git" ]]; then
  git -C "$ROOT" worktree add --detach "$WT" HEAD >/dev/null || exit 2
fi
git -C "$WT" checkout -q --detach "$(git -C "$ROOT" rev-parse HEAD)" || exit 2
git -C "$WT" checkout -q -- . || exit 2
# The Node tools (glTF-Validator, gltf-transform) are not tracked: the worktree borrows them.
if [[ -d "$ROOT/tools" && ! -e "$WT/tools" ]]; then ln -s "$ROOT/tools" "$WT/tools"; fi
cmake -S "$WT" -B "$WT/build" -DCMAKE_BUILD_TYPE=Release -DUNFOLD_MESH_DIR="$MESHES" \
  -DUNFOLD_NODE_MODULES="$ROOT/tools/node/node_modules" >/dev/null || exit 2

survivors=()
caught=()
# BASELINE=1: first run every selected test unmutated; each must pass, or a "caught" below
# would mean nothing.
if [[ "${BASELINE:-0}" == 1 ]]; then
  for i in "${!NAMES[@]}"; do
    wanted "${NAMES[$i]}" || continue
    # shellcheck disable=SC2086
    cmake --build "$WT/build" -j"$JOBS" --target ${TARGETS[$i]} >"$WT/build/baseline.log" 2>&1 || {
      echo "baseline: ${TARGETS[$i]} does not build"; exit 2; }
    cmd="$(eval echo "\"${TESTS[$i]}\"")"
    if ! (cd "$WT/build" && timeout 900 bash -c "$cmd" >>"$WT/build/baseline.log" 2>&1); then
      echo "baseline: '${TESTS[$i]}' fails without any mutation (log: $WT/build/baseline.log)"
      exit 2
    fi
    echo "baseline ok: ${NAMES[$i]}"
  done
fi
for i in "${!NAMES[@]}"; do
  name="${NAMES[$i]}" file="${FILES[$i]}" expr="${EXPRS[$i]}" targets="${TARGETS[$i]}"
  command="${TESTS[$i]}"
  wanted "$name" || continue
  echo "== $name: $file"
  before="$(sha1sum "$WT/$file" | cut -d' ' -f1)"
  sed -i "$expr" "$WT/$file"
  if [[ "$(sha1sum "$WT/$file" | cut -d' ' -f1)" == "$before" ]]; then
    echo "   the mutation did not apply (the code moved?): counted as a survivor"
    survivors+=("$name (did not apply)")
    continue
  fi
  # shellcheck disable=SC2086
  if ! cmake --build "$WT/build" -j"$JOBS" --target $targets >"$WT/build/mutation-$name.log" 2>&1; then
    echo "   caught: the mutant does not build"
    caught+=("$name")
  else
    cmd="$(eval echo "\"$command\"")"
    if (cd "$WT/build" && timeout 900 bash -c "$cmd" >>"$WT/build/mutation-$name.log" 2>&1); then
      echo "   SURVIVED: its test passed (log: $WT/build/mutation-$name.log)"
      survivors+=("$name")
    else
      echo "   caught"
      caught+=("$name")
    fi
  fi
  git -C "$WT" checkout -q -- "$file"
done

echo
echo "mutation smoke: ${#caught[@]} caught, ${#survivors[@]} survived"
for s in "${survivors[@]}"; do echo "  survivor: $s"; done
[[ ${#survivors[@]} -eq 0 ]]
