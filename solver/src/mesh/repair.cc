// Topology repair before charting (atlas.h, stage 1). The paper maps discs (§3) of a manifold
// surface; real assets are polygon soups with pinched vertices, fins, flipped or doubled faces.
// Order: clean faces (repeated corners, zero area, duplicates) -> pair the faces across each edge
// (an edge of more than two faces pairs those that continue each other straightest:
// pair_half_edges) -> orient each component by a breadth-first walk over the pairs -> glue the
// pairs whose two faces now agree -> split every vertex into its fans of glued corners (this
// splits the non-manifold edges between their pairs) -> check, detaching any face that still
// breaks manifoldness.
#include "mesh/repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <queue>
#include <unordered_map>

namespace unfold::internal {
namespace {

Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3d& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Half-edges grouped by undirected edge (sorted keys; no hash map for 1M faces).
struct EdgeGroups {
  std::vector<std::pair<std::uint64_t, int>> sorted;  // (edge key, half-edge)
  std::vector<int> start;                             // group g = sorted[start[g] .. start[g+1])
};

EdgeGroups group_edges(const PolygonMesh& m, const std::vector<int>& corner_face) {
  EdgeGroups g;
  const int nc = static_cast<int>(m.face_indices.size());
  g.sorted.resize(nc);
  for (int c = 0; c < nc; ++c)
    g.sorted[c] = {edge_key(m.face_indices[c], m.face_indices[next_corner(m, corner_face, c)]), c};
  std::sort(g.sorted.begin(), g.sorted.end());
  for (int i = 0; i < nc; ++i)
    if (i == 0 || g.sorted[i].first != g.sorted[i - 1].first) g.start.push_back(i);
  g.start.push_back(nc);
  return g;
}

std::vector<int> corner_faces(const PolygonMesh& m) {
  std::vector<int> cf(m.face_indices.size());
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) cf[c] = static_cast<int>(f);
  return cf;
}

// The partner of each half-edge across its edge, or -1. An edge of two faces pairs them; an
// edge of more faces (a fin, crossing sheets, the walls of a hex grid) pairs them two by two in
// the order of straightest continuation: among the pairs the input winds consistently (the edge
// runs opposite ways in the two faces), the one whose faces leave the edge in the most nearly
// opposite directions first (each face's direction: from the edge to its centroid, orthogonal
// to the edge), then the next among the rest, while they meet at more than a right angle; the
// others stay alone there. (A voxel object's surfels meet four at an edge only where two voxels
// touch along it, at right angles: they stay split, as before.) `flipped` (per face, or null)
// are the faces reversed since the input, so the same pairs come out before and after the
// reorientation; ties go to the lower face. *joined counts the pairs made at such edges.
std::vector<int> pair_half_edges(const PolygonMesh& m, const std::vector<int>& cf,
                                 const EdgeGroups& groups, const std::vector<char>* flipped,
                                 int* non_manifold_edges, int* joined) {
  std::vector<int> partner(m.face_indices.size(), -1);
  *non_manifold_edges = 0;
  *joined = 0;
  auto reversed = [&](int c) { return flipped != nullptr && (*flipped)[cf[c]] != 0; };
  std::vector<Vec3d> away;
  std::vector<std::pair<double, std::array<int, 2>>> candidates;
  for (std::size_t g = 0; g + 1 < groups.start.size(); ++g) {
    const int lo = groups.start[g], n = groups.start[g + 1] - lo;
    if (n == 2) {
      const int a = groups.sorted[lo].second, b = groups.sorted[lo + 1].second;
      partner[a] = b;
      partner[b] = a;
    }
    if (n <= 2) continue;
    ++*non_manifold_edges;
    const std::uint64_t key = groups.sorted[lo].first;
    const Vec3d& p0 = m.positions[static_cast<int>(key >> 32)];
    const Vec3d& p1 = m.positions[static_cast<int>(key & 0xffffffffu)];
    Vec3d axis = sub(p1, p0);
    const double len = norm(axis);
    for (double& x : axis) x /= len;
    away.assign(n, Vec3d{0, 0, 0});
    for (int i = 0; i < n; ++i) {
      const int f = cf[groups.sorted[lo + i].second];
      Vec3d centroid{0, 0, 0};
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c)
        for (int d = 0; d < 3; ++d) centroid[d] += m.positions[m.face_indices[c]][d];
      Vec3d w = sub(centroid,
                    Vec3d{p0[0] * m.face_size(f), p0[1] * m.face_size(f), p0[2] * m.face_size(f)});
      const double along = w[0] * axis[0] + w[1] * axis[1] + w[2] * axis[2];
      for (int d = 0; d < 3; ++d) w[d] -= along * axis[d];
      const double wl = norm(w);
      if (wl > 0)
        for (double& x : w) x /= wl;
      away[i] = w;
    }
    candidates.clear();
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        const int a = groups.sorted[lo + i].second, b = groups.sorted[lo + j].second;
        const bool same_direction =
            (m.face_indices[a] == m.face_indices[b]) != (reversed(a) != reversed(b));
        const double cosine =
            away[i][0] * away[j][0] + away[i][1] * away[j][1] + away[i][2] * away[j][2];
        if (!same_direction && cosine < 0) candidates.push_back({cosine, {i, j}});
      }
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& [cosine, ij] : candidates) {
      const int a = groups.sorted[lo + ij[0]].second, b = groups.sorted[lo + ij[1]].second;
      if (partner[a] >= 0 || partner[b] >= 0) continue;
      partner[a] = b;
      partner[b] = a;
      ++*joined;
    }
  }
  return partner;
}

