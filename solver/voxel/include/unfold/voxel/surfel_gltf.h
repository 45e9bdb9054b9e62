// A surfel mesh with its UV layout as a glTF 2.0 binary (.glb): quads split (0,1,2)+(0,2,3),
// POSITION and TEXCOORD_0, and, when face colours are given, the colours baked into a PNG
// texture over the UV atlas, referenced by the material's baseColorTexture (nearest filtering,
// so every surfel keeps the flat colour of its voxel).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"
#include "unfold/uvimage/png.h"

namespace unfold::voxel {

// The image and its PNG codec live in unfold_uvimage (unfold/uvimage/png.h).
using uvimage::Image;
using uvimage::encode_png;
using uvimage::decode_png;

struct SurfelGlbOptions {
  int texture_size = 0;      // square texture side; 0: from the face count (64 .. 4096)
  double margin = 0.01;      // atlas margin, fraction of its side
  // false: `uv` is already an atlas in [0,1]^2 (parameterize_atlas, v up) and is kept as it is
  // (only flipped to glTF's t = 1 - v); texture_size should then be the packing resolution.
  bool normalize_uv = true;
  int gutter_texels = 4;     // colour dilation into the empty texels around each chart, >= 0
  // Reported as Stage::kBaking (the texture) and kEncoding (the PNG) every ~50 ms; false stops
  // the encoding with kCancelled (a 16384-texel texture takes minutes).
  ProgressCallback progress;
};

// UVs of the layout scaled into [margin, 1 - margin]^2 (aspect kept) and flipped to glTF's
// convention (t = 0 at the top of the image).
std::vector<Vec2d> normalized_texcoords(const std::vector<Vec2d>& uv, double margin);

// Texture of `size` x `size` texels: every face's triangles filled with its colour at the
// texcoords (glTF convention; a texel takes the colour of the face its centre lies in), then the
// texel under each face's UV centre (the mean of its corners) set to that face's colour, so that
// a face smaller than a texel still shows; then the colours grown `gutter` texels into the empty
// space (each empty texel copies a painted 4-neighbour), so that bilinear filtering at a chart's
// edge does not pick up the background. Unpainted texels are transparent.
Image bake_face_colors(const PolygonMesh& mesh, const std::vector<Vec2d>& texcoords,
                       const std::vector<std::array<std::uint8_t, 4>>& face_colors, int size,
                       int gutter = 4, ProgressTicker* ticker = nullptr);

// The GLB bytes. `uv` has one entry per vertex (any scale: it is normalised); `face_colors`
// is empty (no texture) or has one colour per face. kInvalidArgument on mismatched sizes or
// non-finite UVs, or UVs outside [0,1] with normalize_uv false.
StatusOr<std::string> encode_surfel_glb(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                                        const std::vector<std::array<std::uint8_t, 4>>& face_colors,
                                        const SurfelGlbOptions& options = {});

}  // namespace unfold::voxel
