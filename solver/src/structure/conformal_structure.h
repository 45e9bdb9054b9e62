// Stage "structure": the discrete conformal structure of the working mesh (method.md §1-3).
// The unknowns are the vertices of the quad mesh: primal vertices first, then one dual point
// per face, then one per boundary edge (dual structure only). Every residual below is stated on
// those unknowns; the energies (energy/, listed in energy/terms.cc) weigh and normalise them.
#pragma once

#include <array>
#include <cmath>
#include <complex>
#include <vector>

#include <Eigen/Core>

#include "mesh/disc_mesh.h"
#include "unfold/parameterize.h"

namespace unfold::internal {

using cplx = std::complex<double>;

// A complex-linear residual sum_k coef[k] * z[var[k]] (n <= 4 terms).
struct LinearResidual {
  int n = 0;
  std::array<int, 4> var{};
  std::array<cplx, 4> coef{};
};

// Triangle (i, j, k) of the quad mesh with its 3D doubled area (A, Remark 4).
struct AreaTriangle {
  int i, j, k;
  double doubled_area;
};

struct LengthEdge {
  int i, j;
  double length_sq;  // squared 3D length
};

struct BoundaryAngle {
  int prev, cur, next;
  cplx w;  // r_i e^{i tau_i}: residual (z_n - z_i) - w (z_i - z_p)
};

enum class StructureKind { kDual, kTriangle, kQuad };

struct ConformalStructure {
  StructureKind kind = StructureKind::kDual;
  int num_primal = 0;     // primal vertices (compact)
  int num_face_duals = 0;
  int num_edge_duals = 0;
  int num_unknowns() const { return num_primal + num_face_duals + num_edge_duals; }

  // Per quad-mesh unknown: 3D position (dual points as barycentric points of their face) and,
  // for dual points, the barycentric weights on the face's corners (to place them in UV).
  std::vector<Eigen::Vector3d> position3d;
  std::vector<std::array<double, 3>> dual_barycentric;  // per face dual
  std::vector<std::array<int, 2>> edge_dual_ends;       // per boundary-edge dual: its edge (i, j)
  std::vector<int> edge_dual_of_edge;                    // per mesh edge: edge dual unknown or -1

  std::vector<LinearResidual> conformal;     // H: one per quad (dual/quad) or per triangle (Remark 6)
  std::vector<cplx> edge_rho;                // dual: rho per mesh edge (telescoped system, §4)
  std::vector<AreaTriangle> area_triangles;  // A
  std::vector<int> circle_vertices;          // C: boundary vertices of the quad mesh
  std::vector<LengthEdge> boundary_edges;    // L'
  std::vector<LengthEdge> all_edges;         // L
  std::vector<LinearResidual> boundary_angles;  // B, as linear residuals

  // Normalisers on the input mesh (method.md §5).
  double mean_face_area = 1, mean_edge_length = 1, mean_boundary_edge_length = 1;
};

StatusOr<ConformalStructure> build_conformal_structure(const DiscMesh& mesh, StructureKind kind,
                                                       DualPoint dual_point);

// H on one quad: (z_a - z_b) - rho (z_c - z_d), zero when the diagonal z_a - z_b is rho times
// the diagonal z_c - z_d (the quad structure, the dual hinges, the digital surfels).
LinearResidual quad_residual(int a, int b, int c, int d, cplx rho);

// L and L': every mesh edge with its squared length `length_sq(edge)` into cs->all_edges, the
// boundary ones also into cs->boundary_edges, and the mean lengths (the boundary mean left as it
// was when there is no boundary edge).
template <class LengthSq>
void set_edge_lengths(const std::vector<MeshEdge>& edges, LengthSq length_sq,
                      ConformalStructure* cs) {
  cs->all_edges.clear();
  cs->boundary_edges.clear();
  double len_sum = 0, blen_sum = 0;
  for (const MeshEdge& e : edges) {
    const double l2 = length_sq(e);
    cs->all_edges.push_back({e.i, e.j, l2});
    len_sum += std::sqrt(l2);
    if (e.right < 0) {
      cs->boundary_edges.push_back({e.i, e.j, l2});
      blen_sum += std::sqrt(l2);
    }
  }
  cs->mean_edge_length = len_sum / edges.size();
  if (!cs->boundary_edges.empty()) {
    cs->mean_boundary_edge_length = blen_sum / cs->boundary_edges.size();
  }
}

// Barycentric weights of the dual point of a triangle with side lengths opposite its corners.
std::array<double, 3> dual_point_weights(DualPoint dual, double l0, double l1, double l2);

}  // namespace unfold::internal
