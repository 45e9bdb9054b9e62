// Which faces' UV triangles overlap another face's (interiors intersecting), shared by the
// distortion metrics (metrics.cc, with a rounding tolerance) and the defects of a layout as
// written (layout_defects.cc, exact predicates on the stored coordinates).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "unfold/mesh.h"

namespace unfold::internal {

struct OverlapTriangle {
  int v[3];       // indices into the UV array
  int face;       // triangles of one face are never tested against each other
  int twin = -1;  // triangles with the same twin id >= 0 are the same triangle written twice
};

// Per face (num_faces entries): 1 when one of its triangles' UV interior meets another's.
// exact: exact orientation signs on the coordinates as given (a shared edge or vertex never
// overlaps, a penetration by one ulp does); otherwise penetrations no deeper than
// max(1e-9 * triangle size, 4 * uv_rounding) count as touching. Triangles without interior
// (zero area, exactly or below 1e-14 relative) overlap nothing. Grid broad phase, O(n) expected.
std::vector<char> overlapping_faces(std::size_t num_faces, const std::vector<OverlapTriangle>& tris,
                                    const std::vector<Vec2d>& uv, double uv_rounding, bool exact);

// Pairs of triangles (indices into tris, each pair once, sorted) of different faces that come
// closer than `margin` anywhere but at the corners they share (equal UVs), or overlap: two
// triangles sharing an edge are apart when their third corners are `margin` off its line.
// Exact orientation signs; distances in plain doubles.
std::vector<std::pair<int, int>> close_pairs(const std::vector<OverlapTriangle>& tris, const std::vector<Vec2d>& uv,
                                             double margin);

}  // namespace unfold::internal
