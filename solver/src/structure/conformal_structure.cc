// Discrete conformal structure, method.md §1 (quads: rho = (v3 - v1) / (v2 - v0) in a local
// chart, Remark 1), §2 (triangles: one quad per edge through dual points, rho after unfolding
// the hinge; Remark 6 per-triangle variant) and §3 (boundary vertices of the quad mesh).
#include "structure/conformal_structure.h"

#include <cmath>

#include <Eigen/Geometry>

namespace unfold::internal {
namespace {

// Third corner of a triangle with base (0,0)-(L,0) and sides |ik| = a, |jk| = b, above the axis.
Eigen::Vector2d apex(double L, double a, double b) {
  const double x = (a * a - b * b + L * L) / (2 * L);
  const double y = std::sqrt(std::max(a * a - x * x, 0.0));
  return {x, y};
}

cplx to_c(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

}  // namespace

std::array<double, 3> dual_point_weights(DualPoint dual, double l0, double l1, double l2) {
  std::array<double, 3> w{1.0 / 3, 1.0 / 3, 1.0 / 3};
  switch (dual) {
    case DualPoint::kCentroid: return w;
    case DualPoint::kCircumcenter: {
      const double a = l0 * l0, b = l1 * l1, c = l2 * l2;
      w = {a * (b + c - a), b * (c + a - b), c * (a + b - c)};
      break;
    }
    case DualPoint::kIncenter: w = {l0, l1, l2}; break;
  }
  const double s = w[0] + w[1] + w[2];
  for (double& x : w) x /= s;
  return w;
}

LinearResidual quad_residual(int a, int b, int c, int d, cplx rho) {
  LinearResidual r;
  r.n = 4;
  r.var = {a, b, c, d};
  r.coef = {1.0, -1.0, -rho, rho};
  return r;
}

StatusOr<ConformalStructure> build_conformal_structure(const DiscMesh& mesh, StructureKind kind,
                                                       DualPoint dual_point) {
  ConformalStructure cs;
  cs.kind = kind;
  const int nv = mesh.num_vertices(), nf = mesh.num_faces(), fs = mesh.face_size;
  const auto& X = mesh.X;
  cs.num_primal = nv;
  cs.position3d = X;

  // Input-mesh normalisers and the length terms (L, L').
  double area_sum = 0;
  for (int f = 0; f < nf; ++f)
    for (int k = 1; k + 1 < fs; ++k)
      area_sum += 0.5 * (X[mesh.corner(f, k)] - X[mesh.corner(f, 0)])
                            .cross(X[mesh.corner(f, k + 1)] - X[mesh.corner(f, 0)])
                            .norm();
  cs.mean_face_area = area_sum / nf;
  set_edge_lengths(mesh.edges, [&](const MeshEdge& e) { return (X[e.i] - X[e.j]).squaredNorm(); },
                   &cs);

  // B: boundary angles. theta_i = sum of the face angles at v_i; tau_i = pi - theta_i.
  {
    std::vector<double> theta(nv, 0.0);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < fs; ++k) {
        const int v = mesh.corner(f, k), p = mesh.corner(f, (k + fs - 1) % fs), n = mesh.corner(f, (k + 1) % fs);
        const Eigen::Vector3d a = X[p] - X[v], b = X[n] - X[v];
        theta[v] += std::atan2(a.cross(b).norm(), a.dot(b));
      }
    const int nb = static_cast<int>(mesh.boundary.size());
    for (int k = 0; k < nb; ++k) {
      const int p = mesh.boundary[(k + nb - 1) % nb], i = mesh.boundary[k], n = mesh.boundary[(k + 1) % nb];
      const double r = (X[n] - X[i]).norm() / (X[i] - X[p]).norm();
      const cplx w = std::polar(r, M_PI - theta[i]);
      LinearResidual res;
      res.n = 3;
      res.var = {n, i, p, 0};
      res.coef = {1.0, -(1.0 + w), w, 0.0};
      cs.boundary_angles.push_back(res);
    }
  }

  auto add_area = [&](int i, int j, int k) {
    const Eigen::Vector3d& a = cs.position3d[i];
    cs.area_triangles.push_back({i, j, k, (cs.position3d[j] - a).cross(cs.position3d[k] - a).norm()});
  };

