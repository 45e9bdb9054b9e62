// The atlas path (unfold/atlas.h) on every closed, multi-boundary, multi-component and bad mesh
// of the shared fixture: every UV in [0,1], no flipped triangle, no two triangles on one texel
// centre at the packing resolution, no chart inside another's gutter, every chart a disc, and
// the output -> input vertex map consistent with the faces. Checked by atlas_check.h, not by
// the library's own metrics.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../corpus.h"
#include "atlas_check.h"
#include "atlas/charts.h"
#include "mesh/repair.h"
#include "unfold/atlas.h"
#include "unfold/platform/blas_threads.h"
#include "unfold/io/atlas_io.h"
#include "unfold/io/mesh_io.h"
#include "unfold/json/atlas_json.h"
#include "unfold/unwrap_mesh.h"

namespace unfold {
namespace {

namespace fs = std::filesystem;
using atlas_test::Tri;
using atlas_test::UV;

constexpr std::size_t kSmallTestMaxFaces = 3000;  // UNFOLD_SMALL_TESTS=1 (sanitizers): skip larger

bool small_tests() {
  const char* v = std::getenv("UNFOLD_SMALL_TESTS");
  return v != nullptr && std::string(v) != "" && std::string(v) != "0";
}

// Files of the corpus's `folders` (tests/corpus.h), as "folder/name".
std::vector<std::string> files_in(const std::vector<std::string>& folders) {
  std::vector<std::string> out;
  for (const auto& folder : folders)
    for (const std::string& name : corpus::files(folder)) out.push_back(folder + "/" + name);
  return out;
}

// A corpus file ("closed/torus.obj"), read.
StatusOr<io::MeshFile> read_corpus(const std::string& rel) { return io::read_mesh_file(corpus::path(rel).string()); }

ParameterizeOptions default_options() {
  ParameterizeOptions o;
  EXPECT_TRUE(apply_preset("abf_like", &o).ok());
  return o;
}

// The independent checks of atlas_check.h on an atlas of `mesh`.
void expect_valid_atlas(const PolygonMesh& mesh, const Atlas& a, const AtlasOptions& options,
                        const std::string& name) {
  ASSERT_EQ(a.corner_uv.size(), mesh.face_indices.size()) << name;
  ASSERT_EQ(a.face_chart.size(), mesh.num_faces()) << name;
  ASSERT_EQ(a.face_reversed.size(), mesh.num_faces()) << name;
  ASSERT_EQ(a.uv.size(), a.uv_vertex.size()) << name;
  // The xref: every corner's UV belongs to the corner's own input vertex.
  for (std::size_t c = 0; c < mesh.face_indices.size(); ++c) {
    ASSERT_GE(a.corner_uv[c], 0) << name;
    ASSERT_LT(a.corner_uv[c], static_cast<int>(a.uv.size())) << name;
    ASSERT_EQ(a.uv_vertex[a.corner_uv[c]], mesh.face_indices[c]) << name << ": corner " << c;
  }
  std::vector<UV> uv(a.uv.begin(), a.uv.end());
  std::vector<Tri> tris;
  int kept = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (a.face_chart[f] < 0) continue;
    ++kept;
    ASSERT_LT(a.face_chart[f], a.charts) << name;
    // The face as written: reversed where the repair reoriented it.
    std::vector<int> c(a.corner_uv.begin() + mesh.face_offsets[f], a.corner_uv.begin() + mesh.face_offsets[f + 1]);
    if (a.face_reversed[f]) std::reverse(c.begin(), c.end());
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) tris.push_back({{c[0], c[k], c[k + 1]}, a.face_chart[f]});
  }
  EXPECT_GT(kept, 0) << name;
  EXPECT_EQ(static_cast<int>(a.chart_stats.size()), a.charts) << name;
  const atlas_test::LayoutReport r = atlas_test::check_layout(uv, tris, options.packing.resolution, options.packing.padding);
  EXPECT_EQ(r.outside, 0) << name;
  EXPECT_EQ(r.flipped, 0) << name << ": " << r.first_problem;
  EXPECT_EQ(r.overlap_texels, 0) << name << ": " << r.first_problem;
  EXPECT_EQ(r.gutter_texels, 0) << name << ": " << r.first_problem;
  const auto bad = atlas_test::non_disc_charts(tris);
  EXPECT_TRUE(bad.empty()) << name << ": chart " << (bad.empty() ? 0 : bad.begin()->first) << ": "
                           << (bad.empty() ? "" : bad.begin()->second);
  // The library's own numbers agree.
  EXPECT_EQ(a.metrics.flipped_faces, 0) << name;
  EXPECT_EQ(a.metrics.overlapping_faces, 0) << name;
  EXPECT_GT(a.packing_efficiency, 0) << name;
  EXPECT_LE(a.packing_efficiency, 1) << name;
  EXPECT_GE(a.seam_length_ratio, 0) << name;
  EXPECT_LE(a.seam_length_ratio, 1) << name;
}

class AtlasMeshes : public ::testing::TestWithParam<std::string> {};

TEST_P(AtlasMeshes, OneValidAtlas) {
  StatusOr<io::MeshFile> file = read_corpus(GetParam());
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  if (small_tests() && file->mesh.num_faces() > kSmallTestMaxFaces)
    GTEST_SKIP() << GetParam() << ": " << file->mesh.num_faces() << " faces (UNFOLD_SMALL_TESTS=1)";
  AtlasOptions options;
  StatusOr<Atlas> a = parameterize_atlas(file->mesh, default_options(), options);
  ASSERT_TRUE(a.ok()) << GetParam() << ": " << a.status().ToString();
  expect_valid_atlas(file->mesh, *a, options, GetParam());
  if (GetParam().rfind("closed/", 0) == 0) {
    EXPECT_GE(a->charts, 2) << "a closed surface needs a seam";
  }
  EXPECT_GT(a->seam_length_ratio, 0) << GetParam();
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Shared, AtlasMeshes,
                         ::testing::ValuesIn(files_in({"closed", "boundary_multi", "multi_component"})), test_name);

