// Quad meshes of the corpus's quad/ (tests/corpus.h) through the native quad structure (method.md §1): the
// discs parameterize with zero flips and stats matching an independent recomputation; the
// closed / multi-boundary ones are refused cleanly until the atlas path exists (issue 5); a quad
// mesh and its triangulation give comparable distortion.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <set>

#include "../corpus.h"
#include "digital_test_util.h"
#include "unfold/io/mesh_io.h"
#include "unfold/parameterize.h"

namespace unfold {
namespace {

namespace fs = std::filesystem;

// Mean corner-angle error and flipped faces, recomputed from scratch: angles by the law of
// cosines (metrics.cc uses atan2 of cross and dot), on the triangles metrics.h documents
// (quads (0,1,2)+(0,2,3), polygons fanned from corner 0).
struct Recomputed {
  double angle_error_mean = 0;
  int flipped = 0;
};
Recomputed recompute(const PolygonMesh& m, const std::vector<Vec2d>& uv) {
  auto d3 = [&](int a, int b) {
    const auto &p = m.positions[a], &q = m.positions[b];
    return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
  };
  auto d2 = [&](int a, int b) { return std::hypot(uv[a][0] - uv[b][0], uv[a][1] - uv[b][1]); };
  auto corner = [](double a, double b, double c) {  // angle between sides a, b opposite side c
    return std::acos(std::clamp((a * a + b * b - c * c) / (2 * a * b), -1.0, 1.0));
  };
  Recomputed r;
  double sum = 0;
  long corners = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* c = m.face_begin(f);
    bool flipped = false;
    for (int k = 1; k + 1 < m.face_size(f); ++k) {
      const int t[3] = {c[0], c[k], c[k + 1]};
      const double s = (uv[t[1]][0] - uv[t[0]][0]) * (uv[t[2]][1] - uv[t[0]][1]) -
                       (uv[t[1]][1] - uv[t[0]][1]) * (uv[t[2]][0] - uv[t[0]][0]);
      flipped = flipped || !(s > 0);
      for (int j = 0; j < 3; ++j) {
        const int a = t[j], b = t[(j + 1) % 3], o = t[(j + 2) % 3];
        sum += std::abs(corner(d2(a, b), d2(a, o), d2(b, o)) - corner(d3(a, b), d3(a, o), d3(b, o)));
        ++corners;
      }
    }
    r.flipped += flipped;
  }
  r.angle_error_mean = sum / corners;
  return r;
}

int boundary_loops_and_chi(const PolygonMesh& m, int* chi) {
  std::map<std::pair<int, int>, int> directed;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* c = m.face_begin(f);
    for (int k = 0; k < m.face_size(f); ++k) ++directed[{c[k], c[(k + 1) % m.face_size(f)]}];
  }
  std::map<int, int> next;
  for (const auto& [e, n] : directed)
    if (!directed.count({e.second, e.first})) next[e.first] = e.second;
  *chi = digital::testing::euler_characteristic(m);
  std::set<int> seen;
  int loops = 0;
  for (const auto& [a, b] : next) {
    if (seen.count(a)) continue;
    ++loops;
    for (int v = a; !seen.count(v) && next.count(v); v = next[v]) seen.insert(v);
  }
  return loops;
}

// Faces reachable from face 0 through shared edges, breadth first, up to `count`: a patch.
PolygonMesh bfs_patch(const PolygonMesh& m, std::size_t count) {
  std::map<std::pair<int, int>, std::vector<int>> faces_of;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* c = m.face_begin(f);
    for (int k = 0; k < m.face_size(f); ++k) faces_of[std::minmax(c[k], c[(k + 1) % m.face_size(f)])].push_back(static_cast<int>(f));
  }
  std::vector<char> taken(m.num_faces(), 0);
  std::deque<int> queue{0};
  taken[0] = 1;
  PolygonMesh out;
  std::map<int, int> compact;  // only the vertices the patch uses
  while (!queue.empty() && out.num_faces() < count) {
    const int f = queue.front();
    queue.pop_front();
    const int* c = m.face_begin(f);
    std::vector<int> face;
    for (int k = 0; k < m.face_size(f); ++k) {
      auto [it, inserted] = compact.emplace(c[k], static_cast<int>(out.positions.size()));
      if (inserted) out.positions.push_back(m.positions[c[k]]);
      face.push_back(it->second);
    }
    out.add_face(face);
    for (int k = 0; k < m.face_size(f); ++k)
      for (int g : faces_of[std::minmax(c[k], c[(k + 1) % m.face_size(f)])])
        if (!taken[g]) {
          taken[g] = 1;
          queue.push_back(g);
        }
  }
  return out;
}

