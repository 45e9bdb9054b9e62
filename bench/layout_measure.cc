// layout_measure FILE.obj: the metrics of a UV layout as an OBJ file stores it, computed the same
// way whoever wrote the file (bench/layout_vs_bff.sh runs it on Unfold's, CGAL's and Blender's
// outputs). The file's `v`, `vt` and `f v/vt` statements are read by the small parser below (not
// by Unfold's reader), one vertex per (v, vt) pair; angle error and area ratio from
// unfold::compute_metrics (method.md section 8), flips and overlaps from
// unfold::measure_layout_defects, and `collapsed`: triangles whose UV map stretches one
// direction more than 10 times the other (sigma1 / sigma2 > 10) where the 3D triangle is not
// itself a needle (its own shortest height at least 1/10 of its longest edge). One JSON line.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "unfold/layout_defects.h"
#include "unfold/metrics.h"

using namespace unfold;

namespace {

// sigma1 / sigma2 of the linear map from triangle (p0, p1, p2) to (t0, t1, t2), or infinity when
// the UV triangle has no area.
double stretch_ratio(const Vec3d& p0, const Vec3d& p1, const Vec3d& p2, const Vec2d& t0, const Vec2d& t1,
                     const Vec2d& t2) {
  // An orthonormal frame of the 3D triangle: e1 along p0p1, e2 in its plane.
  const double a[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
  const double b[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
  const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  const double x1 = la;
  const double x2 = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / la;
  const double y2 = std::sqrt(std::max(0.0, b[0] * b[0] + b[1] * b[1] + b[2] * b[2] - x2 * x2));
  // J maps (x, y) to (u, v): columns from the two edges.
  const double du1 = t1[0] - t0[0], dv1 = t1[1] - t0[1], du2 = t2[0] - t0[0], dv2 = t2[1] - t0[1];
  const double j00 = du1 / x1, j10 = dv1 / x1;
  const double j01 = (du2 - j00 * x2) / y2, j11 = (dv2 - j10 * x2) / y2;
  const double f = j00 * j00 + j01 * j01 + j10 * j10 + j11 * j11;
  const double det = std::fabs(j00 * j11 - j01 * j10);
  if (!(det > 0)) return INFINITY;
  const double disc = std::sqrt(std::max(0.0, f * f / 4 - det * det));
  const double s1 = std::sqrt(f / 2 + disc), s2 = std::sqrt(std::max(0.0, f / 2 - disc));
  return s2 > 0 ? s1 / s2 : INFINITY;
}

bool needle(const Vec3d& p0, const Vec3d& p1, const Vec3d& p2) {
  auto sub = [](const Vec3d& x, const Vec3d& y) { return std::array<double, 3>{x[0] - y[0], x[1] - y[1], x[2] - y[2]}; };
  const auto a = sub(p1, p0), b = sub(p2, p0), c = sub(p2, p1);
  const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
  const double area2 = std::sqrt(cx * cx + cy * cy + cz * cz);
  double lmax = 0;
  for (const auto& e : {a, b, c}) lmax = std::max(lmax, std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]));
  return !(area2 / lmax >= 0.1 * lmax);  // shortest height = 2 area / longest edge
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: layout_measure FILE.obj\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "layout_measure: cannot read %s\n", argv[1]);
    return 2;
  }
  std::vector<Vec3d> v;
  std::vector<Vec2d> vt;
  PolygonMesh mesh;
  std::vector<Vec2d> uv;
  std::map<std::pair<int, int>, int> vertex_of;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (key == "v") {
      Vec3d p{};
      s >> p[0] >> p[1] >> p[2];
      v.push_back(p);
    } else if (key == "vt") {
      Vec2d t{};
      s >> t[0] >> t[1];
      vt.push_back(t);
    } else if (key == "f") {
      std::vector<int> face;
      std::string corner;
      while (s >> corner) {
        int a = 0, b = 0;
        if (std::sscanf(corner.c_str(), "%d/%d", &a, &b) != 2) {
          std::fprintf(stderr, "layout_measure: %s:%d: a face corner without a texture coordinate\n", argv[1], line_no);
          return 1;
        }
        a = a < 0 ? static_cast<int>(v.size()) + a : a - 1;
        b = b < 0 ? static_cast<int>(vt.size()) + b : b - 1;
        if (a < 0 || a >= static_cast<int>(v.size()) || b < 0 || b >= static_cast<int>(vt.size())) {
          std::fprintf(stderr, "layout_measure: %s:%d: index out of range\n", argv[1], line_no);
          return 1;
        }
        auto [it, inserted] = vertex_of.emplace(std::make_pair(a, b), static_cast<int>(uv.size()));
        if (inserted) {
          mesh.positions.push_back(v[a]);
          uv.push_back(vt[b]);
        }
        face.push_back(it->second);
      }
      mesh.add_face(face);
    }
  }
  if (mesh.num_faces() == 0) {
    std::fprintf(stderr, "layout_measure: %s has no faces\n", argv[1]);
    return 1;
  }
  const Metrics m = compute_metrics(mesh, uv);
  const LayoutDefects d = measure_layout_defects(mesh, uv);
  int collapsed = 0;
  double worst = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* c = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) {
      const Vec3d &p0 = mesh.positions[c[0]], &p1 = mesh.positions[c[k]], &p2 = mesh.positions[c[k + 1]];
      if (needle(p0, p1, p2)) continue;
      const double r = stretch_ratio(p0, p1, p2, uv[c[0]], uv[c[k]], uv[c[k + 1]]);
      worst = std::max(worst, r);
      if (r > 10) ++collapsed;
    }
  }
  std::printf(
      "{\"file\":\"%s\",\"faces\":%d,\"angle_error_mean_rad\":%.6g,\"area_ratio_mean\":%.6g,"
      "\"flipped_faces\":%d,\"overlapping_faces\":%d,\"islands\":%d,\"collapsed_triangles\":%d,"
      "\"max_stretch_ratio\":%.6g}\n",
      argv[1], static_cast<int>(mesh.num_faces()), m.angle_error_mean_rad, m.area_ratio_mean, d.flipped_faces,
      d.overlapping_faces, d.islands, collapsed, std::isfinite(worst) ? worst : 1e300);
  return 0;
}
