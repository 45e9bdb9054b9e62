// The normal equations for tests and the linear solve (normal_equations.h).
#include "minimize/normal_equations.h"

namespace unfold::internal {

double normal_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad) {
  NormalEquations ne(p);
  const double e = ne.assemble(z, grad);
  *jtj = ne.jtj();
  return e;
}

double newton_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad) {
  NormalEquations ne(p);
  const double e = ne.assemble(z, grad, true);
  *jtj = ne.jtj();
  return e;
}

}  // namespace unfold::internal
