// The neutral polygon mesh every stage exchanges: positions and faces, nothing else.
// Readers (solver/io) produce it; the solver consumes it; writers pair it with UVs.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace unfold {

using Vec2d = std::array<double, 2>;
using Vec3d = std::array<double, 3>;

// Faces in CSR form: face f uses indices[offsets[f] .. offsets[f+1]), counter-clockwise
// seen from outside (the surface on the left of each edge).
struct PolygonMesh {
  std::vector<Vec3d> positions;
  std::vector<int> face_offsets{0};  // size num_faces() + 1
  std::vector<int> face_indices;

  std::size_t num_vertices() const { return positions.size(); }
  std::size_t num_faces() const { return face_offsets.size() - 1; }
  int face_size(std::size_t f) const { return face_offsets[f + 1] - face_offsets[f]; }
  const int* face_begin(std::size_t f) const { return face_indices.data() + face_offsets[f]; }
  void add_face(const std::vector<int>& vertices) {
    face_indices.insert(face_indices.end(), vertices.begin(), vertices.end());
    face_offsets.push_back(static_cast<int>(face_indices.size()));
  }
};

}  // namespace unfold
