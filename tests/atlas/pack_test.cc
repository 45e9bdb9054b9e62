// The packing stage (solver/src/atlas/pack.h) and what it promises the atlas: a packing
// efficiency that does not fall below the floor measured on the in-repository closed meshes
// (a tripwire, not a timing), charts that never overlap and keep `padding` texels between them
// and to the border (checked by exact triangle distances, not by the packer's raster), and a
// texel-density spread that is max / min of sqrt(packed UV area / 3D area) over the charts.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "../corpus.h"
#include "atlas/charts.h"
#include "atlas/cut_for_packing.h"
#include "atlas/pack.h"
#include "mesh/repair.h"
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
// not a benchmark; the packer before them gave 0.508, 0.535, 0.617, 0.568, 0.637, 0.394, and
// before irregular charts were cut for packing 0.528, 0.535, 0.618, 0.592, 0.637, 0.401).
// Charts and gaps are checked on the same atlases by atlas_test.
TEST(Packing, EfficiencyDoesNotRegressOnClosedMeshes) {
  const std::map<std::string, double> measured = {
      {"bob_small.ply", 0.5983}, {"double-torus.obj", 0.5347}, {"fox.ply", 0.6182},
      {"icosphere.obj", 0.7481}, {"spot.obj", 0.6778},         {"torus.obj", 0.5037},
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

bool small_tests() {
  const char* v = std::getenv("UNFOLD_SMALL_TESTS");
  return v != nullptr && std::string(v) != "" && std::string(v) != "0";
}

// The smallest bounding box over 1/4 degree turns: the minimum-area rectangle to 1e-4, found
// without the packer's rotating calipers.
double brute_force_rect_area(const std::vector<Vec2d>& p) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 360; ++k) {
    const double t = M_PI * k / 720, c = std::cos(t), s = std::sin(t);
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (const Vec2d& q : p) {
      const double x = c * q[0] + s * q[1], y = -s * q[0] + c * q[1];
      lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x), lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
    }
    best = std::min(best, (hi[0] - lo[0]) * (hi[1] - lo[1]));
  }
  return best;
}

