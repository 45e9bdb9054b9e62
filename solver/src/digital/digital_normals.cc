// Surfel normals by convolution (Fourey & Malgouyres 2009; paper §2.3, method.md §7): the
// trivial normals averaged `steps` times over the edge-adjacency graph of the faces. Each step
// is a convolution with a small kernel; m steps convolve with its m-th power, a kernel of width
// about sqrt(m) surfels; the default m grows with the object's area (default_normal_steps).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "digital/surfel_normals.h"
#include "unfold/digital.h"

namespace unfold::digital {
namespace {

Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
bool normalize(Vec3d* v) {
  const double n = std::sqrt((*v)[0] * (*v)[0] + (*v)[1] * (*v)[1] + (*v)[2] * (*v)[2]);
  if (!(n > 0) || !std::isfinite(n)) return false;
  for (double& x : *v) x /= n;
  return true;
}

}  // namespace

int default_normal_steps(std::size_t num_surfels) {
  // A ball of radius r has about 19 r^2 surfels (4 pi r^2 times the staircase factor 1.5); with
  // r_eff = sqrt(surfels / 19), r_eff^2 / 4 steps give a kernel of width about r_eff / 3 surfels.
  // Measured on digitised balls (tests/digital, Normals.*), this keeps the mean normal error
  // falling with the radius (r^{4/3} or r^{5/3} steps level off, then rise again past r = 24);
  // capped so that huge surfaces stay at a few seconds.
  const double steps = static_cast<double>(num_surfels) / 76.0;
  return static_cast<int>(std::clamp(std::lround(steps), 2L, 1000L));
}

std::vector<Vec3d> estimate_surfel_normals(const PolygonMesh& mesh, int steps) {
  const std::size_t nf = mesh.num_faces();
  const int nv = static_cast<int>(mesh.num_vertices());
  std::vector<Vec3d> normal(nf, Vec3d{0, 0, 0});
  for (std::size_t f = 0; f < nf; ++f) {
    const int n = mesh.face_size(f);
    const int* c = mesh.face_begin(f);
    bool valid = n >= 3;
    for (int k = 0; k < n && valid; ++k) valid = c[k] >= 0 && c[k] < nv;
    if (!valid) continue;
    const auto& X = mesh.positions;
    // Quads: the cross product of the diagonals; else of the first two sides.
    normal[f] = n == 4 ? cross(sub(X[c[2]], X[c[0]]), sub(X[c[3]], X[c[1]]))
                       : cross(sub(X[c[1]], X[c[0]]), sub(X[c[2]], X[c[0]]));
    if (!normalize(&normal[f])) normal[f] = {0, 0, 0};
  }
  if (steps <= 0) return normal;

  // Edge adjacency: faces sharing an (undirected) edge.
  std::unordered_map<std::uint64_t, std::vector<int>> faces_of_edge;
  for (std::size_t f = 0; f < nf; ++f) {
    const int n = mesh.face_size(f);
    const int* c = mesh.face_begin(f);
    for (int k = 0; k < n; ++k) {
      int u = c[k], v = c[(k + 1) % n];
      if (u > v) std::swap(u, v);
      faces_of_edge[(static_cast<std::uint64_t>(static_cast<std::uint32_t>(u)) << 32) |
                    static_cast<std::uint32_t>(v)]
          .push_back(static_cast<int>(f));
    }
  }
  std::vector<int> offsets(nf + 1, 0), neighbours;
  {
    std::vector<std::vector<int>> adj(nf);
    for (const auto& [edge, faces] : faces_of_edge)
      for (int a : faces)
        for (int b : faces)
          if (a != b) adj[a].push_back(b);
    for (std::size_t f = 0; f < nf; ++f) {
      offsets[f + 1] = offsets[f] + static_cast<int>(adj[f].size());
      neighbours.insert(neighbours.end(), adj[f].begin(), adj[f].end());
    }
  }
  std::vector<Vec3d> next(nf);
  for (int step = 0; step < steps; ++step) {
    for (std::size_t f = 0; f < nf; ++f) {
      Vec3d s = normal[f];
      for (int k = offsets[f]; k < offsets[f + 1]; ++k)
        for (int a = 0; a < 3; ++a) s[a] += normal[neighbours[k]][a];
      next[f] = normalize(&s) ? s : normal[f];
    }
    normal.swap(next);
  }
  return normal;
}

SurfelNormalTable::Key SurfelNormalTable::key_of(const PolygonMesh& mesh, std::size_t f) {
  const int* c = mesh.face_begin(f);
  const int n = mesh.face_size(f);
  Vec3d lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (int k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], mesh.positions[c[k]][a]);
      hi[a] = std::max(hi[a], mesh.positions[c[k]][a]);
    }
  int flat = 0;  // the axis of the smallest extent (0 for a surfel)
  for (int a = 1; a < 3; ++a)
    if (hi[a] - lo[a] < hi[flat] - lo[flat]) flat = a;
  return {lo[0], lo[1], lo[2], flat};
}

SurfelNormalTable::SurfelNormalTable(const PolygonMesh& object, const std::vector<Vec3d>& normals) {
  const int nv = static_cast<int>(object.num_vertices());
  for (std::size_t f = 0; f < object.num_faces() && f < normals.size(); ++f) {
    const int* c = object.face_begin(f);
    bool valid = object.face_size(f) >= 3;
    for (int k = 0; k < object.face_size(f) && valid; ++k) valid = c[k] >= 0 && c[k] < nv;
    if (valid) normals_.emplace(key_of(object, f), normals[f]);
  }
}

bool SurfelNormalTable::find(const PolygonMesh& mesh, std::size_t f, Vec3d* normal) const {
  if (f >= mesh.num_faces() || mesh.face_size(f) < 3) return false;
  const int nv = static_cast<int>(mesh.num_vertices());
  const int* c = mesh.face_begin(f);
  for (int k = 0; k < mesh.face_size(f); ++k)
    if (c[k] < 0 || c[k] >= nv) return false;
  const auto it = normals_.find(key_of(mesh, f));
  if (it == normals_.end()) return false;
  *normal = it->second;
  return true;
}

}  // namespace unfold::digital

namespace unfold::internal {

StatusOr<std::vector<Vec3d>> resolve_surfel_normals(const PolygonMesh& mesh, const DigitalOptions& options,
                                                    std::string* note) {
  std::vector<Vec3d> normals;
  if (!options.face_normals.empty()) {
    if (options.face_normals.size() != mesh.num_faces())
      return InvalidArgument("digital.face_normals: " + std::to_string(options.face_normals.size()) +
                             " normals for " + std::to_string(mesh.num_faces()) + " faces");
    normals = options.face_normals;
    if (note) *note = "digital surface: normals given";
  } else if (options.object_normals) {
    normals.resize(mesh.num_faces());
    for (std::size_t f = 0; f < mesh.num_faces(); ++f)
      if (!options.object_normals->find(mesh, f, &normals[f]))
        return InvalidArgument("digital.object_normals: face " + std::to_string(f) +
                               " is no surfel of the object the normals were estimated on");
    if (note) *note = "digital surface: normals of the whole object";
  } else {
    const int steps = options.normal_steps == DigitalOptions::kAutoSteps
                          ? digital::default_normal_steps(mesh.num_faces())
                          : options.normal_steps;
    normals = digital::estimate_surfel_normals(mesh, steps);
    if (note) *note = "digital surface: normals from " + std::to_string(steps) + " averaging steps";
  }
  return normals;
}

}  // namespace unfold::internal
