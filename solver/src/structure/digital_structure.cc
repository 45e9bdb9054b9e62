// Digital conformal structure, method.md §7 / paper §2.3 (Fig. 3): each surfel's four vertices
// are projected on the plane orthogonal to its estimated normal; the parallelogram obtained
// gives rho = (p3 - p1) / (p2 - p0) in a chart of that plane (as Remark 1 for quads), its two
// triangles the areas of A, and the projected edges the lengths of L and L'.
#include "structure/digital_structure.h"
#include "structure/tangent_plane.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <Eigen/Geometry>

namespace unfold::internal {

StatusOr<ConformalStructure> build_digital_structure(const DiscMesh& mesh,
                                                     const std::vector<Eigen::Vector3d>& face_normals,
                                                     double min_cos) {
  if (mesh.face_size != 4) return InvalidArgument("structure digital needs an all-quad mesh");
  const int nf = mesh.num_faces(), nv = mesh.num_vertices();
  if (static_cast<int>(face_normals.size()) != nf) return InvalidArgument("digital structure: one normal per face");
  // The quad structure gives the unknowns, the boundary and the term layout; the geometry below
  // replaces its rho, areas, lengths, angles and normalisers.
  auto cs_or = build_conformal_structure(mesh, StructureKind::kQuad, DualPoint::kCentroid);
  if (!cs_or.ok()) return cs_or.status();
  ConformalStructure cs = std::move(*cs_or);
  const auto& X = mesh.X;

  // Per face: the tangent plane's normal (tangent_plane_normal). For a single layout min_cos is
  // 0.01 (89.4 degrees): anything wider is wrong geometry. Risers near the top of a gentle slope
  // are exactly the surfels whose projection is a thin parallelogram (width ~ the slope), and
  // they make up a fixed fraction of any curved surface; a margin of 78 degrees (cos 0.2) bent
  // their planes and put a floor of ~0.12 rad under the cap layouts' angle error at every radius
  // (tests/digital, Layout.DigitalStructureBeatsPlainSurfelsOnCaps). Atlases for baked
  // textures take 0.2 (DigitalOptions::kAtlasTangentCos).
  std::vector<Eigen::Vector3d> plane(nf);
  std::vector<std::array<Eigen::Vector3d, 4>> P(nf);
  for (int f = 0; f < nf; ++f) {
    const int v0 = mesh.corner(f, 0), v1 = mesh.corner(f, 1), v2 = mesh.corner(f, 2), v3 = mesh.corner(f, 3);
    const Eigen::Vector3d t = (X[v2] - X[v0]).cross(X[v3] - X[v1]).normalized();
    const Vec3d n = tangent_plane_normal({face_normals[f][0], face_normals[f][1], face_normals[f][2]},
                                         {t[0], t[1], t[2]}, min_cos);
    plane[f] = Eigen::Vector3d(n[0], n[1], n[2]);
    const Eigen::Vector3d& nn = plane[f];
    const Eigen::Vector3d c = 0.25 * (X[v0] + X[v1] + X[v2] + X[v3]);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d& x = X[mesh.corner(f, k)];
      P[f][k] = x - nn * nn.dot(x - c);
    }
  }
  auto project = [&](int f, const Eigen::Vector3d& d) { return Eigen::Vector3d(d - plane[f] * plane[f].dot(d)); };

  // H (rho) and A (the two triangles of each parallelogram).
  cs.conformal.clear();
  cs.area_triangles.clear();
  double area_sum = 0;
  for (int f = 0; f < nf; ++f) {
    const auto& p = P[f];
    const Eigen::Vector3d a = p[2] - p[0], b = p[3] - p[1];
    const double la = a.norm();
    if (!(la > 0)) return InvalidMesh("surfel " + std::to_string(mesh.face_source[f]) + " is degenerate");
    const Eigen::Vector3d e1 = a / la, e2 = plane[f].cross(e1);
    const cplx rho = cplx(b.dot(e1), b.dot(e2)) / la;
    cs.conformal.push_back(
        quad_residual(mesh.corner(f, 3), mesh.corner(f, 1), mesh.corner(f, 2), mesh.corner(f, 0), rho));
    const double d012 = (p[1] - p[0]).cross(p[2] - p[0]).norm(), d023 = (p[2] - p[0]).cross(p[3] - p[0]).norm();
    cs.area_triangles.push_back({mesh.corner(f, 0), mesh.corner(f, 1), mesh.corner(f, 2), d012});
    cs.area_triangles.push_back({mesh.corner(f, 0), mesh.corner(f, 2), mesh.corner(f, 3), d023});
    area_sum += 0.5 * (d012 + d023);
  }
  cs.mean_face_area = area_sum / nf;

  // L and L': each edge projected on the planes of its faces, squared lengths averaged.
  set_edge_lengths(mesh.edges, [&](const MeshEdge& e) {
    const Eigen::Vector3d d = X[e.j] - X[e.i];
    double l2 = project(e.left, d).squaredNorm();
    if (e.right >= 0) l2 = 0.5 * (l2 + project(e.right, d).squaredNorm());
    return l2;
  }, &cs);

  // B: boundary angles from the projected corner angles (the raw staircase has 90 / 270 degree
  // corners that the smooth surface does not).
  {
    std::vector<double> theta(nv, 0.0);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d a = P[f][(k + 3) % 4] - P[f][k], b = P[f][(k + 1) % 4] - P[f][k];
        theta[mesh.corner(f, k)] += std::atan2(a.cross(b).norm(), a.dot(b));
      }
    std::unordered_map<std::uint64_t, double> boundary_l2;
    auto key = [](int i, int j) {
      if (i > j) std::swap(i, j);
      return (static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint32_t>(j);
    };
    for (const LengthEdge& e : cs.boundary_edges) boundary_l2[key(e.i, e.j)] = e.length_sq;
    const int nb = static_cast<int>(mesh.boundary.size());
    cs.boundary_angles.clear();
    for (int k = 0; k < nb; ++k) {
      const int p = mesh.boundary[(k + nb - 1) % nb], i = mesh.boundary[k], n = mesh.boundary[(k + 1) % nb];
      const double r = std::sqrt(boundary_l2[key(i, n)] / boundary_l2[key(p, i)]);
      const cplx w = std::polar(r, M_PI - theta[i]);
      LinearResidual res;
      res.n = 3;
      res.var = {n, i, p, 0};
      res.coef = {1.0, -(1.0 + w), w, 0.0};
      cs.boundary_angles.push_back(res);
    }
  }
  return cs;
}

}  // namespace unfold::internal
