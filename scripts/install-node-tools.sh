#!/usr/bin/env bash
# Installs the Node tools the tests run: the Khronos glTF-Validator and gltf-transform (glTF
# tests) into tools/node/, dockerfile-utils (Dockerfile lint) into tools/dockerfile-utils/ of the
# checkout. Idempotent: does nothing for the tools already installed.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PREFIX="$ROOT/tools/node"

# dockerfile-utils (the Dockerfile lint of tests/server/dockerfile_lint.py) has a prefix of its
# own, tools/dockerfile-utils/, so that adding it never reinstalls the glTF tools.
LINT_PREFIX="$ROOT/tools/dockerfile-utils"

need_npm() {
  if ! command -v npm >/dev/null 2>&1; then
    echo "install-node-tools: npm not found (install nodejs and npm)" >&2
    exit 1
  fi
}

if [[ -x "$LINT_PREFIX/node_modules/.bin/dockerfile-utils" ]]; then
  echo "install-node-tools: dockerfile-utils already installed in $LINT_PREFIX"
else
  need_npm
  mkdir -p "$LINT_PREFIX"
  npm install --prefix "$LINT_PREFIX" --no-audit --no-fund dockerfile-utils@0.16.3
fi

if [[ -f "$PREFIX/node_modules/gltf-validator/package.json" &&
      -x "$PREFIX/node_modules/.bin/gltf-transform" ]]; then
  echo "install-node-tools: gltf-validator and gltf-transform already installed in $PREFIX"
  exit 0
fi
need_npm
mkdir -p "$PREFIX"
npm install --prefix "$PREFIX" --no-audit --no-fund gltf-validator@2.0.0-dev.3.10 @gltf-transform/cli
