// The problem's evaluation (problem.h): the coordinate map, the energy per term, and the
// gradient and Jacobian of E from the residual types of residuals.h.
#include "energy/problem.h"

#include "energy/residuals.h"

namespace unfold::internal {

bool LeastSquaresProblem::is_linear() const {
  for (const Block& b : blocks)
    if (b.type != BlockType::kLinear && scale[b.term] != 0) return false;
  return true;
}

void LeastSquaresProblem::to_z(const Eigen::VectorXd& x, std::vector<cplx>* z) const {
  z->resize(num_unknowns);
  for (int u = 0; u < num_unknowns; ++u) {
    double c[2];
    for (int d = 0; d < 2; ++d) {
      const CoordMap& m = coords[2 * u + d];
      c[d] = m.constant;
      for (int t = 0; t < m.n; ++t) c[d] += m.w[t] * x[m.dof[t]];
    }
    (*z)[u] = cplx(c[0], c[1]);
  }
}

EnergyBreakdown LeastSquaresProblem::energy(const std::vector<cplx>& z) const {
  std::array<double, kNumTerms> e{};
  for (const Block& b : blocks) e[b.term] += block_energy(*this, b, z);
  EnergyBreakdown out;
  out.conformal = scale[kTermConformal] * e[kTermConformal];
  out.circle = scale[kTermCircle] * e[kTermCircle];
  out.boundary_length = scale[kTermBoundaryLength] * e[kTermBoundaryLength];
  out.edge_length = scale[kTermEdgeLength] * e[kTermEdgeLength];
  out.area = scale[kTermArea] * e[kTermArea];
  out.boundary_angle = scale[kTermBoundaryAngle] * e[kTermBoundaryAngle];
  out.total = out.conformal + out.circle + out.boundary_length + out.edge_length + out.area + out.boundary_angle +
              scale[kTermBarrier] * e[kTermBarrier];
  return out;
}

double LeastSquaresProblem::total_energy(const std::vector<cplx>& z) const {
  double e = 0;
  for (const Block& b : blocks) e += scale[b.term] * block_energy(*this, b, z);
  return e;
}

double energy_and_gradient(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* grad) {
  grad->setZero(p.num_dofs);
  double e = 0, r[2], g[2][8];
  for (const Block& b : p.blocks) {
    const int rows = eval_block(p, b, z, r, g);
    const double s = p.scale[b.term];
    for (int row = 0; row < rows; ++row) {
      e += s * r[row] * r[row];
      for (int c = 0; c < 2 * b.nz; ++c) {
        const CoordMap& cm = p.coords[2 * b.var[c / 2] + (c & 1)];
        for (int t = 0; t < cm.n; ++t) (*grad)[cm.dof[t]] += 2 * s * r[row] * g[row][c] * cm.w[t];
      }
    }
  }
  return e;
}

void residuals_and_jacobian(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* res,
                            Eigen::SparseMatrix<double>* jac) {
  std::vector<double> rv;
  std::vector<Eigen::Triplet<double>> trip;
  double r[2], g[2][8];
  for (const Block& b : p.blocks) {
    const int rows = eval_block(p, b, z, r, g);
    const double s = std::sqrt(p.scale[b.term]);
    for (int row = 0; row < rows; ++row) {
      const int ri = static_cast<int>(rv.size());
      rv.push_back(s * r[row]);
      for (int c = 0; c < 2 * b.nz; ++c) {
        const CoordMap& cm = p.coords[2 * b.var[c / 2] + (c & 1)];
        for (int t = 0; t < cm.n; ++t) trip.emplace_back(ri, cm.dof[t], s * g[row][c] * cm.w[t]);
      }
    }
  }
  *res = Eigen::Map<Eigen::VectorXd>(rv.data(), static_cast<Eigen::Index>(rv.size()));
  jac->resize(static_cast<Eigen::Index>(rv.size()), p.num_dofs);
  jac->setFromTriplets(trip.begin(), trip.end());
}

}  // namespace unfold::internal
