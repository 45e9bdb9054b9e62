// Stage "repair" of the atlas (atlas.h): any polygon soup -> an edge- and vertex-manifold,
// consistently oriented mesh without degenerate or duplicate faces, where every repaired vertex
// and corner knows the input vertex and corner it came from (xatlas' xref).
#pragma once

#include <string>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold::internal {

struct RepairedMesh {
  PolygonMesh mesh;                   // manifold, consistently oriented (CCW), no zero-area face
  std::vector<int> vertex_to_input;   // repaired vertex -> input vertex
  std::vector<int> face_to_input;     // repaired face -> input face
  std::vector<int> corner_to_input;   // repaired corner (index into mesh.face_indices) -> input corner
  // Half-edge c runs from corner c to the next corner of its face; opposite[c] is the half-edge
  // of the neighbouring face on the same edge (the other direction), or -1 on the boundary.
  std::vector<int> opposite;
  std::vector<int> corner_face;       // repaired corner -> repaired face
  std::vector<int> duplicate_of;      // input face -> input face it duplicates, or -1
  std::vector<char> reversed;         // repaired face: its corners run opposite to the input's
  // Pairs of faces kept joined across edges of more than two faces (sheets that cross or meet:
  // pair_half_edges in repair.cc); a voxel object's surfel mesh has none.
  int sheet_joins = 0;
  std::vector<std::string> repairs;   // one line per kind of change, empty when none was needed
};

// Errors: kInvalidMesh for out-of-range indices, non-finite coordinates used by a face, or when
// no face survives.
// kCancelled when `ticker` (ticked per face) says stop.
StatusOr<RepairedMesh> repair_mesh(const PolygonMesh& mesh, ProgressTicker* ticker = nullptr);

// Next corner of the same face (the end of half-edge c).
inline int next_corner(const PolygonMesh& m, const std::vector<int>& corner_face, int c) {
  const int f = corner_face[c];
  return c + 1 < m.face_offsets[f + 1] ? c + 1 : m.face_offsets[f];
}

}  // namespace unfold::internal
