#!/usr/bin/env bash
# Installs the Node tools the tests run: the Khronos glTF-Validator and gltf-transform (glTF
# tests) into tools/node/, dockerfile-utils (Dockerfile lint) into tools/dockerfile-utils/,
# playwright-core (the page's browser tests, tests/web, driving Debian's chromium) into
# tools/playwright/ of the checkout; and the web page's npm packages (three, pinned by
# server/web/package-lock.json) into server/web/node_modules/, which the build embeds
# (server/CMakeLists.txt). Idempotent: does nothing for the tools already installed.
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

# three, as server/web/package-lock.json pins it (npm ci: the lock file's exact tree).
THREE_VERSION=0.187.0
if [[ -f "$ROOT/server/web/node_modules/three/package.json" ]] &&
   grep -q "\"version\": \"$THREE_VERSION\"" "$ROOT/server/web/node_modules/three/package.json"; then
  echo "install-node-tools: three $THREE_VERSION already installed in server/web/node_modules"
else
  need_npm
  npm ci --prefix "$ROOT/server/web" --no-audit --no-fund
fi

# playwright-core (no browser download: the tests drive Debian's chromium) has a prefix of its
# own, tools/playwright/.
PLAYWRIGHT_PREFIX="$ROOT/tools/playwright"
PLAYWRIGHT_VERSION=1.65.2
if [[ -f "$PLAYWRIGHT_PREFIX/node_modules/playwright-core/package.json" ]] &&
   grep -q "\"version\": \"$PLAYWRIGHT_VERSION\"" \
     "$PLAYWRIGHT_PREFIX/node_modules/playwright-core/package.json"; then
  echo "install-node-tools: playwright-core $PLAYWRIGHT_VERSION already installed in $PLAYWRIGHT_PREFIX"
else
  need_npm
  mkdir -p "$PLAYWRIGHT_PREFIX"
  npm install --prefix "$PLAYWRIGHT_PREFIX" --no-audit --no-fund "playwright-core@$PLAYWRIGHT_VERSION"
fi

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