constexpr double kNeedle = 1e-12;

std::string plural(int n, const char* what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

// The scale for "zero area", relative to the bounding box of the used vertices; every face's
// vertex must exist and be finite.
StatusOr<double> zero_area_scale(const PolygonMesh& in, ProgressTicker* ticker) {
  auto stop = [ticker] { return ticker != nullptr && !ticker->tick(); };
  const int nv_in = static_cast<int>(in.num_vertices());
  const int nf_in = static_cast<int>(in.num_faces());
  Vec3d lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (int f = 0; f < nf_in; ++f) {
    if (stop()) return Cancelled("cancelled while repairing");
    for (int c = in.face_offsets[f]; c < in.face_offsets[f + 1]; ++c) {
      const int v = in.face_indices[c];
      if (v < 0 || v >= nv_in)
        return InvalidMesh("face " + std::to_string(f) + " uses vertex " + std::to_string(v) + " of " +
                           std::to_string(nv_in));
      const Vec3d& p = in.positions[v];
      for (int k = 0; k < 3; ++k) {
        if (!std::isfinite(p[k])) return InvalidMesh("vertex " + std::to_string(v) + " has a non-finite coordinate");
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    }
  }
  const double diag = norm(sub(hi, lo));
  return 1e-12 * diag * diag;
}

// 1. Clean faces: consecutive repeated corners collapse; faces left with a repeated vertex,
// fewer than 3 corners, zero area (or a zero-area fan triangle), or the same vertex set as an
// earlier face are dropped.
Status clean_faces(const PolygonMesh& in, double area_eps, ProgressTicker* ticker, RepairedMesh* out_mesh) {
  auto stop = [ticker] { return ticker != nullptr && !ticker->tick(); };
  const int nf_in = static_cast<int>(in.num_faces());
  RepairedMesh& out = *out_mesh;
  PolygonMesh& m = out.mesh;
  m.positions = in.positions;
  int collapsed = 0, degenerate = 0, duplicates = 0;
  std::map<std::vector<int>, int> seen;
  std::vector<int> corners, sources;
  for (int f = 0; f < nf_in; ++f) {
    if (stop()) return Cancelled("cancelled while repairing");
    corners.clear();
    sources.clear();
    const int n = in.face_size(f);
    for (int k = 0; k < n; ++k) {
      const int v = in.face_indices[in.face_offsets[f] + k];
      if (!corners.empty() && corners.back() == v) continue;
      corners.push_back(v);
      sources.push_back(in.face_offsets[f] + k);
    }
    while (corners.size() > 1 && corners.front() == corners.back()) {
      corners.pop_back();
      sources.pop_back();
    }
    if (static_cast<int>(corners.size()) != n) ++collapsed;
    std::vector<int> key = corners;
    std::sort(key.begin(), key.end());
    bool bad = corners.size() < 3 || std::adjacent_find(key.begin(), key.end()) != key.end();
    if (!bad) {
      Vec3d normal{0, 0, 0};
      const Vec3d& o = in.positions[corners[0]];
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
        const Vec3d& b = in.positions[corners[k]];
        const Vec3d& c = in.positions[corners[k + 1]];
        const Vec3d t = cross(sub(b, o), sub(c, o));
        // Zero area, or a needle the metrics (metrics.cc) would skip as degenerate:
        // twice the area below 1e-12 times the longest edge squared.
        const double l = std::max({norm(sub(b, o)), norm(sub(c, b)), norm(sub(o, c))});
        if (!(norm(t) * 0.5 > area_eps) || !(norm(t) > kNeedle * l * l)) bad = true;
        for (int d = 0; d < 3; ++d) normal[d] += t[d];
      }
      if (!(norm(normal) * 0.5 > area_eps)) bad = true;
    }
    if (bad) {
      ++degenerate;
      continue;
    }
    auto [it, inserted] = seen.emplace(std::move(key), f);
    if (!inserted) {
      ++duplicates;
      out.duplicate_of[f] = it->second;
      continue;
    }
    m.add_face(corners);
    out.face_to_input.push_back(f);
    out.corner_to_input.insert(out.corner_to_input.end(), sources.begin(), sources.end());
  }
  if (m.num_faces() == 0) return InvalidMesh("no face with a positive area");
  if (collapsed > 0) out.repairs.push_back("collapsed repeated corners in " + plural(collapsed, "face"));
  if (degenerate > 0) out.repairs.push_back("dropped " + plural(degenerate, "degenerate face") + " (zero area or repeated vertex)");
  if (duplicates > 0) out.repairs.push_back("dropped " + plural(duplicates, "duplicate face"));

  return Status::Ok();
}

// 2. Orientation: walk each component over its two-face edges, flipping faces to agree;
// closed components get outward normals, open ones keep most faces as they were.
Status orient_faces(const std::vector<int>& cf, ProgressTicker* ticker, RepairedMesh* out_mesh) {
  auto stop = [ticker] { return ticker != nullptr && !ticker->tick(); };
  RepairedMesh& out = *out_mesh;
  PolygonMesh& m = out.mesh;
  const int nf = static_cast<int>(m.num_faces());
  auto head = [&](int c) { return m.face_indices[c]; };
  int non_manifold_edges = 0, joined = 0;
  const std::vector<int> partner =
      pair_half_edges(m, cf, group_edges(m, cf), nullptr, &non_manifold_edges, &joined);
  out.sheet_joins = joined;
  std::vector<char> flip(nf, 0);
  std::vector<int> component(nf, -1);
  int flipped = 0, non_orientable = 0, num_components = 0;
  {
    std::vector<int> members;
    for (int seed = 0; seed < nf; ++seed) {
      if (component[seed] >= 0) continue;
      const int comp = num_components++;
      members.clear();
      std::queue<int> queue;
      component[seed] = comp;
      queue.push(seed);
      bool closed = true;
      while (!queue.empty()) {
        const int f = queue.front();
        queue.pop();
        if (stop()) return Cancelled("cancelled while repairing");
        members.push_back(f);
        for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
          const int o = partner[c];
          if (o < 0) {
            closed = false;
            continue;
          }
          const int g = cf[o];
          const bool same_direction = head(c) == head(o);
          const char want = static_cast<char>(flip[f] ^ (same_direction ? 1 : 0));
          if (component[g] < 0) {
            component[g] = comp;
            flip[g] = want;
            queue.push(g);
          } else if (g != f && flip[g] != want) {
            ++non_orientable;
          }
        }
      }
      // Closed: outward normals (positive signed volume). Open: keep most faces as they were.
      bool reverse_all = false;
      if (closed) {
        double volume = 0;
        for (int f : members) {
          const int* v = m.face_begin(f);
          const int n = m.face_size(f);
          for (int k = 1; k + 1 < n; ++k) {
            const Vec3d& a = m.positions[v[0]];
            const Vec3d& b = m.positions[v[k]];
            const Vec3d& cc = m.positions[v[k + 1]];
            const Vec3d x = cross(b, cc);
            const double s = a[0] * x[0] + a[1] * x[1] + a[2] * x[2];
            volume += flip[f] ? -s : s;
          }
        }
        reverse_all = volume < 0;
      } else {
        int nflip = 0;
        for (int f : members) nflip += flip[f];
        reverse_all = 2 * nflip > static_cast<int>(members.size());
      }
      if (reverse_all)
        for (int f : members) flip[f] ^= 1;
    }
  }
  // Apply the flips: reverse the corner order (corner k of the face keeps its source).
  out.reversed = flip;
  for (int f = 0; f < nf; ++f) {
    if (!flip[f]) continue;
    ++flipped;
    std::reverse(m.face_indices.begin() + m.face_offsets[f], m.face_indices.begin() + m.face_offsets[f + 1]);
    std::reverse(out.corner_to_input.begin() + m.face_offsets[f],
                 out.corner_to_input.begin() + m.face_offsets[f + 1]);
  }
  if (flipped > 0) out.repairs.push_back("reoriented " + plural(flipped, "face"));
  if (non_orientable > 0)
    out.repairs.push_back("cut " + plural(non_orientable / 2 + non_orientable % 2, "edge") +
                          " where the surface is not orientable");
  if (non_manifold_edges > 0)
    out.repairs.push_back(
        "split " + plural(non_manifold_edges, "non-manifold edge") + " (more than two faces" +
        (joined > 0 ? "; " + plural(joined, "pair") + " of faces continuing each other kept joined)"
                    : ")"));

  return Status::Ok();
}