// Bad input: repaired into a valid atlas, or a clear kInvalidMesh; never a crash. Which one is
// pinned per file: an empty string is a valid atlas, anything else a kInvalidMesh refusal whose
// message contains it. Today 2 of the 14 are refused, both a single zero-area triangle (nothing
// is left once it is dropped); the other 12 are repaired (split vertices and non-manifold edges,
// dropped degenerate or duplicate faces, reoriented faces) into a valid atlas.
const std::map<std::string, std::string>& bad_mesh_outcomes() {
  static const std::map<std::string, std::string> outcomes = {
      {"bad/cow.obj", ""},
      {"bad/deg_faces.obj", ""},
      {"bad/degenerate_edge.obj", ""},
      {"bad/degenerate_mesh.obj", "no face with a positive area"},
      {"bad/double_sided.obj", ""},
      {"bad/duplicate_edge.obj", ""},
      {"bad/fan3.obj", ""},
      {"bad/hourglass_ico.obj", ""},
      {"bad/inverted_triangles.obj", ""},
      {"bad/moebius.obj", ""},
      {"bad/non_manifold_wrap.obj", ""},
      {"bad/triple_vierbein.obj", ""},
      {"bad/zero_area_face.obj", "no face with a positive area"},
      {"bad/zero_length_edge.obj", ""},
  };
  return outcomes;
}

class AtlasBadMeshes : public ::testing::TestWithParam<std::string> {};

TEST_P(AtlasBadMeshes, RepairedOrRefused) {
  const auto expected = bad_mesh_outcomes().find(GetParam());
  ASSERT_NE(expected, bad_mesh_outcomes().end()) << GetParam() << ": no expected outcome (bad_mesh_outcomes)";
  StatusOr<io::MeshFile> file = read_corpus(GetParam());
  ASSERT_TRUE(file.ok()) << "unreadable: " << file.status().ToString();
  if (small_tests() && file->mesh.num_faces() > kSmallTestMaxFaces) GTEST_SKIP() << "large";
  AtlasOptions options;
  StatusOr<Atlas> a = parameterize_atlas(file->mesh, default_options(), options);
  std::cout << "[bad atlas] " << GetParam() << ": " << (a.ok() ? "atlas, " + std::to_string(a->charts) + " charts"
                                                               : a.status().ToString())
            << std::endl;
  if (!expected->second.empty()) {
    ASSERT_FALSE(a.ok()) << GetParam() << " should be refused (" << expected->second << "), got an atlas";
    EXPECT_EQ(a.status().code(), StatusCode::kInvalidMesh) << a.status().ToString();
    EXPECT_NE(a.status().message().find(expected->second), std::string::npos) << a.status().ToString();
    return;
  }
  ASSERT_TRUE(a.ok()) << GetParam() << " should be repaired into an atlas: " << a.status().ToString();
  expect_valid_atlas(file->mesh, *a, options, GetParam());
}

TEST(AtlasBadMeshSet, EveryFileHasAnExpectedOutcome) {
  for (const std::string& file : files_in({"bad"}))
    EXPECT_TRUE(bad_mesh_outcomes().count(file)) << file << ": no expected outcome";
  for (const auto& [file, outcome] : bad_mesh_outcomes()) {
    if (corpus::expected(file)) {
      EXPECT_TRUE(fs::exists(corpus::path(file))) << file;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Bad, AtlasBadMeshes, ::testing::ValuesIn(files_in({"bad"})), test_name);

StatusOr<Atlas> atlas_of(const std::string& file) {
  StatusOr<io::MeshFile> f = read_corpus(file);
  if (!f.ok()) return f.status();
  return parameterize_atlas(f->mesh, default_options(), AtlasOptions{});
}

bool mentions(const std::vector<std::string>& lines, const std::string& what) {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(what) != std::string::npos; });
}

// A hex grid written cell by cell (libigl's cube_40k.obj is the 20^3 one): every cell's six
// outward quads, so each inner wall is there twice, wound both ways, and four walls meet at every
// inner edge. The repair keeps one copy of each wall, joins the quads that continue each other
// straight across the non-manifold edges, and the walls become planar sheets (one chart each)
// beside the outer box, instead of thousands of single quads.
PolygonMesh hex_grid_cells(int n) {
  PolygonMesh m;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.positions.push_back({double(i), double(j), double(k)});
  auto v = [n](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        auto c = [&](int a, int b, int d) { return v(i + a, j + b, k + d); };
        m.add_face({c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)});  // -x
        m.add_face({c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)});  // +x
        m.add_face({c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)});  // -y
        m.add_face({c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)});  // +y
        m.add_face({c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)});  // -z
        m.add_face({c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)});  // +z
      }
  return m;
}

TEST(AtlasRepair, HexGridWallsBecomeSheetsJoinedAcrossNonManifoldEdges) {
  const int n = 5;
  const PolygonMesh m = hex_grid_cells(n);
  AtlasOptions options;
  StatusOr<Atlas> a = parameterize_atlas(m, default_options(), options);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  const int inner_walls = 3 * (n - 1) * n * n;
  EXPECT_TRUE(mentions(a->repairs, "dropped " + std::to_string(inner_walls) + " duplicate faces"))
      << ::testing::PrintToString(a->repairs);
  EXPECT_TRUE(mentions(a->repairs, "pairs of faces continuing each other kept joined"))
      << ::testing::PrintToString(a->repairs);
  // 3 (n - 1) inner sheets, and the box (a closed surface) in a few charts.
  EXPECT_GE(a->charts, 3 * (n - 1) + 1);
  EXPECT_LE(a->charts, 3 * (n - 1) + 8) << ::testing::PrintToString(a->repairs);
  EXPECT_EQ(a->metrics.flipped_faces, 0);
  // Each dropped copy shares its wall's texels: one use, not an overlap.
  EXPECT_EQ(a->metrics.overlapping_faces, 0);
  expect_valid_atlas(m, *a, options, "hex grid");
}

