#!/usr/bin/env bash
# Debug build with AddressSanitizer + UndefinedBehaviorSanitizer in build-asan/, and the test
# suite with the large meshes skipped (UNFOLD_SMALL_TESTS=1).
#   BUILD_DIR (default build-asan) and JOBS (default 2) can be overridden from the environment, and
#   UNFOLD_MESH_DIR names the optional larger test corpus (default ../shared/meshes; the suites
#   run on tests/data alone when that folder does not exist).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build-asan}"
JOBS="${JOBS:-2}"
cd "$ROOT"

"$ROOT/scripts/install-deps.sh"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Debug \
  -DUNFOLD_MESH_DIR="${UNFOLD_MESH_DIR:-$ROOT/../shared/meshes}" -DUNFOLD_SANITIZE=ON
cmake --build "$BUILD_DIR" -j"$JOBS"

export UNFOLD_SMALL_TESTS=1
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS"
