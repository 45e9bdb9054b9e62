// Distortion metrics of a UV layout against its 3D mesh (method.md §8, Sander et al. 2001).
// Computed on the triangles the solver used: triangles as given, quads split (0,1,2)+(0,2,3),
// larger polygons fanned from their first corner. Counts are per input face.
#pragma once

#include <vector>

#include "unfold/mesh.h"

namespace unfold {

struct Metrics {
  int faces = 0;                        // input faces
  int vertices = 0;                     // input vertices referenced by faces
  double angle_error_mean_rad = 0;      // mean |uv corner angle - 3D corner angle|
  double angle_error_max_rad = 0;
  double area_ratio_mean = 0;           // mean sqrt(min(a_uv/a_3d, a_3d/a_uv)), UV scaled to 3D area
  double length_ratio_mean = 0;         // mean over edges of min(l_uv/l_3d, l_3d/l_uv), same scaling
  double stretch_l2 = 0;                // Sander L2 stretch (1 = isometric), area-normalised
  double stretch_linf = 0;              // Sander Linf stretch, area-normalised
  double qc_mean = 0;                   // mean sigma1/sigma2 over triangles (1 = conformal)
  double qc_p95 = 0;                    // 95th percentile of sigma1/sigma2
  int flipped_faces = 0;                // faces with a triangle of non-positive UV signed area
  int overlapping_faces = 0;            // faces whose UV triangle overlaps a non-adjacent one
};

// `uv` has one entry per mesh vertex. Degenerate 3D triangles are skipped. uv_rounding: the
// coordinate error of the UVs as stored (0 for doubles; 2^-24 for 32-bit floats in [0,1]): two
// triangles that penetrate each other by no more than a few times that touch (a vertex of one on
// an edge of the other, across a chart's boundary, rounded either way), they do not overlap.
// overlaps kSkip leaves overlapping_faces 0, for a caller that counts them on the stored UVs
// (measure_layout_defects), saving the broad phase (0.5 s on a 1M-face atlas).
enum class Overlaps { kCount, kSkip };
Metrics compute_metrics(const PolygonMesh& mesh, const std::vector<Vec2d>& uv, double uv_rounding = 0,
                        Overlaps overlaps = Overlaps::kCount);

// Number of faces whose UV triangles overlap the interior of another face's triangle
// (triangles sharing a vertex are tested for interior overlap only). Grid broad phase.
int count_overlapping_faces(const PolygonMesh& mesh, const std::vector<Vec2d>& uv);

}  // namespace unfold
