// Charting (atlas.h, stage 2): region growing into disc charts, see charts.h.
#include "atlas/charts.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <queue>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "trace.h"

namespace unfold::internal {
namespace {

double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

double diagonal(const Vec3d& lo, const Vec3d& hi) {
  const Vec3d d{hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
  return std::sqrt(dot(d, d));
}

}  // namespace

ChartGrower::ChartGrower(const RepairedMesh& mesh) : r_(mesh) {
  const PolygonMesh& m = r_.mesh;
  const std::size_t nf = m.num_faces();
  normal_.resize(nf);
  area_.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    // Newell's normal: twice the vector area of the polygon.
    Vec3d n{0, 0, 0};
    const int* v = m.face_begin(f);
    const int k = m.face_size(f);
    for (int i = 0; i < k; ++i) {
      const Vec3d& a = m.positions[v[i]];
      const Vec3d& b = m.positions[v[(i + 1) % k]];
      n[0] += (a[1] - b[1]) * (a[2] + b[2]);
      n[1] += (a[2] - b[2]) * (a[0] + b[0]);
      n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    const double len = std::sqrt(dot(n, n));
    area_[f] = 0.5 * len;
    normal_[f] = len > 0 ? Vec3d{n[0] / len, n[1] / len, n[2] / len} : Vec3d{0, 0, 1};
  }
  // Angle defects; vertices on a boundary half-edge get none (they never become interior).
  std::vector<double> angle_sum(m.num_vertices(), 0);
  std::vector<char> on_boundary(m.num_vertices(), 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const int* v = m.face_begin(f);
    const int k = m.face_size(f);
    for (int i = 0; i < k; ++i) {
      const Vec3d& p = m.positions[v[i]];
      const Vec3d& a = m.positions[v[(i + 1) % k]];
      const Vec3d& b = m.positions[v[(i + k - 1) % k]];
      const Vec3d x{a[0] - p[0], a[1] - p[1], a[2] - p[2]}, y{b[0] - p[0], b[1] - p[1], b[2] - p[2]};
      const Vec3d c{x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]};
      angle_sum[v[i]] += std::atan2(std::sqrt(dot(c, c)), dot(x, y));
      if (r_.opposite[m.face_offsets[f] + i] < 0) on_boundary[v[i]] = on_boundary[v[(i + 1) % k]] = 1;
    }
  }
  defect_.resize(m.num_vertices());
  for (std::size_t v = 0; v < defect_.size(); ++v) defect_[v] = on_boundary[v] ? 0 : std::abs(2 * M_PI - angle_sum[v]);
  chart_.assign(nf, -1);
  stamp_[0].assign(m.num_vertices(), 0);
  stamp_[1].assign(m.num_vertices(), 0);
}

bool ChartGrower::can_add(int f, int chart, const std::vector<int>& stamp, int value) const {
  const PolygonMesh& m = r_.mesh;
  const int begin = m.face_offsets[f], n = m.face_size(f);
  bool shared[64];
  if (n > 64) return false;
  int count = 0;
  for (int k = 0; k < n; ++k) {
    const int o = r_.opposite[begin + k];
    shared[k] = o >= 0 && chart_[r_.corner_face[o]] == chart;
    count += shared[k];
  }
  if (count == 0 || count == n) return false;
  int runs = 0;
  for (int k = 0; k < n; ++k) runs += shared[k] && !shared[(k + n - 1) % n];
  if (runs != 1) return false;
  // Corner k starts edge k and ends edge k-1: off the run, it must be new to the chart.
  for (int k = 0; k < n; ++k)
    if (!shared[k] && !shared[(k + n - 1) % n] && stamp[m.face_indices[begin + k]] == value) return false;
  return true;
}

void ChartGrower::mark(int f, int chart, std::vector<int>* stamp, int value) {
  chart_[f] = chart;
  const PolygonMesh& m = r_.mesh;
  for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) (*stamp)[m.face_indices[c]] = value;
}

double ChartGrower::interior_defect(int f, int chart) const {
  // A corner whose two edges in f are both shared with the chart closes its fan.
  const PolygonMesh& m = r_.mesh;
  const int begin = m.face_offsets[f], n = m.face_size(f);
  double sum = 0;
  for (int k = 0; k < n; ++k) {
    const int o1 = r_.opposite[begin + k], o0 = r_.opposite[begin + (k + n - 1) % n];
    if (o1 >= 0 && o0 >= 0 && chart_[r_.corner_face[o1]] == chart && chart_[r_.corner_face[o0]] == chart)
      sum += defect_[m.face_indices[begin + k]];
  }
  return sum;
}

