// Shared fixtures of the digital-surface tests: digitised balls and caps, manifold checks.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "unfold/digital.h"

namespace unfold::digital::testing {

// The voxels whose centres lie in the ball of radius r around `centre` (grid units), optionally
// only those with centre z above centre[2] (a half ball). Grid big enough to hold it.
inline VoxelVolume digitised_ball(double r, const Vec3d& centre, bool upper_half_only = false) {
  VoxelVolume v;
  const int n = static_cast<int>(std::ceil(2 * r + 4));
  v.size = {n, n, n};
  v.values.assign(static_cast<std::size_t>(n) * n * n, 0);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = x + 0.5 - centre[0], dy = y + 0.5 - centre[1], dz = z + 0.5 - centre[2];
        if (upper_half_only && dz < 0) continue;
        if (dx * dx + dy * dy + dz * dz <= r * r) v.values[v.index(x, y, z)] = 1;
      }
  return v;
}

// Centre of a ball of radius r in its digitised_ball grid, slightly off the lattice so that
// the digitisation has no special symmetry; its z is an integer (the cut plane of caps).
inline Vec3d ball_centre(double r) {
  const double c = std::floor(r + 2);
  return {c + 0.31, c + 0.17, c};
}

// Cap = dome of a half ball: its surfels without the flat bottom (a disc whose boundary is the
// bottom perimeter).
inline SurfelMesh digitised_cap(double r) {
  const Vec3d c = ball_centre(r);
  ExtractOptions o;
  o.clip_axis = 2;
  o.clip_below = c[2] + 0.25;
  auto s = extract_surfels(digitised_ball(r, c, true), o);
  return s.ok() ? *s : SurfelMesh{};
}

// Empty string when every edge has exactly two faces using it in opposite directions and the
// faces around every vertex form one cycle (a closed 2-manifold); else what is wrong.
// With `allow_boundary`, edges used once are allowed and vertex fans may be open paths.
inline std::string manifold_defect(const PolygonMesh& m, bool allow_boundary = false) {
  std::map<std::pair<int, int>, int> directed;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* c = m.face_begin(f);
    const int n = m.face_size(f);
    for (int k = 0; k < n; ++k) ++directed[{c[k], c[(k + 1) % n]}];
  }
  for (const auto& [e, count] : directed) {
    if (count != 1) return "directed edge used " + std::to_string(count) + " times";
    if (!allow_boundary && !directed.count({e.second, e.first})) return "boundary edge";
  }
  // Vertex fans: per vertex, map previous corner -> next corner over its faces.
  std::vector<std::map<int, int>> fan(m.num_vertices());
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* c = m.face_begin(f);
    const int n = m.face_size(f);
    for (int k = 0; k < n; ++k) {
      auto& vf = fan[c[k]];
      if (!vf.emplace(c[(k + 1) % n], c[(k + n - 1) % n]).second) return "vertex fan repeats a neighbour";
    }
  }
  for (std::size_t v = 0; v < fan.size(); ++v) {
    const auto& vf = fan[v];
    if (vf.empty()) continue;
    // Start at a fan end for open fans (a key that is no value), else anywhere.
    std::set<int> values;
    for (const auto& [a, b] : vf) values.insert(b);
    int start = vf.begin()->first;
    for (const auto& [a, b] : vf)
      if (!values.count(a)) start = a;
    std::size_t visited = 0;
    int cur = start;
    while (visited <= vf.size()) {
      auto it = vf.find(cur);
      if (it == vf.end()) break;
      ++visited;
      cur = it->second;
      if (cur == start) break;
    }
    if (visited != vf.size()) return "vertex " + std::to_string(v) + " is not manifold";
    if (!allow_boundary && cur != start) return "vertex " + std::to_string(v) + " has an open fan";
  }
  return "";
}

inline int euler_characteristic(const PolygonMesh& m) {
  std::set<std::pair<int, int>> edges;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* c = m.face_begin(f);
    const int n = m.face_size(f);
    for (int k = 0; k < n; ++k) edges.insert(std::minmax(c[k], c[(k + 1) % n]));
  }
  return static_cast<int>(m.num_vertices()) - static_cast<int>(edges.size()) + static_cast<int>(m.num_faces());
}

}  // namespace unfold::digital::testing
