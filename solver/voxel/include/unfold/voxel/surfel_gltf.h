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
#include "unfold/status.h"

namespace unfold::voxel {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4, rows top to bottom
};

struct SurfelGlbOptions {
  int texture_size = 0;      // square texture side; 0: from the face count (64 .. 4096)
  double margin = 0.01;      // atlas margin, fraction of its side
};

// UVs of the layout scaled into [margin, 1 - margin]^2 (aspect kept) and flipped to glTF's
// convention (t = 0 at the top of the image).
std::vector<Vec2d> normalized_texcoords(const std::vector<Vec2d>& uv, double margin);

// Texture of `size` x `size` texels: every face's triangles filled with its colour at the
// texcoords (glTF convention), then the colours grown 4 texels into the empty space so that
// filtering at a chart's edge does not pick up the background. Unpainted texels are transparent.
Image bake_face_colors(const PolygonMesh& mesh, const std::vector<Vec2d>& texcoords,
                       const std::vector<std::array<std::uint8_t, 4>>& face_colors, int size);

// 8-bit RGBA PNG (zlib-compressed, filter 0 on every row), and its decoder for exactly that
// kind of file (used by the tests to read a baked texture back).
std::string encode_png(const Image& image);
StatusOr<Image> decode_png(const std::string& bytes);

// The GLB bytes. `uv` has one entry per vertex (any scale: it is normalised); `face_colors`
// is empty (no texture) or has one colour per face. kInvalidArgument on mismatched sizes or
// non-finite UVs.
StatusOr<std::string> encode_surfel_glb(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                                        const std::vector<std::array<std::uint8_t, 4>>& face_colors,
                                        const SurfelGlbOptions& options = {});

}  // namespace unfold::voxel
