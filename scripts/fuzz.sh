#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (+ ASan/UBSan) in build-fuzz/ and runs each for a
# short, fixed time (UNFOLD_FUZZ_SECONDS, default 20): the glTF / Draco / meshopt decoders (from
# the special glTF samples), the native mesh readers OBJ / OFF / PLY / STL (from
# tests/io/fuzz_seeds), the neutral scene message the assimp decoder child returns (from
# tests/scene/fuzz_seeds) and the service's request path with no socket (from
# tests/server/fuzz_seeds). BUILD_DIR and JOBS can be overridden from the environment.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build-fuzz}"
JOBS="${JOBS:-2}"
FUZZ_SECONDS="${UNFOLD_FUZZ_SECONDS:-20}"
cd "$ROOT"

"$ROOT/scripts/install-deps.sh"
# Warnings are errors in the GCC builds; clang's own extra warnings are not gated here.
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DUNFOLD_BUILD_FUZZERS=ON -DUNFOLD_WERROR=OFF \
  -DUNFOLD_FUZZ_SECONDS="$FUZZ_SECONDS"
cmake --build "$BUILD_DIR" -j"$JOBS" --target gltf_fuzzer mesh_fuzzer scene_fuzzer request_fuzzer
ctest --test-dir "$BUILD_DIR" --output-on-failure -R '^(gltf_fuzzer|mesh_fuzzer|scene_fuzzer|request_fuzzer)$'