void ChartGrower::grow(int chart, std::vector<int>* members, double cos_cone, double budget) {
  const PolygonMesh& m = r_.mesh;
  const int s = ++next_stamp_;
  Vec3d sum{0, 0, 0};
  for (int f : *members) {
    mark(f, chart, &stamp_[0], s);
    for (int d = 0; d < 3; ++d) sum[d] += area_[f] * normal_[f][d];
  }
  auto axis = [&]() {
    const double len = std::sqrt(dot(sum, sum));
    return len > 0 ? Vec3d{sum[0] / len, sum[1] / len, sum[2] / len} : normal_[(*members)[0]];
  };
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  auto push_neighbours = [&](int f, const Vec3d& n) {
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const int o = r_.opposite[c];
      if (o < 0) continue;
      const int g = r_.corner_face[o];
      if (chart_[g] == -1) queue.emplace(1.0 - dot(normal_[g], n), g);
    }
  };
  Vec3d n = axis();
  for (int f : *members) push_neighbours(f, n);
  double used = 0;  // curvature of the chart's interior (members given: counted as we go)
  while (!queue.empty() && (max_grow_ == 0 || members->size() < max_grow_)) {
    const int g = queue.top().second;
    queue.pop();
    if (chart_[g] != -1) continue;
    if (!can_add(g, chart, stamp_[0], s)) continue;
    const double extra = budget > 0 ? interior_defect(g, chart) : 0;
    const bool developable = budget > 0 && used + extra <= budget;
    if (!developable && dot(normal_[g], n) < cos_cone) continue;
    used += extra;
    mark(g, chart, &stamp_[0], s);
    members->push_back(g);
    for (int d = 0; d < 3; ++d) sum[d] += area_[g] * normal_[g][d];
    n = axis();
    push_neighbours(g, n);
  }
}

bool ChartGrower::is_disc(const std::vector<int>& faces) const {
  const PolygonMesh& m = r_.mesh;
  std::unordered_map<int, int> boundary_from;  // vertex -> boundary half-edge leaving it
  std::unordered_map<int, char> vertices;
  const std::unordered_set<int> members(faces.begin(), faces.end());
  long half_edges = 0, boundary = 0;
  for (int f : faces) {
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      vertices.emplace(m.face_indices[c], 1);
      ++half_edges;
      if (r_.opposite[c] < 0 || !members.count(r_.corner_face[r_.opposite[c]])) {
        ++boundary;
        boundary_from[m.face_indices[c]] = c;
      }
    }
  }
  if (boundary == 0) return false;
  const long edges = (half_edges + boundary) / 2;
  const long chi = static_cast<long>(vertices.size()) - edges + static_cast<long>(faces.size());
  if (chi != 1) return false;
  // One boundary loop: follow it from any boundary half-edge.
  const int start = boundary_from.begin()->second;
  int c = start;
  long steps = 0;
  do {
    auto it = boundary_from.find(m.face_indices[next_corner(m, r_.corner_face, c)]);
    if (it == boundary_from.end()) return false;
    c = it->second;
  } while (c != start && ++steps <= boundary);
  return c == start && steps + 1 == boundary;
}

ChartGrower::Plane ChartGrower::plane(const std::vector<int>& faces) const {
  const PolygonMesh& m = r_.mesh;
  Plane pl;
  Vec3d n{0, 0, 0};
  pl.lo = {1e300, 1e300, 1e300};
  pl.hi = {-1e300, -1e300, -1e300};
  for (int f : faces) {
    for (int d = 0; d < 3; ++d) n[d] += area_[f] * own_face_normals()[f][d];
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c)
      for (int d = 0; d < 3; ++d) {
        pl.lo[d] = std::min(pl.lo[d], m.positions[m.face_indices[c]][d]);
        pl.hi[d] = std::max(pl.hi[d], m.positions[m.face_indices[c]][d]);
      }
  }
  const double len = std::sqrt(dot(n, n));
  if (!(len > 0) || faces.empty()) return pl;
  pl.normal = {n[0] / len, n[1] / len, n[2] / len};
  // Through the centroid of the distinct corners.
  std::unordered_set<int> seen;
  Vec3d centroid{0, 0, 0};
  for (int f : faces)
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c)
      if (seen.insert(m.face_indices[c]).second)
        for (int d = 0; d < 3; ++d) centroid[d] += m.positions[m.face_indices[c]][d];
  for (double& x : centroid) x /= static_cast<double>(seen.size());
  pl.offset = dot(pl.normal, centroid);
  const double tol = kPlanarTolerance * diagonal(pl.lo, pl.hi);
  pl.planar = true;
  for (int f : faces)
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1] && pl.planar; ++c)
      pl.planar = std::fabs(dot(pl.normal, m.positions[m.face_indices[c]]) - pl.offset) <= tol;
  return pl;
}

