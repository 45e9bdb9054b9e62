// The complex preconditioner's matrix and real model for tests (complex_preconditioner.h).
#include "minimize/complex_preconditioner.h"

namespace unfold::internal {

Eigen::MatrixXcd complex_normal_matrix(const LeastSquaresProblem& p, const std::vector<cplx>& z, bool newton,
                                       std::vector<std::array<int, 2>>* real_of) {
  ComplexPreconditioner cp(p);
  cp.assemble(z, 0.0, Eigen::VectorXd::Zero(p.num_dofs), newton);
  const Eigen::MatrixXcd upper = Eigen::MatrixXcd(cp.matrix()).triangularView<Eigen::Upper>();
  Eigen::MatrixXcd full = upper + upper.adjoint();
  full.diagonal() = upper.diagonal();
  *real_of = cp.real_of();
  return full;
}

double complex_pattern_model(const LeastSquaresProblem& p, const std::vector<cplx>& z, bool newton,
                             Eigen::VectorXd* grad, Eigen::VectorXd* diag, Eigen::MatrixXd* dense) {
  ComplexPreconditioner cp(p);
  const double e = cp.assemble_real(z, newton, grad, diag);
  dense->resize(p.num_dofs, p.num_dofs);
  for (int k = 0; k < p.num_dofs; ++k) dense->col(k) = cp.apply_real(Eigen::VectorXd::Unit(p.num_dofs, k));
  return e;
}

}  // namespace unfold::internal
