// Stage "problem" of one disc parameterization (parameterize.cc): the conformal structure and
// the options -> the least-squares problem for a start layout. The boundary mode, the pins and
// the gauge (method.md §3-4) decide which coordinates of the unknowns are fixed, tied or free;
// the energy blocks (energy terms of method.md §5) are added on top.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mesh/disc_mesh.h"
#include "energy/problem.h"
#include "structure/conformal_structure.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold::internal {

// The unknowns' real coordinates: free, fixed, or tied (a boundary-edge dual point at the
// midpoint of its edge).
class CoordinateSetup {
 public:
  explicit CoordinateSetup(int num_unknowns) : kind_(2 * num_unknowns, kFree), value_(2 * num_unknowns, 0.0),
                                               tie_(num_unknowns, {-1, -1}) {}
  void fix(int u, cplx z) { fix_coord(2 * u, z.real()); fix_coord(2 * u + 1, z.imag()); }
  void fix_coord(int c, double v) { kind_[c] = kFixed; value_[c] = v; }
  void tie_to_midpoint(int u, int a, int b) { tie_[u] = {a, b}; kind_[2 * u] = kind_[2 * u + 1] = kTied; }
  bool is_fixed(int u) const { return kind_[2 * u] == kFixed && kind_[2 * u + 1] == kFixed; }
  bool is_tied(int u) const { return tie_[u][0] >= 0; }

  // Builds problem.coords / num_dofs, and the starting x from the layout z0.
  Eigen::VectorXd apply(const std::vector<cplx>& z0, LeastSquaresProblem* p) const;

 private:
  enum Kind { kFree, kFixed, kTied };
  std::vector<Kind> kind_;
  std::vector<double> value_;
  std::vector<std::array<int, 2>> tie_;
};

// What the stages after "structure" share: the disc, its structure, the options, the pins in
// compact indices and the boundary facts the start, the constraints and the safeguard use.
struct DiscSetup {
  DiscSetup(const PolygonMesh& i, const ParameterizeOptions& o, const DiscMesh& m, const ConformalStructure& c)
      : input(i), options(o), mesh(m), cs(c) {}
  const PolygonMesh& input;
  const ParameterizeOptions& options;
  const DiscMesh& mesh;
  const ConformalStructure& cs;
  bool digital = false;
  bool metric = false;       // a term that wants the 3D scale (A, L, L')
  bool scale_fixed = false;  // metric or C: no automatic pins needed
  bool midpoint = false;     // boundary-edge dual points tied to their edge's midpoint
  int nv = 0, nb = 0;        // vertices, boundary vertices
  std::vector<char> on_boundary;
  std::vector<std::pair<int, cplx>> pins;
  // Set by add_boundary_facts (stage "start"):
  double area3d = 0;
  std::pair<int, int> far_pair{0, 0};   // boundary indices of two boundary points far apart
  std::pair<int, int> auto_pins{0, 0};  // their vertices
  bool use_auto_pins = false;           // scale-free energy, free boundary, fewer than two pins
  std::vector<cplx> circle;             // the boundary on the circle by arc length
};

// The setup for the options on this disc: the pins checked and mapped to compact indices, and
// the free-boundary rank check of method.md §3.
StatusOr<DiscSetup> make_disc_setup(const PolygonMesh& input, const ParameterizeOptions& options, const DiscMesh& mesh,
                                    const ConformalStructure& cs, StructureKind kind, bool digital);

// The area, the far boundary pair (the automatic pins) and the boundary circle.
void add_boundary_facts(DiscSetup* s);

// The problem for a start layout: constraints of the boundary mode, pins and gauge, then the
// energy blocks and the flip triangles; returns the starting x. The layout is scaled to the 3D
// area where the energy is metric and nothing pins the scale, and its dual points start from
// extend_to_duals; when `duals` is given (all unknowns, as to_z writes them) the problem
// continues from there instead: the layout as it is, the dual points from its dual entries.
StatusOr<Eigen::VectorXd> build_disc_problem(const DiscSetup& s, std::vector<cplx> layout, LeastSquaresProblem* problem,
                                             const std::vector<cplx>* duals = nullptr);

// Quad-mesh layout from a primal layout: dual points at the same barycentric combination of
// their face's UV corners, boundary-edge dual points at their edge's UV midpoint.
std::vector<cplx> extend_to_duals(const DiscMesh& mesh, const ConformalStructure& cs, const std::vector<cplx>& uv);

// Signed UV area of the disc's faces (fanned from their first corner).
double uv_area(const DiscMesh& mesh, const std::vector<cplx>& uv);

}  // namespace unfold::internal
