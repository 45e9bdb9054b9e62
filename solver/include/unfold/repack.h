// Repack: the UV islands a mesh already has, kept in shape and packed again into [0,1]^2 (what
// Blender's "Pack Islands" does), instead of a new parameterization.
//
// Data flow (one stage each, in repack.cc):
//   faces with a UV index per corner -> islands (connected components of the faces that share a
//   UV index) -> stacks (islands whose UV triangles coincide, mirrored ones too: pack once) ->
//   per stack one rigid chart (its UVs, or with Scale::kTexelDensity scaled to its 3D area) ->
//   pack (pack.cc, the atlas's packer: rotation, quarter turns, holes, padding, one common scale)
//   -> per stack the similarity the packer applied (fitted to its output), given to every member
//   -> new UV per UV index.
// No HTTP, JSON or threads in here.
#pragma once

#include <string>
#include <vector>

#include "unfold/atlas.h"
#include "unfold/mesh.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold {

struct RepackOptions {
  PackingOptions packing;  // resolution and padding, as for the atlas
  // true: islands whose UV triangles coincide (stacked or mirrored parts sharing texture space)
  // pack once and keep sharing it; false: every island gets its own place.
  bool keep_stacked = true;
  enum class Scale {
    kCommon,        // one scale for all islands: their relative sizes are kept
    kTexelDensity,  // each island scaled so that its UV area over its 3D area is the same
  };
  Scale scale = Scale::kCommon;
  // OK, or kInvalidArgument naming the field ("packing.padding: ...").
  Status Validate() const;
};

// "common", "texel_density" (the options JSON's "repack_scale").
const char* RepackScaleName(RepackOptions::Scale scale);

struct Repack {
  // The new UV of every input UV index (a UV no face uses is kept as it was).
  std::vector<Vec2d> uv;
  std::vector<int> uv_island;    // per input UV: its island, -1 when no face uses it
  std::vector<int> face_island;  // per face: its island
  int islands = 0;
  int stacks = 0;           // groups of two or more coinciding islands (found either way)
  int stacked_islands = 0;  // islands in those groups
  // UV area of the islands (a stack counted once) over the area of the square around them all,
  // before; and over [0,1]^2 after.
  double packing_efficiency_before = 0;
  double packing_efficiency = 0;
  // Largest distance between an input UV and its new UV taken back through its island's
  // transform (in units of the input UVs): 0 up to rounding when every island kept its shape.
  double max_shape_error = 0;
  int padding = 0;  // gutter texels actually used (the packer may reduce it)
  std::vector<std::string> notes;
};

// `mesh` gives the faces (and, for Scale::kTexelDensity, the 3D areas); `corner_uv` one index
// into `uv` per face corner (parallel to mesh.face_indices).
// Errors: kInvalidArgument (options, sizes), kInvalidMesh (a corner without a UV, non-finite
// UVs, no face), kCancelled (progress).
StatusOr<Repack> repack_uvs(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                            const std::vector<int>& corner_uv, const RepackOptions& options,
                            const ProgressCallback& progress = {});

// The repacked layout as an Atlas's wedge UVs (one per distinct vertex and UV index, each chart
// an island), so that the atlas writers (io::encode_mesh_atlas, split_mesh) write it. Only the
// layout fields are set (uv, uv_vertex, corner_uv, face_chart, face_reversed, charts,
// packing_efficiency).
Atlas repacked_atlas(const PolygonMesh& mesh, const std::vector<int>& corner_uv,
                     const Repack& repack);

}  // namespace unfold