TEST(AtlasRepair, ReportsWhatItChanged) {
  StatusOr<Atlas> a = atlas_of("bad/hourglass_ico.obj");  // two spheres pinched at one vertex
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_TRUE(mentions(a->repairs, "split 1 vertex")) << ::testing::PrintToString(a->repairs);
  a = atlas_of("bad/fan3.obj");  // three triangles on one edge
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_TRUE(mentions(a->repairs, "non-manifold edge")) << ::testing::PrintToString(a->repairs);
  // A square whose first triangle is repeated back to back (same vertex indices).
  PolygonMesh sq;
  sq.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  sq.add_face({0, 1, 2});
  sq.add_face({0, 2, 3});
  sq.add_face({0, 2, 1});
  a = parameterize_atlas(sq, default_options(), AtlasOptions{});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_TRUE(mentions(a->repairs, "dropped 1 duplicate face")) << ::testing::PrintToString(a->repairs);
  EXPECT_EQ(a->face_chart[2], -1);
  EXPECT_EQ(a->face_reversed[2], 1);  // it runs the other way round: written reversed
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a->uv_vertex[a->corner_uv[6 + k]], sq.face_indices[6 + k]);
  a = atlas_of("closed/icosphere.obj");  // nothing to repair
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_TRUE(a->repairs.empty()) << ::testing::PrintToString(a->repairs);
}

TEST(AtlasRepair, FlippedFacesAreReoriented) {
  // A closed octahedron with two faces written clockwise: one consistent, outward surface.
  PolygonMesh m;
  m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const int faces[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int f = 0; f < 8; ++f) {
    if (f == 1 || f == 6) {
      m.add_face({faces[f][0], faces[f][2], faces[f][1]});
    } else {
      m.add_face({faces[f][0], faces[f][1], faces[f][2]});
    }
  }
  StatusOr<Atlas> a = parameterize_atlas(m, default_options(), AtlasOptions{});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_TRUE(mentions(a->repairs, "reoriented 2 faces")) << ::testing::PrintToString(a->repairs);
  expect_valid_atlas(m, *a, AtlasOptions{}, "octahedron");
}

TEST(AtlasCharts, DiscStaysOneChartUnlessItsDistortionDemandsMore) {
  StatusOr<io::MeshFile> f = read_corpus("disk/cat_head.obj");
  ASSERT_TRUE(f.ok());
  AtlasOptions lenient;
  lenient.charts.max_angle_error = 1;
  lenient.charts.max_area_distortion = 1;
  StatusOr<Atlas> one = parameterize_atlas(f->mesh, default_options(), lenient);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  EXPECT_EQ(one->charts, 1);
  EXPECT_EQ(one->seam_length_ratio, 0);
  expect_valid_atlas(f->mesh, *one, lenient, "cat_head lenient");
  // The same disc with a strict area limit is split.
  AtlasOptions strict;
  strict.charts.max_area_distortion = 0.02;
  StatusOr<Atlas> split = parameterize_atlas(f->mesh, default_options(), strict);
  ASSERT_TRUE(split.ok()) << split.status().ToString();
  EXPECT_GT(split->charts, 1);
  EXPECT_GT(split->metrics.area_ratio_mean, one->metrics.area_ratio_mean);
  expect_valid_atlas(f->mesh, *split, strict, "cat_head strict");
  // A flat disc under the default limits: one chart (a 12 x 12 grid of squares, each split in two).
  PolygonMesh flat;
  for (int j = 0; j <= 12; ++j)
    for (int i = 0; i <= 12; ++i) flat.positions.push_back({i / 12.0, j / 12.0, 0});
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 12; ++i) {
      const int a = j * 13 + i;
      flat.add_face({a, a + 1, a + 14});
      flat.add_face({a, a + 14, a + 13});
    }
  StatusOr<Atlas> grid = parameterize_atlas(flat, default_options(), AtlasOptions{});
  ASSERT_TRUE(grid.ok()) << grid.status().ToString();
  EXPECT_EQ(grid->charts, 1);
}

TEST(AtlasCharts, MaxChartsStopsDistortionSplits) {
  StatusOr<io::MeshFile> f = read_corpus("closed/torus.obj");
  ASSERT_TRUE(f.ok());
  AtlasOptions strict;
  strict.charts.max_angle_error = 0.001;  // demands splits everywhere
  StatusOr<Atlas> many = parameterize_atlas(f->mesh, default_options(), strict);
  ASSERT_TRUE(many.ok()) << many.status().ToString();
  AtlasOptions capped = strict;
  capped.charts.max_charts = 12;
  StatusOr<Atlas> few = parameterize_atlas(f->mesh, default_options(), capped);
  ASSERT_TRUE(few.ok()) << few.status().ToString();
  EXPECT_GT(many->charts, few->charts);
  EXPECT_LE(few->charts, 12 + 1);  // the last split may add one more than asked
}

TEST(AtlasCharts, PerChartStatsCoverTheMesh) {
  StatusOr<Atlas> a = atlas_of("multi_component/teapot.obj");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  int faces = 0;
  for (const ChartStats& c : a->chart_stats) {
    faces += c.faces;
    EXPECT_GT(c.area_3d, 0);
    EXPECT_EQ(c.metrics.flipped_faces, 0);
  }
  EXPECT_EQ(faces, a->metrics.faces);
}

TEST(AtlasOptionsTest, ValidateNamesTheField) {
  AtlasOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.charts.max_angle_error = -1;
  EXPECT_NE(o.Validate().message().find("charts.max_angle_error"), std::string::npos);
  o = AtlasOptions{};
  o.packing.resolution = 8;
  EXPECT_NE(o.Validate().message().find("packing.resolution"), std::string::npos);
  o = AtlasOptions{};
  o.packing.padding = 100;
  EXPECT_NE(o.Validate().message().find("packing.padding"), std::string::npos);
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.add_face({0, 1, 2});
  StatusOr<Atlas> a = parameterize_atlas(m, default_options(), o);
  EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
}

