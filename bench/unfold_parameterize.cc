// unfold_parameterize: unfold's side of bench/run_bench.sh, timed as cgal_parameterize times CGAL.
//
//   unfold_parameterize MESH [--preset NAME] [--reps N] [--min-time-ms T] [--tune-allocator]
//
// Reads an OBJ / OFF / PLY disc with unfold's reader, then calls unfold::parameterize N times in
// this one process (with --min-time-ms, more calls until they took T ms together, at most 200),
// as cgal_parameterize calls CGAL's parameterize(): the best call is
// the one a long-running caller (the server, a pipeline linking the library) sees, with code,
// page tables and allocator warm; the first call of a fresh process pays for those too (the
// unfold CLI's wall time, which run_bench.sh also reports). Prints one JSON line: the stats
// JSON of the best call (the CLI's --stats document: metrics, energy, time_ms) plus
//   "status":"ok", "reps":N, "time_ms_runs":[total - metrics of each call, ms]
// On failure: {"status":"error","error":"..."} and exit status 1. Every call must give the same
// UVs (the library is deterministic): a difference is reported as an error too.
// --tune-allocator: glibc malloc as unfold-server sets it (unfold/platform/allocator.h);
// cgal_parameterize takes the same flag, so both sides run under the same allocator.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "unfold/io/mesh_io.h"
#include "unfold/json/options_json.h"
#include "unfold/parameterize.h"
#include "unfold/platform/allocator.h"

namespace {

int fail(const std::string& message) {
  std::printf("%s\n", nlohmann::json{{"status", "error"}, {"error", message}}.dump().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mesh_path, preset = "abf_like";
  int reps = 3;
  double min_time_ms = 0;
  constexpr int kMaxCalls = 200;  // with --min-time-ms
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if ((a == "--preset" || a == "--reps" || a == "--min-time-ms") && k + 1 < argc) {
      const std::string v = argv[++k];
      if (a == "--preset") preset = v;
      else if (a == "--reps") reps = std::atoi(v.c_str());
      else min_time_ms = std::atof(v.c_str());
    } else if (a == "--tune-allocator") {
      if (!unfold::platform::configure_allocator().applied) return fail("--tune-allocator: malloc not tunable here");
    } else if (a.rfind("--", 0) == 0 || !mesh_path.empty()) {
      std::fprintf(stderr,
                   "usage: unfold_parameterize MESH [--preset NAME] [--reps N] [--min-time-ms T] [--tune-allocator]\n");
      return 2;
    } else {
      mesh_path = a;
    }
  }
  if (mesh_path.empty() || reps < 1) {
    std::fprintf(stderr, "usage: unfold_parameterize MESH [--preset NAME] [--reps N]\n");
    return 2;
  }
  unfold::ParameterizeOptions options;
  if (unfold::Status st = unfold::apply_preset(preset, &options); !st.ok()) return fail(st.message());
  unfold::StatusOr<unfold::io::MeshFile> file = unfold::io::read_mesh_file(mesh_path);
  if (!file.ok()) return fail(file.status().message());

  std::vector<double> runs;
  nlohmann::json best;
  double best_ms = 0;
  std::vector<unfold::Vec2d> first_uv;
  double spent_ms = 0;
  for (int r = 0; r < reps || (spent_ms < min_time_ms && r < kMaxCalls); ++r) {
    unfold::StatusOr<unfold::Parameterization> result = unfold::parameterize(file->mesh, options, {});
    if (!result.ok()) return fail(result.status().message());
    const auto& t = result->summary.time_ms;
    const double ms = t.at("total") - (t.count("metrics") ? t.at("metrics") : 0.0);
    runs.push_back(ms);
    spent_ms += ms;
    if (r == 0) first_uv = result->uv;
    else if (result->uv != first_uv) return fail("call " + std::to_string(r + 1) + " gave other UVs than the first");
    if (r == 0 || ms < best_ms) {
      best_ms = ms;
      best = unfold::stats_to_json(*result);
    }
  }
  best["status"] = "ok";
  best["reps"] = runs.size();
  best["time_ms_runs"] = runs;
  std::printf("%s\n", best.dump().c_str());
  return 0;
}
