// The tool's one skeleton, read -> solve (with progress) -> write -> stats, and the input kinds
// plugged into it (gltfpack's split by stage): each kind says how it checks its arguments, reads
// INPUT, solves, writes OUTPUT and sums up; run_input() owns the order, the progress line, the
// messages and the exit codes.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

#include "args.h"
#include "unfold/atlas.h"
#include "unfold/io/mesh_io.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold::cli {

class InputKind {
 public:
  virtual ~InputKind() = default;
  // Before anything is read, so that a typo costs no read or solve: the output name, the flags
  // and the options. -1 to go on, else the exit code (the message written).
  virtual int check(const Args& args) = 0;
  // Reads INPUT; a failure exits 3 (kExitBadMesh), named after INPUT.
  virtual Status read(const Args& args) = 0;
  // Parameterizes what was read; a failure is named after INPUT and exits solve_exit_code().
  virtual Status solve(const ProgressCallback& progress) = 0;
  virtual int solve_exit_code(StatusCode code) const;
  // Writes OUTPUT; a failure exits 1 (kExitWriteFailed), named after OUTPUT, except a cancel
  // (Ctrl-C in a stage of the write that reports progress): exit 4, named after INPUT.
  virtual Status write(const Args& args, const ProgressCallback& progress) = 0;
  // The result as the OBJ text the service gives for it (GET /v1/jobs/{id}/result?format=obj),
  // once solved: what --uv-png draws. kInvalidArgument when the result has no mesh to draw.
  virtual StatusOr<std::string> result_obj() const = 0;
  // The statistics JSON (--stats), once written.
  virtual nlohmann::json stats() const = 0;
  // The closing line on a terminal ("wrote 'out.obj': ..."); "" for none.
  virtual std::string summary(const Args& args) const = 0;
};

// Runs `kind` on the arguments: the exit code.
int run_input(InputKind& kind, const Args& args);

// The input kinds (mesh_input.cc, gltf_input.cc, voxel_input.cc); main.cc picks one.
std::unique_ptr<InputKind> mesh_input();  // .obj, .off, .ply (unfold_io)
std::unique_ptr<InputKind> gltf_input();  // .gltf, .glb (unfold_gltf)
// .fbx, .dae, .3ds, ... (scene::assimp_formats(): the unfold-decode child, then as glTF)
std::unique_ptr<InputKind> assimp_input();
std::unique_ptr<InputKind> voxel_input();   // .vox, .vol (unfold_voxel)
std::unique_ptr<InputKind> repack_input();  // --repack: .obj with vt, .gltf, .glb

// Helpers of more than one kind.
// The value of `result` into *out, else its status.
template <class T, class Out>
Status keep(StatusOr<T> result, Out* out) {
  if (!result.ok()) return result.status();
  *out = std::move(result).value();
  return Status();
}
// A usage error (2) when --open-floor is given for an input that is not voxels; -1 otherwise.
int reject_open_floor(const Args& args);
// The disc's or the atlas's stats (stats_to_json / atlas_stats_to_json).
nlohmann::json unwrap_stats(const std::optional<Atlas>& atlas,
                            const std::optional<Parameterization>& disc);
// `file` with the disc's texture coordinates (one vt per vertex) or the atlas's (one per chart
// corner), as OBJ or PLY.
Status write_unwrapped(const io::MeshFile& file, const std::optional<Atlas>& atlas,
                       const std::optional<Parameterization>& disc, const std::string& path);
// The same as glTF (.glb, or .gltf with its .bin beside it or embedded by --embed; Draco by
// --draco): the atlas's mesh split at its seams, or the disc's UVs fitted into [0,1]^2, through
// gltf::mesh_asset and gltf::write_asset. *stats gets the written file's flipped and overlapping
// faces (and, with Draco, the texcoord bits used and the faces their raise fixed).
Status write_unwrapped_gltf(const io::MeshFile& file, const std::optional<Atlas>& atlas,
                            const std::optional<Parameterization>& disc, const Args& args,
                            nlohmann::json* stats);
// The same as OBJ text in memory (the service's OBJ result of a mesh or voxel input).
StatusOr<std::string> unwrapped_obj(const io::MeshFile& file, const std::optional<Atlas>& atlas,
                                    const std::optional<Parameterization>& disc);

}  // namespace unfold::cli
