// A voxel model -> its boundary surfels -> UVs -> a (textured) GLB: the whole voxel path, shared by
// the CLI (and, later, the server). A disc (an object standing on the floor, with open_floor)
// gets one layout; anything else (every closed object) the atlas (unfold/atlas.h), each chart
// with the digital structure and the surfel normals estimated once on the whole object
// (DigitalOptions::object_normals), so that chart borders do not bias them.
#pragma once

#include <optional>
#include <string>

#include "unfold/atlas.h"
#include "unfold/digital.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"
#include "unfold/voxel/voxel_io.h"

namespace unfold::voxel {

struct VoxelUnwrapOptions {
  ParameterizeOptions parameterize;  // structure auto becomes digital (midpoint duals: dual)
  AtlasOptions atlas;
  // false: atlas.packing.resolution is replaced by voxel_atlas_resolution(surfels).
  bool atlas_resolution_given = false;
  bool open_floor = false;  // leave out the surfels on the grid's floor (z = 0, facing -z)
};

struct VoxelUnwrap {
  digital::SurfelMesh surfels;
  std::optional<Parameterization> disc;  // set when the surfels form a disc
  std::optional<Atlas> atlas;            // else this
  int atlas_resolution = 0;              // the packing resolution used (atlas only)
  int atlas_padding = 0;
};

// Texels along the side of a voxel object's atlas: about 6 x 6 texels per surfel at the packing
// efficiencies measured (0.3 - 0.5), a power of two in [256, 4096].
int voxel_atlas_resolution(std::size_t surfels);

// Errors: kInvalidMesh (no surfels), the solver's and the atlas's statuses.
StatusOr<VoxelUnwrap> unwrap_voxels(const VoxelModel& model, const VoxelUnwrapOptions& options,
                                    const ProgressCallback& progress = {});

// The GLB of an unwrapped model: the surfel mesh (split along the seams for an atlas) in glTF's
// y-up frame for .vox (MagicaVoxel is z-up), TEXCOORD_0, and for models with colours the PNG
// texture (the atlas's own UVs at its packing resolution, gutter = packing padding). kCancelled
// when `progress` (Stage::kBaking, kEncoding: SurfelGlbOptions::progress) says stop.
StatusOr<std::string> voxel_glb(const VoxelModel& model, const VoxelUnwrap& unwrap,
                                const ProgressCallback& progress = {});

}  // namespace unfold::voxel
