// The neutral scene message (unfold/scene/scene_message.h): round trips, and every defect the
// parser must refuse (it reads what a possibly compromised decoder child wrote), including every
// truncation and single-byte corruption of a valid message.
#include "unfold/scene/scene_message.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "unfold/scene/assimp_formats.h"

namespace unfold::scene {
namespace {

Scene two_meshes() {
  Scene s;
  Material m;
  m.name = "red";
  m.base_color = {1, 0, 0, 0.5f};
  m.textures[0].mime = "image/png";
  m.textures[0].bytes = std::string("\x89PNG\r\n\x1a\n....", 12);
  m.textures[1].file = "normal.png";
  m.textures[1].uv_set = 1;
  s.materials.push_back(m);
  Mesh a;
  a.name = "quad";
  a.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  a.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  a.colors = std::vector<float>(16, 0.5f);
  a.uv_sets = {{0, 0, 1, 0, 1, 1, 0, 1}, {0, 0, 2, 0, 2, 2, 0, 2}};
  a.indices = {0, 1, 2, 0, 2, 3};
  a.material = 0;
  s.meshes.push_back(a);
  Mesh b;
  b.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  b.indices = {0, 1, 2};
  s.meshes.push_back(b);
  Node root;
  root.name = "root";
  Node child;
  child.parent = 0;
  child.matrix[12] = 5;
  child.meshes = {0, 1};
  s.nodes = {root, child};
  s.dropped.animations = 2;
  s.dropped.cameras = 1;
  s.notes = {"a note"};
  return s;
}

TEST(SceneMessage, RoundTripKeepsEverything) {
  const Scene s = two_meshes();
  ASSERT_TRUE(validate_scene(s).ok());
  const std::string bytes = encode_scene_message(s, kSceneFlagNetworkIsolated);
  uint32_t flags = 0;
  StatusOr<Scene> back = decode_scene_message(bytes, {}, &flags);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(flags, kSceneFlagNetworkIsolated);
  ASSERT_EQ(back->meshes.size(), 2u);
  EXPECT_EQ(back->meshes[0].positions, s.meshes[0].positions);
  EXPECT_EQ(back->meshes[0].normals, s.meshes[0].normals);
  EXPECT_EQ(back->meshes[0].colors, s.meshes[0].colors);
  EXPECT_EQ(back->meshes[0].uv_sets, s.meshes[0].uv_sets);
  EXPECT_EQ(back->meshes[0].indices, s.meshes[0].indices);
  EXPECT_EQ(back->meshes[0].material, 0);
  EXPECT_EQ(back->meshes[1].material, -1);
  EXPECT_TRUE(back->meshes[1].normals.empty());
  ASSERT_EQ(back->materials.size(), 1u);
  EXPECT_EQ(back->materials[0].name, "red");
  EXPECT_EQ(back->materials[0].base_color, s.materials[0].base_color);
  EXPECT_EQ(back->materials[0].textures[0].bytes, s.materials[0].textures[0].bytes);
  EXPECT_EQ(back->materials[0].textures[0].mime, "image/png");
  EXPECT_EQ(back->materials[0].textures[1].file, "normal.png");
  EXPECT_EQ(back->materials[0].textures[1].uv_set, 1u);
  EXPECT_FALSE(back->materials[0].textures[2].present());
  ASSERT_EQ(back->nodes.size(), 2u);
  EXPECT_EQ(back->nodes[1].parent, 0);
  EXPECT_EQ(back->nodes[1].matrix[12], 5.0f);
  EXPECT_EQ(back->nodes[1].meshes, (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(back->dropped.animations, 2u);
  EXPECT_EQ(back->dropped.cameras, 1u);
  EXPECT_EQ(back->notes, s.notes);
  // The same bytes again: the writer is a function of the scene.
  EXPECT_EQ(encode_scene_message(*back, flags), bytes);
}

// Every prefix of a valid message is refused (a child killed mid-write), never read past.
TEST(SceneMessage, EveryTruncationIsRefused) {
  const std::string bytes = encode_scene_message(two_meshes());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    StatusOr<Scene> s = decode_scene_message(std::string_view(bytes.data(), n));
    ASSERT_FALSE(s.ok()) << "prefix of " << n << " bytes";
    EXPECT_EQ(s.status().code(), StatusCode::kInvalidMesh);
  }
  EXPECT_FALSE(decode_scene_message(bytes + "x").ok());  // a byte after the trailer
}

// Each byte set to 0xff in turn: either still a valid scene (a float or a name changed) or a
// clear refusal; never a crash, and what is accepted passes validate_scene.
TEST(SceneMessage, EverySingleByteCorruptionIsSafe) {
  const std::string bytes = encode_scene_message(two_meshes());
  int refused = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (unsigned char v : {0x00, 0x7f, 0xff}) {
      std::string bad = bytes;
      bad[i] = static_cast<char>(v);
      StatusOr<Scene> s = decode_scene_message(bad);
      if (s.ok()) {
        EXPECT_TRUE(validate_scene(*s).ok());
      } else {
        ++refused;
        EXPECT_EQ(s.status().code(), StatusCode::kInvalidMesh);
      }
    }
  }
  EXPECT_GT(refused, 0);
}

std::string expect_refused(const Scene& s) {
  const Status v = validate_scene(s);
  EXPECT_FALSE(v.ok());
  StatusOr<Scene> d = decode_scene_message(encode_scene_message(s));
  EXPECT_FALSE(d.ok());
  return d.ok() ? std::string() : d.status().message();
}

TEST(SceneMessage, RefusesDefects) {
  {
    Scene s = two_meshes();
    s.meshes[0].indices[4] = 4;
    EXPECT_NE(expect_refused(s).find("index 4 of triangle 1 is not below the 4 vertices"),
              std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.meshes[0].positions[5] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_NE(expect_refused(s).find("not finite"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.meshes[0].uv_sets[1][3] = std::numeric_limits<float>::infinity();
    EXPECT_NE(expect_refused(s).find("UV that is not finite"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.nodes[0].parent = 1;  // 0 -> 1 -> 0
    EXPECT_NE(expect_refused(s).find("form a cycle"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.nodes[1].parent = 1;
    EXPECT_NE(expect_refused(s).find("its own parent"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.nodes[1].parent = 7;
    EXPECT_NE(expect_refused(s).find("names parent 7"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.nodes[1].meshes.push_back(2);
    EXPECT_NE(expect_refused(s).find("names mesh 2"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.meshes[1].material = 3;
    EXPECT_NE(expect_refused(s).find("names material 3"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.materials[0].base_color[1] = 2;
    EXPECT_NE(expect_refused(s).find("outside [0,1]"), std::string::npos);
  }
  {
    Scene s = two_meshes();
    s.nodes[1].matrix[3] = std::numeric_limits<float>::infinity();
    EXPECT_NE(expect_refused(s).find("matrix entry"), std::string::npos);
  }
}

TEST(SceneMessage, LimitsAreAppliedBeforeAllocating) {
  const std::string bytes = encode_scene_message(two_meshes());
  SceneLimits tight;
  tight.max_triangles = 2;
  StatusOr<Scene> s = decode_scene_message(bytes, tight);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("more than 2 triangles"), std::string::npos);
  tight = {};
  tight.max_message_bytes = bytes.size() - 1;
  EXPECT_FALSE(decode_scene_message(bytes, tight).ok());
  tight = {};
  tight.max_string_bytes = 3;
  s = decode_scene_message(bytes, tight);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("more than the limit of 3"), std::string::npos);

  // A header that claims 1M nodes in a few bytes is refused by its size, at once.
  std::string huge = bytes.substr(0, 8 + 4 + 4);
  for (uint32_t v : {0u, 0u, 1000000u, 0u}) {
    for (int k = 0; k < 4; ++k) huge.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  }
  huge += std::string(32, '\0') + "ENDSCENE";
  s = decode_scene_message(huge);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("runs past the end"), std::string::npos);
  // A mesh that claims 2^32-1 vertices: refused by the bytes left, not by an allocation.
  Scene one;
  one.meshes.push_back(Mesh{});
  std::string m = encode_scene_message(one);
  const std::size_t vertices_at = 8 + 4 * 6 + 4 * 8 + 4 + 4;  // header, name, material
  for (int k = 0; k < 4; ++k) m[vertices_at + k] = '\xff';
  s = decode_scene_message(m);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("more than"), std::string::npos) << s.status().message();
}

TEST(SceneMessage, RefusesWrongMagicAndVersion) {
  std::string bytes = encode_scene_message(two_meshes());
  std::string bad = bytes;
  bad[0] = 'X';
  EXPECT_NE(decode_scene_message(bad).status().message().find("magic"), std::string::npos);
  bad = bytes;
  bad[8] = 2;
  EXPECT_NE(decode_scene_message(bad).status().message().find("version 2"), std::string::npos);
  EXPECT_FALSE(decode_scene_message("").ok());
}

TEST(AssimpFormats, RoutesByExtensionNotNativeFormats) {
  ASSERT_NE(assimp_format_for_path("a/b/Model.FBX"), nullptr);
  EXPECT_EQ(assimp_format_for_path("a/b/Model.FBX")->name, "fbx");
  EXPECT_EQ(assimp_format_for_path("x.dae")->media_types.front(), "model/vnd.collada+xml");
  for (const char* native :
       {"a.obj", "a.off", "a.ply", "a.stl", "a.gltf", "a.glb", "a.xml", "noext"}) {
    EXPECT_EQ(assimp_format_for_path(native), nullptr) << native;
  }
}

}  // namespace
}  // namespace unfold::scene
