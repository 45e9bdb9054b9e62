#!/usr/bin/env bash
# Installs the Node tools the glTF tests run (Khronos glTF-Validator, gltf-transform) into
# tools/node/ of the checkout. Idempotent: does nothing when both are already installed.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PREFIX="$ROOT/tools/node"

if [[ -f "$PREFIX/node_modules/gltf-validator/package.json" &&
      -x "$PREFIX/node_modules/.bin/gltf-transform" ]]; then
  echo "install-node-tools: gltf-validator and gltf-transform already installed in $PREFIX"
  exit 0
fi
if ! command -v npm >/dev/null 2>&1; then
  echo "install-node-tools: npm not found (install nodejs and npm)" >&2
  exit 1
fi
mkdir -p "$PREFIX"
npm install --prefix "$PREFIX" --no-audit --no-fund gltf-validator@2.0.0-dev.3.10 @gltf-transform/cli
