// Repack (unfold/repack.h) checked independently of the library: the atlas of spot.obj (made by
// parameterize_atlas, as the CLI makes it), its islands scrambled (random turns, offsets that make
// them overlap), repacked; then per island a similarity fitted by the test itself (shape kept to
// 1e-6, one common scale), atlas_check.h's texel rasteriser for overlaps and gutters, the UV
// area over the square for the efficiencies, and stacks built from copies of the islands.
#include "unfold/repack.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <vector>

#include "../corpus.h"
#include "atlas_check.h"
#include "unfold/atlas.h"
#include "unfold/io/mesh_io.h"

namespace unfold {
namespace {

namespace corpus = unfold::corpus;
using atlas_test::Tri;
using atlas_test::UV;

// A mesh with a UV index per corner: the repack's input.
struct UvMesh {
  PolygonMesh mesh;
  std::vector<Vec2d> uv;
  std::vector<int> corner_uv;
  std::vector<int> island;  // per UV, as the test builds it
};

// spot.obj's atlas: UV i of the atlas is a wedge; its island is its chart.
const UvMesh& spot_atlas() {
  static const UvMesh m = [] {
    StatusOr<io::MeshFile> file = io::read_mesh_file(corpus::path("closed/spot.obj").string());
    EXPECT_TRUE(file.ok()) << file.status().ToString();
    ParameterizeOptions options;
    options.solver.max_iterations = 30;
    AtlasOptions atlas_options;
    StatusOr<Atlas> atlas = parameterize_atlas(file->mesh, options, atlas_options);
    EXPECT_TRUE(atlas.ok()) << atlas.status().ToString();
    UvMesh out;
    out.mesh = file->mesh;
    out.uv = atlas->uv;
    out.corner_uv = atlas->corner_uv;
    out.island.assign(out.uv.size(), -1);
    for (std::size_t f = 0; f < out.mesh.num_faces(); ++f) {
      for (int c = out.mesh.face_offsets[f]; c < out.mesh.face_offsets[f + 1]; ++c) {
        out.island[out.corner_uv[c]] = atlas->face_chart[f];
      }
    }
    return out;
  }();
  return m;
}

int count_islands(const UvMesh& m) {
  return 1 + *std::max_element(m.island.begin(), m.island.end());
}

// Each island turned by a random angle and moved to a random place in [0, spread]^2 (they overlap).
UvMesh scrambled(const UvMesh& in, double spread, unsigned seed) {
  UvMesh out = in;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), offset(0, spread);
  const int n = count_islands(in);
  for (int i = 0; i < n; ++i) {
    const double a = angle(rng), ox = offset(rng), oy = offset(rng);
    for (std::size_t j = 0; j < in.uv.size(); ++j) {
      if (in.island[j] != i) continue;
      const Vec2d& p = in.uv[j];
      out.uv[j] = {std::cos(a) * p[0] - std::sin(a) * p[1] + ox,
                   std::sin(a) * p[0] + std::cos(a) * p[1] + oy};
    }
  }
  return out;
}

// The test's own fit per island: the scale of the similarity from `before` to `after` and the
// largest residual relative to the island's size.
struct Fit {
  double scale = 0, residual = 0;
};
std::vector<Fit> fit_islands(const UvMesh& m, const std::vector<Vec2d>& before,
                             const std::vector<Vec2d>& after) {
  const int n = count_islands(m);
  std::vector<Fit> fits(n);
  for (int i = 0; i < n; ++i) {
    std::vector<int> idx;
    for (std::size_t j = 0; j < m.uv.size(); ++j)
      if (m.island[j] == i) idx.push_back(static_cast<int>(j));
    Vec2d pc{0, 0}, qc{0, 0};
    for (int j : idx)
      for (int a = 0; a < 2; ++a) {
        pc[a] += before[j][a] / idx.size();
        qc[a] += after[j][a] / idx.size();
      }
    double dot = 0, crs = 0, norm = 0, size = 0;
    for (int j : idx) {
      const double px = before[j][0] - pc[0], py = before[j][1] - pc[1];
      const double qx = after[j][0] - qc[0], qy = after[j][1] - qc[1];
      dot += px * qx + py * qy;
      crs += px * qy - py * qx;
      norm += px * px + py * py;
      size = std::max(size, std::hypot(px, py));
    }
    const double c = dot / norm, s = crs / norm;
    fits[i].scale = std::hypot(c, s);
    for (int j : idx) {
      const double px = before[j][0] - pc[0], py = before[j][1] - pc[1];
      const Vec2d q{c * px - s * py + qc[0], s * px + c * py + qc[1]};
      fits[i].residual =
          std::max(fits[i].residual,
                   std::hypot(q[0] - after[j][0], q[1] - after[j][1]) / (fits[i].scale * size));
    }
  }
  return fits;
}

std::vector<Tri> triangles(const UvMesh& m) {
  std::vector<Tri> tris;
  for (std::size_t f = 0; f < m.mesh.num_faces(); ++f) {
    const int* c = m.corner_uv.data() + m.mesh.face_offsets[f];
    for (int k = 1; k + 1 < m.mesh.face_size(f); ++k)
      tris.push_back({{c[0], c[k], c[k + 1]}, m.island[c[0]]});
  }
  return tris;
}

std::vector<UV> as_uv(const std::vector<Vec2d>& uv) { return {uv.begin(), uv.end()}; }

double uv_area(const UvMesh& m, const std::vector<Vec2d>& uv) {
  double area = 0;
  for (const Tri& t : triangles(m))
    area += std::abs(atlas_test::signed_area(uv[t.uv[0]], uv[t.uv[1]], uv[t.uv[2]]));
  return area;
}

TEST(Repack, ScrambledAtlasKeepsShapesAndPacksWithoutOverlap) {
  const UvMesh& atlas = spot_atlas();
  const UvMesh in = scrambled(atlas, 3.0, 7);
  RepackOptions options;
  options.packing.resolution = 512;
  options.packing.padding = 2;
  StatusOr<Repack> r = repack_uvs(in.mesh, in.uv, in.corner_uv, options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->islands, count_islands(in));
  EXPECT_EQ(r->stacks, 0);
  EXPECT_LT(r->max_shape_error, 1e-9);

  const std::vector<Fit> fits = fit_islands(in, in.uv, r->uv);
  for (std::size_t i = 0; i < fits.size(); ++i) {
    EXPECT_LT(fits[i].residual, 1e-6) << "island " << i << " changed shape";
    EXPECT_NEAR(fits[i].scale / fits[0].scale, 1.0, 1e-6)
        << "island " << i << ": not the common scale";
  }
  const atlas_test::LayoutReport layout =
      atlas_test::check_layout(as_uv(r->uv), triangles(in), options.packing.resolution, r->padding);
  EXPECT_EQ(layout.outside, 0);
  EXPECT_EQ(layout.flipped, 0) << layout.first_problem;
  EXPECT_EQ(layout.overlap_texels, 0) << layout.first_problem;
  EXPECT_EQ(layout.gutter_texels, 0) << layout.first_problem;
  EXPECT_EQ(r->padding, options.packing.padding);

  // The efficiencies, recomputed: the scattered layout over its square, the packed one over 1.
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const Vec2d& p : in.uv)
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  const double side = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  EXPECT_NEAR(r->packing_efficiency_before, uv_area(in, in.uv) / (side * side), 1e-9);
  EXPECT_NEAR(r->packing_efficiency, uv_area(in, r->uv), 1e-9);
  EXPECT_GT(r->packing_efficiency, r->packing_efficiency_before);
  EXPECT_GT(r->packing_efficiency, 0.4);
}

