// Charting (atlas.h, stage 2): region growing into disc charts, see charts.h.
#include "charts.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <queue>
#include <unordered_map>
#include <utility>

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

void ChartGrower::grow(int chart, std::vector<int>* members, double cos_cone) {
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
  while (!queue.empty()) {
    const int g = queue.top().second;
    queue.pop();
    if (chart_[g] != -1) continue;
    if (dot(normal_[g], n) < cos_cone) continue;
    if (!can_add(g, chart, stamp_[0], s)) continue;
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
      grow(id, &charts.back(), cos_cone);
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