void expect_clean_disc_layout(const std::string& name, const PolygonMesh& m) {
  auto p = parameterize(m, ParameterizeOptions{});
  ASSERT_TRUE(p.ok()) << name << ": " << p.status().ToString();
  EXPECT_EQ(p->metrics.flipped_faces, 0) << name;
  EXPECT_EQ(p->metrics.overlapping_faces, 0) << name;
  const Recomputed r = recompute(m, p->uv);
  EXPECT_EQ(r.flipped, p->metrics.flipped_faces) << name;
  EXPECT_NEAR(r.angle_error_mean, p->metrics.angle_error_mean_rad, 1e-6 * (1 + r.angle_error_mean)) << name;
  EXPECT_EQ(p->metrics.faces, static_cast<int>(m.num_faces()));
  std::printf("%s: %zu faces, structure %s, angle error %.4f rad (recomputed %.4f), flips %d\n", name.c_str(),
              m.num_faces(), p->summary.structure.c_str(), p->metrics.angle_error_mean_rad, r.angle_error_mean,
              p->metrics.flipped_faces);
}

TEST(QuadMeshes, DiscsParameterizeAndOthersAreRefusedCleanly) {
  int discs = 0, files = 0;
  for (const std::string& name : corpus::files("quad")) {
    auto file = io::read_mesh_file(corpus::path("quad/" + name).string());
    ASSERT_TRUE(file.ok()) << file.status().ToString();
    ++files;
    const PolygonMesh& m = file->mesh;
    int chi = 0;
    const int loops = boundary_loops_and_chi(m, &chi);
    if (loops == 1 && chi == 1) {
      ++discs;
      expect_clean_disc_layout(name, m);
    } else {
      // Closed or several boundary loops: charts are needed (the atlas path, issue 5).
      auto p = parameterize(m, ParameterizeOptions{});
      ASSERT_FALSE(p.ok()) << name;
      EXPECT_TRUE(p.status().code() == StatusCode::kNotADisc || p.status().code() == StatusCode::kInvalidMesh) << name;
      // A patch cut out of it (breadth first from face 0) is a disc, when it is one.
      const PolygonMesh patch = bfs_patch(m, m.num_faces() / 3);
      int pchi = 0;
      if (boundary_loops_and_chi(patch, &pchi) == 1 && pchi == 1 && patch.num_faces() >= 10) {
        ++discs;
        expect_clean_disc_layout(name + " (patch)", patch);
      }
    }
  }
  // tests/data's 7, and the 4 of the optional corpus's 10 that tests/data does not hold.
  EXPECT_EQ(files, corpus::optional_present() ? 11 : 7);
  EXPECT_GE(discs, 4);
}

// Each quad split in two along its diagonal (0, 2).
PolygonMesh triangulated(const PolygonMesh& quads) {
  PolygonMesh tris;
  tris.positions = quads.positions;
  for (std::size_t f = 0; f < quads.num_faces(); ++f) {
    const int* c = quads.face_begin(f);
    tris.add_face({c[0], c[1], c[2]});
    tris.add_face({c[0], c[2], c[3]});
  }
  return tris;
}

