// The least-squares problem the energies produce and the minimisers consume (method.md §5-6):
// every energy term is a sum of squared residuals over the real coordinates of the quad-mesh
// unknowns, stored as blocks of a few residual rows each. The residual types and their
// derivatives are in residuals.h (one header per type); the terms that add them, in terms.cc.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "structure/conformal_structure.h"
#include "unfold/parameterize.h"

namespace unfold::internal {

enum Term {
  kTermConformal = 0, kTermCircle, kTermBoundaryLength, kTermEdgeLength, kTermArea, kTermBoundaryAngle,
  kTermBarrier,  // injectivity safeguard only (not a paper term): area barrier a_3d / a_uv - 1
  kNumTerms
};

// One line per residual type; each has its header (linear.h, area.h, ...) and its line in
// residuals.h's visit_block.
enum class BlockType : std::uint8_t {
  kLinear,  // sum_k coef_k z_k                         (H, B): 2 rows
  kArea,    // Im(conj(z1 - z0)(z2 - z0)) - target      (A):    1 row
  kCircle,  // |z0|^2 - 1                               (C):    1 row
  kLength,   // |z0 - z1|^2 - target                     (L, L'): 1 row
  kBarrier,  // target / Im(conj(z1 - z0)(z2 - z0)) - 1  (safeguard): 1 row, infinite at a flip
};

// 32 bytes: a complex-linear block's coefficients are kept beside the blocks
// (LeastSquaresProblem::coefs), so that the other residuals (two thirds of the default preset's:
// A's triangles) do not carry them (96 bytes a block before: 0.43 GB of blocks at 1M faces).
struct Block {
  BlockType type = BlockType::kLinear;
  std::uint8_t term = 0;
  std::uint8_t nz = 0;
  std::array<int, 4> var{};
  int coef = -1;  // kLinear: its coefficients, LeastSquaresProblem::coefs[coef]
  double target = 0;
};

// Maps the real coordinates of the unknowns (2 per complex unknown) to the free variables x:
// coordinate = constant + sum_k w_k x[dof_k] (fixed: no term; free: one; tied: two).
struct CoordMap {
  double constant = 0;
  int n = 0;
  std::array<int, 2> dof{};
  std::array<double, 2> w{};
};

struct LeastSquaresProblem {
  int num_unknowns = 0;                 // complex unknowns z
  std::vector<Block> blocks;
  std::vector<std::array<cplx, 4>> coefs;  // of the complex-linear blocks (Block::coef)
  std::array<double, kNumTerms> scale{};  // weight / normaliser per term
  std::vector<CoordMap> coords;         // 2 * num_unknowns
  // Per unknown, how `coords` came about: free, fixed, or tied to the midpoint of two vertices.
  enum class UnknownKind : std::uint8_t { kFree, kFixed, kTied, kPartlyFixed };
  std::vector<UnknownKind> unknown_kind;
  int num_dofs = 0;
  std::vector<std::array<int, 3>> flip_triangles;  // UV triangles that must keep a positive area
  // When set, a step may not make this closed polyline (the disc's boundary) self-intersect:
  // with no flipped triangle, that keeps the layout free of overlaps.
  std::vector<int> boundary_loop;
  // Boundary vertices of the disc (0: unknown). With the number of flip triangles it says how
  // long the boundary is for the area, which decides for the complex preconditioner.
  int boundary_vertices = 0;
  // Dual structure only (else empty): per unknown, the dual point predicted from primal unknowns
  // (a face dual: its face's corners with its barycentric weights; a boundary-edge dual: its
  // edge's ends, 1/2 each; n = 0 for a primal unknown). The two-level preconditioner's coarse
  // space (two_level_preconditioner.h): primal steps with the dual points following them.
  struct DualPrediction {
    int n = 0;
    std::array<int, 3> var{};
    std::array<double, 3> w{};
  };
  std::vector<DualPrediction> dual_prediction;

  bool is_linear() const;
  void to_z(const Eigen::VectorXd& x, std::vector<cplx>* z) const;
  // Energy per term (weighted and normalised) and total.
  EnergyBreakdown energy(const std::vector<cplx>& z) const;
  double total_energy(const std::vector<cplx>& z) const;
};

// Appends the blocks of every term with a positive weight in `w`, with the normalisers of
// method.md §5 in problem->scale. C skips the unknowns for which is_fixed(u) is true.
void add_energy_blocks(const ConformalStructure& cs, const EnergyWeights& w,
                       const std::function<bool(int)>& is_fixed, LeastSquaresProblem* problem);

// E(z) = sum_t scale_t sum r^2 and its gradient with respect to the free variables.
double energy_and_gradient(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* grad);
// Scaled residuals and their Jacobian w.r.t. the free variables (rows in block order).
void residuals_and_jacobian(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* res,
                            Eigen::SparseMatrix<double>* jac);

// Signed doubled area of the triangle (0, a, b): Im(conj(a) b).
inline double cross(cplx a, cplx b) { return a.real() * b.imag() - a.imag() * b.real(); }

}  // namespace unfold::internal