TEST(Repack, SameInputSameOutput) {
  const UvMesh in = scrambled(spot_atlas(), 2.0, 3);
  StatusOr<Repack> a = repack_uvs(in.mesh, in.uv, in.corner_uv, {});
  StatusOr<Repack> b = repack_uvs(in.mesh, in.uv, in.corner_uv, {});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->uv, b->uv);
}

// Two copies of the atlas's faces with their own UV indices at the same UVs: one a copy, one
// mirrored in 3D (its faces run the other way, so do its UV triangles). Every island then has
// two partners it coincides with.
UvMesh tripled(const UvMesh& in) {
  UvMesh out = in;
  const int nv = static_cast<int>(in.mesh.num_vertices()), nuv = static_cast<int>(in.uv.size());
  const int ni = count_islands(in);
  for (int copy = 1; copy <= 2; ++copy) {
    for (const Vec3d& p : in.mesh.positions)
      out.mesh.positions.push_back({copy == 2 ? -p[0] : p[0], p[1], p[2] + 3 * copy});
    for (std::size_t f = 0; f < in.mesh.num_faces(); ++f) {
      std::vector<int> face(in.mesh.face_begin(f), in.mesh.face_begin(f) + in.mesh.face_size(f));
      std::vector<int> cuv(in.corner_uv.begin() + in.mesh.face_offsets[f],
                           in.corner_uv.begin() + in.mesh.face_offsets[f + 1]);
      if (copy == 2) {
        std::reverse(face.begin(), face.end());
        std::reverse(cuv.begin(), cuv.end());
      }
      for (int& v : face) v += copy * nv;
      for (int& t : cuv) t += copy * nuv;
      out.mesh.add_face(face);
      out.corner_uv.insert(out.corner_uv.end(), cuv.begin(), cuv.end());
    }
    out.uv.insert(out.uv.end(), in.uv.begin(), in.uv.end());
    for (int i : in.island) out.island.push_back(i + copy * ni);
  }
  return out;
}

