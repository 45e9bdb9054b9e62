// The atlas path on every glTF sample of the shared fixture: each readable sample is unwrapped
// (surfaces that are not discs become atlases), written, passed through the Khronos validator,
// read back, and every mesh's new texture coordinates are checked by atlas_check.h: in [0,1],
// no flipped triangle, no texel centre covered twice at the packing resolution, no chart in
// another's gutter, every chart (a component of the UV mesh, welded by position and UV) a disc.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <numeric>

#include "atlas_check.h"
#include "gltf_test_util.h"
#include "unfold/gltf/gltf_asset.h"

namespace unfold::gltf::test {
namespace {

using atlas_test::Tri;
using atlas_test::UV;
constexpr int kSmallTestMaxTriangles = 3000;  // UNFOLD_SMALL_TESTS=1 (sanitizers): skip larger

class AtlasGltf : public ::testing::TestWithParam<fs::path> {};

TEST_P(AtlasGltf, ValidAtlasPerMesh) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  StatusOr<Asset> asset = read_asset(GetParam().string());
  if (!asset.ok()) GTEST_SKIP() << "not readable (a corrupt sample): " << asset.status().ToString();
  int triangles = 0;
  for (const auto& mesh : asset->impl().model.meshes)
    for (const auto& prim : mesh.primitives)
      triangles += static_cast<int>(triangle_corners(asset->impl().model, prim).size() / 3);
  if (small_tests() && triangles > kSmallTestMaxTriangles) GTEST_SKIP() << triangles << " triangles";
  UnwrapOptions options;
  options.parameterize.solver.max_iterations = 50;
  StatusOr<Json> stats = unwrap_asset(&*asset, options);
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  const fs::path dir = temp_dir("atlas_" + sample_name(GetParam()));
  const fs::path out = dir / "out.glb";
  // Plain accessors: Draco's 14-bit texcoord quantization (the default for Draco input) moves
  // UVs by up to 1/16 texel, which can fold needle triangles (a known limit, see docs/method.md).
  WriteOptions plain;
  plain.draco = DracoOutput::kOff;
  ASSERT_TRUE(write_asset(*asset, out.string(), plain).ok());
  const Json report = validate(out);
  EXPECT_EQ(report["errors"], 0) << report.dump();
  StatusOr<Asset> back = read_asset(out.string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  const tinygltf::Model& model = back->impl().model;

  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const Json& mj = (*stats)["meshes"][m];
    std::vector<UV> uv;
    std::vector<atlas_test::P3> pos3;  // per welded vertex
    std::vector<Tri> tris;
    std::map<std::array<double, 5>, int> weld;
    for (std::size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      const Json& pj = mj["primitives"][p];
      const auto& prim = model.meshes[m].primitives[p];
      const bool triangle_mode = prim.mode == TINYGLTF_MODE_TRIANGLES || prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
                                 prim.mode == TINYGLTF_MODE_TRIANGLE_FAN;
      if (!triangle_mode) continue;
      // Every triangle primitive gets UVs: discs and atlases alike.
      EXPECT_EQ(pj["status"], "parameterized") << GetParam() << " mesh " << m << ": " << pj.dump();
      if (pj["status"] != "parameterized") continue;
      AccessorData pos, tc;
      ASSERT_TRUE(read_accessor(model, prim.attributes.at("POSITION"), "POSITION", &pos).ok());
      ASSERT_TRUE(read_accessor(model, prim.attributes.at(pj["texcoord_attribute"].get<std::string>()), "uv", &tc).ok());
      std::vector<int> id(pos.count, -1);
      const std::vector<uint32_t> corners = triangle_corners(model, prim);
      for (uint32_t v : corners) {
        if (id[v] >= 0) continue;
        const std::array<double, 5> key = {pos.get(v, 0), pos.get(v, 1), pos.get(v, 2), tc.get(v, 0), tc.get(v, 1)};
        auto [it, inserted] = weld.emplace(key, static_cast<int>(uv.size()));
        if (inserted) {
          uv.push_back({tc.get(v, 0), 1.0 - tc.get(v, 1)});  // v from the top
          pos3.push_back({pos.get(v, 0), pos.get(v, 1), pos.get(v, 2)});
        }
        id[v] = it->second;
      }
      for (std::size_t t = 0; t + 2 < corners.size(); t += 3) {
        const std::array<int, 3> f = {id[corners[t]], id[corners[t + 1]], id[corners[t + 2]]};
        const std::array<double, 3> a = {pos.get(corners[t], 0), pos.get(corners[t], 1), pos.get(corners[t], 2)};
        const std::array<double, 3> b = {pos.get(corners[t + 1], 0), pos.get(corners[t + 1], 1), pos.get(corners[t + 1], 2)};
        const std::array<double, 3> c = {pos.get(corners[t + 2], 0), pos.get(corners[t + 2], 1), pos.get(corners[t + 2], 2)};
        const std::array<double, 3> x = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, y = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double area2 = std::hypot(x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]);
        const double l = std::max({std::hypot(x[0], x[1], x[2]), std::hypot(y[0], y[1], y[2]),
                                   std::hypot(c[0] - b[0], c[1] - b[1], c[2] - b[2])});
        if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || !(area2 > 1e-12 * l * l)) continue;  // degenerate in 3D
        tris.push_back({f, 0});
      }
    }
    if (tris.empty()) continue;
    // Charts: components of triangles sharing a welded edge.
    std::vector<int> parent(tris.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    std::map<std::pair<int, int>, int> edge;
    for (std::size_t t = 0; t < tris.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        int a = tris[t].uv[k], b = tris[t].uv[(k + 1) % 3];
        if (a > b) std::swap(a, b);
        auto [it, inserted] = edge.emplace(std::make_pair(a, b), static_cast<int>(t));
        if (!inserted) parent[root(static_cast<int>(t))] = root(it->second);
      }
    for (std::size_t t = 0; t < tris.size(); ++t) tris[t].chart = root(static_cast<int>(t));
    const std::string what = GetParam().string() + " mesh " + std::to_string(m);
    const bool atlas = mj.contains("stats") && mj["stats"].contains("charts");
    const atlas_test::LayoutReport r =
        atlas_test::check_layout(uv, tris, options.atlas.packing.resolution, atlas ? options.atlas.packing.padding : 0,
                                 std::ldexp(1.0, -24));  // 32-bit float texture coordinates
    EXPECT_EQ(r.outside, 0) << what;
    EXPECT_EQ(r.flipped, 0) << what << ": " << r.first_problem;
    EXPECT_EQ(r.overlap_texels, 0) << what << ": " << r.first_problem;
    EXPECT_EQ(r.gutter_texels, 0) << what << ": " << r.first_problem;
    // Discs, or planar charts laid out isometrically (a plate with holes whose cuts coincide).
    auto bad = atlas_test::non_disc_charts(tris);
    for (auto it = bad.begin(); it != bad.end();)
      it = atlas_test::planar_isometry(uv, pos3, tris, it->first) ? bad.erase(it) : std::next(it);
    EXPECT_TRUE(bad.empty()) << what << ": " << bad.size() << " charts are not discs, e.g. "
                             << (bad.empty() ? "" : bad.begin()->second);
  }
}

INSTANTIATE_TEST_SUITE_P(Samples, AtlasGltf, ::testing::ValuesIn(sample_files()),
                         [](const ::testing::TestParamInfo<fs::path>& p) { return sample_name(p.param); });

}  // namespace
}  // namespace unfold::gltf::test
