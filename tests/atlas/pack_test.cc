// The packing stage (solver/src/atlas/pack.h) and what it promises the atlas: a packing
// efficiency that does not fall below the floor measured on the in-repository closed meshes
// (a tripwire, not a timing), charts that never overlap and keep `padding` texels between them
// and to the border (checked by exact triangle distances, not by the packer's raster), and a
// texel-density spread that is max / min of sqrt(packed UV area / 3D area) over the charts.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "../corpus.h"
#include "atlas/pack.h"
#include "unfold/atlas.h"
#include "unfold/layout_defects.h"
#include "unfold/io/mesh_io.h"

namespace unfold {
namespace {

using Triangle = std::array<Vec2d, 3>;

double orient(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

bool inside(const Vec2d& p, const Triangle& t) {
  const double a = orient(t[0], t[1], p), b = orient(t[1], t[2], p), c = orient(t[2], t[0], p);
  return (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
}

struct Gaps {
  double between_charts = std::numeric_limits<double>::infinity();  // texels
  double to_border = std::numeric_limits<double>::infinity();       // texels
};

// Per chart its triangles in texels: the smallest distance between two charts (all pairs of
// triangles whose boxes come within `limit` texels) and to the atlas' border.
Gaps measure_gaps(const std::vector<std::vector<Triangle>>& charts, double resolution, double limit) {
  Gaps g;
  struct Box {
    double lo[2], hi[2];
  };
  std::vector<std::vector<Box>> boxes(charts.size());
  for (std::size_t c = 0; c < charts.size(); ++c)
    for (const Triangle& t : charts[c]) {
      Box b{{1e300, 1e300}, {-1e300, -1e300}};
      for (const Vec2d& p : t)
        for (int d = 0; d < 2; ++d) {
          b.lo[d] = std::min(b.lo[d], p[d]), b.hi[d] = std::max(b.hi[d], p[d]);
          g.to_border = std::min({g.to_border, p[d], resolution - p[d]});
        }
      boxes[c].push_back(b);
    }
  for (std::size_t a = 0; a < charts.size(); ++a)
    for (std::size_t b = a + 1; b < charts.size(); ++b)
      for (std::size_t i = 0; i < charts[a].size(); ++i)
        for (std::size_t j = 0; j < charts[b].size(); ++j) {
          const Box &p = boxes[a][i], &q = boxes[b][j];
          if (p.lo[0] > q.hi[0] + limit || q.lo[0] > p.hi[0] + limit || p.lo[1] > q.hi[1] + limit ||
              q.lo[1] > p.hi[1] + limit)
            continue;
          g.between_charts = std::min(g.between_charts, uv_triangle_distance(charts[a][i], charts[b][j]));
        }
  return g;
}

// A chart: a regular polygon of n sides and radius r (a triangle fan), or an annulus sector.
internal::PackChart polygon_chart(int n, double r, double stretch) {
  internal::PackChart c;
  c.uv.push_back({0, 0});
  for (int k = 0; k < n; ++k) c.uv.push_back({stretch * r * std::cos(2 * M_PI * k / n), r * std::sin(2 * M_PI * k / n)});
  for (int k = 0; k < n; ++k) c.triangles.push_back({0, 1 + k, 1 + (k + 1) % n});
  return c;
}

internal::PackChart ring_chart(double inner, double outer, double sweep, int segments) {
  internal::PackChart c;
  for (int i = 0; i <= segments; ++i) {
    const double t = sweep * i / segments;
    c.uv.push_back({inner * std::cos(t), inner * std::sin(t)});
    c.uv.push_back({outer * std::cos(t), outer * std::sin(t)});
  }
  for (int i = 0; i < segments; ++i) {
    c.triangles.push_back({2 * i, 2 * i + 1, 2 * i + 3});
    c.triangles.push_back({2 * i, 2 * i + 3, 2 * i + 2});
  }
  return c;
}

// Charts of many shapes and sizes (rings with holes, needles, polygons), deterministic.
std::vector<internal::PackChart> mixed_charts() {
  std::vector<internal::PackChart> charts;
  for (int i = 0; i < 40; ++i) {
    const double size = 0.2 + 0.8 * ((i * 37) % 23) / 22.0;
    switch (i % 4) {
      case 0: charts.push_back(ring_chart(0.6 * size, size, 1.5 + 0.1 * i, 24)); break;
      case 1: charts.push_back(polygon_chart(3 + i % 5, size, 1)); break;
      case 2: charts.push_back(polygon_chart(4, 0.1 * size, 8)); break;  // a needle
      default: charts.push_back(polygon_chart(12, 0.5 * size, 1.7)); break;
    }
  }
  return charts;
}

TEST(Packing, ChartsNeverOverlapAndKeepTheirPadding) {
  const std::vector<internal::PackChart> charts = mixed_charts();
  for (int padding : {0, 1, 3, 8}) {
    PackingOptions options;
    options.resolution = 256;
    options.padding = padding;
    StatusOr<internal::PackResult> packed = internal::pack_charts(charts, options);
    ASSERT_TRUE(packed.ok()) << packed.status().ToString();
    ASSERT_EQ(packed->padding, padding) << "the padding was reduced";
    EXPECT_GE(packed->fit_scale, 1.0);
    std::vector<std::vector<Triangle>> texel(charts.size());
    for (std::size_t c = 0; c < charts.size(); ++c)
      for (const auto& t : charts[c].triangles) {
        Triangle tri;
        for (int k = 0; k < 3; ++k) tri[k] = {packed->uv[c][t[k]][0] * 256, packed->uv[c][t[k]][1] * 256};
        texel[c].push_back(tri);
      }
    const Gaps g = measure_gaps(texel, 256, padding + 1);
    // (Padding 0: charts may touch, never overlap; the rounding of a coordinate is 1e-12 texels.)
    if (padding == 0)
      EXPECT_GE(g.between_charts, 0) << "padding 0";
    else
      EXPECT_GE(g.between_charts, padding - 1e-9) << "padding " << padding;
    EXPECT_GE(g.to_border, padding - 1e-9) << "padding " << padding;
    if (padding == 0) {
      // Overlap, not touching: no triangle's centroid inside another chart's triangle.
      int overlaps = 0;
      for (std::size_t a = 0; a < texel.size(); ++a)
        for (const Triangle& s : texel[a]) {
          const Vec2d centroid{(s[0][0] + s[1][0] + s[2][0]) / 3, (s[0][1] + s[1][1] + s[2][1]) / 3};
          for (std::size_t b = 0; b < texel.size(); ++b)
            if (b != a)
              for (const Triangle& t : texel[b]) overlaps += inside(centroid, t);
        }
      EXPECT_EQ(overlaps, 0);
    }
  }
}

// Two unit squares with the same layout, one standing for four times the surface of the other:
// at one texel scale both get the same UV area, so their texels per unit surface length differ
// by sqrt(4) = 2. A chart without a 3D area does not count.
TEST(Packing, TexelDensitySpreadOfAHandBuiltCase) {
  auto square = [](double area_3d) {
    internal::PackChart c;
    c.uv = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    c.triangles = {{0, 1, 2}, {0, 2, 3}};
    c.area_3d = area_3d;
    return c;
  };
  PackingOptions options;
  options.resolution = 128;
  options.padding = 2;
  StatusOr<internal::PackResult> packed = internal::pack_charts({square(1), square(4), square(0)}, options);
  ASSERT_TRUE(packed.ok()) << packed.status().ToString();
  EXPECT_NEAR(packed->texel_density_spread, 2.0, 1e-9);
  // The same from the packed UVs: density = sqrt(UV area / 3D area).
  auto uv_area = [&](int c) {
    double a = 0;
    for (const auto& t : std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}})
      a += 0.5 * std::abs(orient(packed->uv[c][t[0]], packed->uv[c][t[1]], packed->uv[c][t[2]]));
    return a;
  };
  EXPECT_NEAR(std::sqrt(uv_area(0) / 1) / std::sqrt(uv_area(1) / 4), 2.0, 1e-9);
  // Without any 3D area there is no spread to give.
  StatusOr<internal::PackResult> unknown = internal::pack_charts({square(0), square(0)}, options);
  ASSERT_TRUE(unknown.ok());
  EXPECT_EQ(unknown->texel_density_spread, 0);
}

// The packing efficiency of the closed meshes of tests/data at the default options, against the
// figures measured when this floor was set (x 0.98: a tripwire for a regression of the packer,
// not a benchmark; the packer before them gave 0.508, 0.535, 0.617, 0.568, 0.637, 0.394).
// Charts and gaps are checked on the same atlases by atlas_test.
TEST(Packing, EfficiencyDoesNotRegressOnClosedMeshes) {
  const std::map<std::string, double> measured = {
      {"bob_small.ply", 0.5284}, {"double-torus.obj", 0.5347}, {"fox.ply", 0.6182},
      {"icosphere.obj", 0.5915}, {"spot.obj", 0.6371},         {"torus.obj", 0.4006},
  };
  ParameterizeOptions options;
  ASSERT_TRUE(apply_preset("abf_like", &options).ok());
  for (const auto& [name, floor] : measured) {
    StatusOr<io::MeshFile> file = io::read_mesh_file((corpus::in_repo_root() / "closed" / name).string());
    ASSERT_TRUE(file.ok()) << file.status().ToString();
    StatusOr<Atlas> atlas = parameterize_atlas(file->mesh, options, AtlasOptions{});
    ASSERT_TRUE(atlas.ok()) << name << ": " << atlas.status().ToString();
    std::printf("%s: packing efficiency %.4f, texel-density spread %.4f, %d charts\n", name.c_str(),
                atlas->packing_efficiency, atlas->texel_density_spread, atlas->charts);
    EXPECT_GE(atlas->packing_efficiency, 0.98 * floor) << name;
    EXPECT_GE(atlas->texel_density_spread, 1.0) << name;
  }
}

}  // namespace
}  // namespace unfold
