# Shared by the server benchmarks (source it): start_server, now_ms. The caller keeps PIDS (an
# array; its exit trap kills them).

# start_server BIN LOG ARGS...: BIN (an unfold-server) on a free port with ARGS; sets PORT and
# SERVER (its pid).
start_server() {
  "$1" --port 0 "${@:3}" >"$2" 2>&1 &
  SERVER=$!
  PIDS+=("$SERVER")
  PORT=""
  for _ in $(seq 200); do
    PORT="$(grep -m1 '"msg":"listening"' "$2" 2>/dev/null | jq -r .port 2>/dev/null || true)"
    [[ -n "$PORT" ]] && return 0
    sleep 0.05
  done
  echo "server did not start: $(cat "$2")" >&2
  exit 1
}

# Milliseconds since the epoch, with decimals.
now_ms() { date +%s%N | awk '{printf "%.3f", $1 / 1e6}'; }