TEST(AtlasOptionsTest, JsonKeysAndErrors) {
  ParameterizeOptions p;
  AtlasOptions a;
  const nlohmann::json ok = nlohmann::json::parse(
      R"({"preset": "lscm", "charts": {"max_angle_error": 0.2, "max_charts": 5}, "packing": {"resolution": 512, "padding": 2}})");
  ASSERT_TRUE(parse_atlas_options(ok, &p, &a).ok());
  EXPECT_EQ(a.charts.max_angle_error, 0.2);
  EXPECT_EQ(a.charts.max_charts, 5);
  EXPECT_EQ(a.packing.resolution, 512);
  EXPECT_EQ(a.packing.padding, 2);
  EXPECT_EQ(p.boundary_dual, BoundaryDual::kMidpoint);  // the lscm preset
  auto message = [&](const char* text) {
    ParameterizeOptions pp;
    AtlasOptions aa;
    return parse_atlas_options(nlohmann::json::parse(text), &pp, &aa).message();
  };
  EXPECT_EQ(message(R"({"charts": {"max_angel": 1}})").rfind("options.charts.max_angel: unknown key", 0), 0u);
  EXPECT_EQ(message(R"({"packing": {"resolution": 10}})").rfind("options.packing.resolution", 0), 0u);
  EXPECT_EQ(message(R"({"packing": {"padding": 1.5}})").rfind("options.packing.padding", 0), 0u);
  EXPECT_EQ(message(R"({"packing": 3})").rfind("options.packing: must be an object", 0), 0u);
  EXPECT_EQ(message(R"({"chart": {}})").rfind("options.chart: unknown key", 0), 0u);
  // Round trip.
  ParameterizeOptions p2;
  AtlasOptions a2;
  ASSERT_TRUE(parse_atlas_options(atlas_options_to_json(a), &p2, &a2).ok());
  EXPECT_EQ(a2.packing.resolution, a.packing.resolution);
  EXPECT_EQ(a2.charts.max_charts, a.charts.max_charts);
}

TEST(AtlasStatsJson, TopLevelKeysDescribeTheWhole) {
  StatusOr<Atlas> a = atlas_of("multi_component/gazebo.obj");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  const nlohmann::json j = atlas_stats_to_json(*a);
  for (const std::string& k : atlas_stats_keys()) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["charts"], a->charts);
  EXPECT_EQ(j["chart_stats"].size(), static_cast<std::size_t>(a->charts));
  EXPECT_EQ(j["faces"], a->metrics.faces);
  int faces = 0;
  for (const auto& c : j["chart_stats"]) faces += c["faces"].get<int>();
  EXPECT_EQ(faces, j["faces"].get<int>());
}

TEST(AtlasIo, ObjWritesOneVtPerChartCorner) {
  StatusOr<io::MeshFile> f = read_corpus("closed/icosphere.obj");
  ASSERT_TRUE(f.ok());
  StatusOr<Atlas> a = parameterize_atlas(f->mesh, default_options(), AtlasOptions{});
  ASSERT_TRUE(a.ok());
  StatusOr<std::string> text = io::encode_mesh_wedges(*f, a->uv, a->uv_vertex, a->corner_uv, io::MeshFormat::kObj);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  StatusOr<io::MeshFile> back = io::read_mesh_bytes(*text, "obj");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->mesh.num_vertices(), f->mesh.num_vertices());
  EXPECT_EQ(back->mesh.face_indices, f->mesh.face_indices);
  EXPECT_EQ(back->obj.num_texcoords, static_cast<int>(a->uv.size()));
  EXPECT_GT(a->uv.size(), f->mesh.num_vertices());  // seams split UVs
  // PLY: split vertices, one UV each.
  StatusOr<std::string> ply = io::encode_mesh_wedges(*f, a->uv, a->uv_vertex, a->corner_uv, io::MeshFormat::kPly);
  ASSERT_TRUE(ply.ok());
  StatusOr<io::MeshFile> pb = io::read_mesh_bytes(*ply, "ply");
  ASSERT_TRUE(pb.ok()) << pb.status().ToString();
  EXPECT_EQ(pb->mesh.num_vertices(), a->uv.size());
  std::vector<int> bad_corner = a->corner_uv;
  bad_corner[0] = -1;
  EXPECT_FALSE(io::encode_mesh_wedges(*f, a->uv, a->uv_vertex, bad_corner, io::MeshFormat::kObj).ok());
}

// A closed cube of 12 triangles with two faces wound the other way: the repair reorients them.
io::MeshFile misoriented_cube() {
  io::MeshFile f;
  f.format = io::MeshFormat::kObj;
  for (int i = 0; i < 8; ++i) f.mesh.positions.push_back({double(i & 1), double(i >> 1 & 1), double(i >> 2 & 1)});
  const std::vector<std::array<int, 3>> tris = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                                {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const auto& v = tris[t];
    if (t == 3 || t == 8) {
      f.mesh.add_face({v[0], v[2], v[1]});
    } else {
      f.mesh.add_face({v[0], v[1], v[2]});
    }
  }
  return f;
}

TEST(AtlasIo, AtlasWriterWritesTheRepairedOrientation) {
  const io::MeshFile f = misoriented_cube();
  StatusOr<Atlas> a = parameterize_atlas(f.mesh, default_options(), AtlasOptions{});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  int reversed = 0;
  for (char r : a->face_reversed) reversed += r != 0;
  ASSERT_GT(reversed, 0);
  StatusOr<std::string> text = io::encode_mesh_atlas(f, *a, io::MeshFormat::kObj);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  StatusOr<io::MeshFile> back = io::read_mesh_bytes(*text, "obj");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->mesh.num_faces(), f.mesh.num_faces());
  for (std::size_t t = 0; t < f.mesh.num_faces(); ++t) {
    std::vector<int> in(f.mesh.face_begin(t), f.mesh.face_begin(t) + 3);
    const std::vector<int> out(back->mesh.face_begin(t), back->mesh.face_begin(t) + 3);
    if (a->face_reversed[t]) std::reverse(in.begin(), in.end());
    EXPECT_EQ(out, in) << "face " << t;
  }
  // The same as the wedge writer given the reoriented faces and corner UVs.
  io::MeshFile oriented = f;
  std::vector<int> corner_uv = a->corner_uv;
  for (std::size_t t = 0; t < f.mesh.num_faces(); ++t) {
    if (!a->face_reversed[t]) continue;
    std::reverse(oriented.mesh.face_indices.begin() + 3 * t, oriented.mesh.face_indices.begin() + 3 * t + 3);
    std::reverse(corner_uv.begin() + 3 * t, corner_uv.begin() + 3 * t + 3);
  }
  StatusOr<std::string> ply = io::encode_mesh_atlas(f, *a, io::MeshFormat::kPly);
  StatusOr<std::string> ply_wedges =
      io::encode_mesh_wedges(oriented, a->uv, a->uv_vertex, corner_uv, io::MeshFormat::kPly);
  ASSERT_TRUE(ply.ok() && ply_wedges.ok());
  EXPECT_EQ(*ply, *ply_wedges);
  EXPECT_FALSE(io::encode_mesh_atlas(f, *a, io::MeshFormat::kOff).ok());
}

