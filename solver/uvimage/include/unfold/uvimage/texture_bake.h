// Texture re-sampling from an old UV layout to a new one (issue 20, `"bake": true`): a texture
// painted on the old texture coordinates becomes a new image laid out on the new ones, so that a
// surface point looked up through its new UV shows the colour its old UV showed.
//
// Per triangle, its corners' new UVs are rasterised at texel centres of the new image,
// conservatively (every texel that a bilinear lookup inside the triangle reads is written: the
// centres within sqrt(2) texels of it, a texel covered by several triangles taking the one whose
// triangle is closest, inside first); each texel's barycentrics (of the closest point of the
// triangle when the centre lies outside) map it to the old UV, where the old image is sampled
// bilinearly with the old sampler's wrap modes. Then the written texels are dilated into the
// empty ones (`gutter` passes), so that mipmaps do not pull in the background.
//
// Bilinear interpolation runs on the stored 8-bit values (sRGB colour textures are not
// linearised): the blend of two neighbouring texels differs from a linear-light blend by less
// than the quantization of smooth textures, and renderers filter the stored values the same way.
//
// UVs follow glTF: u to the right, v down (v = 0 is the image's first row), texel (i, j) covers
// [i, i+1)/W x [j, j+1)/H. No Eigen, no JSON.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "unfold/parameterize.h"
#include "unfold/status.h"
#include "unfold/uvimage/png.h"

namespace unfold::uvimage {

enum class Wrap { kRepeat, kMirroredRepeat, kClampToEdge };  // glTF sampler wrapS / wrapT

// The wrap mode of a glTF sampler value (10497 repeat, 33648 mirrored, 33071 clamp; anything
// else, or none, is repeat as the spec's default).
Wrap wrap_from_gl(int gl);

// Bilinear lookup of `image` at uv (texel centres at (i + 0.5) / W), the texel indices wrapped
// per axis. RGBA, each channel in [0, 255] (not rounded).
std::array<double, 4> sample_bilinear(const Image& image, double u, double v, Wrap wrap_s,
                                      Wrap wrap_t);

// One triangle list with both layouts: corner k of triangle t has old_uv[3t + k] and
// new_uv[3t + k].
struct BakeTriangles {
  std::vector<std::array<double, 2>> old_uv;
  std::vector<std::array<double, 2>> new_uv;
};

struct BakeOptions {
  int width = 1024, height = 1024;  // the new image, texels (each in [1, 16384])
  int gutter = 8;                   // dilation passes into the empty texels, >= 0
  Wrap wrap_s = Wrap::kRepeat, wrap_t = Wrap::kRepeat;  // the old sampler's
};

// The new image (unwritten texels transparent black). kInvalidArgument for sizes out of range or
// a corner count that is not 3 per triangle on both layouts; kCancelled once `ticker` says stop
// (ticked per triangle and per texel row).
StatusOr<Image> bake_texture(const Image& old_image, const std::vector<BakeTriangles>& parts,
                             const BakeOptions& options, ProgressTicker* ticker = nullptr);

}  // namespace unfold::uvimage
