// glTF in, glTF out (unfold_gltf): the asset is written when it could be read, whatever
// happened to its individual primitives (they pass through, the stats say why). The assimp
// formats (FBX, COLLADA, 3DS, ...) take the same path: decoded by the unfold-decode child
// process (unfold/scene/decode_sandbox.h), converted to a glTF asset (scene_asset.h, external
// textures read from the input's folder), then unwrapped and written as glTF input is.
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "options.h"
#include "pipeline.h"
#include "report.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/gltf/scene_asset.h"
#include "unfold/io/mesh_io.h"
#include "unfold/scene/assimp_formats.h"
#include "unfold/scene/decode_sandbox.h"

namespace unfold::cli {
namespace {

// The input file's bytes, at most 1 GiB (the size gltf::ReadLimits allows a glTF file).
StatusOr<std::string> read_whole_file(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return IoError("cannot open '" + path + "': " + ec.message());
  if (size > (std::uintmax_t{1} << 30)) return InvalidMesh("'" + path + "' is larger than 1 GiB");
  std::ifstream in(path, std::ios::binary);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(size))) {
    return IoError("cannot read '" + path + "'");
  }
  return bytes;
}

class GltfInput : public InputKind {
 public:
  explicit GltfInput(bool assimp) : assimp_(assimp) {}

  int check(const Args& args) override {
    if (const int code = reject_open_floor(args); code >= 0) return code;
    const std::string out_ext = lower_extension(*args.output);
    if (out_ext != ".gltf" && out_ext != ".glb") {
      return usage_error("output '" + *args.output +
                         "': " + (assimp_ ? "a file read through assimp" : "a glTF input") +
                         " is written as .gltf or .glb");
    }
    if (args.embed && out_ext != ".gltf") return usage_error("--embed needs a .gltf OUTPUT");
    return build_options(args, &unwrap_.parameterize, &unwrap_.atlas, &unwrap_.overwrite,
                         &unwrap_.preset, nullptr, nullptr, &unwrap_.bake);
  }

  Status read(const Args& args) override {
    if (!assimp_) return keep(gltf::read_asset(args.input), &asset_);
    return read_through_assimp(args.input);
  }

  Status solve(const ProgressCallback& progress) override {
    unwrap_.progress = progress;
    if (Status s = keep(gltf::unwrap_asset(&*asset_, unwrap_), &stats_); !s.ok()) return s;
    if (assimp_) stats_["converted"] = conversion_;
    return Status::Ok();
  }

  // A primitive that cannot be parameterized passes through: only a cancel fails the solve
  // with exit 4; an asset none of whose primitives can be read is a bad mesh.
  int solve_exit_code(StatusCode code) const override {
    return code == StatusCode::kCancelled ? kExitSolverFailed : kExitBadMesh;
  }

  Status write(const Args& args, const ProgressCallback&) override {
    gltf::WriteOptions write;
    write.embed = args.embed;
    if (args.draco) write.draco = *args.draco ? gltf::DracoOutput::kOn : gltf::DracoOutput::kOff;
    // The stats printed are the written file's (its Draco texture coordinates decoded).
    gltf::WriteReport report;
    if (Status s = gltf::write_asset(*asset_, *args.output, write, &report); !s.ok()) return s;
    gltf::restate_written_stats(report, &stats_);
    return Status::Ok();
  }

  // The parameterized primitives as one mesh with a UV per vertex (v up), as the service's OBJ
  // result of a glTF job (gltf_as_mesh in server/src/mesh_codec.cc builds the same mesh).
  StatusOr<std::string> result_obj() const override {
    StatusOr<std::vector<gltf::UnwrappedPrimitive>> prims =
        gltf::unwrapped_primitives(*asset_, stats_);
    if (!prims.ok()) return prims.status();
    if (prims->empty()) {
      return InvalidArgument(
          "no primitive of this glTF asset could be parameterized: no UV layout to draw");
    }
    io::MeshFile file;
    file.format = io::MeshFormat::kObj;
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
    const nlohmann::json& a = stats_["asset"];
    return "wrote '" + *args.output + "': " + a["parameterized_primitives"].dump() + " of " +
           a["primitives"].dump() + " primitives parameterized";
  }

 private:
  // The file's bytes to the decoder child; its scene to a glTF asset.
  Status read_through_assimp(const std::string& path) {
    StatusOr<std::string> bytes = read_whole_file(path);
    if (!bytes.ok()) return bytes.status();
    const scene::AssimpFormat* format = scene::assimp_format_for_path(path);
    scene::DecodeReport report;
    StatusOr<scene::Scene> decoded = scene::decode_in_sandbox(*bytes, format->name, {}, &report);
    if (!decoded.ok()) return decoded.status();
    gltf::SceneAssetOptions options;
    options.texture_dir = std::filesystem::path(path).parent_path().string();
    if (options.texture_dir.empty()) options.texture_dir = ".";
    if (Status s = keep(gltf::scene_asset(*decoded, options, &conversion_), &asset_); !s.ok()) {
      return Status(s.code(), "the " + format->name + " file: " + s.message());
    }
    conversion_["format"] = format->name;
    conversion_["decoder"] = {{"seconds", report.seconds},
                              {"network_isolated", report.network_isolated}};
    return Status::Ok();
  }

  bool assimp_;
  nlohmann::json conversion_;  // assimp input: scene_asset's account, with the decoder's
  gltf::UnwrapOptions unwrap_;
  std::optional<gltf::Asset> asset_;  // once read
  nlohmann::json stats_;
};

}  // namespace

std::unique_ptr<InputKind> gltf_input() { return std::make_unique<GltfInput>(false); }
std::unique_ptr<InputKind> assimp_input() { return std::make_unique<GltfInput>(true); }

}  // namespace unfold::cli