TEST(Repack, StackedIslandsStayStackedWhenKept) {
  const UvMesh base = scrambled(spot_atlas(), 1.0, 11);
  const UvMesh in = tripled(base);
  const int n = count_islands(base);
  const int nuv = static_cast<int>(base.uv.size());
  RepackOptions options;
  options.packing.resolution = 512;
  StatusOr<Repack> r = repack_uvs(in.mesh, in.uv, in.corner_uv, options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->islands, 3 * n);
  EXPECT_EQ(r->stacks, n);
  EXPECT_EQ(r->stacked_islands, 3 * n);
  for (int j = 0; j < nuv; ++j) {
    for (int copy = 1; copy <= 2; ++copy) {
      ASSERT_NEAR(r->uv[j + copy * nuv][0], r->uv[j][0], 1e-9)
          << "UV " << j << " copy " << copy << " left its stack";
      ASSERT_NEAR(r->uv[j + copy * nuv][1], r->uv[j][1], 1e-9)
          << "UV " << j << " copy " << copy << " left its stack";
    }
  }
  // The stack is packed once: the first copy alone is a valid layout, as efficient as the base.
  const atlas_test::LayoutReport layout =
      atlas_test::check_layout(as_uv(r->uv), triangles(base), 512, r->padding);
  EXPECT_EQ(layout.overlap_texels, 0) << layout.first_problem;
  EXPECT_EQ(layout.gutter_texels, 0) << layout.first_problem;
  StatusOr<Repack> single = repack_uvs(base.mesh, base.uv, base.corner_uv, options);
  ASSERT_TRUE(single.ok());
  EXPECT_NEAR(r->packing_efficiency, single->packing_efficiency, 1e-9);
}

TEST(Repack, StackedIslandsAreSeparatedWhenNotKept) {
  const UvMesh in = tripled(scrambled(spot_atlas(), 1.0, 11));
  RepackOptions options;
  options.packing.resolution = 512;
  options.keep_stacked = false;
  StatusOr<Repack> r = repack_uvs(in.mesh, in.uv, in.corner_uv, options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->stacks, count_islands(in) / 3);  // still found and counted
  const std::vector<Fit> fits = fit_islands(in, in.uv, r->uv);
  for (std::size_t i = 0; i < fits.size(); ++i) EXPECT_LT(fits[i].residual, 1e-6) << "island " << i;
  // Mirrored copies have clockwise UV triangles: only overlaps and gutters are asked of them.
  const atlas_test::LayoutReport layout =
      atlas_test::check_layout(as_uv(r->uv), triangles(in), 512, r->padding);
  EXPECT_EQ(layout.outside, 0);
  EXPECT_EQ(layout.overlap_texels, 0) << layout.first_problem;
  EXPECT_EQ(layout.gutter_texels, 0) << layout.first_problem;
}

