#!/usr/bin/env bash
# Installs the Debian 12 packages Unfold builds and tests against. Idempotent: when every package
# is already installed (checked with dpkg-query) it does nothing, so repeated runs are fast.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git ca-certificates
  libeigen3-dev libopenmesh-dev libsuitesparse-dev libopenblas0-serial libcgal-dev
  nlohmann-json3-dev libtinygltf-dev libdraco-dev libcpp-httplib-dev libmeshoptimizer-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  curl jq python3 nodejs
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  status="$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)"
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$pkg")
  fi
done

# Node tools for the glTF tests (Khronos validator, gltf-transform) go to tools/node/.
install_node_tools() {
  "$(dirname "${BASH_SOURCE[0]}")/install-node-tools.sh"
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
install_node_tools
