// The minimisers (method.md §6): every energy term is a sum of squared residuals, so the
// problem is a sparse nonlinear least-squares problem over the real coordinates of the
// quad-mesh unknowns. Solved by one linear solve (when every residual is linear), by
// Levenberg-Marquardt on the normal equations with a supernodal Cholesky factorisation whose
// symbolic analysis is done once, or by L-BFGS (the paper's choice).
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <vector>

#include <functional>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "structure/conformal_structure.h"
#include "unfold/parameterize.h"

struct cholmod_common_struct;  // CHOLMOD's cholmod_common

namespace unfold::internal {

enum Term {
  kTermConformal = 0, kTermCircle, kTermBoundaryLength, kTermEdgeLength, kTermArea, kTermBoundaryAngle,
  kTermBarrier,  // injectivity safeguard only (not a paper term): area barrier a_3d / a_uv - 1
  kNumTerms
};

enum class BlockType : std::uint8_t {
  kLinear,  // sum_k coef_k z_k                         (H, B): 2 rows
  kArea,    // Im(conj(z1 - z0)(z2 - z0)) - target      (A):    1 row
  kCircle,  // |z0|^2 - 1                               (C):    1 row
  kLength,   // |z0 - z1|^2 - target                     (L, L'): 1 row
  kBarrier,  // target / Im(conj(z1 - z0)(z2 - z0)) - 1  (safeguard): 1 row, infinite at a flip
};

struct Block {
  BlockType type = BlockType::kLinear;
  std::uint8_t term = 0;
  std::uint8_t nz = 0;
  std::array<int, 4> var{};
  std::array<cplx, 4> coef{};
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

  bool is_linear() const;
  void to_z(const Eigen::VectorXd& x, std::vector<cplx>* z) const;
  // Energy per term (weighted and normalised) and total.
  EnergyBreakdown energy(const std::vector<cplx>& z) const;
  double total_energy(const std::vector<cplx>& z) const;
};

struct MinimizeOptions {
  Algorithm algorithm = Algorithm::kGaussNewton;  // kLbfgs or kGaussNewton (kAuto resolved by caller)
  int max_iterations = 200;
  double tolerance = 1e-4;
  double time_limit_s = 0;
  bool prevent_flips = true;
};

struct MinimizeResult {
  Termination termination = Termination::kConverged;
  std::string algorithm;
  int iterations = 0;
  int factorizations = 0;  // numeric Cholesky factorisations
  int newton_from = 0;     // first iteration with full Newton steps (0: Gauss-Newton throughout)
  std::vector<IterationRecord> records;
};

// Minimises from x (in/out). A linear problem is solved exactly (plus iterative refinement).
StatusOr<MinimizeResult> minimize(const LeastSquaresProblem& problem, Eigen::VectorXd* x,
                                  const MinimizeOptions& options, const ProgressCallback& progress);

// Appends the blocks of every term with a positive weight in `w`, with the normalisers of
// method.md §5 in problem->scale. C skips the unknowns for which is_fixed(u) is true.
void add_energy_blocks(const ConformalStructure& cs, const EnergyWeights& w,
                       const std::function<bool(int)>& is_fixed, LeastSquaresProblem* problem);

// E(z) = sum_t scale_t sum r^2 and its gradient with respect to the free variables.
double energy_and_gradient(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* grad);
// Scaled residuals and their Jacobian w.r.t. the free variables (rows in block order).
void residuals_and_jacobian(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* res,
                            Eigen::SparseMatrix<double>* jac);
// J^T J (upper triangle) and J^T r as the Gauss-Newton solver assembles them; returns E.
double normal_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad);

// Half the exact Hessian of E, J^T J plus the second-order term of the quadratic residuals
// (A, C, L, L': sum of s r nabla^2 r), as the solver's full Newton steps assemble it.
double newton_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad);
// The Hermitian matrix M of the complex preconditioner at z (Gauss-Newton, or with `newton`
// the second-order term too), dense, over its complex variables; (*real_of)[k]: the real dofs
// (x, y) of variable k, -1 for none. dz^H M dz is the rotation-invariant part of the real
// quadratic form: (q(dz) + q(i dz)) / 2. For tests, on small problems.
Eigen::MatrixXcd complex_normal_matrix(const LeastSquaresProblem& p, const std::vector<cplx>& z, bool newton,
                                       std::vector<std::array<int, 2>>* real_of);

// The real model (J^T J, with `newton` the second-order term) as the Gauss-Newton solver keeps it
// while the complex preconditioner serves: 2x2 blocks on the complex pattern. E, its gradient
// (J^T r), the diagonal and the dense matrix (products with unit vectors). For tests, on small
// problems: it must equal normal_equations / newton_equations.
double complex_pattern_model(const LeastSquaresProblem& p, const std::vector<cplx>& z, bool newton,
                             Eigen::VectorXd* grad, Eigen::VectorXd* diag, Eigen::MatrixXd* dense);

// CHOLMOD's settings for every factorisation of the solver: no messages, the simplicial or
// supernodal method chosen by CHOLMOD (CHOLMOD_AUTO), and a simplicial factor turned into LL^T
// so that an indefinite matrix is reported (info() != Success), as the supernodal one does.
void configure_cholmod(cholmod_common_struct* common);

// True when the closed polyline z[loop[0]], z[loop[1]], ... crosses itself.
bool polyline_self_intersects(const std::vector<cplx>& z, const std::vector<int>& loop);

// Number of flip_triangles with non-positive signed area.
int count_flips(const LeastSquaresProblem& problem, const std::vector<cplx>& z);

}  // namespace unfold::internal
