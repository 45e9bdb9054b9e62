// The plane a surfel of a digital surface is projected on (method.md §7), shared by the digital
// structure and the atlas, which judges digital charts on the same projected geometry.
#pragma once

#include <cmath>

#include "unfold/mesh.h"

namespace unfold::internal {

// Its estimated normal (unit, or the surfel's own unit normal `own` when the estimate is not
// usable), bent towards `own` until their dot product is at least min_cos
// (DigitalOptions::min_tangent_cos): the projected parallelogram keeps its orientation and at
// least that fraction of its width.
inline Vec3d tangent_plane_normal(const Vec3d& estimated, const Vec3d& own, double min_cos) {
  auto dot = [](const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto unit = [&](const Vec3d& a) {
    const double l = std::sqrt(dot(a, a));
    return Vec3d{a[0] / l, a[1] / l, a[2] / l};
  };
  const double len = std::sqrt(dot(estimated, estimated));
  Vec3d n = std::isfinite(len) && len > 0 ? unit(estimated) : own;
  for (int k = 0; k < 8 && dot(n, own) < min_cos; ++k) n = unit({n[0] + own[0], n[1] + own[1], n[2] + own[2]});
  if (!(dot(n, own) > 0)) n = own;
  return n;
}

}  // namespace unfold::internal
