#!/usr/bin/env bash
# Installs the dependencies, builds Release into build/ and starts the service:
#   scripts/run-server.sh [unfold-server flags...]     (default: 127.0.0.1:8080)
#   BUILD_DIR (default build) and JOBS (default 2) can be overridden from the environment.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
JOBS="${JOBS:-2}"
cd "$ROOT"

"$ROOT/scripts/install-deps.sh"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j"$JOBS" --target unfold-server
exec "$BUILD_DIR/bin/unfold-server" "$@"