std::vector<std::vector<int>> ChartGrower::segment(const ChartingParams& params, ProgressTicker* ticker) {
  auto stop = [ticker] { return ticker != nullptr && !ticker->tick(); };
  const PolygonMesh& m = r_.mesh;
  const int nf = static_cast<int>(m.num_faces());
  const double cos_cone = std::cos(params.cone_deg * M_PI / 180);
  const double cos_relaxed = std::cos(params.relaxed_cone_deg * M_PI / 180);
  std::fill(chart_.begin(), chart_.end(), -1);
  max_grow_ = params.max_chart_faces > 0 ? static_cast<std::size_t>(params.max_chart_faces) : 0;
  std::vector<std::vector<int>> charts;
  std::vector<int> component(nf, -1);
  std::vector<int> comp;
  for (int seed = 0; seed < nf; ++seed) {
    if (component[seed] >= 0) continue;
    if (stop()) break;
    comp.clear();
    comp.push_back(seed);
    component[seed] = seed;
    for (std::size_t i = 0; i < comp.size(); ++i) {
      const int f = comp[i];
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
        const int o = r_.opposite[c];
        if (o < 0) continue;
        const int g = r_.corner_face[o];
        if (component[g] < 0) {
          component[g] = seed;
          comp.push_back(g);
        }
      }
    }
    if (is_disc(comp)) {
      const int id = static_cast<int>(charts.size());
      for (int f : comp) chart_[f] = id;
      charts.push_back(comp);
      continue;
    }
    const std::size_t first = charts.size();
    std::sort(comp.begin(), comp.end());
    for (int f : comp) {
      if (chart_[f] != -1) continue;
      if (stop()) break;
      const int id = static_cast<int>(charts.size());
      charts.push_back({f});
      grow(id, &charts.back(), cos_cone, params.curvature_budget);
    }
    // Tiny charts are dissolved; their neighbours absorb them with a wider cone.
    bool dissolved = false;
    for (std::size_t k = first; k < charts.size(); ++k) {
      if (static_cast<int>(charts[k].size()) >= params.min_chart_faces) continue;
      for (int f : charts[k]) chart_[f] = -1;
      charts[k].clear();
      dissolved = true;
    }
    if (!dissolved) continue;
    const std::size_t end = charts.size();
    for (std::size_t k = first; k < end; ++k)
      if (!charts[k].empty()) grow(static_cast<int>(k), &charts[k], cos_relaxed);
    for (int f : comp) {
      if (chart_[f] != -1) continue;
      const int id = static_cast<int>(charts.size());
      charts.push_back({f});
      grow(id, &charts.back(), cos_relaxed);
    }
  }
  max_grow_ = 0;
  // Renumber without the emptied charts.
  std::vector<std::vector<int>> out;
  for (auto& c : charts) {
    if (c.empty()) continue;
    for (int f : c) chart_[f] = static_cast<int>(out.size());
    out.push_back(std::move(c));
  }
  next_chart_ = static_cast<int>(out.size());
  return out;
}

Chart ChartMerges::chart(int node) const {
  Chart out;
  std::vector<int> stack{node};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    out.cuts.insert(out.cuts.end(), own_cuts[n].begin(), own_cuts[n].end());
    if (children[n][0] < 0) {
      out.faces.insert(out.faces.end(), leaves[n].faces.begin(), leaves[n].faces.end());
      out.cuts.insert(out.cuts.end(), leaves[n].cuts.begin(), leaves[n].cuts.end());
    } else {
      stack.push_back(children[n][1]);
      stack.push_back(children[n][0]);
    }
  }
  return out;
}

