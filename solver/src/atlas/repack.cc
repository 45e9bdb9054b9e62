// Repack (unfold/repack.h): existing UV islands packed again, each moved rigidly. The packing is
// the atlas's (pack.h) through its interface: a stack is one PackChart, and what the packer did
// to it (a rotation, a common scale and a translation) is read back as the least-squares
// similarity between its chart and its placed UVs (Umeyama 1991 without reflection), so that the
// other members of a stack get exactly the same move.
#include "unfold/repack.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <unordered_map>
#include <utility>

#include "atlas/pack.h"

namespace unfold {
namespace {

// Two islands stack when every UV triangle of one has a triangle of the other whose corners lie
// within this fraction of the island's bounding-box diagonal. OBJ files store UVs with about 6
// significant digits and glTF with 24-bit mantissas: 1e-4 of the island stays far above both
// roundings and far below the shape differences of parts that merely look alike.
constexpr double kStackTolerance = 1e-4;
// The packing is all a repack does, so it searches as hard as the atlas's last packing
// (PackSearch): spot.obj's own 13 islands pack to 0.705 against 0.630 with the defaults, the CLI's
// 28-chart atlas of it to 0.663 against 0.637, in 0.4-0.6 s instead of 0.1 s.
constexpr int kPackRetries = 4;
constexpr int kPackColumns = 16;

double cross(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

double triangle_area_3d(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const Vec3d n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

// One island: its UV indices and its faces fanned into triangles of those indices.
struct Island {
  std::vector<int> uvs;                       // input UV indices, ascending
  std::vector<std::array<int, 3>> triangles;  // input UV indices
  Vec2d lo{0, 0}, hi{0, 0};                   // bounding box of its UVs
  double uv_area = 0;                         // sum of |triangle areas|
  double area_3d = 0;
  double diagonal() const { return std::hypot(hi[0] - lo[0], hi[1] - lo[1]); }
};

std::vector<Island> find_islands(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                                 const std::vector<int>& corner_uv, Repack* out) {
  std::vector<int> parent(uv.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int first = corner_uv[mesh.face_offsets[f]];
    for (int c = mesh.face_offsets[f] + 1; c < mesh.face_offsets[f + 1]; ++c) {
      parent[root(corner_uv[c])] = root(first);
    }
  }
  std::vector<int> island_of_root(uv.size(), -1);
  std::vector<Island> islands;
  out->face_island.assign(mesh.num_faces(), -1);
  out->uv_island.assign(uv.size(), -1);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int r = root(corner_uv[mesh.face_offsets[f]]);
    if (island_of_root[r] < 0) {
      island_of_root[r] = static_cast<int>(islands.size());
      islands.emplace_back();
    }
    const int i = island_of_root[r];
    Island& island = islands[i];
    out->face_island[f] = i;
    const int* c = corner_uv.data() + mesh.face_offsets[f];
    const int* v = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) {
      island.triangles.push_back({c[0], c[k], c[k + 1]});
      island.uv_area += 0.5 * std::abs(cross(uv[c[0]], uv[c[k]], uv[c[k + 1]]));
      island.area_3d +=
          triangle_area_3d(mesh.positions[v[0]], mesh.positions[v[k]], mesh.positions[v[k + 1]]);
    }
  }
  // A UV index no corner names joins no island.
  std::vector<char> used(uv.size(), 0);
  for (int c : corner_uv) used[c] = 1;
  for (std::size_t j = 0; j < uv.size(); ++j) {
    if (!used[j]) continue;
    out->uv_island[j] = island_of_root[root(static_cast<int>(j))];
    Island& island = islands[out->uv_island[j]];
    if (island.uvs.empty()) island.lo = island.hi = uv[j];
    island.uvs.push_back(static_cast<int>(j));
    for (int a = 0; a < 2; ++a) {
      island.lo[a] = std::min(island.lo[a], uv[j][a]);
      island.hi[a] = std::max(island.hi[a], uv[j][a]);
    }
  }
  return islands;
}

// True when every UV triangle of `b` coincides with a distinct triangle of `a` (corners within
// `tol`, in any order: a mirrored part's triangles run the other way round). Triangles of `a`
// are found through a grid of their centroids (cells of 2 tol: a match is within tol), counted
// from a's box so that the cell numbers stay small (b's box is within tol of a's).
bool coincide(const Island& a, const Island& b, const std::vector<Vec2d>& uv, double tol) {
  if (a.triangles.size() != b.triangles.size()) return false;
  const double cell = tol > 0 ? 2 * tol : 1.0;  // a point island: one cell
  auto centroid = [&](const std::array<int, 3>& t) {
    return Vec2d{(uv[t[0]][0] + uv[t[1]][0] + uv[t[2]][0]) / 3 - a.lo[0],
                 (uv[t[0]][1] + uv[t[1]][1] + uv[t[2]][1]) / 3 - a.lo[1]};
  };
  auto key = [&](long long x, long long y) {
    return static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(y);
  };
  std::unordered_multimap<std::uint64_t, int> grid;
  for (std::size_t t = 0; t < a.triangles.size(); ++t) {
    const Vec2d c = centroid(a.triangles[t]);
    grid.emplace(key(std::llround(std::floor(c[0] / cell)), std::llround(std::floor(c[1] / cell))),
                 static_cast<int>(t));
  }
  auto close = [&](int p, int q) {
    return std::hypot(uv[p][0] - uv[q][0], uv[p][1] - uv[q][1]) <= tol;
  };
  std::vector<char> taken(a.triangles.size(), 0);
  for (const auto& tb : b.triangles) {
    const Vec2d c = centroid(tb);
    const long long cx = std::llround(std::floor(c[0] / cell)),
                    cy = std::llround(std::floor(c[1] / cell));
    bool found = false;
    for (long long dx = -1; dx <= 1 && !found; ++dx) {
      for (long long dy = -1; dy <= 1 && !found; ++dy) {
        auto range = grid.equal_range(key(cx + dx, cy + dy));
        for (auto it = range.first; it != range.second && !found; ++it) {
          if (taken[it->second]) continue;
          const auto& ta = a.triangles[it->second];
          std::array<int, 3> perm{0, 1, 2};
          do {
            found =
                close(ta[perm[0]], tb[0]) && close(ta[perm[1]], tb[1]) && close(ta[perm[2]], tb[2]);
          } while (!found && std::next_permutation(perm.begin(), perm.end()));
          if (found) taken[it->second] = 1;
        }
      }
    }
    if (!found) return false;
  }
  return true;
}

// Per island: the first island of its stack (itself when it stacks with none).
std::vector<int> find_stacks(const std::vector<Island>& islands, const std::vector<Vec2d>& uv) {
  std::vector<int> stack_of(islands.size());
  std::map<std::size_t, std::vector<int>> firsts_by_size;  // triangle count -> stack firsts
  for (std::size_t i = 0; i < islands.size(); ++i) {
    const Island& island = islands[i];
    const double tol = kStackTolerance * island.diagonal();
    stack_of[i] = static_cast<int>(i);
    std::vector<int>& firsts = firsts_by_size[island.triangles.size()];
    for (int r : firsts) {
      const Island& first = islands[r];
      const bool boxes_match = std::abs(first.lo[0] - island.lo[0]) <= tol &&
                               std::abs(first.lo[1] - island.lo[1]) <= tol &&
                               std::abs(first.hi[0] - island.hi[0]) <= tol &&
                               std::abs(first.hi[1] - island.hi[1]) <= tol;
      if (boxes_match && coincide(first, island, uv, tol)) {
        stack_of[i] = r;
        break;
      }
    }
    if (stack_of[i] == static_cast<int>(i)) firsts.push_back(static_cast<int>(i));
  }
  return stack_of;
}

// q ~ m (p - p0) + q0, m = [c -s; s c]: the least-squares rotation and scale with translation.
struct Similarity {
  Vec2d p0{0, 0}, q0{0, 0};
  double c = 1, s = 0;
  Vec2d apply(const Vec2d& p) const {
    const double x = p[0] - p0[0], y = p[1] - p0[1];
    return {c * x - s * y + q0[0], s * x + c * y + q0[1]};
  }
  // The inverse; a degenerate (point) fit maps everything back to p0.
  Vec2d undo(const Vec2d& q) const {
    const double d = c * c + s * s;
    if (!(d > 0)) return p0;
    const double x = q[0] - q0[0], y = q[1] - q0[1];
    return {(c * x + s * y) / d + p0[0], (-s * x + c * y) / d + p0[1]};
  }
};

Similarity fit_similarity(const std::vector<Vec2d>& p, const std::vector<Vec2d>& q) {
  Similarity t;
  const double n = static_cast<double>(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int a = 0; a < 2; ++a) {
      t.p0[a] += p[i][a] / n;
      t.q0[a] += q[i][a] / n;
    }
  }
  double dot = 0, crs = 0, norm = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double px = p[i][0] - t.p0[0], py = p[i][1] - t.p0[1];
    const double qx = q[i][0] - t.q0[0], qy = q[i][1] - t.q0[1];
    dot += px * qx + py * qy;
    crs += px * qy - py * qx;
    norm += px * px + py * py;
  }
  t.c = norm > 0 ? dot / norm : 0;
  t.s = norm > 0 ? crs / norm : 0;
  return t;
}

}  // namespace

