// Stage "pack" of the atlas (atlas.h), its chart cuts: a chart that fills little of its
// minimum-area bounding rectangle (a C-shaped annulus sector, an L, a ring) leaves room around it
// that a greedy packer cannot fill. Such a chart is cut along a straight line of its layout (the
// faces on either side, by their UV centroids: the seam is the edge path along that line) into
// two or three pieces whose rectangles, summed, are smaller. The pieces keep their part of the
// chart's layout (sub_layout), so no distortion changes; only the seams grow. The atlas keeps a
// cut only when a trial packing fills the atlas better (atlas.cc, cut_irregular_charts).
#pragma once

#include <vector>

#include "atlas/flatten_chart.h"
#include "mesh/repair.h"

namespace unfold::internal {

struct RectangularCutOptions {
  // Only charts whose UV area is less than this fraction of their minimum-area rectangle's.
  double max_rectangularity = 0.75;
  // A cut is proposed only when its pieces' rectangles add up to at most this fraction of the
  // chart's rectangle (each cut costs a gutter of padding around both sides of its seam).
  double max_rect_fraction = 0.9;
  int directions = 24;  // cut lines at 180 / directions degree steps
  int positions = 15;   // per direction, the lines at these many quantiles of the chart's UV area
  int max_pieces = 3;   // a line may leave up to this many edge-connected pieces
  // Every piece at least this fraction of the chart's UV area (no slivers for one corner).
  double min_piece_fraction = 0.05;
  // Charts of fewer faces are left as they are.
  int min_faces = 8;
  // Only cuts that save at least this much rectangle area (the chart's UV units squared); a
  // chart whose rectangle exceeds its area by less is not searched (no cut can save more).
  double min_saving = 0;
};

struct RectangularCut {
  // Indices into the chart's faces, one list per piece (empty: no cut worth proposing).
  std::vector<std::vector<int>> pieces;
  double chart_rect_area = 0;  // the chart's minimum-area rectangle, in its UV units
  double rect_area = 0;        // the pieces' rectangles summed
};

// The chart's UV area over the area of its minimum-area rectangle (1 for a rectangle, pi/4 for
// a disc, about 0.5 for a half annulus).
double rectangularity(const RepairedMesh& r, const ChartLayout& c);

// The straight cut of chart c's layout whose pieces (each edge-connected and a topological disc
// in the chart's local mesh, its cuts kept) have the smallest summed rectangle area, when that is
// at most options.max_rect_fraction of the chart's. Deterministic.
RectangularCut best_rectangular_cut(const RepairedMesh& r, const ChartLayout& c,
                                    const RectangularCutOptions& options = {});

// The pieces of `cut` as layouts (sub_layout), each with the chart's cut half-edges on its faces.
std::vector<ChartLayout> cut_layouts(const RepairedMesh& r, const std::vector<double>& face_area,
                                     const ChartLayout& c, const RectangularCut& cut);

}  // namespace unfold::internal