// A deep cup (a tube closed at one end: a disc, like a leg): its conformal map shrinks the
// closed end exponentially, e^-(2 pi depth / circumference), far below what 32-bit texture
// coordinates resolve, so the one chart collapses there; unwrap_mesh lays it out as an atlas
// instead (when the options ask for an injective layout), without flips or overlaps.
PolygonMesh deep_cup(int around, int rings, double depth) {
  PolygonMesh m;
  m.positions.push_back({0, 0, -depth});  // the bottom's centre
  for (int r = 0; r <= rings; ++r)
    for (int k = 0; k < around; ++k) {
      const double a = 2 * M_PI * k / around;
      m.positions.push_back({std::cos(a), std::sin(a), -depth + depth * r / rings});
    }
  auto v = [around](int r, int k) { return 1 + r * around + (k % around); };
  for (int k = 0; k < around; ++k) m.add_face({0, v(0, k + 1), v(0, k)});
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < around; ++k) {
      m.add_face({v(r, k), v(r, k + 1), v(r + 1, k + 1)});
      m.add_face({v(r, k), v(r + 1, k + 1), v(r + 1, k)});
    }
  return m;
}

TEST(UnwrapMesh, ADiscWhoseOneChartCollapsesBecomesAnAtlas) {
  const PolygonMesh cup = deep_cup(12, 30, 20.0);
  // The disc path itself: a valid layout in doubles, its bottom below 32-bit resolution.
  StatusOr<Parameterization> disc = parameterize(cup, default_options());
  ASSERT_TRUE(disc.ok()) << disc.status().ToString();
  StatusOr<MeshUnwrap> u = unwrap_mesh(cup, default_options(), AtlasOptions{});
  ASSERT_TRUE(u.ok()) << u.status().ToString();
  ASSERT_TRUE(u->atlas.has_value()) << "the collapsed disc kept its one chart";
  EXPECT_GT(u->atlas->charts, 1);
  EXPECT_EQ(u->atlas->metrics.flipped_faces, 0);
  EXPECT_EQ(u->atlas->metrics.overlapping_faces, 0);
  ASSERT_FALSE(u->atlas->summary.notes.empty());
  EXPECT_NE(u->atlas->summary.notes.front().find("collapsed"), std::string::npos) << u->atlas->summary.notes.front();
  // Folds accepted (prevent_flips off): the one chart stays, as asked.
  ParameterizeOptions accept = default_options();
  accept.solver.prevent_flips = false;
  StatusOr<MeshUnwrap> kept = unwrap_mesh(cup, accept, AtlasOptions{});
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  EXPECT_TRUE(kept->disc.has_value());
}

TEST(UnwrapMesh, DiscsKeepTheDiscPathOtherMeshesGetTheAtlas) {
  StatusOr<io::MeshFile> disc = read_corpus("disk/cat_head.obj");
  ASSERT_TRUE(disc.ok());
  StatusOr<MeshUnwrap> d = unwrap_mesh(disc->mesh, default_options(), AtlasOptions{});
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  ASSERT_TRUE(d->disc.has_value());
  EXPECT_FALSE(d->atlas.has_value());
  EXPECT_EQ(d->disc->uv.size(), disc->mesh.num_vertices());

  StatusOr<io::MeshFile> closed = read_corpus("closed/icosphere.obj");
  ASSERT_TRUE(closed.ok());
  StatusOr<MeshUnwrap> c = unwrap_mesh(closed->mesh, default_options(), AtlasOptions{});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FALSE(c->disc.has_value());
  ASSERT_TRUE(c->atlas.has_value());
  EXPECT_GT(c->atlas->charts, 1);

  // No face of non-zero area: parameterize()'s reason, not the atlas's.
  PolygonMesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.add_face({0, 1, 2});
  StatusOr<MeshUnwrap> bad = unwrap_mesh(flat, default_options(), AtlasOptions{});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidMesh);
  EXPECT_EQ(bad.status().message(), parameterize(flat, default_options()).status().message());

  // Cancelled through the progress callback: kCancelled.
  StatusOr<MeshUnwrap> cancelled =
      unwrap_mesh(closed->mesh, default_options(), AtlasOptions{}, [](const Progress&) { return false; });
  ASSERT_FALSE(cancelled.ok());
  EXPECT_EQ(cancelled.status().code(), StatusCode::kCancelled);
}

// A cancel at any one of the progress reports of an atlas (repair, charting, the charts' solves,
// packing) ends it with kCancelled: no stage carries on past a "stop".
TEST(AtlasCancel, StopAtAnyReportGivesCancelled) {
  StatusOr<io::MeshFile> closed = read_corpus("closed/bob_small.ply");
  ASSERT_TRUE(closed.ok());
  int total = 0;
  std::set<Stage> stages;
  ASSERT_TRUE(parameterize_atlas(closed->mesh, default_options(), AtlasOptions{}, [&](const Progress& p) {
                ++total;
                stages.insert(p.stage);
                return true;
              }).ok());
  EXPECT_TRUE(stages.count(Stage::kCharting));
  EXPECT_TRUE(stages.count(Stage::kPacking));
  ASSERT_GT(total, 3);
  int stopped = 0;
  for (int k = 0; k < 24; ++k) {
    // The stop: report n, up to 90% of them. The ~50 ms reports of the long loops vary from run
    // to run (under a sanitizer on a loaded machine a run made fewer than 153 of a first run's
    // 195), so a run that ended before its n-th report never saw the stop: it is not counted,
    // and most stops must have been seen.
    const int n = 1 + static_cast<int>(static_cast<long>(total * 9 / 10) * k / 23);
    int calls = 0;
    StatusOr<Atlas> a = parameterize_atlas(closed->mesh, default_options(), AtlasOptions{},
                                           [&](const Progress&) { return ++calls < n; });
    if (calls < n) {
      ASSERT_TRUE(a.ok()) << "no stop at report " << n << " (" << calls << " reports): " << a.status().ToString();
      continue;
    }
    ++stopped;
    ASSERT_FALSE(a.ok()) << "stop at report " << n << " of " << total;
    EXPECT_EQ(a.status().code(), StatusCode::kCancelled) << n << ": " << a.status().ToString();
  }
  EXPECT_GE(stopped, 20) << "of 24 stops, " << stopped << " came before the atlas ended";
}

