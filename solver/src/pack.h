// Stage "pack" of the atlas (atlas.h): flattened charts -> one square atlas in [0,1]^2.
// Every chart keeps its 3D scale (common texel density), is rotated to its minimum-area bounding
// rectangle (rotating calipers on the convex hull), rasterised conservatively at the texel
// scale and placed on a skyline of the rasterised footprints (the lowest position whose bottom
// profile clears the skyline, trying 0 and 90 degrees), its footprint dilated by the padding so
// that no chart comes within `padding` texels of another. The texel scale is the largest one
// (bisection) at which everything fits in resolution x resolution texels. Then (up to 4,000
// charts) a bitmap packer, which also uses the holes under the skyline, grows that scale in 4%
// steps while everything still fits (2CylinderEngine at padding 1: efficiency 0.48 -> 0.53; CesiumMilkTruck 0.62 ->
// 0.67).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "unfold/atlas.h"
#include "unfold/mesh.h"
#include "unfold/status.h"

namespace unfold::internal {

struct PackChart {
  std::vector<Vec2d> uv;                       // the chart's layout at its 3D scale
  std::vector<std::array<int, 3>> triangles;   // footprint triangles (polygons fanned)
};

struct PackResult {
  std::vector<std::vector<Vec2d>> uv;  // per chart: its vertices in [0,1]^2
  double efficiency = 0;               // UV area of the charts / 1
  int padding = 0;                     // gutter actually used (reduced if nothing fitted)
  std::vector<std::string> notes;
};

StatusOr<PackResult> pack_charts(const std::vector<PackChart>& charts, const PackingOptions& options);

}  // namespace unfold::internal
