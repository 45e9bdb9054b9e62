// Neutral scene -> glTF asset (unfold/gltf/scene_asset.h), checked on the written GLB's JSON:
// hierarchy and TRS transforms (recomposed independently), one child node per extra mesh,
// UV sets kept, textures on a UV set a mesh lacks dropped with a count, embedded PNG kept, and
// the unwrap adding its set after the input's own.
#include "unfold/gltf/scene_asset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "unfold/gltf/gltf_asset.h"

namespace unfold::gltf {
namespace {

using Json = nlohmann::json;

// A 1x1 PNG (the bytes only need to look like one: images are never decoded here).
const std::string kPng = std::string("\x89PNG\r\n\x1a\n", 8) + std::string(32, '\0');

scene::Mesh grid(int n, int uv_sets) {
  scene::Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      m.positions.insert(m.positions.end(),
                         {float(i) / n, float(j) / n, 0.1f * float(i * j) / (n * n)});
    }
  for (int s = 0; s < uv_sets; ++s) {
    std::vector<float> uv;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) uv.insert(uv.end(), {float(i) / n, float(j) / n});
    m.uv_sets.push_back(uv);
  }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = j * (n + 1) + i;
      m.indices.insert(m.indices.end(), {a, a + 1, a + n + 2, a, a + n + 2, a + n + 1});
    }
  return m;
}

Json glb_json(const std::string& glb) {
  uint32_t n;
  std::memcpy(&n, glb.data() + 12, 4);
  return Json::parse(glb.substr(20, n));
}

TEST(SceneAsset, HierarchyTransformsUvSetsAndTextures) {
  scene::Scene s;
  s.meshes = {grid(4, 2), grid(3, 1)};
  s.meshes[0].material = 0;
  s.meshes[1].material = 1;
  scene::Material textured;
  textured.textures[0].mime = "image/png";
  textured.textures[0].bytes = kPng;
  textured.textures[0].uv_set = 1;     // mesh 0 has set 1
  scene::Material lacking = textured;  // mesh 1 has no set 1: dropped
  s.materials = {textured, lacking};
  scene::Node root;
  root.name = "root";
  // Rotation by 90 degrees about z, scale 2, translation (1, 2, 3), column-major.
  root.matrix = {0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1};
  scene::Node child;
  child.parent = 0;
  child.meshes = {0, 1};
  s.nodes = {root, child};
  s.dropped.animations = 3;

  Json conversion;
  StatusOr<Asset> asset = scene_asset(s, {}, &conversion);
  ASSERT_TRUE(asset.ok()) << asset.status().ToString();
  EXPECT_EQ(conversion["dropped"]["animations"], 3);
  EXPECT_EQ(conversion["dropped"]["textures"], 1);
  EXPECT_EQ(conversion["textures"], 1);

  StatusOr<std::string> glb = write_asset_to_memory(*asset, true);
  ASSERT_TRUE(glb.ok());
  const Json doc = glb_json(*glb);
  ASSERT_EQ(doc["nodes"].size(), 4u);  // root, child, one node per mesh under the child
  EXPECT_EQ(doc["scenes"][0]["nodes"], Json::array({0}));
  EXPECT_EQ(doc["nodes"][0]["children"], Json::array({1}));
  EXPECT_EQ(doc["nodes"][1]["children"].size(), 2u);
  // TRS recomposed here: R(q) * 2 applied to x gives the matrix's first column (0, 2, 0).
  const Json& n0 = doc["nodes"][0];
  ASSERT_TRUE(n0.contains("rotation") && n0.contains("scale") && n0.contains("translation"));
  const double x = n0["rotation"][0], y = n0["rotation"][1], z = n0["rotation"][2],
               w = n0["rotation"][3];
  const double col0[3] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)};
  EXPECT_NEAR(col0[0] * double(n0["scale"][0]), 0, 1e-6);
  EXPECT_NEAR(col0[1] * double(n0["scale"][0]), 2, 1e-6);
  EXPECT_NEAR(col0[2] * double(n0["scale"][0]), 0, 1e-6);
  EXPECT_EQ(n0["translation"], Json::array({1.0, 2.0, 3.0}));
  EXPECT_FALSE(n0.contains("matrix"));
  // Materials: the kept texture samples TEXCOORD_1.
  EXPECT_EQ(doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"], 1);
  EXPECT_FALSE(doc["materials"][1]["pbrMetallicRoughness"].contains("baseColorTexture"));
  EXPECT_EQ(doc["images"][0]["mimeType"], "image/png");
  EXPECT_TRUE(doc["meshes"][0]["primitives"][0]["attributes"].contains("TEXCOORD_1"));

  // The unwrap adds its layout after the input's own sets.
  StatusOr<Json> stats = unwrap_asset(&*asset, {});
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  EXPECT_EQ((*stats)["asset"]["parameterized_primitives"], 2);
  EXPECT_EQ((*stats)["meshes"][0]["primitives"][0]["texcoord"], 2);
  EXPECT_EQ((*stats)["meshes"][1]["primitives"][0]["texcoord"], 1);
}

TEST(SceneAsset, NoTriangleMeshIsInvalidMeshNamingTheDropped) {
  scene::Scene s;
  s.dropped.point_line_meshes = 2;
  s.dropped.cameras = 1;
  StatusOr<Asset> asset = scene_asset(s);
  ASSERT_FALSE(asset.ok());
  EXPECT_EQ(asset.status().code(), StatusCode::kInvalidMesh);
  EXPECT_NE(asset.status().message().find("no triangle mesh"), std::string::npos);
  EXPECT_NE(asset.status().message().find("2 point_and_line_meshes"), std::string::npos);
}

TEST(SceneAsset, ExternalTexturesOnlyFromTheAllowedFolder) {
  scene::Scene s;
  s.meshes = {grid(2, 1)};
  s.meshes[0].material = 0;
  scene::Material m;
  m.textures[0].file = "../../etc/passwd";  // looked up by base name in texture_dir only
  s.materials = {m};
  s.nodes = {scene::Node{}};
  s.nodes[0].meshes = {0};
  Json conversion;
  ASSERT_TRUE(scene_asset(s, {}, &conversion).ok());  // the server: never read
  EXPECT_EQ(conversion["dropped"]["textures"], 1);
  SceneAssetOptions cli;
  cli.texture_dir = UNFOLD_SOURCE_DIR "/tests/data/assimp";
  ASSERT_TRUE(scene_asset(s, cli, &conversion).ok());  // no passwd there: dropped, noted
  EXPECT_EQ(conversion["dropped"]["textures"], 1);
  EXPECT_EQ(conversion["textures"], 0);
}

}  // namespace
}  // namespace unfold::gltf