// Two unit squares in 3D, one drawn 4 times larger in UV: texel_density makes them equal.
TEST(Repack, TexelDensityEqualisesScales) {
  UvMesh m;
  m.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                      {2, 0, 0}, {3, 0, 0}, {3, 1, 0}, {2, 1, 0}};
  m.mesh.add_face({0, 1, 2, 3});
  m.mesh.add_face({4, 5, 6, 7});
  m.uv = {{0, 0}, {0.1, 0}, {0.1, 0.1}, {0, 0.1}, {0.5, 0.5}, {0.9, 0.5}, {0.9, 0.9}, {0.5, 0.9}};
  m.corner_uv = {0, 1, 2, 3, 4, 5, 6, 7};
  m.island = {0, 0, 0, 0, 1, 1, 1, 1};
  RepackOptions options;
  options.packing.padding = 0;
  options.scale = RepackOptions::Scale::kTexelDensity;
  StatusOr<Repack> r = repack_uvs(m.mesh, m.uv, m.corner_uv, options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const std::vector<Fit> fits = fit_islands(m, m.uv, r->uv);
  EXPECT_NEAR(fits[0].scale / fits[1].scale, 4.0, 1e-6);
  EXPECT_LT(fits[0].residual, 1e-6);
  options.scale = RepackOptions::Scale::kCommon;
  r = repack_uvs(m.mesh, m.uv, m.corner_uv, options);
  ASSERT_TRUE(r.ok());
  const std::vector<Fit> common = fit_islands(m, m.uv, r->uv);
  EXPECT_NEAR(common[0].scale / common[1].scale, 1.0, 1e-6);
}

// Islands without area (all corners on one UV, or on one line) are packed too, and two of them
// on the same point stack.
TEST(Repack, DegenerateIslandsArePlacedInTheSquare) {
  UvMesh m;
  m.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 0, 0}, {6, 0, 0},
                      {5, 1, 0}, {9, 0, 0}, {9, 1, 0}, {9, 0, 1}};
  m.mesh.add_face({0, 1, 2});
  m.mesh.add_face({3, 4, 5});
  m.mesh.add_face({6, 7, 8});
  m.mesh.add_face({6, 8, 7});
  m.uv = {{0.1, 0.1}, {0.6, 0.1}, {0.1, 0.6}, {0.7, 0.7}, {0.7, 0.7}, {0.7, 0.7},
          {0.2, 0.9}, {0.5, 0.9}, {0.9, 0.9}, {0.7, 0.7}, {0.7, 0.7}, {0.7, 0.7}};
  m.corner_uv = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  StatusOr<Repack> r = repack_uvs(m.mesh, m.uv, m.corner_uv, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->islands, 4);
  EXPECT_EQ(r->stacks, 1);
  for (const Vec2d& p : r->uv) {
    EXPECT_TRUE(std::isfinite(p[0]) && std::isfinite(p[1]) && p[0] >= 0 && p[0] <= 1 && p[1] >= 0 &&
                p[1] <= 1)
        << p[0] << " " << p[1];
  }
}

TEST(Repack, CornerWithoutUvIsAnInvalidMesh) {
  UvMesh m;
  m.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.mesh.add_face({0, 1, 2});
  m.uv = {{0, 0}, {1, 0}};
  m.corner_uv = {0, 1, -1};
  StatusOr<Repack> r = repack_uvs(m.mesh, m.uv, m.corner_uv, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidMesh);
  RepackOptions bad;
  bad.packing.padding = 65;
  m.corner_uv = {0, 1, 1};
  EXPECT_EQ(repack_uvs(m.mesh, m.uv, m.corner_uv, bad).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace unfold
