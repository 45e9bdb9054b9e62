// atlas_measure FILE.glb|.gltf [TEXCOORD_INDEX [RESOLUTION]]: measures the atlas in TEXCOORD_n
// (default 0) of every glTF mesh with the same code whoever wrote it (bench/atlas_vs_xatlas.sh
// runs it on our output and on xatlas'). Per mesh, all triangle primitives together; vertices
// welded by position and UV; charts = connected components of triangles sharing a welded edge;
// angle error and area ratio from unfold::compute_metrics; packing efficiency = UV area of the
// triangles (the square [0,1]^2 has area 1); texel-density spread = max / min over charts of
// sqrt(UV area / 3D area) (texels per unit surface length, up to the resolution) in one mesh's
// atlas, the largest over the meshes; min gap = the
// smallest distance between triangles of different charts, in texels of RESOLUTION (default
// 1024; only gaps under kGapCap are seen). Prints one JSON line: face-weighted means over the
// meshes, charts and triangles summed, the largest spread and the smallest gap.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "model.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/layout_defects.h"
#include "unfold/metrics.h"

using namespace unfold;
using namespace unfold::gltf;

namespace {

std::vector<uint32_t> triangles(const tinygltf::Model& model, const tinygltf::Primitive& prim, int count) {
  std::vector<uint32_t> order;
  if (prim.indices >= 0) {
    AccessorData idx;
    if (!read_accessor(model, prim.indices, "indices", &idx).ok()) return {};
    for (int i = 0; i < idx.count; ++i) order.push_back(idx.get_uint(i, 0));
  } else {
    order.resize(count);
    std::iota(order.begin(), order.end(), 0u);
  }
  std::vector<uint32_t> out;
  auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (a != b && b != c && a != c) out.insert(out.end(), {a, b, c});
  };
  const std::size_t n = order.size();
  if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
    for (std::size_t i = 0; i + 2 < n; i += 3) add(order[i], order[i + 1], order[i + 2]);
  } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (std::size_t i = 0; i + 2 < n; ++i)
      i % 2 ? add(order[i + 1], order[i], order[i + 2]) : add(order[i], order[i + 1], order[i + 2]);
  } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (std::size_t i = 1; i + 1 < n; ++i) add(order[0], order[i], order[i + 1]);
  }
  return out;
}

