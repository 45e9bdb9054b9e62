#!/usr/bin/env bash
# Installs the Debian 12 packages Unfold builds and tests against. Idempotent: when every package
# is already installed (checked with dpkg-query) it does nothing, so repeated runs are fast.
# Then node + npm (any install: Debian's or NodeSource's) and the Node packages: the glTF tests'
# tools, the page's three.js (server/web/node_modules, which the build embeds) and the browser
# tests' playwright-core (scripts/install-node-tools.sh; skipped when that script is not beside
# this one, as in the Docker build, which runs `npm ci --prefix server/web` itself, or with
# UNFOLD_SKIP_NODE_TOOLS=1).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
WANT_NODE_TOOLS=0
if [[ -f "$HERE/install-node-tools.sh" && "${UNFOLD_SKIP_NODE_TOOLS:-0}" != 1 ]]; then
  WANT_NODE_TOOLS=1
fi

PACKAGES=(
  build-essential cmake pkg-config git ca-certificates
  libeigen3-dev libopenmesh-dev libsuitesparse-dev libopenblas0-serial libopenblas0-pthread
  libcgal-dev
  nlohmann-json3-dev libtinygltf-dev libdraco-dev libcpp-httplib-dev libmeshoptimizer-dev zlib1g-dev
  libpng-dev libjpeg62-turbo-dev
  # FBX, COLLADA, 3DS, ... through the unfold-decode child (solver/assimp); the test models for
  # tests/scene's assimp_models_test and scripts/assimp_sweep.py (/usr/share/assimp/models).
  libassimp-dev assimp-testmodels
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  curl jq python3 python3-jsonschema python3-yaml
  time  # /usr/bin/time -v: bench/large_meshes.sh's wall time and peak RSS
  libhiredis-dev redis-server
  clang libclang-rt-14-dev
)
# The page's browser tests (tests/web) drive Debian's chromium headless with the Node tools'
# playwright-core: installed with them (not in the Docker build, which has no use for either).
if [[ $WANT_NODE_TOOLS -eq 1 ]]; then
  PACKAGES+=(chromium)
fi

missing=()
for pkg in "${PACKAGES[@]}"; do
  status="$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)"
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$pkg")
  fi
done

if [[ $WANT_NODE_TOOLS -eq 1 ]]; then
  command -v node >/dev/null 2>&1 || missing+=(nodejs)
  command -v npm >/dev/null 2>&1 || missing+=(npm)
fi

# Node tools for the glTF tests (Khronos validator, gltf-transform) go to tools/node/.
install_node_tools() {
  if [[ $WANT_NODE_TOOLS -eq 1 ]]; then
    bash "$HERE/install-node-tools.sh"
  fi
}

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  install_node_tools
  exit 0
fi

SUDO=()
if [[ "$(id -u)" -ne 0 ]]; then
  if ! command -v sudo >/dev/null 2>&1; then
    echo "install-deps: not root and sudo is not available; missing: ${missing[*]}" >&2
    exit 1
  fi
  SUDO=(sudo)
fi

echo "install-deps: installing ${missing[*]}"
# ${SUDO[@]+...}: an empty array is "unbound" under `set -u` in bash < 4.4.
${SUDO[@]+"${SUDO[@]}"} env DEBIAN_FRONTEND=noninteractive apt-get update
${SUDO[@]+"${SUDO[@]}"} env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y --no-install-recommends "${missing[@]}"
# libopenblas0-pthread is for the executables that solve on several threads (unfold-server's
# solver pool, the unfold CLI's chart threads, atlas_test), which link it ahead of CHOLMOD's BLAS
# (solver/platform/include/unfold/platform/blas_threads.h). Installing it makes it the system's
# BLAS alternative; keep openblas-serial there, as before, so every other program sees the same
# single-threaded BLAS on every machine.
if [[ " ${missing[*]} " == *" libopenblas0-pthread "* ]]; then
  libdir="/usr/lib/$(gcc -print-multiarch)"
  for alt in libblas.so.3 liblapack.so.3 libopenblas.so.0; do
    if [[ -e "$libdir/openblas-serial/$alt" ]]; then
      ${SUDO[@]+"${SUDO[@]}"} update-alternatives --set "$alt-$(gcc -print-multiarch)" \
        "$libdir/openblas-serial/$alt"
    fi
  done
fi
install_node_tools
