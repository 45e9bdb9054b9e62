#include "pipeline.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "progress.h"
#include "report.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/io/atlas_io.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/options_json.h"
#include "unfold/uvimage/uv_image.h"

namespace unfold::cli {

namespace {

// --uv-png: the result's OBJ text drawn (uv_image.h) and written to the file.
Status write_uv_png(const InputKind& kind, const Args& args) {
  StatusOr<std::string> obj = kind.result_obj();
  if (!obj.ok()) return obj.status();
  uvimage::UvImageOptions options;
  options.size = args.uv_png_size;
  options.color = *uvimage::UvColorFromName(args.uv_png_color);
  StatusOr<std::string> png = uvimage::render_uv_png(*obj, options);
  if (!png.ok()) return png.status();
  std::ofstream out(*args.uv_png, std::ios::binary | std::ios::trunc);
  out << *png;
  out.close();
  if (!out) return IoError(std::string("cannot write: ") + std::strerror(errno));
  return Status();
}

}  // namespace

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
  if (args.uv_png) {
    if (const Status s = write_uv_png(kind, args); !s.ok()) {
      complain(describe(s, *args.uv_png));
      return kExitWriteFailed;
    }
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

Status write_unwrapped_gltf(const io::MeshFile& file, const std::optional<Atlas>& atlas,
                            const std::optional<Parameterization>& disc, const Args& args,
                            nlohmann::json* stats) {
  StatusOr<gltf::Asset> asset = atlas ? gltf::mesh_asset(split_mesh(file.mesh, *atlas), atlas->uv, *stats)
                                      : gltf::mesh_asset(file.mesh, disc->uv, *stats, true);
  if (!asset.ok()) return asset.status();
  gltf::WriteOptions write;
  write.embed = args.embed;
  if (args.draco) write.draco = *args.draco ? gltf::DracoOutput::kOn : gltf::DracoOutput::kOff;
  gltf::WriteReport report;
  if (Status s = gltf::write_asset(*asset, *args.output, write, &report); !s.ok()) return s;
  if (auto it = report.meshes.find(0); it != report.meshes.end()) {
    (*stats)["flipped_faces"] = it->second.flipped_faces;
    (*stats)["overlapping_faces"] = it->second.overlapping_faces;
    if (it->second.draco_texcoord_bits > 0) {
      (*stats)["draco_texcoord_bits"] = it->second.draco_texcoord_bits;
      (*stats)["quantization_fixes"] =
          stats->value("quantization_fixes", 0) + it->second.quantization_fixes;
    }
  }
  return Status::Ok();
}

StatusOr<std::string> unwrapped_obj(const io::MeshFile& file, const std::optional<Atlas>& atlas,
                                    const std::optional<Parameterization>& disc) {
  return atlas ? io::encode_mesh_atlas(file, *atlas, io::MeshFormat::kObj)
               : io::encode_mesh(file, disc->uv, io::MeshFormat::kObj);
}

}  // namespace unfold::cli
