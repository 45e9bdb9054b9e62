// Generated surfaces with known conformal maps, shared by the solver tests.
#pragma once

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "unfold/mesh.h"

namespace unfold::testing {

// Triangulated disc of radius 1 in the (u, v) plane: `rings` concentric rings, 6k points on
// ring k, so triangles stay well shaped under refinement. params[v] = (u, v).
inline PolygonMesh polar_disc(int rings, std::vector<Vec2d>* params) {
  PolygonMesh m;
  params->clear();
  params->push_back({0, 0});
  std::vector<int> ring_start{0}, ring_size{1};
  for (int k = 1; k <= rings; ++k) {
    ring_start.push_back(static_cast<int>(params->size()));
    ring_size.push_back(6 * k);
    for (int j = 0; j < 6 * k; ++j) {
      const double a = 2 * M_PI * j / (6 * k);
      params->push_back({std::cos(a) * k / rings, std::sin(a) * k / rings});
    }
  }
  for (int k = 1; k <= rings; ++k) {
    // Stitch ring k-1 (inner) to ring k (outer), walking both by angle.
    const int ni = ring_size[k - 1], no = ring_size[k], si = ring_start[k - 1], so = ring_start[k];
    if (ni == 1) {
      for (int o = 0; o < no; ++o) m.add_face({si, so + o, so + (o + 1) % no});
      continue;
    }
    int i = 0, o = 0;
    while (i < ni || o < no) {
      const double ai = 2 * M_PI * (i + 0.5) / ni, ao = 2 * M_PI * (o + 0.5) / no;
      const int in = si + (i % ni);
      if (o < no && (ao <= ai || i >= ni)) {
        m.add_face({in, so + o, so + (o + 1) % no});
        ++o;
      } else {
        m.add_face({in, so + (o % no), si + (i + 1) % ni});
        ++i;
      }
    }
  }
  for (const auto& p : *params) m.positions.push_back({p[0], p[1], 0});
  return m;
}

// Equilateral lattice on a regular hexagon of `radius` edges per side: no obtuse angles.
inline PolygonMesh hex_patch(int radius, std::vector<Vec2d>* params) {
  PolygonMesh m;
  params->clear();
  const int n = 2 * radius + 1;
  std::vector<int> id(n * n, -1);
  auto pos = [&](int i, int j) {
    return Vec2d{(i - radius) + 0.5 * (j - radius), (j - radius) * std::sqrt(3.0) / 2};
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Vec2d p = pos(i, j);
      const int q = i - radius, r = j - radius;
      if (std::abs(q + r) <= radius) {
        id[j * n + i] = static_cast<int>(params->size());
        params->push_back({p[0] / radius, p[1] / radius});
      }
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = id[j * n + i], b = id[j * n + i + 1], c = id[(j + 1) * n + i], d = id[(j + 1) * n + i + 1];
      if (a >= 0 && b >= 0 && c >= 0) m.add_face({a, b, c});
      if (b >= 0 && d >= 0 && c >= 0) m.add_face({b, d, c});
    }
  for (const auto& p : *params) m.positions.push_back({p[0], p[1], 0});
  return m;
}

// Lifts every vertex: position = f(u, v).
inline void map_positions(PolygonMesh* m, const std::vector<Vec2d>& params,
                          const std::function<Vec3d(double, double)>& f) {
  for (std::size_t v = 0; v < params.size(); ++v) m->positions[v] = f(params[v][0], params[v][1]);
}

// Enneper's surface: (u, v) are isothermal coordinates.
inline Vec3d enneper(double u, double v) {
  return {u - u * u * u / 3 + u * v * v, v - v * v * v / 3 + v * u * u, u * u - v * v};
}

// Rectangular grid [0, w] x [0, h], nx x ny cells, each split in two triangles.
inline PolygonMesh grid(int nx, int ny, double w, double h, std::vector<Vec2d>* params) {
  PolygonMesh m;
  params->clear();
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) params->push_back({w * i / nx, h * j / ny});
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      if ((i + j) % 2) {
        m.add_face({a, b, d});
        m.add_face({a, d, c});
      } else {
        m.add_face({a, b, c});
        m.add_face({b, d, c});
      }
    }
  for (const auto& p : *params) m.positions.push_back({p[0], p[1], 0});
  return m;
}

inline std::string mesh_dir() { return UNFOLD_MESH_DIR; }

}  // namespace unfold::testing