// The same surface as quads (native structure) and as triangles (each quad split along
// (0, 2); dual structure): comparable distortion, measured on the same triangles. Per mesh, the
// quad / triangulation angle-error ratio measured (0.889, 1.111, 1.109) within 0.1 either way,
// and the area ratios' difference within about 20% above the measured one (0.00026, 0.00231,
// 0.00425). inspired_mesh_quads_Conjugate.off is in the optional corpus only; the in-repository
// quad disc, Enneper's, has its own test below.
TEST(QuadMeshes, QuadMeshAndItsTriangulationAgree) {
  struct Expected {
    const char* name;
    double angle_ratio, max_area_difference;
  };
  int compared = 0;
  for (const Expected& e : {Expected{"inspired_mesh_quads_Conjugate.off", 0.889, 0.0003},
                            Expected{"spot_quadrangulated.obj", 1.111, 0.0028},
                            Expected{"fandisk_quads.off", 1.109, 0.0051}}) {
    const char* name = e.name;
    const std::string rel = std::string("quad/") + name;
    if (!corpus::expected(rel)) continue;
    ++compared;
    auto file = io::read_mesh_file(corpus::path(rel).string());
    ASSERT_TRUE(file.ok()) << rel;
    // The disc itself, or the curved patch of QuadMeshes.DiscsParameterize... for closed meshes.
    int chi = 0;
    const bool disc = boundary_loops_and_chi(file->mesh, &chi) == 1 && chi == 1;
    const PolygonMesh quads = disc ? file->mesh : bfs_patch(file->mesh, file->mesh.num_faces() / 3);
    const PolygonMesh tris = triangulated(quads);
    auto q = parameterize(quads, ParameterizeOptions{});
    auto t = parameterize(tris, ParameterizeOptions{});
    ASSERT_TRUE(q.ok() && t.ok()) << name;
    EXPECT_EQ(q->summary.structure, "quad");
    EXPECT_EQ(t->summary.structure, "dual");
    const double aq = q->metrics.angle_error_mean_rad, at = t->metrics.angle_error_mean_rad;
    std::printf("%s: %zu quads; angle error quad structure %.5f, triangulation (dual) %.5f (ratio %.3f); "
                "area ratio %.5f vs %.5f\n",
                name, quads.num_faces(), aq, at, aq / at, q->metrics.area_ratio_mean, t->metrics.area_ratio_mean);
    EXPECT_NEAR(aq / at, e.angle_ratio, 0.1) << name;
    EXPECT_NEAR(q->metrics.area_ratio_mean, t->metrics.area_ratio_mean, e.max_area_difference) << name;
    EXPECT_EQ(q->metrics.flipped_faces, 0);
    EXPECT_EQ(t->metrics.flipped_faces, 0);
  }
  EXPECT_EQ(compared, corpus::optional_present() ? 3 : 2);
}

// Enneper's surface over a square (tests/data/quad/enneper_quads.obj): (u, v) is isothermal, so a
// conformal map exists and the conformal preset must come near it, through the quad structure
// better than through the triangulation (measured: 0.0214 and 0.0406 rad mean angle error).
// (The default preset, abf_like, stops at the flip barrier here with 0.228 rad: a defect of the
// default layout on strongly curved quad discs, left to the default-layout work, not pinned.)
TEST(QuadMeshes, EnneperQuadDiscIsNearlyConformal) {
  auto file = io::read_mesh_file(corpus::path("quad/enneper_quads.obj").string());
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  const PolygonMesh& quads = file->mesh;
  const PolygonMesh tris = triangulated(quads);
  ParameterizeOptions options;
  ASSERT_TRUE(apply_preset("conformal_natural", &options).ok());
  auto q = parameterize(quads, options);
  auto t = parameterize(tris, options);
  ASSERT_TRUE(q.ok() && t.ok());
  EXPECT_EQ(q->summary.structure, "quad");
  std::printf("enneper_quads.obj, conformal_natural: angle error quad %.5f, triangulation %.5f\n",
              q->metrics.angle_error_mean_rad, t->metrics.angle_error_mean_rad);
  EXPECT_LT(q->metrics.angle_error_mean_rad, 0.025);
  EXPECT_LT(q->metrics.angle_error_mean_rad, t->metrics.angle_error_mean_rad);
  EXPECT_EQ(q->metrics.flipped_faces, 0);
}

}  // namespace
}  // namespace unfold
