#include "pipeline.h"

#include <unistd.h>

#include "progress.h"
#include "report.h"
#include "unfold/io/atlas_io.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/options_json.h"

namespace unfold::cli {

int InputKind::solve_exit_code(StatusCode code) const { return exit_code_for_solver(code); }

int run_input(InputKind& kind, const Args& args) {
  if (const int code = kind.check(args); code >= 0) return code;
  if (const Status s = kind.read(args); !s.ok()) {
    complain(describe(s, args.input));
    return kExitBadMesh;
  }

  const bool interactive = !args.quiet && isatty(STDERR_FILENO) == 1;
  install_sigint_handler();
  ProgressLine progress(interactive);
  const ProgressCallback report = [&progress](const Progress& p) { return progress.update(p); };
  const Status solved = kind.solve(report);
  progress.clear();
  if (!solved.ok()) {
    complain(describe(solved, args.input));
    return kind.solve_exit_code(solved.code());
  }

  const Status written = kind.write(args, report);
  progress.clear();
  if (written.code() == StatusCode::kCancelled) {
    complain(describe(written, args.input));
    return kExitSolverFailed;
  }
  if (!written.ok()) {
    complain(describe(written, *args.output));
    return kExitWriteFailed;
  }

  if (!write_stats(args, kind.stats())) return kExitWriteFailed;
  if (interactive) {
    const std::string line = kind.summary(args);
    if (!line.empty()) complain(line);
  }
  return kExitOk;
}

int reject_open_floor(const Args& args) {
  if (args.open_floor) return usage_error("--open-floor applies to voxel input (.vox, .vol) only");
  return -1;
}

nlohmann::json unwrap_stats(const std::optional<Atlas>& atlas,
                            const std::optional<Parameterization>& disc) {
  return atlas ? atlas_stats_to_json(*atlas) : stats_to_json(*disc);
}

Status write_unwrapped(const io::MeshFile& file, const std::optional<Atlas>& atlas,
                       const std::optional<Parameterization>& disc, const std::string& path) {
  return atlas ? io::write_mesh_file_atlas(file, *atlas, path)
               : io::write_mesh_file(file, disc->uv, path);
}

}  // namespace unfold::cli
