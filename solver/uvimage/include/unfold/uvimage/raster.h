// Texel rasterisation of UV triangles and gutter dilation, shared by the texture bakers: the
// voxel models' face colours (unfold/voxel/surfel_gltf.h) and the glTF texture re-sampling
// (unfold/uvimage/texture_bake.h). No Eigen, no JSON.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "unfold/parameterize.h"
#include "unfold/uvimage/png.h"

namespace unfold::uvimage {

// A triangle in texel coordinates (x right, y down, texel (i, j) covers [i, i+1) x [j, j+1), its
// centre at (i + 0.5, j + 0.5)).
using TexelTriangle = std::array<std::array<double, 2>, 3>;

// Calls visit(x, y, b0, b1, b2, distance) for every texel of a width x height grid whose centre
// lies within `reach` texels (Euclidean) of the triangle: (b0, b1, b2) are the barycentrics of
// the closest point of the triangle to that centre (the centre's own when inside), `distance`
// the centre's distance to the triangle (0 inside, edges included). reach = 0: the texels whose
// centre lies in the closed triangle. reach = sqrt(2): every texel that a bilinear lookup at a
// point of the triangle reads. Degenerate (zero-area) and non-finite triangles visit nothing.
using TexelVisitor =
    std::function<void(int x, int y, double b0, double b1, double b2, double distance)>;
void rasterize_triangle(const TexelTriangle& t, int width, int height, double reach,
                        const TexelVisitor& visit);

// Grows the painted texels `passes` times into their unpainted 4-neighbours (each unpainted
// texel next to a painted one copies the first painted one of left, right, up, down), so that
// bilinear filtering and mipmaps at a chart's edge read the chart's colours, not the background.
// `painted` has width * height entries and is updated. Stops early (false) once `ticker` says
// cancel.
bool dilate_gutter(Image* image, std::vector<char>* painted, int passes,
                   ProgressTicker* ticker = nullptr);

}  // namespace unfold::uvimage