  switch (kind) {
    case StructureKind::kQuad: {
      if (fs != 4) return InvalidArgument("structure quad needs an all-quad mesh");
      for (int f = 0; f < nf; ++f) {
        const int v0 = mesh.corner(f, 0), v1 = mesh.corner(f, 1), v2 = mesh.corner(f, 2), v3 = mesh.corner(f, 3);
        // Remark 1: project the diagonals on the quad's tangent plane (normal from its two triangles).
        const Eigen::Vector3d n =
            ((X[v1] - X[v0]).cross(X[v2] - X[v0]) + (X[v2] - X[v0]).cross(X[v3] - X[v0])).normalized();
        Eigen::Vector3d a = X[v2] - X[v0], b = X[v3] - X[v1];
        a -= n * n.dot(a);
        b -= n * n.dot(b);
        const double la = a.norm();
        if (!(la > 0) || !n.allFinite())
          return InvalidMesh("quad " + std::to_string(mesh.face_source[f]) + " is degenerate");
        const Eigen::Vector3d e1 = a / la, e2 = n.cross(e1);
        const cplx rho = cplx(b.dot(e1), b.dot(e2)) / la;
        cs.conformal.push_back(quad_residual(v3, v1, v2, v0, rho));
        add_area(v0, v1, v2);
        add_area(v0, v2, v3);
      }
      cs.circle_vertices = mesh.boundary;
      break;
    }
    case StructureKind::kTriangle: {
      for (int f = 0; f < nf; ++f) {
        const int v0 = mesh.corner(f, 0), v1 = mesh.corner(f, 1), v2 = mesh.corner(f, 2);
        const double L = (X[v1] - X[v0]).norm();
        const Eigen::Vector2d p2 = apex(L, (X[v2] - X[v0]).norm(), (X[v2] - X[v1]).norm());
        const cplx rho = to_c(p2) / L;
        LinearResidual r;
        r.n = 3;
        r.var = {v2, v1, v0, 0};
        r.coef = {1.0, -rho, rho - 1.0, 0.0};
        cs.conformal.push_back(r);
        add_area(v0, v1, v2);
      }
      cs.circle_vertices = mesh.boundary;
      break;
    }
    case StructureKind::kDual: {
      cs.num_face_duals = nf;
      cs.dual_barycentric.resize(nf);
      for (int f = 0; f < nf; ++f) {
        const int a = mesh.corner(f, 0), b = mesh.corner(f, 1), c = mesh.corner(f, 2);
        const auto w = dual_point_weights(dual_point, (X[b] - X[c]).norm(), (X[c] - X[a]).norm(),
                                          (X[a] - X[b]).norm());
        cs.dual_barycentric[f] = w;
        cs.position3d.push_back(w[0] * X[a] + w[1] * X[b] + w[2] * X[c]);
      }
      cs.edge_dual_of_edge.assign(mesh.edges.size(), -1);
      for (std::size_t e = 0; e < mesh.edges.size(); ++e) {
        const MeshEdge& me = mesh.edges[e];
        if (me.right >= 0) continue;
        cs.edge_dual_of_edge[e] = nv + nf + cs.num_edge_duals++;
        cs.edge_dual_ends.push_back({me.i, me.j});
        cs.position3d.push_back(0.5 * (X[me.i] + X[me.j]));
      }
      // Dual point of face f in the hinge chart of edge (i, j): weights on f's corners.
      auto dual_in_hinge = [&](int f, int i, int j, const Eigen::Vector2d& pk) {
        Eigen::Vector2d c(0, 0);
        const double L = (X[j] - X[i]).norm();
        for (int k = 0; k < 3; ++k) {
          const int v = mesh.corner(f, k);
          const Eigen::Vector2d p = v == i ? Eigen::Vector2d(0, 0) : v == j ? Eigen::Vector2d(L, 0) : pk;
          c += cs.dual_barycentric[f][k] * p;
        }
        return c;
      };
      auto third = [&](int f, int i, int j) {
        for (int k = 0; k < 3; ++k)
          if (mesh.corner(f, k) != i && mesh.corner(f, k) != j) return mesh.corner(f, k);
        return -1;
      };
      cs.edge_rho.resize(mesh.edges.size());
      for (std::size_t e = 0; e < mesh.edges.size(); ++e) {
        const MeshEdge& me = mesh.edges[e];
        const int i = me.i, j = me.j, f = me.left;
        const double L = (X[j] - X[i]).norm();
        const int kf = third(f, i, j);
        const Eigen::Vector2d pf = apex(L, (X[kf] - X[i]).norm(), (X[kf] - X[j]).norm());
        const cplx cf = to_c(dual_in_hinge(f, i, j, pf));
        const int zf = nv + f;
        int zg;
        cplx cg;
        if (me.right >= 0) {
          const int g = me.right, kg = third(g, i, j);
          Eigen::Vector2d pg = apex(L, (X[kg] - X[i]).norm(), (X[kg] - X[j]).norm());
          pg.y() = -pg.y();  // unfolded below the hinge
          cg = to_c(dual_in_hinge(g, i, j, pg));
          zg = nv + g;
        } else {
          cg = cplx(L / 2, 0);
          zg = cs.edge_dual_of_edge[e];
        }
        const cplx rho = (cf - cg) / L;
        cs.edge_rho[e] = rho;
        // Quad (v_i, c_g, v_j, c_f): (c_f - c_g) - rho (v_j - v_i).
        cs.conformal.push_back(quad_residual(zf, zg, j, i, rho));
        add_area(i, zg, j);
        add_area(i, j, zf);
      }
      cs.circle_vertices = mesh.boundary;
      for (int k = 0; k < cs.num_edge_duals; ++k) cs.circle_vertices.push_back(nv + nf + k);
      break;
    }
  }
  return cs;
}

}  // namespace unfold::internal
