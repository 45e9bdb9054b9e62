#include "start/initialization.h"

#include <array>
#include <cmath>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include "minimize/minimize.h"
#include "minimize/telescoped.h"

namespace unfold::internal {

std::vector<cplx> circle_boundary(const DiscMesh& mesh, double radius) {
  const auto& b = mesh.boundary;
  const int n = static_cast<int>(b.size());
  std::vector<double> s(n + 1, 0.0);
  for (int k = 0; k < n; ++k) s[k + 1] = s[k] + (mesh.X[b[(k + 1) % n]] - mesh.X[b[k]]).norm();
  std::vector<cplx> out(n);
  for (int k = 0; k < n; ++k) out[k] = std::polar(radius, 2 * M_PI * s[k] / s[n]);
  return out;
}

std::pair<int, int> far_boundary_pair(const DiscMesh& mesh) {
  // Two sweeps of "farthest point" give a near-diameter pair in O(n).
  const auto& b = mesh.boundary;
  auto farthest = [&](int from) {
    int best = 0;
    double d = -1;
    for (int k = 0; k < static_cast<int>(b.size()); ++k) {
      const double dk = (mesh.X[b[k]] - mesh.X[b[from]]).squaredNorm();
      if (dk > d) { d = dk; best = k; }
    }
    return best;
  };
  const int a = farthest(0);
  const int c = farthest(a);
  return {a, c};
}

namespace {

// The LSCM energy is |sum_k c_k z_k|^2 per triangle: z^H M z with M Hermitian. Minimised over the
// free vertices with the pins fixed: M_ff z_f = -M_fp z_p, one complex Cholesky solve. False when
// the factorisation fails or the solution does not satisfy the system (then the caller takes the
// general least-squares solver).
bool solve_lscm_directly(const std::vector<std::array<int, 3>>& tri, const std::vector<std::array<cplx, 3>>& coef,
                         int nv, int a, cplx za, int b, cplx zb, std::vector<cplx>* z) {
  using SpC = Eigen::SparseMatrix<cplx>;
  std::vector<int> row(nv, -1);
  int n = 0;
  for (int v = 0; v < nv; ++v)
    if (v != a && v != b) row[v] = n++;
  z->assign(nv, 0.0);
  (*z)[a] = za;
  (*z)[b] = zb;
  std::vector<Eigen::Triplet<cplx>> upper;
  upper.reserve(tri.size() * 6);
  Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(n);
  for (std::size_t t = 0; t < tri.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      const int rj = row[tri[t][j]];
      if (rj < 0) continue;
      for (int k = 0; k < 3; ++k) {
        const cplx m = std::conj(coef[t][j]) * coef[t][k];  // M_jk
        const int rk = row[tri[t][k]];
        if (rk < 0) {
          rhs[rj] -= m * (*z)[tri[t][k]];
          continue;
        }
        if (rj <= rk) upper.emplace_back(rj, rk, m);
      }
    }
  if (n == 0) return true;
  SpC U(n, n);
  U.setFromTriplets(upper.begin(), upper.end());
  Eigen::VectorXcd x;
  // Accept only a true solution (a numerically singular M fails here).
  if (!solve_hermitian_system(U, rhs, &x) ||
      !((U.selfadjointView<Eigen::Upper>() * x - rhs).norm() <= 1e-8 * (rhs.norm() + 1e-300)))
    return false;
  for (int v = 0; v < nv; ++v)
    if (row[v] >= 0) (*z)[v] = x[row[v]];
  return true;
}

}  // namespace

StatusOr<std::vector<cplx>> lscm_layout(const DiscMesh& mesh, int a, int b) {
  // Per triangle, in its own 2D frame (p0 = 0, p1 on the x axis), the holomorphy residual
  // sum_k W_k z_k / sqrt(2 area) with W_k = p_{k+2} - p_{k+1}: zero exactly for similarities.
  std::vector<std::array<int, 3>> tri;
  std::vector<std::array<cplx, 3>> coef;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 1; k + 1 < mesh.face_size; ++k) {
      const int v[3] = {mesh.corner(f, 0), mesh.corner(f, k), mesh.corner(f, k + 1)};
      const Eigen::Vector3d e1 = mesh.X[v[1]] - mesh.X[v[0]], e2 = mesh.X[v[2]] - mesh.X[v[0]];
      const double l1 = e1.norm();
      const Eigen::Vector3d ex = e1 / l1;
      const cplx q[3] = {0.0, l1, cplx(e2.dot(ex), (e2 - ex * e2.dot(ex)).norm())};
      const double s = 1.0 / std::sqrt(std::max(q[2].imag() * l1, 1e-300));
      tri.push_back({v[0], v[1], v[2]});
      coef.push_back({(q[2] - q[1]) * s, (q[0] - q[2]) * s, (q[1] - q[0]) * s});
    }
  const int nv = mesh.num_vertices();
  const double d = (mesh.X[a] - mesh.X[b]).norm();
  std::vector<cplx> z;
  if (a != b && solve_lscm_directly(tri, coef, nv, a, 0.0, b, d, &z)) return z;
  // The general least-squares solver (refined, with its diagnostics) otherwise.
  LeastSquaresProblem p;
  p.num_unknowns = nv;
  p.scale.fill(0);
  p.scale[kTermConformal] = 1;
  for (std::size_t t = 0; t < tri.size(); ++t) {
    Block blk;
    blk.type = BlockType::kLinear;
    blk.term = kTermConformal;
    blk.nz = 3;
    blk.coef = static_cast<int>(p.coefs.size());
    std::array<cplx, 4>& c4 = p.coefs.emplace_back();
    for (int c = 0; c < 3; ++c) {
      blk.var[c] = tri[t][c];
      c4[c] = coef[t][c];
    }
    p.blocks.push_back(blk);
  }
  p.coords.resize(2 * nv);
  for (int u = 0; u < nv; ++u)
    for (int c = 0; c < 2; ++c) {
      CoordMap& m = p.coords[2 * u + c];
      if (u == a || u == b) {
        m.constant = (u == b && c == 0) ? d : 0.0;
      } else {
        m.n = 1;
        m.dof[0] = p.num_dofs++;
        m.w[0] = 1;
      }
    }
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.num_dofs);
  auto r = minimize(p, &x, MinimizeOptions{}, {});
  if (!r.ok()) return r.status();
  p.to_z(x, &z);
  return z;
}

