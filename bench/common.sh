# Sourced by the bench scripts (run_bench.sh, area_target.sh, factorization_vs_cgal.sh).

# The discs every script benchmarks by default: the OBJ / OFF / PLY files of DIR except the tiny
# 2triangles and planexy, sorted by path, one per line.
bench_default_discs() {
  find "$1" -maxdepth 1 -type f \( -name '*.obj' -o -name '*.off' -o -name '*.ply' \) \
    ! -name '2triangles.*' ! -name 'planexy.*' | sort
}

# Exits with a message unless every TOOL is an executable (the bench build's programs).
bench_require() {  # SCRIPT_NAME TOOL...
  local script="$1" tool
  shift
  for tool in "$@"; do
    [[ -x "$tool" ]] || { echo "$script: $tool missing (run bench/run_bench.sh once)" >&2; exit 1; }
  done
}