ChartMerges ChartGrower::merge(std::vector<Chart> charts, const MergeParams& params,
                               const std::function<bool(int, const Chart&)>& verify,
                               ProgressTicker* ticker) const {
  const PolygonMesh& m = r_.mesh;
  const int nf = static_cast<int>(m.num_faces()), nv = static_cast<int>(m.num_vertices());
  const int nc = static_cast<int>(m.face_indices.size());
  const int n0 = static_cast<int>(charts.size());
  ChartMerges out;
  out.children.assign(n0, {-1, -1});
  out.own_cuts.assign(n0, {});
  // Union-find over nodes: a face's chart is the root above its leaf.
  std::vector<int> parent(n0), leaf_of(nf, -1);
  for (int k = 0; k < n0; ++k) {
    parent[k] = k;
    for (int f : charts[k].faces) leaf_of[f] = k;
  }
  auto find = [&](int k) {
    int root = k;
    while (parent[root] != root) root = parent[root];
    while (parent[k] != root) k = std::exchange(parent[k], root);
    return root;
  };
  auto chart_of = [&](int f) { return leaf_of[f] < 0 ? -1 : find(leaf_of[f]); };
  auto next = [&](int c) { return next_corner(m, r_.corner_face, c); };
  // Cut half-edges, and the wedges: union-find over corners, a class per fan of a vertex's
  // corners in one chart glued along its non-cut edges.
  std::vector<char> cut(nc, 0);
  for (const Chart& ch : charts)
    for (int c : ch.cuts) {
      cut[c] = 1;
      if (r_.opposite[c] >= 0) cut[r_.opposite[c]] = 1;
    }
  Wedges wedges(r_);
  auto wedge_of = [&](int c) { return wedges.of(c); };
  auto glue = [&](int c) { wedges.glue(c); };
  for (int f = 0; f < nf; ++f)
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const int o = r_.opposite[c];
      if (o > c && !cut[c] && leaf_of[f] >= 0 && leaf_of[r_.corner_face[o]] == leaf_of[f]) glue(c);
    }
  // Vertex -> incident faces.
  std::vector<int> vf_begin(nv + 1, 0), vf;
  for (int c : m.face_indices) ++vf_begin[c + 1];
  for (int v = 0; v < nv; ++v) vf_begin[v + 1] += vf_begin[v];
  vf.resize(m.face_indices.size());
  {
    std::vector<int> fill(vf_begin.begin(), vf_begin.end() - 1);
    for (int f = 0; f < nf; ++f)
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) vf[fill[m.face_indices[c]]++] = f;
  }
  auto edge_length = [&](int c) {
    const Vec3d& a = m.positions[m.face_indices[c]];
    const Vec3d& b = m.positions[m.face_indices[next(c)]];
    const Vec3d d{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    return std::sqrt(dot(d, d));
  };
  struct Shared {
    double length = 0;
    int edges = 0;
  };
  struct Node {
    int faces = 0;
    double perimeter = 0, curvature = 0;
    std::unordered_map<int, Shared> next;  // neighbouring chart -> shared seam
    bool alive = true;
    bool planar = false;  // all its vertices on one plane (plane()): normal . x = offset
    bool cut = false;     // it has cuts
    Vec3d normal{0, 0, 0}, lo{0, 0, 0}, hi{0, 0, 0};
    double offset = 0;
  };
  std::vector<Node> node(n0);
  for (int k = 0; k < n0; ++k) {
    Node& nd = node[k];
    nd.faces = static_cast<int>(charts[k].faces.size());
    nd.cut = !charts[k].cuts.empty();
    const Plane pl = plane(charts[k].faces);
    nd.planar = pl.planar;
    nd.normal = pl.normal;
    nd.lo = pl.lo;
    nd.hi = pl.hi;
    nd.offset = pl.offset;
  }
  // Two planar charts on one plane: normals within kPlanarTolerance radians, plane offsets
  // within its fraction of the union's diagonal.
  auto coplanar = [&](const Node& a, const Node& b) {
    if (!a.planar || !b.planar) return false;
    if (1 - dot(a.normal, b.normal) > 0.5 * kPlanarTolerance * kPlanarTolerance) return false;
    Vec3d lo, hi;
    for (int d = 0; d < 3; ++d) lo[d] = std::min(a.lo[d], b.lo[d]), hi[d] = std::max(a.hi[d], b.hi[d]);
    return std::fabs(a.offset - b.offset) <= kPlanarTolerance * diagonal(lo, hi);
  };
  for (int f = 0; f < nf; ++f) {
    const int a = chart_of(f);
    if (a < 0) continue;
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const int o = r_.opposite[c];
      const int b = o >= 0 ? chart_of(r_.corner_face[o]) : -1;
      if (b == a && !cut[c]) continue;
      const double len = edge_length(c);
      node[a].perimeter += len;
      if (b >= 0 && b != a) {
        Shared& s = node[a].next[b];
        s.length += len;
        s.edges += 1;
      }
    }
  }
  // A vertex is inside a chart when every edge around it joins two faces of the chart uncut.
  // `glued(c)`: half-edge c is glued within the chart being tested.
  auto inside = [&](int v, const auto& in_chart, const auto& glued) {
    for (int i = vf_begin[v]; i < vf_begin[v + 1]; ++i) {
      const int f = vf[i];
      if (!in_chart(f)) return false;
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
        if (m.face_indices[c] != v) continue;
        const int prev = c == m.face_offsets[f] ? m.face_offsets[f + 1] - 1 : c - 1;
        if (!glued(c) || !glued(prev)) return false;
      }
    }
    return true;
  };
  // Interior curvature of the given charts.
  for (int v = 0; v < nv; ++v) {
    if (defect_[v] == 0 || vf_begin[v] == vf_begin[v + 1]) continue;
    const int a = leaf_of[vf[vf_begin[v]]];
    if (a < 0) continue;
    auto in_a = [&](int f) { return leaf_of[f] == a; };
    auto glued = [&](int c) { return r_.opposite[c] >= 0 && !cut[c] && leaf_of[r_.corner_face[r_.opposite[c]]] == a; };
    if (inside(v, in_a, glued)) node[a].curvature += defect_[v];
  }
  struct Candidate {
    double score;
    int a, b;
    bool operator<(const Candidate& o) const { return score < o.score; }
  };
  std::priority_queue<Candidate> queue;
  auto push = [&](int a, int b, const Shared& s) {
    const double p = std::min(node[a].perimeter, node[b].perimeter);
    if (p > 0) queue.push({s.length / p, a, b});
  };
  for (int a = 0; a < n0; ++a)
    for (const auto& [b, s] : node[a].next)
      if (a < b) push(a, b, s);
  std::vector<int> seen(nv, -1), glue_mark(nc, -1);
  int trial = 0, reject_disc = 0, reject_curv = 0, reject_verify = 0;
  long verified = 0;
  auto faces_of = [&](int top) {
    std::vector<int> faces, stack{top};
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      if (out.children[k][0] < 0) {
        faces.insert(faces.end(), charts[k].faces.begin(), charts[k].faces.end());
      } else {
        stack.push_back(out.children[k][0]);
        stack.push_back(out.children[k][1]);
      }
    }
    return faces;
  };
  // Gluing half-edges `glue_set` (small's side) joins two discs into a disc exactly when it
  // joins k + 1 pairs of distinct wedges for k edges (Euler characteristic 1 + 1 - merges + k);
  // a closed run or a run that pinches a chart's boundary joins more or fewer.
  std::unordered_map<int, int> tentative;
  auto joins_disc = [&](const std::vector<int>& glue_set) {
    tentative.clear();
    auto root = [&](int w) {
      auto it = tentative.find(w);
      while (it != tentative.end() && it->second != w) {
        w = it->second;
        it = tentative.find(w);
      }
      return w;
    };
    long joined = 0;
    auto join = [&](int a, int b) {
      a = root(wedge_of(a));
      b = root(wedge_of(b));
      if (a == b) return;
      tentative[a] = b;
      tentative.emplace(b, b);
      ++joined;
    };
    for (int c : glue_set) {
      const int o = r_.opposite[c];
      join(c, next(o));
      join(next(c), o);
    }
    return joined == static_cast<long>(glue_set.size()) + 1;
  };
  std::vector<int> shared_edges, glue_set, run_of;
  std::unordered_map<long long, int> run_at;
  while (!queue.empty()) {
    if (ticker != nullptr && !ticker->tick()) break;
    const Candidate cand = queue.top();
    queue.pop();
    if (!node[cand.a].alive || !node[cand.b].alive) continue;
    const int small = node[cand.a].faces <= node[cand.b].faces ? cand.a : cand.b;
    const int large = small == cand.a ? cand.b : cand.a;
    if (node[small].faces > params.max_smaller_fraction * (node[small].faces + node[large].faces)) continue;
    if (params.max_faces > 0 && node[small].faces + node[large].faces > params.max_faces) continue;
    // A chart with cuts stays planar: laid out by projection, both sides of each cut fall on the
    // same points; in a curved union they would only nearly meet.
    const bool union_planar = coplanar(node[small], node[large]);
    if ((node[small].cut || node[large].cut) && !union_planar) continue;
    ++trial;
    const std::vector<int> small_faces = faces_of(small);
    shared_edges.clear();
    for (int f : small_faces)
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
        const int o = r_.opposite[c];
        if (o >= 0 && chart_of(r_.corner_face[o]) == large) shared_edges.push_back(c);
      }
    // All shared edges, else the longest run of them (edges that meet in one wedge of each
    // chart at a common vertex are consecutive on both boundaries).
    glue_set = shared_edges;
    if (!joins_disc(glue_set)) {
      const int k = static_cast<int>(shared_edges.size());
      run_of.resize(k);
      for (int i = 0; i < k; ++i) run_of[i] = i;
      auto run_root = [&](int i) {
        while (run_of[i] != i) i = run_of[i] = run_of[run_of[i]];
        return i;
      };
      run_at.clear();
      for (int i = 0; i < k; ++i) {
        const int c = shared_edges[i], o = r_.opposite[c];
        for (const auto& [s_side, l_side] : {std::pair<int, int>{c, next(o)}, std::pair<int, int>{next(c), o}}) {
          const long long key = static_cast<long long>(wedge_of(s_side)) * nc + wedge_of(l_side);
          auto [it, fresh] = run_at.emplace(key, i);
          if (!fresh) run_of[run_root(i)] = run_root(it->second);
        }
      }
      std::unordered_map<int, double> run_length;
      for (int i = 0; i < k; ++i) run_length[run_root(i)] += edge_length(shared_edges[i]);
      int best = -1;
      for (const auto& [rt, len] : run_length)
        if (best < 0 || len > run_length[best] || (len == run_length[best] && rt < best)) best = rt;
      glue_set.clear();
      for (int i = 0; i < k; ++i)
        if (run_root(i) == best) glue_set.push_back(shared_edges[i]);
      // Planar unions (a plate with its hole: the projection puts both sides of the cut on the
      // same points) and curved ones of two charts without cuts (the two halves of a tube
      // unroll into one strip), which then merge no further.
      if (glue_set.size() == shared_edges.size() || !joins_disc(glue_set)) {
        ++reject_disc;
        continue;
      }
    }
    // Vertices the glued edges make interior add their curvature.
    for (int c : glue_set) glue_mark[c] = glue_mark[r_.opposite[c]] = trial;
    auto in_union = [&](int f) {
      const int g = chart_of(f);
      return g == small || g == large;
    };
    auto glued = [&](int c) {
      const int o = r_.opposite[c];
      if (o < 0 || cut[c]) return false;
      const int a = chart_of(r_.corner_face[c]), b = chart_of(r_.corner_face[o]);
      return a == b || glue_mark[c] == trial;
    };
    double curvature = node[small].curvature + node[large].curvature, glued_length = 0;
    for (int c : glue_set) {
      glued_length += edge_length(c);
      for (int v : {m.face_indices[c], m.face_indices[next(c)]}) {
        if (seen[v] == trial) continue;
        seen[v] = trial;
        if (defect_[v] > 0 && inside(v, in_union, glued)) curvature += defect_[v];
      }
    }
    if (curvature > params.curvature_budget) { ++reject_curv; continue; }
    std::vector<int> new_cuts;
    if (glue_set.size() < shared_edges.size())
      for (int c : shared_edges)
        if (glue_mark[c] != trial) {
          new_cuts.push_back(c);
          new_cuts.push_back(r_.opposite[c]);
        }
    if (verify) {
      const long size = node[small].faces + node[large].faces;
      if (params.max_verified_faces > 0 && verified + size > params.max_verified_faces) break;
      verified += size;
      Chart both;
      both.faces = faces_of(large);
      both.faces.insert(both.faces.end(), small_faces.begin(), small_faces.end());
      std::vector<int> stack{large, small};
      while (!stack.empty()) {
        const int k = stack.back();
        stack.pop_back();
        both.cuts.insert(both.cuts.end(), out.own_cuts[k].begin(), out.own_cuts[k].end());
        if (out.children[k][0] < 0) both.cuts.insert(both.cuts.end(), charts[k].cuts.begin(), charts[k].cuts.end());
        else stack.insert(stack.end(), out.children[k].begin(), out.children[k].end());
      }
      both.cuts.insert(both.cuts.end(), new_cuts.begin(), new_cuts.end());
      if (!verify(static_cast<int>(node.size()), both)) {
        ++reject_verify;
        continue;
      }
    }
    // Merge into a new node.
    for (int c : glue_set) glue(c);
    for (int c : new_cuts) cut[c] = 1;
    if (!new_cuts.empty()) ++out.cut_merges;
    const int id = static_cast<int>(node.size());
    node.emplace_back();
    parent.push_back(id);
    parent[small] = parent[large] = id;
    out.children.push_back({large, small});
    out.own_cuts.push_back(std::move(new_cuts));
    Node& merged = node.back();
    merged.faces = node[small].faces + node[large].faces;
    merged.perimeter = node[small].perimeter + node[large].perimeter - 2 * glued_length;
    merged.curvature = curvature;
    merged.planar = union_planar;
    merged.cut = node[small].cut || node[large].cut || !out.own_cuts.back().empty();
    merged.normal = node[large].normal;
    merged.offset = node[large].offset;
    for (int d = 0; d < 3; ++d) {
      merged.lo[d] = std::min(node[small].lo[d], node[large].lo[d]);
      merged.hi[d] = std::max(node[small].hi[d], node[large].hi[d]);
    }
    for (int k : {small, large}) {
      for (const auto& [b, s] : node[k].next) {
        if (b == small || b == large) continue;
        Shared& t = merged.next[b];
        t.length += s.length;
        t.edges += s.edges;
        node[b].next.erase(k);
      }
      node[k].alive = false;
      node[k].next.clear();
    }
    for (const auto& [b, s] : merged.next) {
      node[b].next[id] = s;
      push(id, b, s);
    }
    ++out.merges;
  }
  for (int k = 0; k < static_cast<int>(node.size()); ++k)
    if (node[k].alive) out.roots.push_back(k);
  if (trace_enabled())
    std::fprintf(stderr, "[unfold] merge: %d charts, %d trials, %d merges (%d with cuts), rejected %d disc %d curvature %d verify -> %zu roots\n",
                 n0, trial, out.merges, out.cut_merges, reject_disc, reject_curv, reject_verify, out.roots.size());
  out.leaves = std::move(charts);
  return out;
}

