// --repack (options "mode": "repack"): the input's own UV islands packed again (unfold/repack.h),
// for an OBJ with vt (written as OBJ / PLY, the vt moved) or a glTF asset (its
// TEXCOORD_<source_texcoord> moved into a new set, unfold/gltf/gltf_repack.h).
#include <optional>
#include <string>

#include "options.h"
#include "pipeline.h"
#include "report.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/gltf/gltf_repack.h"
#include "unfold/io/atlas_io.h"
#include "unfold/io/mesh_io.h"
#include "unfold/json/repack_json.h"
#include "unfold/repack.h"
#include "unfold/voxel/voxel_io.h"

namespace unfold::cli {
namespace {

class RepackInput : public InputKind {
 public:
  int check(const Args& args) override {
    if (const int code = reject_open_floor(args); code >= 0) return code;
    if (voxel::is_voxel_path(args.input)) {
      return usage_error("--repack: voxel input has no texture coordinates to repack");
    }
    gltf_ = gltf::is_gltf_path(args.input);
    const std::string ext = lower_extension(*args.output);
    if (gltf_) {
      if (ext != ".gltf" && ext != ".glb") {
        return usage_error("output '" + *args.output +
                           "': a glTF input is written as .gltf or .glb");
      }
      if (args.embed && ext != ".gltf") return usage_error("--embed needs a .gltf OUTPUT");
    } else {
      if (args.embed || args.draco) {
        return usage_error("--embed, --draco and --no-draco apply to glTF output only");
      }
      if (ext != ".obj" && ext != ".ply") {
        return usage_error("output '" + *args.output + "': unknown extension '" + ext +
                           "' (expected .obj or .ply)");
      }
    }
    ParameterizeOptions unused_parameterize;
    AtlasOptions atlas;
    bool overwrite = false;
    if (const int code = build_options(args, &unused_parameterize, &atlas,
                                       gltf_ ? &overwrite : nullptr, nullptr, nullptr, &request_);
        code >= 0) {
      return code;
    }
    if (!gltf_ && request_.source_texcoord != 0) {
      return usage_error(
          "options.source_texcoord: applies to glTF input only (an OBJ has one vt set)");
    }
    gltf_options_.repack = request_.options;
    gltf_options_.source_texcoord = request_.source_texcoord;
    gltf_options_.overwrite = overwrite;
    return -1;
  }

  Status read(const Args& args) override {
    if (gltf_) return keep(gltf::read_asset(args.input), &asset_);
    return keep(io::read_mesh_file(args.input), &file_);
  }

  Status solve(const ProgressCallback& progress) override {
    if (gltf_) {
      gltf_options_.progress = progress;
      return keep(gltf::repack_asset(&*asset_, gltf_options_), &stats_);
    }
    const io::ObjSource& obj = file_.obj;
    if (file_.format != io::MeshFormat::kObj || obj.corner_texcoords.empty()) {
      return InvalidMesh(
          "no texture coordinates to repack (repack needs an OBJ whose faces name vt, or a "
          "glTF asset with TEXCOORD_n)");
    }
    Repack repack;
    if (Status s = keep(
            repack_uvs(file_.mesh, obj.texcoords, obj.corner_texcoords, request_.options, progress),
            &repack);
        !s.ok()) {
      return s;
    }
    atlas_ = repacked_atlas(file_.mesh, obj.corner_texcoords, repack);
    stats_ = repack_stats_to_json(repack, request_.options, file_.mesh.num_faces());
    return Status();
  }

  Status write(const Args& args, const ProgressCallback&) override {
    if (!gltf_) return io::write_mesh_file_atlas(file_, atlas_, *args.output);
    gltf::WriteOptions write;
    write.embed = args.embed;
    if (args.draco) write.draco = *args.draco ? gltf::DracoOutput::kOn : gltf::DracoOutput::kOff;
    return gltf::write_asset(*asset_, *args.output, write);
  }

  StatusOr<std::string> result_obj() const override {
    if (!gltf_) return io::encode_mesh_atlas(file_, atlas_, io::MeshFormat::kObj);
    // The repacked primitives as one mesh, v up (as gltf_input.cc draws an unwrap).
    StatusOr<std::vector<gltf::UnwrappedPrimitive>> prims =
        gltf::repacked_primitives(*asset_, stats_);
    if (!prims.ok()) return prims.status();
    io::MeshFile file;
    std::vector<Vec2d> uv;
    for (const auto& prim : *prims) {
      const int base = static_cast<int>(file.mesh.positions.size());
      for (std::size_t i = 0; i < prim.positions.size(); ++i) {
        file.mesh.positions.push_back(
            {prim.positions[i][0], prim.positions[i][1], prim.positions[i][2]});
        uv.push_back({prim.texcoords[i][0], 1.0 - prim.texcoords[i][1]});
      }
      for (const auto& t : prim.triangles)
        file.mesh.add_face({base + t[0], base + t[1], base + t[2]});
    }
    return io::encode_mesh(file, uv, io::MeshFormat::kObj);
  }

  nlohmann::json stats() const override { return stats_; }

  std::string summary(const Args& args) const override {
    return "wrote '" + *args.output + "': " + stats_["islands"].dump() +
           " islands repacked, packing efficiency " + stats_["packing_efficiency_before"].dump() +
           " -> " + stats_["packing_efficiency"].dump();
  }

 private:
  bool gltf_ = false;
  RepackRequest request_;
  gltf::RepackAssetOptions gltf_options_;
  io::MeshFile file_;
  Atlas atlas_;                       // mesh input: the moved vt as wedges
  std::optional<gltf::Asset> asset_;  // glTF input, once read
  nlohmann::json stats_;
};

}  // namespace

std::unique_ptr<InputKind> repack_input() { return std::make_unique<RepackInput>(); }

}  // namespace unfold::cli
