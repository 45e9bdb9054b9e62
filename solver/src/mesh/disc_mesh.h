// Stage "validate": PolygonMesh -> DiscMesh, the validated topological disc the solver works on.
// Built on OpenMesh's halfedge model; every defect is a Status naming the face / vertex / edge.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "unfold/mesh.h"
#include "unfold/status.h"

namespace unfold::internal {

// An undirected edge of the working mesh. Half-edge i->j has `left` on its left;
// `right` is the face across (or -1 on the boundary).
struct MeshEdge {
  int i = 0, j = 0;
  int left = -1, right = -1;
};

struct DiscMesh {
  // Compact vertices: those referenced by faces (isolated input vertices are ignored).
  std::vector<Eigen::Vector3d> X;
  std::vector<int> to_input;    // compact -> input vertex
  std::vector<int> from_input;  // input -> compact, -1 if isolated
  // Working faces, counter-clockwise, compact indices: all triangles or all quads.
  int face_size = 3;
  std::vector<std::array<int, 4>> faces;  // [3] unused for triangles
  std::vector<int> face_source;           // working face -> input face
  std::vector<MeshEdge> edges;
  std::vector<int> boundary;              // boundary loop, surface on the left (counter-clockwise)
  std::vector<std::string> notes;

  int num_vertices() const { return static_cast<int>(X.size()); }
  int num_faces() const { return static_cast<int>(faces.size()); }
  int corner(int f, int k) const { return faces[f][k]; }
};

enum class FaceMode {
  kTriangles,  // triangulate: quads along the shorter diagonal, larger polygons fanned
  kQuads,      // every face must be a quad
};

// Validates `mesh` (finite coordinates, no repeated-index or zero-area faces, manifold,
// consistently oriented, one component, a topological disc) and builds the working mesh.
StatusOr<DiscMesh> build_disc_mesh(const PolygonMesh& mesh, FaceMode mode);

// True when every face of `mesh` has four corners.
bool all_quads(const PolygonMesh& mesh);

}  // namespace unfold::internal