// Packing at 16384 texels with a 64-texel gutter (what a request may ask for) takes tens of
// seconds on any mesh; a cancel must stop it within about a second (2 s here, for a loaded machine), not at its end.
TEST(AtlasCancel, LargePackingStopsWithinASecond) {
  // A timing threshold on a 16384^2 packing: Release only (the sanitizer phase sets
  // UNFOLD_SMALL_TESTS; StopAtAnyReportGivesCancelled covers the logic there).
  if (std::getenv("UNFOLD_SMALL_TESTS") != nullptr) GTEST_SKIP() << "timing test (UNFOLD_SMALL_TESTS=1)";
  StatusOr<io::MeshFile> closed = read_corpus("closed/bob_small.ply");
  ASSERT_TRUE(closed.ok());
  AtlasOptions options;
  options.packing.resolution = 16384;
  options.packing.padding = 64;
  // The stop comes half a second into packing (whatever the machine's load made of the stages
  // before it); the time measured is from that stop to the return.
  using Clock = std::chrono::steady_clock;
  std::optional<Clock::time_point> packing_since, stopped_at;
  Stage last = Stage::kValidating;
  StatusOr<Atlas> a = parameterize_atlas(closed->mesh, default_options(), options, [&](const Progress& p) {
    last = p.stage;
    if (p.stage == Stage::kPacking && !packing_since) packing_since = Clock::now();
    if (!packing_since || Clock::now() - *packing_since < std::chrono::milliseconds(500)) return true;
    if (!stopped_at) stopped_at = Clock::now();
    return false;
  });
  ASSERT_FALSE(a.ok()) << "finished before half a second of packing: make the case larger";
  ASSERT_TRUE(stopped_at.has_value());
  const double took = std::chrono::duration<double>(Clock::now() - *stopped_at).count();
  EXPECT_EQ(a.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(last, Stage::kPacking);
  EXPECT_LT(took, 1.0) << "after the stop";
}


// A cube whose faces are k x k grids of triangulated quads.
PolygonMesh grid_cube(int k) {
  PolygonMesh m;
  std::map<std::array<int, 3>, int> index;
  auto vertex = [&](std::array<int, 3> p) {
    auto [it, added] = index.emplace(p, static_cast<int>(m.positions.size()));
    if (added) m.positions.push_back({double(p[0]) / k, double(p[1]) / k, double(p[2]) / k});
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j) {
          std::array<int, 4> q;
          const int a = (axis + 1) % 3, b = (axis + 2) % 3;
          const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            std::array<int, 3> p{};
            p[axis] = side * k;
            p[a] = i + di[c];
            p[b] = j + dj[c];
            q[c] = vertex(p);
          }
          if (side == 0) std::swap(q[1], q[3]);  // outward normals
          m.add_face({q[0], q[1], q[2]});
          m.add_face({q[0], q[2], q[3]});
        }
  return m;
}

// The normal cone alone cuts a cube at every crease (6 charts); merged while the union stays a
// disc within the curvature budget, faces unfold into nets: fewer charts, still a valid atlas.
TEST(AtlasCharts, BoxFacesMergeIntoNets) {
  const PolygonMesh cube = grid_cube(4);
  AtlasOptions options;
  StatusOr<Atlas> a = parameterize_atlas(cube, default_options(), options);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  expect_valid_atlas(cube, *a, options, "grid cube");
  EXPECT_LT(a->charts, 6);
  EXPECT_GE(a->charts, 2);
  EXPECT_TRUE(mentions(a->summary.notes, "merges kept")) << a->summary.notes.size();
  // Nets of flat faces across at most one corner each stay close to isometric.
  EXPECT_LT(a->metrics.angle_error_mean_rad, 0.12);
}

// Packing keeps the holes of a footprint: a thin ring (a disc cut along one radius) takes the
// whole atlas, and small squares go inside it instead of shrinking everything to fit beside it.
TEST(AtlasPacking, SmallChartsFillARingsHole) {
  PolygonMesh m;
  constexpr int kSegments = 96;
  constexpr double kOuter = 1.0, kInner = 0.85;
  // The ring: kSegments quads around, not closed (the slit keeps it a disc).
  for (int i = 0; i <= kSegments; ++i) {
    const double t = 2 * M_PI * (0.999 * i) / kSegments;
    m.positions.push_back({kInner * std::cos(t), kInner * std::sin(t), 0});
    m.positions.push_back({kOuter * std::cos(t), kOuter * std::sin(t), 0});
  }
  for (int i = 0; i < kSegments; ++i) {
    const int a = 2 * i, b = a + 1, c = a + 3, d = a + 2;
    m.add_face({a, b, c});
    m.add_face({a, c, d});
  }
  const int ring_faces = static_cast<int>(m.num_faces());
  // 16 squares of side 0.25 (area 1, the ring's 0.88; the hole's 2.27), each its own component.
  constexpr int kSquares = 16;
  for (int s = 0; s < kSquares; ++s) {
    const int base = static_cast<int>(m.positions.size());
    const double x = 3 + s, y = 0;
    m.positions.push_back({x, y, 0});
    m.positions.push_back({x + 0.25, y, 0});
    m.positions.push_back({x + 0.25, y + 0.25, 0});
    m.positions.push_back({x, y + 0.25, 0});
    m.add_face({base, base + 1, base + 2});
    m.add_face({base, base + 2, base + 3});
  }
  AtlasOptions options;
  options.packing.resolution = 256;
  options.packing.padding = 1;
  // (max_charts keeps the ring whole, the packer's holes being what is tested: the atlas would
  // otherwise cut it into arcs for packing, cut_irregular_charts, which fills the atlas better
  // still, efficiency 0.461 -> 0.665 with the ring in 5 pieces.)
  options.charts.max_charts = 1 + kSquares;
  StatusOr<Atlas> a = parameterize_atlas(m, default_options(), options);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  expect_valid_atlas(m, *a, options, "ring and squares");
  ASSERT_EQ(a->charts, 1 + kSquares);
  // The ring's centre and inner radius in the atlas, from its inner boundary's UVs.
  std::vector<Vec2d> inner;
  for (int f = 0; f < ring_faces; ++f)
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c)
      if (m.face_indices[c] % 2 == 0) inner.push_back(a->uv[a->corner_uv[c]]);
  Vec2d centre{0, 0};
  for (const Vec2d& p : inner) centre = {centre[0] + p[0] / inner.size(), centre[1] + p[1] / inner.size()};
  double radius = 1e300;
  for (const Vec2d& p : inner) radius = std::min(radius, std::hypot(p[0] - centre[0], p[1] - centre[1]));
  int inside = 0;
  for (int s = 0; s < kSquares; ++s) {
    bool all = true;
    for (int f = ring_faces + 2 * s; f < ring_faces + 2 * s + 2; ++f)
      for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
        const Vec2d& p = a->uv[a->corner_uv[c]];
        all &= std::hypot(p[0] - centre[0], p[1] - centre[1]) < radius;
      }
    inside += all;
  }
  EXPECT_GE(inside, kSquares / 2) << "squares inside the ring: " << inside << " of " << kSquares;
}