const char* RepackScaleName(RepackOptions::Scale scale) {
  switch (scale) {
    case RepackOptions::Scale::kCommon:
      return "common";
    case RepackOptions::Scale::kTexelDensity:
      return "texel_density";
  }
  return "unknown";
}

Status RepackOptions::Validate() const {
  if (packing.resolution < 16 || packing.resolution > 16384) {
    return InvalidArgument("packing.resolution: must be an integer in [16, 16384], got " +
                           std::to_string(packing.resolution));
  }
  if (packing.padding < 0 || packing.padding > 64) {
    return InvalidArgument("packing.padding: must be an integer in [0, 64], got " +
                           std::to_string(packing.padding));
  }
  return Status::Ok();
}

StatusOr<Repack> repack_uvs(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                            const std::vector<int>& corner_uv, const RepackOptions& options,
                            const ProgressCallback& progress) {
  if (Status s = options.Validate(); !s.ok()) return s;
  if (corner_uv.size() != mesh.face_indices.size()) {
    return InvalidArgument("repack: " + std::to_string(corner_uv.size()) + " corner UVs for " +
                           std::to_string(mesh.face_indices.size()) + " face corners");
  }
  if (mesh.num_faces() == 0) return InvalidMesh("repack: the mesh has no faces");
  for (std::size_t c = 0; c < corner_uv.size(); ++c) {
    if (corner_uv[c] < 0 || static_cast<std::size_t>(corner_uv[c]) >= uv.size()) {
      return InvalidMesh("repack: face corner " + std::to_string(c) + " has no texture coordinate" +
                         (corner_uv[c] < 0 ? std::string()
                                           : " (index " + std::to_string(corner_uv[c]) + " of " +
                                                 std::to_string(uv.size()) + ")"));
    }
    const Vec2d& t = uv[corner_uv[c]];
    if (!std::isfinite(t[0]) || !std::isfinite(t[1])) {
      return InvalidMesh("repack: texture coordinate " + std::to_string(corner_uv[c]) +
                         " is not finite");
    }
  }

  Repack out;
  out.uv = uv;
  const std::vector<Island> islands = find_islands(mesh, uv, corner_uv, &out);
  const std::vector<int> stack_of = find_stacks(islands, uv);
  out.islands = static_cast<int>(islands.size());
  std::vector<int> members(islands.size(), 0);
  for (int r : stack_of) ++members[r];
  for (std::size_t r = 0; r < islands.size(); ++r) {
    if (members[r] > 1) {
      ++out.stacks;
      out.stacked_islands += members[r];
    }
  }

  // Before: the islands' UV area (a stack once) over the square around all of them.
  Vec2d lo = islands[0].lo, hi = islands[0].hi;
  double area_once = 0;
  for (std::size_t i = 0; i < islands.size(); ++i) {
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], islands[i].lo[a]);
      hi[a] = std::max(hi[a], islands[i].hi[a]);
    }
    if (stack_of[i] == static_cast<int>(i)) area_once += islands[i].uv_area;
  }
  const double side = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  out.packing_efficiency_before = side > 0 ? area_once / (side * side) : 0;

  // The charts to pack: one per stack kept, else one per island.
  std::vector<int> unit_of(islands.size());
  std::vector<int> unit_island;
  for (std::size_t i = 0; i < islands.size(); ++i) {
    const int first = options.keep_stacked ? stack_of[i] : static_cast<int>(i);
    if (first == static_cast<int>(i)) {
      unit_of[i] = static_cast<int>(unit_island.size());
      unit_island.push_back(static_cast<int>(i));
    } else {
      unit_of[i] = unit_of[first];
    }
  }
  // Per chart the factor from input UVs to chart UVs: one for all (relative sizes kept), or the
  // one that makes its UV area its 3D area (a stack: its members' mean 3D area).
  std::vector<double> factor(unit_island.size(), 1.0);
  if (options.scale == RepackOptions::Scale::kTexelDensity) {
    std::vector<double> area3(unit_island.size(), 0.0), count(unit_island.size(), 0.0);
    for (std::size_t i = 0; i < islands.size(); ++i) {
      area3[unit_of[i]] += islands[i].area_3d;
      count[unit_of[i]] += 1;
    }
    for (std::size_t u = 0; u < unit_island.size(); ++u) {
      const double a_uv = islands[unit_island[u]].uv_area, a_3d = area3[u] / count[u];
      if (a_uv > 0 && a_3d > 0) factor[u] = std::sqrt(a_3d / a_uv);
    }
    // An island without UV or 3D area has no density of its own: the median of the others.
    std::vector<double> known;
    for (std::size_t u = 0; u < unit_island.size(); ++u) {
      const double a_uv = islands[unit_island[u]].uv_area, a_3d = area3[u] / count[u];
      if (a_uv > 0 && a_3d > 0) known.push_back(factor[u]);
    }
    if (!known.empty()) {
      std::nth_element(known.begin(), known.begin() + known.size() / 2, known.end());
      for (std::size_t u = 0; u < unit_island.size(); ++u) {
        if (!(islands[unit_island[u]].uv_area > 0 && area3[u] > 0))
          factor[u] = known[known.size() / 2];
      }
    }
  }
  std::vector<internal::PackChart> charts(unit_island.size());
  for (std::size_t u = 0; u < unit_island.size(); ++u) {
    const Island& island = islands[unit_island[u]];
    std::unordered_map<int, int> local;
    for (int j : island.uvs) {
      local.emplace(j, static_cast<int>(charts[u].uv.size()));
      charts[u].uv.push_back({uv[j][0] * factor[u], uv[j][1] * factor[u]});
    }
    for (const auto& t : island.triangles)
      charts[u].triangles.push_back({local[t[0]], local[t[1]], local[t[2]]});
  }

  internal::PackSearch search;
  search.retries = kPackRetries;
  search.columns = kPackColumns;
  StatusOr<internal::PackResult> packed =
      internal::pack_charts(charts, options.packing, search, progress);
  if (!packed.ok()) return packed.status();
  out.padding = packed->padding;
  out.notes = packed->notes;

  // Every island moved by its chart's similarity; the chart's own island takes the packer's UVs.
  std::vector<Similarity> move(unit_island.size());
  for (std::size_t u = 0; u < unit_island.size(); ++u)
    move[u] = fit_similarity(charts[u].uv, packed->uv[u]);
  double area_after = 0;
  for (std::size_t i = 0; i < islands.size(); ++i) {
    const int u = unit_of[i];
    const bool first = unit_island[u] == static_cast<int>(i);
    for (std::size_t k = 0; k < islands[i].uvs.size(); ++k) {
      const int j = islands[i].uvs[k];
      const Vec2d chart_uv{uv[j][0] * factor[u], uv[j][1] * factor[u]};
      out.uv[j] = first ? packed->uv[u][k] : move[u].apply(chart_uv);
      const Vec2d back = move[u].undo(out.uv[j]);
      if (move[u].c != 0 || move[u].s != 0) {
        out.max_shape_error =
            std::max(out.max_shape_error,
                     std::hypot(back[0] / factor[u] - uv[j][0], back[1] / factor[u] - uv[j][1]));
      }
    }
    if (first) {
      for (const auto& t : islands[i].triangles)
        area_after += 0.5 * std::abs(cross(out.uv[t[0]], out.uv[t[1]], out.uv[t[2]]));
    }
  }
  out.packing_efficiency = area_after;
  return out;
}

Atlas repacked_atlas(const PolygonMesh& mesh, const std::vector<int>& corner_uv,
                     const Repack& repack) {
  Atlas atlas;
  std::map<std::pair<int, int>, int> wedge;  // (vertex, input UV) -> output UV
  atlas.corner_uv.resize(corner_uv.size());
  for (std::size_t c = 0; c < corner_uv.size(); ++c) {
    const auto [it, inserted] = wedge.emplace(std::make_pair(mesh.face_indices[c], corner_uv[c]),
                                              static_cast<int>(atlas.uv.size()));
    if (inserted) {
      atlas.uv.push_back(repack.uv[corner_uv[c]]);
      atlas.uv_vertex.push_back(mesh.face_indices[c]);
    }
    atlas.corner_uv[c] = it->second;
  }
  atlas.face_chart = repack.face_island;
  atlas.face_reversed.assign(mesh.num_faces(), 0);
  atlas.charts = repack.islands;
  atlas.packing_efficiency = repack.packing_efficiency;
  return atlas;
}

}  // namespace unfold
