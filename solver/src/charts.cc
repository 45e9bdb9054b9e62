// Charting (atlas.h, stage 2): region growing into disc charts, see charts.h.
#include "charts.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <queue>
#include <unordered_map>
#include <utility>

#include "trace.h"

namespace unfold::internal {
namespace {

double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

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
  while (!queue.empty()) {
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
  long half_edges = 0, boundary = 0;
  for (int f : faces) {
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      vertices.emplace(m.face_indices[c], 1);
      ++half_edges;
      if (r_.opposite[c] < 0) {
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

std::vector<std::vector<int>> ChartGrower::segment(const ChartingParams& params) {
  const PolygonMesh& m = r_.mesh;
  const int nf = static_cast<int>(m.num_faces());
  const double cos_cone = std::cos(params.cone_deg * M_PI / 180);
  const double cos_relaxed = std::cos(params.relaxed_cone_deg * M_PI / 180);
  std::fill(chart_.begin(), chart_.end(), -1);
  std::vector<std::vector<int>> charts;
  std::vector<int> component(nf, -1);
  std::vector<int> comp;
  for (int seed = 0; seed < nf; ++seed) {
    if (component[seed] >= 0) continue;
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

std::vector<int> ChartMerges::faces(int node) const {
  std::vector<int> out, stack{node};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (children[n][0] < 0) {
      out.insert(out.end(), leaf_faces[n].begin(), leaf_faces[n].end());
    } else {
      stack.push_back(children[n][1]);
      stack.push_back(children[n][0]);
    }
  }
  return out;
}

ChartMerges ChartGrower::merge(std::vector<std::vector<int>> charts, const MergeParams& params,
                               const std::function<bool(int, const std::vector<int>&)>& verify) const {
  const PolygonMesh& m = r_.mesh;
  const int nf = static_cast<int>(m.num_faces()), nv = static_cast<int>(m.num_vertices());
  const int n0 = static_cast<int>(charts.size());
  ChartMerges out;
  out.children.assign(n0, {-1, -1});
  // Union-find over nodes: a face's chart is the root above its leaf.
  std::vector<int> parent(n0), leaf_of(nf, -1);
  for (int k = 0; k < n0; ++k) {
    parent[k] = k;
    for (int f : charts[k]) leaf_of[f] = k;
  }
  auto find = [&](int k) {
    int root = k;
    while (parent[root] != root) root = parent[root];
    while (parent[k] != root) k = std::exchange(parent[k], root);
    return root;
  };
  auto chart_of = [&](int f) { return leaf_of[f] < 0 ? -1 : find(leaf_of[f]); };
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
    const Vec3d& b = m.positions[m.face_indices[next_corner(m, r_.corner_face, c)]];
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
  };
  std::vector<Node> node(n0);
  for (int k = 0; k < n0; ++k) node[k].faces = static_cast<int>(charts[k].size());
  for (int f = 0; f < nf; ++f) {
    const int a = chart_of(f);
    if (a < 0) continue;
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const int o = r_.opposite[c];
      const int b = o >= 0 ? chart_of(r_.corner_face[o]) : -1;
      if (b == a) continue;
      const double len = edge_length(c);
      node[a].perimeter += len;
      if (b >= 0) {
        Shared& s = node[a].next[b];
        s.length += len;
        s.edges += 1;
      }
    }
  }
  // Interior curvature of the grown charts.
  for (int v = 0; v < nv; ++v) {
    if (defect_[v] == 0 || vf_begin[v] == vf_begin[v + 1]) continue;
    const int a = chart_of(vf[vf_begin[v]]);
    bool inside = a >= 0;
    for (int i = vf_begin[v]; i < vf_begin[v + 1] && inside; ++i) inside = chart_of(vf[i]) == a;
    if (inside) node[a].curvature += defect_[v];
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
  std::vector<int> seen(nv, -1);
  int trial = 0, reject_disc = 0, reject_curv = 0, reject_verify = 0;
  long verified = 0;
  auto faces_of = [&](int top) {
    std::vector<int> faces, stack{top};
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      if (out.children[k][0] < 0) {
        faces.insert(faces.end(), charts[k].begin(), charts[k].end());
      } else {
        stack.push_back(out.children[k][0]);
        stack.push_back(out.children[k][1]);
      }
    }
    return faces;
  };
  while (!queue.empty()) {
    const Candidate cand = queue.top();
    queue.pop();
    if (!node[cand.a].alive || !node[cand.b].alive) continue;
    const int small = node[cand.a].faces <= node[cand.b].faces ? cand.a : cand.b;
    const int large = small == cand.a ? cand.b : cand.a;
    const Shared shared = node[small].next.at(large);
    if (node[small].faces > params.max_smaller_fraction * (node[small].faces + node[large].faces)) continue;
    // The union is a disc when the shared edges form one path and the charts meet nowhere else:
    // shared vertices = shared edges + 1. Vertices inside the union add their curvature.
    ++trial;
    int shared_vertices = 0;
    double curvature = node[small].curvature + node[large].curvature;
    const std::vector<int> small_faces = faces_of(small);
    for (int f : small_faces)
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
        const int v = m.face_indices[c];
        if (seen[v] == trial) continue;
        seen[v] = trial;
        bool touches = false, inside = true;
        for (int i = vf_begin[v]; i < vf_begin[v + 1]; ++i) {
          const int g = chart_of(vf[i]);
          touches |= g == large;
          inside &= g == large || g == small;
        }
        if (!touches) continue;
        ++shared_vertices;
        if (inside) curvature += defect_[v];
      }
    if (shared_vertices != shared.edges + 1) { ++reject_disc; continue; }
    if (curvature > params.curvature_budget) { ++reject_curv; continue; }
    if (verify) {
      const long size = node[small].faces + node[large].faces;
      if (params.max_verified_faces > 0 && verified + size > params.max_verified_faces) break;
      verified += size;
      std::vector<int> both = faces_of(large);
      both.insert(both.end(), small_faces.begin(), small_faces.end());
      if (!verify(static_cast<int>(node.size()), both)) {
        ++reject_verify;
        continue;
      }
    }
    // Merge into a new node.
    const int id = static_cast<int>(node.size());
    node.emplace_back();
    parent.push_back(id);
    parent[small] = parent[large] = id;
    out.children.push_back({large, small});
    Node& merged = node.back();
    merged.faces = node[small].faces + node[large].faces;
    merged.perimeter = node[small].perimeter + node[large].perimeter - 2 * shared.length;
    merged.curvature = curvature;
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
    std::fprintf(stderr, "[unfold] merge: %d charts, %d trials, %d merges, rejected %d disc %d curvature %d verify -> %zu roots\n",
                 n0, trial, out.merges, reject_disc, reject_curv, reject_verify, out.roots.size());
  out.leaf_faces = std::move(charts);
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