// Two triangles per grid cell (i, j) of [0, ni) x [0, nj), corners v(i, j), except where skip(i, j).
template <typename Vertex, typename Skip>
void add_grid_triangles(PolygonMesh* m, int ni, int nj, const Vertex& v, const Skip& skip) {
  for (int j = 0; j < nj; ++j)
    for (int i = 0; i < ni; ++i) {
      if (skip(i, j)) continue;
      m->add_face({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      m->add_face({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
}

// The atlas of m with the default options, checked by expect_valid_atlas.
void valid_default_atlas(const PolygonMesh& m, const std::string& name, std::optional<Atlas>* out) {
  AtlasOptions options;
  StatusOr<Atlas> a = parameterize_atlas(m, default_options(), options);
  ASSERT_TRUE(a.ok()) << name << ": " << a.status().ToString();
  expect_valid_atlas(m, *a, options, name);
  *out = std::move(a).value();
}

// A flat square plate with a square hole in the middle (an annulus, k x k grid of quads less the
// middle ones, triangulated): the normal cone grows it in pieces (a chart never closes around a
// hole), which merge along one of their shared runs into one chart with a cut, laid out by
// projection, both sides of the cut on the same UVs.
TEST(AtlasCharts, PlateWithAHoleIsOneChart) {
  PolygonMesh m;
  constexpr int k = 12;
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) m.positions.push_back({0.1 * i, 0.1 * j, 0.3 * 0.1 * i});  // tilted plane
  add_grid_triangles(&m, k, k, [&](int i, int j) { return j * (k + 1) + i; },
                     [](int i, int j) { return i >= 4 && i < 8 && j >= 4 && j < 8; });  // the hole
  std::optional<Atlas> a;
  ASSERT_NO_FATAL_FAILURE(valid_default_atlas(m, "plate with a hole", &a));
  EXPECT_EQ(a->charts, 1);
  ASSERT_EQ(a->chart_stats.size(), 1u);
  EXPECT_EQ(a->chart_stats[0].summary.algorithm, "projection");
  // Exact but for the stored grid (UVs rounded to 2^-24: 2.3e-7 rad on these triangles).
  EXPECT_LT(a->metrics.angle_error_max_rad, 1e-6);
  // The cut: some vertex has two UVs, at the same place (float rounding aside).
  std::map<int, std::vector<Vec2d>> copies;
  for (std::size_t i = 0; i < a->uv.size(); ++i) copies[a->uv_vertex[i]].push_back(a->uv[i]);
  int cut_vertices = 0;
  for (const auto& [vertex, uvs] : copies) {
    if (uvs.size() < 2) continue;
    ++cut_vertices;
    for (const Vec2d& p : uvs) EXPECT_NEAR(std::hypot(p[0] - uvs[0][0], p[1] - uvs[0][1]), 0, 1e-12) << vertex;
  }
  EXPECT_GE(cut_vertices, 2);
  EXPECT_GT(a->seam_length_ratio, 0);
}

// An open tube (a cylinder without caps, an annulus) is grown into pieces around its axis; the
// last two pieces merge with a cut along one of their runs, and the tube unrolls into one
// rectangle, isometrically.
TEST(AtlasCharts, TubeUnrollsIntoOneStrip) {
  PolygonMesh m;
  constexpr int kAround = 32, kAlong = 8;  // 2 pi around, 4 along: not long enough to be split for packing
  for (int j = 0; j <= kAlong; ++j)
    for (int i = 0; i < kAround; ++i) {
      const double t = 2 * M_PI * i / kAround;
      m.positions.push_back({std::cos(t), std::sin(t), 0.5 * j});
    }
  add_grid_triangles(&m, kAround, kAlong, [&](int i, int j) { return j * kAround + i % kAround; },
                     [](int, int) { return false; });
  std::optional<Atlas> a;
  ASSERT_NO_FATAL_FAILURE(valid_default_atlas(m, "tube", &a));
  EXPECT_EQ(a->charts, 1);
  EXPECT_LT(a->metrics.angle_error_mean_rad, 1e-6);
  EXPECT_GT(a->metrics.area_ratio_mean, 0.999999);
  EXPECT_EQ(a->metrics.overlapping_faces, 0);
}

// Large meshes grow charts of a bounded size (parameterize_atlas sets the bound above 200k
// faces): on a torus every grown chart, and every merge, stays within max_chart_faces, the
// charts cover the mesh and are discs; unbounded, the normal cone grows larger ones.
TEST(AtlasCharts, GrowthStopsAtMaxChartFaces) {
  PolygonMesh m;
  constexpr int kAround = 48, kTube = 24;
  for (int j = 0; j < kTube; ++j)
    for (int i = 0; i < kAround; ++i) {
      const double u = 2 * M_PI * i / kAround, v = 2 * M_PI * j / kTube;
      m.positions.push_back({(2 + std::cos(v)) * std::cos(u), (2 + std::cos(v)) * std::sin(u), std::sin(v)});
    }
  add_grid_triangles(&m, kAround, kTube, [&](int i, int j) { return (j % kTube) * kAround + i % kAround; },
                     [](int, int) { return false; });
  StatusOr<internal::RepairedMesh> r = internal::repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  constexpr int kMax = 100;
  std::size_t largest_unbounded = 0;
  {
    internal::ChartGrower grower(*r);
    for (const auto& c : grower.segment(internal::ChartingParams{})) largest_unbounded = std::max(largest_unbounded, c.size());
  }
  EXPECT_GT(largest_unbounded, static_cast<std::size_t>(kMax));
  internal::ChartGrower grower(*r);
  internal::ChartingParams params;
  params.max_chart_faces = kMax;
  std::vector<internal::Chart> charts;
  std::vector<int> covered(r->mesh.num_faces(), 0);
  for (auto& c : grower.segment(params)) {
    EXPECT_LE(c.size(), static_cast<std::size_t>(kMax));
    EXPECT_TRUE(grower.is_disc(c));
    for (int f : c) ++covered[f];
    charts.push_back({std::move(c), {}});
  }
  for (int n : covered) EXPECT_EQ(n, 1);
  internal::MergeParams merging;
  merging.max_faces = kMax;
  const internal::ChartMerges merges = grower.merge(std::move(charts), merging);
  for (int root : merges.roots) EXPECT_LE(merges.chart(root).faces.size(), static_cast<std::size_t>(kMax));
}

// Charts laid out through AtlasOptions::run_tasks: in reverse order, or on two threads, the
// atlas is the one laid out one chart after the other, to the bit.
TEST(AtlasTasks, SameAtlasWhateverOrderOrThreads) {
  StatusOr<io::MeshFile> f = read_corpus("closed/double-torus.obj");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  std::vector<TaskRunner> runners;
  int reversed_tasks = 0;
  runners.push_back([&](const std::vector<std::function<void()>>& tasks) {
    reversed_tasks += static_cast<int>(tasks.size());
    for (auto it = tasks.rbegin(); it != tasks.rend(); ++it) (*it)();
  });
  if (platform::configure_blas().thread_safe) {
    runners.push_back([](const std::vector<std::function<void()>>& tasks) {
      std::atomic<std::size_t> next{0};
      auto work = [&] {
        for (std::size_t i = next++; i < tasks.size(); i = next++) tasks[i]();
      };
      std::thread helper(work);
      work();
      helper.join();
    });
  }
  int progress_calls = 0;  // the callback is called one at a time: no data race on this
  const ProgressCallback progress = [&](const Progress&) { return ++progress_calls > 0; };
  StatusOr<Atlas> serial = parameterize_atlas(f->mesh, default_options(), AtlasOptions{}, progress);
  ASSERT_TRUE(serial.ok()) << serial.status().ToString();
  ASSERT_GT(serial->charts, 2);
  for (std::size_t k = 0; k < runners.size(); ++k) {
    AtlasOptions options;
    options.run_tasks = runners[k];
    StatusOr<Atlas> a = parameterize_atlas(f->mesh, default_options(), options, progress);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    EXPECT_EQ(a->charts, serial->charts) << "runner " << k;
    EXPECT_TRUE(a->uv == serial->uv) << "runner " << k << ": other UVs";
    EXPECT_EQ(a->corner_uv, serial->corner_uv) << "runner " << k;
    EXPECT_EQ(a->face_chart, serial->face_chart) << "runner " << k;
  }
  EXPECT_GT(reversed_tasks, serial->charts) << "the charts were not laid out through run_tasks";
  // A runner that runs nothing is an error, not a crash.
  AtlasOptions broken;
  broken.run_tasks = [](const std::vector<std::function<void()>>&) {};
  StatusOr<Atlas> b = parameterize_atlas(f->mesh, default_options(), broken);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), StatusCode::kSolverFailed) << b.status().ToString();
}

// The job's progress counts (Progress::charts_done .. faces_total, what the CLI's progress line
// and the service's job progress show): on an atlas, serially and on two threads, the fraction
// of faces laid out never decreases, reaches 1, and the charts done never pass those queued.
TEST(AtlasProgress, FractionOfFacesIsMonotoneAndReachesOne) {
  StatusOr<io::MeshFile> f = read_corpus("closed/bob_small.ply");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  std::vector<TaskRunner> runners = {TaskRunner{}};
  if (platform::configure_blas().thread_safe) {
    runners.push_back([](const std::vector<std::function<void()>>& tasks) {
      std::atomic<std::size_t> next{0};
      auto work = [&] {
        for (std::size_t i = next++; i < tasks.size(); i = next++) tasks[i]();
      };
      std::thread helper(work);
      work();
      helper.join();
    });
  }
  for (std::size_t k = 0; k < runners.size(); ++k) {
    SCOPED_TRACE("runner " + std::to_string(k));
    double last = -1;
    int counted = 0, decreases = 0, overtaken = 0;
    long long faces_total = 0;
    AtlasOptions options;
    options.run_tasks = runners[k];
    StatusOr<Atlas> a = parameterize_atlas(f->mesh, default_options(), options, [&](const Progress& p) {
      const double fraction = progress_fraction(p);
      if (fraction < 0) return true;  // no counts: the stages before and after the charts
      ++counted;
      if (fraction < last) ++decreases;
      if (p.charts_done > p.charts_queued) ++overtaken;
      last = fraction;
      faces_total = p.faces_total;
      return true;
    });
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    EXPECT_GT(counted, 2);
    EXPECT_EQ(decreases, 0);
    EXPECT_EQ(overtaken, 0);
    EXPECT_EQ(last, 1.0);
    EXPECT_EQ(faces_total, static_cast<long long>(f->mesh.num_faces()));
  }
}

// The arithmetic behind the estimate of the time left.
TEST(AtlasProgress, FractionAndEstimate) {
  Progress p;
  EXPECT_EQ(progress_fraction(p), -1);  // no counts
  p.faces_total = 200;
  p.faces_done = 50;
  EXPECT_DOUBLE_EQ(progress_fraction(p), 0.25);
  p.faces_done = 300;  // never above 1
  EXPECT_DOUBLE_EQ(progress_fraction(p), 1.0);
  EXPECT_DOUBLE_EQ(estimate_seconds_left(0.25, 10), 30);  // 10 s for a quarter: 30 s to go
  EXPECT_DOUBLE_EQ(estimate_seconds_left(1, 10), 0);
  EXPECT_EQ(estimate_seconds_left(kMinFractionForEstimate / 2, 10), -1);  // too early to say
  EXPECT_EQ(estimate_seconds_left(-1, 10), -1);                           // unknown fraction
}

}  // namespace
}  // namespace unfold