std::vector<std::vector<int>> ChartGrower::split(const std::vector<int>& faces) {
  if (faces.size() <= 1) return {faces};
  const PolygonMesh& m = r_.mesh;
  for (int f : faces) chart_[f] = -1;
  // Two faces far apart (two breadth-first sweeps over the chart's dual graph).
  auto farthest = [&](int from) {
    std::unordered_map<int, char> seen;
    std::deque<int> queue{from};
    seen[from] = 1;
    int last = from;
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      last = f;
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
        const int o = r_.opposite[c];
        if (o < 0) continue;
        const int g = r_.corner_face[o];
        if (chart_[g] == -1 && seen.emplace(g, 1).second) queue.push_back(g);
      }
    }
    return last;
  };
  const int a = farthest(faces[0]);
  const int b = farthest(a);
  const int id[2] = {next_chart_, next_chart_ + 1};
  next_chart_ += 2;
  const int s[2] = {++next_stamp_, ++next_stamp_};
  std::vector<std::vector<int>> pieces(2);
  std::deque<std::pair<int, int>> queue;  // (face, side): both sides grow breadth-first together
  auto take = [&](int f, int side) {
    mark(f, id[side], &stamp_[side], s[side]);
    pieces[side].push_back(f);
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const int o = r_.opposite[c];
      if (o >= 0 && chart_[r_.corner_face[o]] == -1) queue.emplace_back(r_.corner_face[o], side);
    }
  };
  take(a, 0);
  if (b != a) take(b, 1);
  while (!queue.empty()) {
    const auto [f, side] = queue.front();
    queue.pop_front();
    if (chart_[f] != -1 || !can_add(f, id[side], stamp_[side], s[side])) continue;
    take(f, side);
  }
  if (pieces[1].empty()) pieces.pop_back();
  for (int f : faces) {
    if (chart_[f] != -1) continue;
    pieces.push_back({f});
    const int nid = next_chart_++;
    grow(nid, &pieces.back(), -2.0);
  }
  return pieces;
}

}  // namespace unfold::internal
