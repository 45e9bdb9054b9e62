// Mesh in, mesh out (.obj, .off, .ply -> .obj, .ply; unfold_io): a disc keeps the disc path (one
// vt per vertex); anything else becomes an atlas of disc charts (unfold/unwrap_mesh.h).
#include <string>

#include "options.h"
#include "pipeline.h"
#include "report.h"
#include "unfold/unwrap_mesh.h"

namespace unfold::cli {
namespace {

class MeshInput : public InputKind {
 public:
  // Cheap checks first: a typo in the output name or the options should not cost a solve.
  int check(const Args& args) override {
    if (const int code = reject_open_floor(args); code >= 0) return code;
    if (args.embed || args.draco) {
      return usage_error("--embed, --draco and --no-draco apply to glTF output only");
    }
    const std::string ext = lower_extension(*args.output);
    if (ext == ".off") {
      return usage_error("output '" + *args.output +
                         "': OFF cannot store texture coordinates (use .obj or .ply)");
    }
    if (ext != ".obj" && ext != ".ply") {
      return usage_error("output '" + *args.output + "': unknown extension '" + ext +
                         "' (expected .obj or .ply)");
    }
    return build_options(args, &options_, &atlas_options_);
  }

  Status read(const Args& args) override { return keep(io::read_mesh_file(args.input), &file_); }

  Status solve(const ProgressCallback& progress) override {
    return keep(unwrap_mesh(file_.mesh, options_, atlas_options_, progress), &unwrap_);
  }

  // Faces the repair reoriented are written reversed (their UVs run counter-clockwise so).
  Status write(const Args& args, const ProgressCallback&) override {
    return write_unwrapped(file_, unwrap_.atlas, unwrap_.disc, *args.output);
  }

  StatusOr<std::string> result_obj() const override {
    return unwrapped_obj(file_, unwrap_.atlas, unwrap_.disc);
  }

  nlohmann::json stats() const override { return unwrap_stats(unwrap_.atlas, unwrap_.disc); }

  std::string summary(const Args& args) const override {
    if (const std::optional<Atlas>& atlas = unwrap_.atlas) {
      return "wrote '" + *args.output + "': " + std::to_string(atlas->metrics.faces) +
             " faces, " + std::to_string(atlas->charts) + " charts";
    }
    const Parameterization& result = *unwrap_.disc;
    const Summary& s = result.summary;
    return "wrote '" + *args.output + "': " + std::to_string(result.metrics.faces) + " faces, " +
           std::to_string(s.iterations) + " iterations, " + TerminationName(s.termination);
  }

 private:
  ParameterizeOptions options_;
  AtlasOptions atlas_options_;
  io::MeshFile file_;
  MeshUnwrap unwrap_;
};

}  // namespace

std::unique_ptr<InputKind> mesh_input() { return std::make_unique<MeshInput>(); }

}  // namespace unfold::cli
