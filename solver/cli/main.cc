// unfold INPUT -o OUTPUT [--preset NAME] [--options JSON|@FILE] [--stats FILE] [--threads N]
// [--quiet]
//        [--embed] [--draco | --no-draco] [--open-floor]
//
// Reads a mesh (unfold_io, or unfold_gltf for .gltf / .glb assets, or unfold_voxel for .vox /
// .vol volumes, whose boundary surfels are the mesh, or the unfold-decode child process for
// FBX, COLLADA, 3DS and the rest of assimp's formats), parameterizes it
// (unfold_solver) with options from JSON (unfold_json), writes the mesh with texture
// coordinates and prints the stats JSON. A glTF asset that was read is written even when some
// of its primitives could not be parameterized (they pass through, the stats say why).
// Exit codes: 0 success, 1 output not written, 2 bad usage or options, 3 unreadable / invalid
// mesh, 4 solver failure (or an unexpected internal error). Messages on stderr start "unfold: ".
//
// The parts: args.cc (the command line), options.cc (--preset, --options, --threads),
// pipeline.cc (the skeleton every input kind runs through: read, progress, solve, write,
// stats, messages and exit codes), one file per input kind (mesh_input.cc, gltf_input.cc,
// voxel_input.cc), progress.cc (the terminal line, Ctrl-C), report.cc (messages, stats).
#include <cstdio>
#include <exception>
#include <memory>

#include "args.h"
#include "options.h"
#include "pipeline.h"
#include "report.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/platform/allocator.h"
#include "unfold/platform/blas_threads.h"
#include "unfold/scene/assimp_formats.h"
#include "unfold/voxel/voxel_io.h"

namespace unfold::cli {
namespace {

// The input kind of the arguments, tried in order: a repack (of any input) by the flag or the
// options, voxels by INPUT, then glTF by INPUT, else a mesh file (written as OBJ, PLY or glTF).
// A new input format is one *_input.cc file and one line here.
std::unique_ptr<InputKind> input_kind(const Args& args) {
  if (repack_requested(args)) return repack_input();
  if (voxel::is_voxel_path(args.input)) return voxel_input();
  if (gltf::is_gltf_path(args.input)) return gltf_input();
  // The native readers first (mesh_input: OBJ, OFF, PLY, STL), assimp for what they do not read.
  if (scene::assimp_format_for_path(args.input) != nullptr) return assimp_input();
  return mesh_input();
}

int run(int argc, char** argv) {
  // One factorisation after another (and chart after chart) reuse freed memory (allocator.h).
  platform::configure_allocator();
  // One BLAS thread and no OpenMP team, also for a disc (the atlas's task runner does it too).
  platform::configure_blas();
  Args args;
  if (const int code = parse_args(argc, argv, &args); code >= 0) return code;
  return run_input(*input_kind(args), args);
}

}  // namespace
}  // namespace unfold::cli

int main(int argc, char** argv) {
  try {
    return unfold::cli::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unfold: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "unfold: internal error (unknown exception)\n");
  }
  return unfold::cli::kExitSolverFailed;
}