// A flat chart of the plane z = 0 laid out as it lies (its UVs its x, y): a grid of `ni` x `nj`
// quads, each two triangles, at the points at(i, j).
struct FlatChart {
  internal::RepairedMesh r;
  internal::ChartLayout layout;
};
template <typename At>
FlatChart flat_chart(int ni, int nj, const At& at) {
  PolygonMesh m;
  for (int j = 0; j <= nj; ++j)
    for (int i = 0; i <= ni; ++i) {
      const Vec2d p = at(i, j);
      m.positions.push_back({p[0], p[1], 0});
    }
  auto v = [&](int i, int j) { return j * (ni + 1) + i; };
  for (int j = 0; j < nj; ++j)
    for (int i = 0; i < ni; ++i) {
      m.add_face({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      m.add_face({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  StatusOr<internal::RepairedMesh> r = internal::repair_mesh(m);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  FlatChart out{std::move(r).value(), {}};
  const PolygonMesh& rm = out.r.mesh;
  for (std::size_t f = 0; f < rm.num_faces(); ++f) out.layout.faces.push_back(static_cast<int>(f));
  out.layout.corners = rm.face_indices;
  for (std::size_t k = 0; k < rm.positions.size(); ++k) {
    out.layout.vertices.push_back(static_cast<int>(k));
    out.layout.uv.push_back({rm.positions[k][0], rm.positions[k][1]});
  }
  return out;
}

// A half annulus (radii 1 and 2: it fills 0.59 of its 4 x 2 rectangle) is cut into pieces that
// are discs, cover it once, keep its layout (moved and scaled to their 3D area only) and whose
// rectangles, measured here without the packer's calipers, add up to less; a rectangle is not cut.
TEST(CutForPacking, HalfAnnulusIsCutRectangleIsNot) {
  FlatChart half = flat_chart(48, 4, [](int i, int j) {
    const double t = M_PI * i / 48, rho = 1 + 0.25 * j;
    return Vec2d{rho * std::cos(t), rho * std::sin(t)};
  });
  const internal::ChartLayout& c = half.layout;
  EXPECT_NEAR(internal::rectangularity(half.r, c), 0.5 * M_PI * 3 / 8, 0.01);
  const internal::RectangularCut cut = internal::best_rectangular_cut(half.r, c);
  ASSERT_GE(cut.pieces.size(), 2u);
  EXPECT_NEAR(cut.chart_rect_area, brute_force_rect_area(c.uv), 1e-3);
  internal::ChartGrower grower(half.r);
  std::vector<int> covered(c.faces.size(), 0);
  double pieces_rect = 0;
  const std::vector<internal::ChartLayout> layouts = internal::cut_layouts(half.r, grower.face_areas(), c, cut);
  ASSERT_EQ(layouts.size(), cut.pieces.size());
  for (std::size_t p = 0; p < cut.pieces.size(); ++p) {
    std::vector<int> faces;
    for (int i : cut.pieces[p]) ++covered[i], faces.push_back(c.faces[i]);
    EXPECT_TRUE(grower.is_disc(faces)) << "piece " << p;
    const internal::ChartLayout& l = layouts[p];
    EXPECT_EQ(l.faces, faces);
    pieces_rect += brute_force_rect_area(l.uv);
    // Its layout: the chart's, scaled by one factor (1 here: flat, laid out at its own size).
    double uv_area = 0;
    for (std::size_t f = 0; f < l.faces.size(); ++f) {
      const Vec2d &a = l.uv[l.corners[3 * f]], &b = l.uv[l.corners[3 * f + 1]], &d = l.uv[l.corners[3 * f + 2]];
      uv_area += 0.5 * std::abs(orient(a, b, d));
      for (int k = 0; k < 3; ++k) {
        const Vec3d& x = half.r.mesh.positions[l.vertices[l.corners[3 * f + k]]];
        EXPECT_NEAR(l.uv[l.corners[3 * f + k]][0], x[0], 1e-9);
        EXPECT_NEAR(l.uv[l.corners[3 * f + k]][1], x[1], 1e-9);
      }
    }
    EXPECT_NEAR(uv_area, l.area_3d, 1e-9);
  }
  for (int n : covered) EXPECT_EQ(n, 1);
  EXPECT_NEAR(pieces_rect, cut.rect_area, 1e-3 * cut.chart_rect_area);
  EXPECT_LT(pieces_rect, 0.9 * cut.chart_rect_area);

  FlatChart plate = flat_chart(16, 4, [](int i, int j) { return Vec2d{0.5 * i, 0.25 * j}; });
  EXPECT_NEAR(internal::rectangularity(plate.r, plate.layout), 1.0, 1e-9);
  EXPECT_TRUE(internal::best_rectangular_cut(plate.r, plate.layout).pieces.empty());
}

// bench/atlas_vs_xatlas.sh's settings (padding 1, xatlas' resolution on the mesh) on the closed
// meshes of few large, irregular charts where the packing stayed below xatlas': it must now
// reach xatlas' efficiency (there, measured on its written files; 0.345, 0.520 and 0.549 before
// the irregular charts were cut), recomputed here from the atlas' UVs, with fewer charts than it.
TEST(Packing, IrregularChartsAreCutToPackAtLeastAsXatlas) {
  struct Case {
    const char* name;
    int resolution;
    double xatlas_efficiency;
    int xatlas_charts;
  };
  const Case cases[] = {{"torus.obj", 1379, 0.415, 13}, {"bob_small.ply", 1174, 0.572, 15},
                        {"double-torus.obj", 1174, 0.573, 20}};
  ParameterizeOptions options;
  ASSERT_TRUE(apply_preset("abf_like", &options).ok());
  for (const Case& k : cases) {
    StatusOr<io::MeshFile> file = io::read_mesh_file((corpus::in_repo_root() / "closed" / k.name).string());
    ASSERT_TRUE(file.ok()) << file.status().ToString();
    if (small_tests() && file->mesh.num_faces() > 3000) continue;  // (sanitizers: bob_small only)
    AtlasOptions atlas_options;
    atlas_options.packing.padding = 1;
    atlas_options.packing.resolution = k.resolution;
    StatusOr<Atlas> atlas = parameterize_atlas(file->mesh, options, atlas_options);
    ASSERT_TRUE(atlas.ok()) << k.name << ": " << atlas.status().ToString();
    const PolygonMesh& m = file->mesh;
    double uv_area = 0;
    for (std::size_t f = 0; f < m.num_faces(); ++f) {
      const int* c = atlas->corner_uv.data() + m.face_offsets[f];
      for (int j = 1; j + 1 < m.face_size(f); ++j)
        uv_area += 0.5 * std::abs(orient(atlas->uv[c[0]], atlas->uv[c[j]], atlas->uv[c[j + 1]]));
    }
    std::printf("%s: packing efficiency %.4f (recomputed %.4f), %d charts\n", k.name, atlas->packing_efficiency,
                uv_area, atlas->charts);
    EXPECT_NEAR(uv_area, atlas->packing_efficiency, 1e-3) << k.name;
    EXPECT_GE(uv_area, k.xatlas_efficiency) << k.name;
    EXPECT_LT(atlas->charts, k.xatlas_charts) << k.name;
    EXPECT_EQ(atlas->metrics.overlapping_faces, 0) << k.name;
    EXPECT_EQ(atlas->metrics.flipped_faces, 0) << k.name;
    EXPECT_LT(atlas->texel_density_spread, 1.01) << k.name;
  }
}

}  // namespace
}  // namespace unfold
