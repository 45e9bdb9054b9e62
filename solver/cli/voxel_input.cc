// Voxel volume in (.vox / .vol): boundary surfels (unfold/digital.h), the digital structure,
// then a GLB (textured for .vox), OBJ or PLY of the surfel mesh (unfold/voxel/voxel_unwrap.h:
// an open disc gets one layout, anything else the atlas).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "options.h"
#include "pipeline.h"
#include "report.h"
#include "unfold/voxel/voxel_io.h"
#include "unfold/voxel/voxel_unwrap.h"

namespace unfold::cli {
namespace {

bool all_finite(const std::vector<Vec2d>& uv) {
  return std::all_of(uv.begin(), uv.end(),
                     [](const Vec2d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); });
}

class VoxelInput : public InputKind {
 public:
  int check(const Args& args) override {
    const std::string out_ext = lower_extension(*args.output);
    if (out_ext != ".glb" && out_ext != ".obj" && out_ext != ".ply") {
      return usage_error("output '" + *args.output + "': a voxel input is written as .glb, .obj or .ply");
    }
    if (args.embed || args.draco) return usage_error("--embed, --draco and --no-draco apply to glTF input only");
    options_.open_floor = args.open_floor;
    return build_options(args, &options_.parameterize, &options_.atlas, nullptr, nullptr,
                         &options_.atlas_resolution_given);
  }

  Status read(const Args& args) override {
    return keep(voxel::read_voxel_file(args.input), &model_);
  }

  Status solve(const ProgressCallback& progress) override {
    if (Status s = keep(voxel::unwrap_voxels(model_, options_, progress), &unwrap_); !s.ok()) {
      return s;
    }
    const std::optional<Atlas>& atlas = unwrap_.atlas;
    const std::optional<Parameterization>& result = unwrap_.disc;
    if (atlas ? !all_finite(atlas->uv)
              : result->uv.size() != unwrap_.surfels.mesh.num_vertices() || !all_finite(result->uv)) {
      return SolverFailed("the solver returned invalid texture coordinates");
    }
    return Status();
  }

  // .glb: the colours baked into the texture report progress (a Ctrl-C there is a cancel).
  Status write(const Args& args, const ProgressCallback& progress) override {
    const std::string out_ext = lower_extension(*args.output);
    if (out_ext == ".glb") {
      StatusOr<std::string> glb = voxel::voxel_glb(model_, unwrap_, progress);
      if (!glb.ok()) return glb.status();
      std::ofstream out(*args.output, std::ios::binary | std::ios::trunc);
      out << *glb;
      out.close();
      if (!out) return IoError(std::string("cannot write: ") + std::strerror(errno));
      return Status();
    }
    io::MeshFile file;
    file.format = out_ext == ".obj" ? io::MeshFormat::kObj : io::MeshFormat::kPly;
    file.mesh = unwrap_.surfels.mesh;
    return write_unwrapped(file, unwrap_.atlas, unwrap_.disc, *args.output);
  }

  // The surfel mesh as the service's OBJ result of a voxel job.
  StatusOr<std::string> result_obj() const override {
    io::MeshFile file;
    file.format = io::MeshFormat::kObj;
    file.mesh = unwrap_.surfels.mesh;
    return unwrapped_obj(file, unwrap_.atlas, unwrap_.disc);
  }

  nlohmann::json stats() const override { return unwrap_stats(unwrap_.atlas, unwrap_.disc); }

  std::string summary(const Args& args) const override {
    if (!unwrap_.atlas) return "";
    return "wrote '" + *args.output + "': " + std::to_string(unwrap_.surfels.mesh.num_faces()) +
           " surfels, " + std::to_string(unwrap_.atlas->charts) + " charts";
  }

 private:
  voxel::VoxelUnwrapOptions options_;
  voxel::VoxelModel model_;
  voxel::VoxelUnwrap unwrap_;
};

}  // namespace

std::unique_ptr<InputKind> voxel_input() { return std::make_unique<VoxelInput>(); }

}  // namespace unfold::cli
