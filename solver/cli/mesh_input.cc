// Mesh in, mesh out (.obj, .off, .ply, .stl -> .obj, .ply; unfold_io; or -> .glb, .gltf through
// unfold_gltf): a disc keeps the disc path (one vt per vertex); anything else becomes an atlas of
// disc charts (unfold/unwrap_mesh.h).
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
    const std::string ext = lower_extension(*args.output);
    gltf_output_ = ext == ".glb" || ext == ".gltf";
    if (!gltf_output_ && (args.embed || args.draco)) {
      return usage_error("--embed, --draco and --no-draco apply to glTF output only");
    }
    if (args.embed && ext != ".gltf") return usage_error("--embed needs a .gltf OUTPUT");
    if (ext == ".off" || ext == ".stl") {
      return usage_error("output '" + *args.output + "': " + (ext == ".off" ? "OFF" : "STL") +
                         " cannot store texture coordinates (use .obj, .ply, .glb or .gltf)");
    }
    if (ext != ".obj" && ext != ".ply" && !gltf_output_) {
      return usage_error("output '" + *args.output + "': unknown extension '" + ext +
                         "' (expected .obj, .ply, .glb or .gltf)");
    }
    return build_options(args, &options_, &atlas_options_);
  }

  Status read(const Args& args) override { return keep(io::read_mesh_file(args.input), &file_); }

  Status solve(const ProgressCallback& progress) override {
    return keep(unwrap_mesh(file_.mesh, options_, atlas_options_, progress), &unwrap_);
  }

  // Faces the repair reoriented are written reversed (their UVs run counter-clockwise so).
  // glTF: the stats become the written file's (Draco's decoded UVs measured).
  Status write(const Args& args, const ProgressCallback&) override {
    if (gltf_output_) {
      stats_ = unwrap_stats(unwrap_.atlas, unwrap_.disc);
      return write_unwrapped_gltf(file_, unwrap_.atlas, unwrap_.disc, args, &stats_);
    }
    return write_unwrapped(file_, unwrap_.atlas, unwrap_.disc, *args.output);
  }

  StatusOr<std::string> result_obj() const override {
    return unwrapped_obj(file_, unwrap_.atlas, unwrap_.disc);
  }

  nlohmann::json stats() const override {
    return stats_.is_null() ? unwrap_stats(unwrap_.atlas, unwrap_.disc) : stats_;
  }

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
  bool gltf_output_ = false;  // .glb / .gltf OUTPUT
  nlohmann::json stats_;      // glTF output: the stats restated from the written file
};

}  // namespace

std::unique_ptr<InputKind> mesh_input() { return std::make_unique<MeshInput>(); }

}  // namespace unfold::cli
