// Stage "pack" of the atlas (atlas.h): flattened charts -> one square atlas in [0,1]^2.
// Every chart keeps its 3D scale (common texel density), is rotated to its minimum-area bounding
// rectangle (rotating calipers on the convex hull), rasterised conservatively at the texel
// scale (per texel column, the row intervals its triangles touch: holes stay free, so small
// charts go inside rings and windows), its footprint dilated by the padding so that no chart
// comes within `padding` texels of another. Up to 4,000 charts a bitmap packer places each
// chart (largest first) where its top is lowest, in any of 4 quarter turns, holes included;
// beyond, a skyline packer (0 and 90 degrees, holes under overhangs given up) is fast enough.
// The texel scale is the largest one (bisection to 1%) at which everything fits in
// resolution x resolution texels; for a few charts (16 at most) a dense packing then also tries
// every candidate column and 16 orientations at scales above it. The layout is then scaled up
// until it just fits (every gap grows with it). Each chart's texel density (texels per unit of
// surface length) is reported as the spread max / min over the charts.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "unfold/atlas.h"
#include "unfold/mesh.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold::internal {

struct PackChart {
  std::vector<Vec2d> uv;                       // the chart's layout at its 3D scale
  std::vector<std::array<int, 3>> triangles;   // footprint triangles (polygons fanned)
  double area_3d = 0;                          // surface area of its faces (0: not known)
};

struct PackResult {
  std::vector<std::vector<Vec2d>> uv;  // per chart: its vertices in [0,1]^2
  double efficiency = 0;               // UV area of the charts / 1
  // The scale the charts were packed at (texels per unit of their UVs: the next packing's
  // PackSearch::scale_hint), and the factor (>= 1) the packed layout was then scaled up by to
  // fill the atlas: the charts' UVs are texels_per_unit * fit_scale texels per unit.
  double texels_per_unit = 0;
  double fit_scale = 1;
  // Max / min over the charts with a known area_3d of their texels per unit surface length,
  // sqrt(packed UV area / area_3d) (1: one texel density; 0 when no chart has area_3d).
  double texel_density_spread = 0;
  int padding = 0;                     // gutter actually used (reduced if nothing fitted)
  std::vector<std::string> notes;
};

// The minimum-area rectangle around the points: its long axis (a unit vector) and its sides,
// length >= width.
struct ChartAxis {
  Vec2d dir{1, 0};
  double length = 0, width = 0;
};
ChartAxis chart_axis(const std::vector<Vec2d>& uv);

// The longer side of the minimum-area rectangle around the points: how long a chart with these
// UVs is in the atlas, at their scale.
double packed_extent(const std::vector<Vec2d>& uv);

// Up to this many charts (a closed mesh in a few large pieces, where the shapes decide and the
// search is cheap), a dense packing (PackSearch::retries > 0) also tries every candidate column
// and more orientations at scales above the one found.
constexpr std::size_t kFewCharts = 16;

// How hard pack_charts searches.
struct PackSearch {
  // The texels_per_unit of an earlier packing of nearly the same charts (0: none): the search for
  // the scale starts there.
  double scale_hint = 0;
  // At each scale tried above the first that fits, a chart that does not fit is moved to the
  // front of the order and the packing tried again, up to this many times (slower, denser).
  int retries = 0;
  // Candidate columns per chart width (the bitmap packer tries one every width / columns texels).
  int columns = 8;
  // The scale is found to this ratio (a scale that fits, and one above that did not).
  double precision = 1.01;
};

// kCancelled when `progress` says stop (reported as Stage::kPacking every ~50 ms).
StatusOr<PackResult> pack_charts(const std::vector<PackChart>& charts, const PackingOptions& options,
                                 const PackSearch& search = {}, const ProgressCallback& progress = {});

}  // namespace unfold::internal
