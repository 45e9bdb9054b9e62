#!/usr/bin/env bash
# Submit a mesh to unfold-server, poll the job until it finishes, download the result.
#
#   client_examples/curl.sh MESH [OUTPUT] [OPTIONS_JSON]
#
#   UNFOLD_URL    server (default http://127.0.0.1:8080)
#   UNFOLD_TOKEN  bearer token, when the server was started with --token
#
# Example:
#   client_examples/curl.sh tests/data/disk/cat_head.obj cat_head_uv.obj '{"preset": "conformal_natural"}'
# Prints the job's stats JSON on stdout; exits non-zero when the job does not succeed.
set -euo pipefail

if [[ $# -lt 1 ]]; then
  sed -n '2,11p' "$0" >&2
  exit 2
fi
MESH="$1"
OUTPUT="${2:-}"
OPTIONS="${3:-{\}}"
URL="${UNFOLD_URL:-http://127.0.0.1:8080}"
AUTH=()
if [[ -n "${UNFOLD_TOKEN:-}" ]]; then AUTH=(-H "Authorization: Bearer ${UNFOLD_TOKEN}"); fi

# 1. Submit: multipart parts `mesh` (the file) and `options` (JSON). 202 + the job document.
job="$(curl -sS --fail-with-body ${AUTH[@]+"${AUTH[@]}"} \
  -F "mesh=@${MESH}" -F "options=${OPTIONS};type=application/json" \
  "${URL}/v1/jobs")" || { echo "curl.sh: submit failed: ${job:-}" >&2; exit 1; }
id="$(jq -r .id <<<"$job")"
echo "curl.sh: job ${id} $(jq -r .status <<<"$job")" >&2

# 2. Poll until the job is final.
while :; do
  job="$(curl -sS --fail-with-body ${AUTH[@]+"${AUTH[@]}"} "${URL}/v1/jobs/${id}")"
  status="$(jq -r .status <<<"$job")"
  case "$status" in
    succeeded) break ;;
    failed | canceled)
      echo "curl.sh: job ${id} ${status}: $(jq -c .error <<<"$job")" >&2
      exit 1 ;;
  esac
  echo "curl.sh: ${status} $(jq -r '.stage // ""' <<<"$job") $(jq -r '.progress.fraction' <<<"$job")" >&2
  sleep 0.2
done

# 3. Download the result (the input's format; OFF input gives OBJ) and print the stats.
if [[ -z "$OUTPUT" ]]; then
  OUTPUT="$(basename "${MESH%.*}")_uv.$(jq -r .result.format <<<"$job")"
fi
curl -sS --fail-with-body ${AUTH[@]+"${AUTH[@]}"} -o "$OUTPUT" "${URL}/v1/jobs/${id}/result"
echo "curl.sh: wrote ${OUTPUT}" >&2
jq .stats <<<"$job"
