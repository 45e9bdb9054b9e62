#!/usr/bin/env bash
# Makes the README's pictures of the page (docs/images/page_face.png, checker_face.png,
# checker_spot.png) with the built unfold-server and headless Chromium:
# scripts/readme_pictures.mjs. The UV pictures made by the CLI (uv_face_angle.png,
# uv_spot_charts.png) come from the commands beside them in the README.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/install-deps.sh"
cmake -S "$ROOT" -B "$ROOT/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$ROOT/build" -j2 --target unfold-server
node "$ROOT/scripts/readme_pictures.mjs" "$ROOT/build/bin/unfold-server" "$ROOT/docs/images"