StatusOr<std::vector<cplx>> tutte_layout(const DiscMesh& mesh, const std::vector<cplx>& boundary) {
  const int nv = mesh.num_vertices();
  std::vector<int> fixed(nv, -1);
  for (std::size_t k = 0; k < mesh.boundary.size(); ++k) fixed[mesh.boundary[k]] = static_cast<int>(k);
  std::vector<int> row(nv, -1);
  int n = 0;
  for (int v = 0; v < nv; ++v)
    if (fixed[v] < 0) row[v] = n++;
  std::vector<cplx> z(nv);
  for (int v = 0; v < nv; ++v)
    if (fixed[v] >= 0) z[v] = boundary[fixed[v]];
  if (n == 0) return z;
  // Mean-value weights w_ij = (tan(a/2) + tan(b/2)) / |x_i - x_j|, summed per face corner.
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd bu = Eigen::VectorXd::Zero(n), bv = Eigen::VectorXd::Zero(n);
  std::vector<double> diag(n, 0.0);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int fs = mesh.face_size;
    for (int k = 0; k < fs; ++k) {
      const int i = mesh.corner(f, k), j = mesh.corner(f, (k + 1) % fs), l = mesh.corner(f, (k + fs - 1) % fs);
      if (row[i] < 0) continue;
      const Eigen::Vector3d a = mesh.X[j] - mesh.X[i], c = mesh.X[l] - mesh.X[i];
      const double ang = std::atan2(a.cross(c).norm(), a.dot(c));
      const double t = std::tan(ang / 2);
      for (const auto& [nb, len] : {std::pair<int, double>{j, a.norm()}, std::pair<int, double>{l, c.norm()}}) {
        const double w = t / len;
        diag[row[i]] += w;
        if (row[nb] >= 0) trip.emplace_back(row[i], row[nb], -w);
        else {
          bu[row[i]] += w * z[nb].real();
          bv[row[i]] += w * z[nb].imag();
        }
      }
    }
  }
  for (int r = 0; r < n; ++r) trip.emplace_back(r, r, diag[r]);
  Eigen::SparseMatrix<double> L(n, n);
  L.setFromTriplets(trip.begin(), trip.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(L);
  if (lu.info() != Eigen::Success) return SolverFailed("Tutte embedding: singular system");
  const Eigen::VectorXd u = lu.solve(bu), w = lu.solve(bv);
  for (int v = 0; v < nv; ++v)
    if (row[v] >= 0) z[v] = cplx(u[row[v]], w[row[v]]);
  return z;
}

}  // namespace unfold::internal
