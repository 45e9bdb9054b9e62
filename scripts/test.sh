#!/usr/bin/env bash
# Release build of everything in build/ and the full test suite.
#   BUILD_DIR (default build) and JOBS (default 2) can be overridden from the environment, and
#   UNFOLD_MESH_DIR names the optional larger test corpus (default ../shared/meshes; the suites
#   run on tests/data alone when that folder does not exist).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
JOBS="${JOBS:-2}"
cd "$ROOT"

"$ROOT/scripts/install-deps.sh"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release \
  -DUNFOLD_MESH_DIR="${UNFOLD_MESH_DIR:-$ROOT/../shared/meshes}"
cmake --build "$BUILD_DIR" -j"$JOBS"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS"
