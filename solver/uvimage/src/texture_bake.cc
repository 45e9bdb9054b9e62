// Texture re-sampling from old to new UVs (texture_bake.h).
#include "unfold/uvimage/texture_bake.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "unfold/uvimage/raster.h"

namespace unfold::uvimage {
namespace {

int wrap_index(long long i, int n, Wrap wrap) {
  switch (wrap) {
    case Wrap::kClampToEdge:
      return static_cast<int>(std::clamp<long long>(i, 0, n - 1));
    case Wrap::kMirroredRepeat: {
      const long long period = 2LL * n;
      long long k = i % period;
      if (k < 0) k += period;
      return static_cast<int>(k < n ? k : period - 1 - k);
    }
    case Wrap::kRepeat:
    default: {
      long long k = i % n;
      if (k < 0) k += n;
      return static_cast<int>(k);
    }
  }
}

}  // namespace

Wrap wrap_from_gl(int gl) {
  if (gl == 33648) return Wrap::kMirroredRepeat;
  if (gl == 33071) return Wrap::kClampToEdge;
  return Wrap::kRepeat;
}

std::array<double, 4> sample_bilinear(const Image& image, double u, double v, Wrap wrap_s,
                                      Wrap wrap_t) {
  std::array<double, 4> out = {0, 0, 0, 0};
  if (image.width <= 0 || image.height <= 0 || !std::isfinite(u) || !std::isfinite(v)) return out;
  // Far outside the texture the coordinates would overflow the texel index; a repeat there
  // has no meaningful phase left either.
  const double x = std::clamp(u * image.width - 0.5, -1e12, 1e12);
  const double y = std::clamp(v * image.height - 0.5, -1e12, 1e12);
  const double fx0 = std::floor(x), fy0 = std::floor(y);
  const double ax = x - fx0, ay = y - fy0;
  const long long x0 = static_cast<long long>(fx0), y0 = static_cast<long long>(fy0);
  const int xs[2] = {wrap_index(x0, image.width, wrap_s), wrap_index(x0 + 1, image.width, wrap_s)};
  const int ys[2] = {wrap_index(y0, image.height, wrap_t),
                     wrap_index(y0 + 1, image.height, wrap_t)};
  const double wx[2] = {1 - ax, ax}, wy[2] = {1 - ay, ay};
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      const double w = wx[i] * wy[j];
      const std::uint8_t* p =
          &image.rgba[(static_cast<std::size_t>(ys[j]) * image.width + xs[i]) * 4];
      for (int c = 0; c < 4; ++c) out[c] += w * p[c];
    }
  }
  return out;
}

StatusOr<Image> bake_texture(const Image& old_image, const std::vector<BakeTriangles>& parts,
                             const BakeOptions& options, ProgressTicker* ticker) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384) {
    return InvalidArgument("bake: the new image must be 1 .. 16384 texels per side");
  }
  if (options.gutter < 0) return InvalidArgument("bake: gutter must be >= 0");
  if (old_image.width < 1 || old_image.height < 1 ||
      old_image.rgba.size() != std::size_t(old_image.width) * old_image.height * 4) {
    return InvalidArgument("bake: the old image is empty or malformed");
  }
  for (const BakeTriangles& part : parts) {
    if (part.old_uv.size() != part.new_uv.size() || part.new_uv.size() % 3 != 0) {
      return InvalidArgument("bake: the old and new layouts need 3 corners per triangle each");
    }
  }
  const int w = options.width, h = options.height;
  Image out;
  out.width = w;
  out.height = h;
  out.rgba.assign(std::size_t(w) * h * 4, 0);
  std::vector<float> best(std::size_t(w) * h, std::numeric_limits<float>::infinity());
  const double reach = std::sqrt(2.0);
  for (const BakeTriangles& part : parts) {
    for (std::size_t t = 0; t + 2 < part.new_uv.size(); t += 3) {
      if (ticker != nullptr && !ticker->tick()) return Cancelled("cancelled while baking");
      TexelTriangle tri;
      for (int k = 0; k < 3; ++k) tri[k] = {part.new_uv[t + k][0] * w, part.new_uv[t + k][1] * h};
      const auto& o = part.old_uv;
      rasterize_triangle(tri, w, h, reach,
                         [&](int x, int y, double b0, double b1, double b2, double d) {
                           const std::size_t i = std::size_t(y) * w + x;
                           if (!(d < best[i])) return;
                           best[i] = static_cast<float>(d);
                           const double u = b0 * o[t][0] + b1 * o[t + 1][0] + b2 * o[t + 2][0];
                           const double v = b0 * o[t][1] + b1 * o[t + 1][1] + b2 * o[t + 2][1];
                           const std::array<double, 4> c =
                               sample_bilinear(old_image, u, v, options.wrap_s, options.wrap_t);
                           for (int k = 0; k < 4; ++k)
                             out.rgba[4 * i + k] =
                                 static_cast<std::uint8_t>(std::clamp(std::lround(c[k]), 0L, 255L));
                         });
    }
  }
  std::vector<char> painted(best.size());
  for (std::size_t i = 0; i < best.size(); ++i) painted[i] = std::isfinite(best[i]) ? 1 : 0;
  if (!dilate_gutter(&out, &painted, options.gutter, ticker))
    return Cancelled("cancelled while baking");
  return out;
}

}  // namespace unfold::uvimage