int root(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

// Gaps at least this wide (texels) are all the same to the check: the padding is at most 64
// and the bench pads 1 to 4.
constexpr double kGapCap = 8;

double orient(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// The smallest distance (texels, capped at kGapCap) between triangles of different charts:
// triangles binned by their bounding boxes grown by the cap, pairs sharing a bin compared.
double min_chart_gap(const PolygonMesh& pm, const std::vector<Vec2d>& uv, const std::vector<int>& chart,
                     double resolution) {
  const int nf = static_cast<int>(pm.num_faces());
  const int cells = std::max(1, static_cast<int>(resolution / kGapCap));
  const double cell = resolution / cells;
  std::vector<std::vector<int>> bins(static_cast<std::size_t>(cells) * cells);
  std::vector<std::array<Vec2d, 3>> tri(nf);
  for (int f = 0; f < nf; ++f) {
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (int k = 0; k < 3; ++k) {
      const Vec2d& q = uv[pm.face_indices[3 * f + k]];
      tri[f][k] = {q[0] * resolution, q[1] * resolution};
      for (int d = 0; d < 2; ++d) lo[d] = std::min(lo[d], tri[f][k][d]), hi[d] = std::max(hi[d], tri[f][k][d]);
    }
    auto bin = [&](double x) { return std::clamp(static_cast<int>(std::floor(x / cell)), 0, cells - 1); };
    for (int i = bin(lo[0] - kGapCap); i <= bin(hi[0] + kGapCap); ++i)
      for (int j = bin(lo[1] - kGapCap); j <= bin(hi[1] + kGapCap); ++j) bins[static_cast<std::size_t>(i) * cells + j].push_back(f);
  }
  double gap = kGapCap;
  for (const auto& b : bins)
    for (std::size_t x = 0; x < b.size(); ++x)
      for (std::size_t y = x + 1; y < b.size(); ++y)
        if (chart[b[x]] != chart[b[y]]) gap = std::min(gap, uv_triangle_distance(tri[b[x]], tri[b[y]]));
  return gap;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: atlas_measure FILE.glb|.gltf [TEXCOORD_INDEX]\n");
    return 2;
  }
  const std::string name = "TEXCOORD_" + std::string(argc > 2 ? argv[2] : "0");
  const double resolution = argc > 3 ? std::atof(argv[3]) : 1024;
  StatusOr<Asset> asset = read_asset(argv[1]);
  if (!asset.ok()) {
    std::fprintf(stderr, "atlas_measure: %s\n", asset.status().ToString().c_str());
    return 3;
  }
  const tinygltf::Model& model = asset->impl().model;
  long faces = 0, charts = 0, flipped = 0, overlapping = 0, missing = 0;
  double angle = 0, area_ratio = 0, efficiency = 0;
  double spread = 0, gap = kGapCap;
  for (const auto& mesh : model.meshes) {
    PolygonMesh pm;
    std::vector<Vec2d> uv;
    std::map<std::array<double, 5>, int> weld;
    double uv_area = 0;
    for (const auto& prim : mesh.primitives) {
      if (!prim.attributes.count("POSITION")) continue;
      AccessorData pos, tc;
      if (!read_accessor(model, prim.attributes.at("POSITION"), "POSITION", &pos).ok()) continue;
      const std::vector<uint32_t> tri = triangles(model, prim, pos.count);
      if (tri.empty()) continue;
      if (!prim.attributes.count(name) || !read_accessor(model, prim.attributes.at(name), name, &tc).ok()) {
        missing += static_cast<long>(tri.size() / 3);
        continue;
      }
      std::vector<int> id(pos.count, -1);
      for (uint32_t v : tri) {
        if (id[v] >= 0) continue;
        // glTF v runs from the top: flip to the usual orientation.
        const std::array<double, 5> key = {pos.get(v, 0), pos.get(v, 1), pos.get(v, 2), tc.get(v, 0), 1.0 - tc.get(v, 1)};
        auto [it, inserted] = weld.emplace(key, static_cast<int>(pm.positions.size()));
        if (inserted) {
          pm.positions.push_back({key[0], key[1], key[2]});
          uv.push_back({key[3], key[4]});
        }
        id[v] = it->second;
      }
      for (std::size_t t = 0; t + 2 < tri.size(); t += 3) {
        const int a = id[tri[t]], b = id[tri[t + 1]], c = id[tri[t + 2]];
        if (a == b || b == c || a == c) continue;
        pm.add_face({a, b, c});
        uv_area += 0.5 * std::abs(orient(uv[a], uv[b], uv[c]));
      }
    }
    const int nf = static_cast<int>(pm.num_faces());
    if (nf == 0) continue;
    // Charts: triangles joined across welded edges.
    std::vector<int> parent(nf);
    std::iota(parent.begin(), parent.end(), 0);
    std::map<std::pair<int, int>, int> edge_face;
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        int a = pm.face_indices[3 * f + k], b = pm.face_indices[3 * f + (k + 1) % 3];
        if (a > b) std::swap(a, b);
        auto [it, inserted] = edge_face.emplace(std::make_pair(a, b), f);
        if (!inserted) parent[root(parent, f)] = root(parent, it->second);
      }
    for (int f = 0; f < nf; ++f) charts += root(parent, f) == f;
    // Per chart: UV and 3D area, for its texel density.
    std::vector<int> chart(nf);
    std::map<int, std::array<double, 2>> chart_area;
    for (int f = 0; f < nf; ++f) {
      chart[f] = root(parent, f);
      const int* v = &pm.face_indices[3 * f];
      const Vec3d& p = pm.positions[v[0]];
      const Vec3d e1{pm.positions[v[1]][0] - p[0], pm.positions[v[1]][1] - p[1], pm.positions[v[1]][2] - p[2]};
      const Vec3d e2{pm.positions[v[2]][0] - p[0], pm.positions[v[2]][1] - p[1], pm.positions[v[2]][2] - p[2]};
      const double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2], nz = e1[0] * e2[1] - e1[1] * e2[0];
      auto& a = chart_area[chart[f]];
      a[0] += 0.5 * std::abs(orient(uv[v[0]], uv[v[1]], uv[v[2]]));
      a[1] += 0.5 * std::sqrt(nx * nx + ny * ny + nz * nz);
    }
    double density_min = std::numeric_limits<double>::infinity(), density_max = 0;
    for (const auto& [c, a] : chart_area) {
      if (!(a[0] > 0 && a[1] > 0)) continue;
      const double density = std::sqrt(a[0] / a[1]);
      density_min = std::min(density_min, density), density_max = std::max(density_max, density);
    }
    if (density_max > 0) spread = std::max(spread, density_max / density_min);
    gap = std::min(gap, min_chart_gap(pm, uv, chart, resolution));
    // (UVs read from 32-bit floats in [0,1]: penetrations within their rounding are touching.)
    const Metrics m = compute_metrics(pm, uv, 0x1p-24);
    faces += nf;
    angle += m.angle_error_mean_rad * nf;
    area_ratio += m.area_ratio_mean * nf;
    efficiency += uv_area * nf;
    flipped += m.flipped_faces;
    overlapping += m.overlapping_faces;
  }
  const double w = faces > 0 ? static_cast<double>(faces) : 1.0;
  std::printf(
      "{\"file\": \"%s\", \"triangles\": %ld, \"without_uv\": %ld, \"charts\": %ld, \"angle_error_mean_rad\": %.6f, "
      "\"area_ratio_mean\": %.6f, \"packing_efficiency\": %.6f, \"texel_density_spread\": %.4f, "
      "\"min_gap_texels\": %.3f, \"flipped_faces\": %ld, \"overlapping_faces\": %ld}\n",
      argv[1], faces, missing, charts, angle / w, area_ratio / w, efficiency / w,
      spread, gap, flipped, overlapping);
  return 0;
}