// 3-5. Glue, split vertices into fans, check; faces still on a bad edge are detached.
void glue_into_fans(const PolygonMesh& in, const std::vector<int>& cf, RepairedMesh* out_mesh) {
  const int nv_in = static_cast<int>(in.num_vertices());
  RepairedMesh& out = *out_mesh;
  PolygonMesh& m = out.mesh;
  const int nf = static_cast<int>(m.num_faces());
  auto head = [&](int c) { return m.face_indices[c]; };
  auto tail = [&](int c) { return m.face_indices[next_corner(m, cf, c)]; };
  int non_manifold_edges = 0, joined = 0;  // counted by orient_faces
  // Corner order changed with the flips: the half-edges are found again, the pairs are the same.
  const std::vector<int> partner =
      pair_half_edges(m, cf, group_edges(m, cf), &out.reversed, &non_manifold_edges, &joined);
  std::vector<char> detached(nf, 0);
  int detached_count = 0, split_vertices = 0;
  for (int round = 0;; ++round) {
    const int nc = static_cast<int>(m.face_indices.size());
    out.opposite.assign(nc, -1);
    for (int a = 0; a < nc; ++a) {
      const int b = partner[a];
      if (b < a || detached[cf[a]] || detached[cf[b]] || head(a) != tail(b)) continue;
      out.opposite[a] = b;
      out.opposite[b] = a;
    }
    // Fans: corner c (at vertex head(c)) joins the corner of the opposite face at the same vertex.
    std::vector<int> parent(nc);
    std::iota(parent.begin(), parent.end(), 0);
    for (int c = 0; c < nc; ++c) {
      const int o = out.opposite[c];
      if (o < 0) continue;
      const int a = find_root(parent, c), b = find_root(parent, next_corner(m, cf, o));
      if (a != b) parent[a] = b;
    }
    std::vector<int> new_index(nc, -1);
    std::vector<int> vertex_to_input;
    std::vector<int> fans_of(nv_in, 0);
    std::vector<int> new_face_indices(nc);
    for (int c = 0; c < nc; ++c) {
      const int r = find_root(parent, c);
      if (new_index[r] < 0) {
        new_index[r] = static_cast<int>(vertex_to_input.size());
        vertex_to_input.push_back(in.face_indices[out.corner_to_input[c]]);
        ++fans_of[vertex_to_input.back()];
      }
      new_face_indices[c] = new_index[r];
    }
    // Check the result: every edge with at most two half-edges, two only when opposite.
    PolygonMesh check = m;
    check.face_indices = new_face_indices;
    EdgeGroups cg = group_edges(check, cf);
    bool clean = true;
    for (std::size_t g = 0; g + 1 < cg.start.size(); ++g) {
      const int n = cg.start[g + 1] - cg.start[g];
      if (n == 1) continue;
      const int a = cg.sorted[cg.start[g]].second, b = cg.sorted[cg.start[g] + 1].second;
      if (n == 2 && out.opposite[a] == b) continue;
      if (n == 2 && check.face_indices[a] == check.face_indices[next_corner(check, cf, b)]) {
        // Opposite directions but not glued (met around a fan): glue them too.
        out.opposite[a] = b;
        out.opposite[b] = a;
        continue;
      }
      clean = false;
      for (int i = cg.start[g] + (n == 2 ? 1 : 0); i < cg.start[g + 1]; ++i) {
        const int f = cf[cg.sorted[i].second];
        if (!detached[f]) {
          detached[f] = 1;
          ++detached_count;
        }
      }
    }
    if (clean || round >= 4) {
      m.face_indices = std::move(new_face_indices);
      out.vertex_to_input = std::move(vertex_to_input);
      for (int v = 0; v < nv_in; ++v) split_vertices += fans_of[v] > 1;
      if (!clean) {
        // Last resort: every detached face gets its own vertices.
        for (int f = 0; f < nf; ++f) {
          if (!detached[f]) continue;
          for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
            out.opposite[c] = -1;
            m.face_indices[c] = static_cast<int>(out.vertex_to_input.size());
            out.vertex_to_input.push_back(in.face_indices[out.corner_to_input[c]]);
          }
        }
        for (int c = 0; c < nc; ++c)
          if (out.opposite[c] >= 0 && out.opposite[out.opposite[c]] != c) out.opposite[c] = -1;
      }
      break;
    }
  }
  if (detached_count > 0) out.repairs.push_back("detached " + plural(detached_count, "face") + " along non-manifold edges");
  if (split_vertices > 0)
    out.repairs.push_back("split " + std::to_string(split_vertices) +
                          (split_vertices == 1 ? " vertex" : " vertices") + " into manifold fans");
}

}  // namespace

StatusOr<RepairedMesh> repair_mesh(const PolygonMesh& in, ProgressTicker* ticker) {
  const int nf_in = static_cast<int>(in.num_faces());
  if (nf_in == 0) return InvalidMesh("the mesh has no faces");
  if (in.face_offsets.empty() || in.face_offsets.back() != static_cast<int>(in.face_indices.size()))
    return InvalidMesh("inconsistent face index arrays");
  RepairedMesh out;
  out.duplicate_of.assign(nf_in, -1);
  StatusOr<double> area_eps = zero_area_scale(in, ticker);
  if (!area_eps.ok()) return area_eps.status();
  if (Status s = clean_faces(in, *area_eps, ticker, &out); !s.ok()) return s;
  std::vector<int> cf = corner_faces(out.mesh);
  if (Status s = orient_faces(cf, ticker, &out); !s.ok()) return s;
  glue_into_fans(in, cf, &out);
  PolygonMesh& m = out.mesh;
  m.positions.resize(out.vertex_to_input.size());
  for (std::size_t v = 0; v < out.vertex_to_input.size(); ++v) m.positions[v] = in.positions[out.vertex_to_input[v]];
  out.corner_face = std::move(cf);
  return out;
}

}  // namespace unfold::internal
