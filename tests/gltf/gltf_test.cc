// glTF round trips through the library API: every sample of ../shared/meshes/gltf is read,
// unwrapped and written (plain and, for Draco inputs, Draco), then checked with the Khronos
// validator, re-read, compared attribute by attribute through the triangle corners, and its
// stats recomputed from the written file (for Draco: from gltf-transform's decoding). A
// generated disc covers what the samples lack (multi-primitive welding, padded strides, sparse
// morph targets, overwrite). Bad files must give clear errors, never crash (run under ASan).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <iostream>
#include <map>
#include <set>

#include "gltf_test_util.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/metrics.h"

namespace unfold::gltf::test {
namespace {

const std::vector<std::string> kCompared = {"faces", "angle_error_mean_rad", "area_ratio_mean",
                                            "stretch_l2", "flipped_faces"};

UnwrapOptions fast_options() {
  UnwrapOptions o;
  o.parameterize.solver.max_iterations = 50;
  return o;
}

// Metrics recomputed from written positions, triangle corners and glTF UVs (v from the top).
// Vertices are welded by position and UV: an atlas (a surface that is not a disc) keeps its
// seams split.
Metrics recompute(const std::vector<std::array<double, 3>>& positions,
                  const std::vector<std::array<double, 2>>& texcoords,
                  const std::vector<uint32_t>& corners) {
  PolygonMesh mesh;
  std::map<std::array<double, 5>, int> weld;
  std::vector<Vec2d> uv;
  std::vector<int> id(positions.size(), -1);
  for (uint32_t v : corners) {
    if (id[v] >= 0) continue;
    const std::array<double, 5> key = {positions[v][0], positions[v][1], positions[v][2],
                                       texcoords[v][0], texcoords[v][1]};
    auto [it, inserted] = weld.emplace(key, int(mesh.positions.size()));
    if (inserted) {
      mesh.positions.push_back({positions[v][0], positions[v][1], positions[v][2]});
      uv.push_back({texcoords[v][0], 1.0 - texcoords[v][1]});
    }
    id[v] = it->second;
  }
  for (std::size_t t = 0; t + 2 < corners.size(); t += 3) {
    const int a = id[corners[t]], b = id[corners[t + 1]], c = id[corners[t + 2]];
    if (a != b && b != c && a != c) mesh.add_face({a, b, c});
  }
  return compute_metrics(mesh, uv);
}

void expect_metrics_agree(const Metrics& m, const Json& stats, double tol, const std::string& what) {
  EXPECT_EQ(m.faces, stats["faces"].get<int>()) << what;
  EXPECT_EQ(m.flipped_faces, stats["flipped_faces"].get<int>()) << what;
  EXPECT_NEAR(m.angle_error_mean_rad, stats["angle_error_mean_rad"].get<double>(), tol) << what;
  EXPECT_NEAR(m.area_ratio_mean, stats["area_ratio_mean"].get<double>(), tol) << what;
  EXPECT_NEAR(m.stretch_l2, stats["stretch_l2"].get<double>(), tol * 10) << what;
}

struct Counts {
  std::size_t nodes, meshes, materials, textures, images, animations, skins, cameras;
  std::vector<std::size_t> primitives;
  bool operator==(const Counts& o) const {
    return nodes == o.nodes && meshes == o.meshes && materials == o.materials &&
           textures == o.textures && images == o.images && animations == o.animations &&
           skins == o.skins && cameras == o.cameras && primitives == o.primitives;
  }
};
Counts counts(const tinygltf::Model& m) {
  Counts c{m.nodes.size(), m.meshes.size(), m.materials.size(), m.textures.size(),
           m.images.size(), m.animations.size(), m.skins.size(), m.cameras.size(), {}};
  for (const auto& mesh : m.meshes) c.primitives.push_back(mesh.primitives.size());
  return c;
}

// The written asset against the source: same counts; every parameterized primitive has its
// new UVs in [0,1] and every other attribute (and morph target) equal corner by corner; every
// other primitive unchanged. Returns the number of parameterized primitives checked.
void check_round_trip_into(const tinygltf::Model& in, const tinygltf::Model& out,
                           const Json& stats, bool overwrite, int* count) {
  EXPECT_TRUE(counts(in) == counts(out) || overwrite);
  int& parameterized = *count;
  for (std::size_t m = 0; m < in.meshes.size() && m < out.meshes.size(); ++m) {
    for (std::size_t p = 0; p < in.meshes[m].primitives.size(); ++p) {
      const auto& pi = in.meshes[m].primitives[p];
      const auto& po = out.meshes[m].primitives[p];
      const Json& pj = stats["meshes"][m]["primitives"][p];
      const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      if (pj["status"] != "parameterized") {
        EXPECT_TRUE(pj.contains("reason")) << what;
        EXPECT_EQ(pi.mode, po.mode) << what;
        EXPECT_EQ(pi.attributes.size(), po.attributes.size()) << what;
        for (const auto& [name, a] : pi.attributes) {
          AccessorData x, y;
          ASSERT_TRUE(read_accessor(in, a, what, &x).ok());
          ASSERT_TRUE(read_accessor(out, po.attributes.at(name), what, &y).ok()) << what << name;
          EXPECT_EQ(x.bytes, y.bytes) << what << " " << name;
        }
        continue;
      }
      ++parameterized;
      const int slot = pj["texcoord"].get<int>();
      const std::string uv_name = "TEXCOORD_" + std::to_string(slot);
      EXPECT_EQ(po.mode, TINYGLTF_MODE_TRIANGLES) << what;
      EXPECT_EQ(po.attributes.size(), pi.attributes.size() + 1) << what;
      const auto ci = triangle_corners(in, pi), co = triangle_corners(out, po);
      ASSERT_EQ(ci.size(), co.size()) << what;
      AccessorData uv;
      ASSERT_TRUE(read_accessor(out, po.attributes.at(uv_name), what, &uv).ok()) << what;
      EXPECT_EQ(uv.component_type, TINYGLTF_COMPONENT_TYPE_FLOAT);
      EXPECT_EQ(uv.components, 2);
      for (int i = 0; i < uv.count; ++i) {
        for (int c = 0; c < 2; ++c) {
          ASSERT_TRUE(std::isfinite(uv.get(i, c)));
          EXPECT_GE(uv.get(i, c), -1e-6);
          EXPECT_LE(uv.get(i, c), 1 + 1e-6);
        }
      }
      for (const auto& [name, a] : pi.attributes) {
        std::string out_name = name;
        if (overwrite && name == "TEXCOORD_0") out_name = "TEXCOORD_" + std::to_string(pj["old_texcoord_0_moved_to"].get<int>());
        ASSERT_TRUE(po.attributes.count(out_name)) << what << " lost " << name;
        AccessorData x, y;
        ASSERT_TRUE(read_accessor(in, a, what, &x).ok());
        ASSERT_TRUE(read_accessor(out, po.attributes.at(out_name), what, &y).ok());
        for (std::size_t k = 0; k < ci.size(); ++k) {
          ASSERT_EQ(element(x, ci[k]), element(y, co[k])) << what << " " << name << " corner " << k;
        }
      }
      ASSERT_EQ(pi.targets.size(), po.targets.size()) << what;
      for (std::size_t t = 0; t < pi.targets.size(); ++t) {
        for (const auto& [name, a] : pi.targets[t]) {
          AccessorData x, y;
          ASSERT_TRUE(read_accessor(in, a, what, &x).ok());
          ASSERT_TRUE(read_accessor(out, po.targets[t].at(name), what, &y).ok());
          for (std::size_t k = 0; k < ci.size(); ++k) {
            ASSERT_EQ(element(x, ci[k]), element(y, co[k])) << what << " target " << name;
          }
        }
      }
      // Stats recomputed from the written file.
      AccessorData pos;
      ASSERT_TRUE(read_accessor(out, po.attributes.at("POSITION"), what, &pos).ok());
      std::vector<std::array<double, 3>> positions(pos.count);
      std::vector<std::array<double, 2>> tex(uv.count);
      for (int i = 0; i < pos.count; ++i) positions[i] = {pos.get(i, 0), pos.get(i, 1), pos.get(i, 2)};
      for (int i = 0; i < uv.count; ++i) tex[i] = {uv.get(i, 0), uv.get(i, 1)};
      expect_metrics_agree(recompute(positions, tex, co), pj["stats"], 2e-3, what);
    }
  }
}
int check_round_trip(const tinygltf::Model& in, const tinygltf::Model& out, const Json& stats,
                     bool overwrite = false) {
  int count = 0;
  check_round_trip_into(in, out, stats, overwrite, &count);
  return count;
}

// Stats recomputed from gltf-transform's decoding of a (Draco) file.
int check_decoded_stats(const fs::path& file, const Json& stats) {
  const Json decoded = decode_with_gltf_transform(file);
  EXPECT_FALSE(decoded.is_null()) << "gltf-transform cannot read " << file;
  if (decoded.is_null()) return 0;
  int checked = 0;
  for (std::size_t m = 0; m < stats["meshes"].size(); ++m) {
    for (std::size_t p = 0; p < stats["meshes"][m]["primitives"].size(); ++p) {
      const Json& pj = stats["meshes"][m]["primitives"][p];
      if (pj["status"] != "parameterized") continue;
      const Json& dp = decoded["meshes"][m]["primitives"][p];
      const std::string uv_name = pj["texcoord_attribute"];
      EXPECT_TRUE(dp["attributes"].contains(uv_name)) << file;
      if (!dp["attributes"].contains(uv_name)) continue;
      const auto& pv = dp["attributes"]["POSITION"]["values"];
      const auto& tv = dp["attributes"][uv_name]["values"];
      std::vector<std::array<double, 3>> positions(pv.size() / 3);
      std::vector<std::array<double, 2>> tex(tv.size() / 2);
      for (std::size_t i = 0; i < positions.size(); ++i) {
        positions[i] = {pv[3 * i].get<double>(), pv[3 * i + 1].get<double>(), pv[3 * i + 2].get<double>()};
      }
      for (std::size_t i = 0; i < tex.size(); ++i) tex[i] = {tv[2 * i].get<double>(), tv[2 * i + 1].get<double>()};
      std::vector<uint32_t> corners;
      for (const auto& i : dp["indices"]) corners.push_back(i.get<uint32_t>());
      const Metrics decoded_metrics = recompute(positions, tex, corners);
      if (pj["stats"].contains("charts")) {
        // An atlas: 14-bit texcoords move small charts by up to 1/16 texel, which can fold
        // the CAD needles of 2CylinderEngine; the means still agree (to 2e-2).
        EXPECT_NEAR(decoded_metrics.angle_error_mean_rad, pj["stats"]["angle_error_mean_rad"].get<double>(), 2e-2)
            << file.string() << " mesh " << m;
        EXPECT_NEAR(decoded_metrics.area_ratio_mean, pj["stats"]["area_ratio_mean"].get<double>(), 2e-2)
            << file.string() << " mesh " << m;
      } else {
        expect_metrics_agree(decoded_metrics, pj["stats"], 5e-3, file.string() + " mesh " + std::to_string(m));
      }
      ++checked;
    }
  }
  return checked;
}

Status read_bytes(const std::string& bytes) { return read_asset_from_memory(bytes, "").status(); }

void expect_error(const std::string& bytes, const std::string& needle) {
  const Status s = read_bytes(bytes);
  EXPECT_FALSE(s.ok()) << needle;
  EXPECT_NE(s.message().find(needle), std::string::npos) << s.ToString() << " (expected " << needle << ")";
}

bool has_draco(const fs::path& file) {
  return read_file(file).find("KHR_draco_mesh_compression") != std::string::npos;
}

class GltfSample : public ::testing::TestWithParam<fs::path> {};
constexpr std::size_t kSmallTestMaxTriangles = 20000;

TEST_P(GltfSample, RoundTripsValidAndIntact) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path src = GetParam();
  const std::string ext = src.extension().string();
  StatusOr<Asset> original = read_asset(src.string());
  ASSERT_TRUE(original.ok()) << original.status().ToString();
  // Under the sanitizers (UNFOLD_SMALL_TESTS=1) the atlas of 2CylinderEngine's ~100k triangles
  // takes minutes per variant: the Release run covers the large samples.
  if (small_tests() && original->num_triangles() > kSmallTestMaxTriangles)
    GTEST_SKIP() << original->num_triangles() << " triangles (UNFOLD_SMALL_TESTS=1)";
  StatusOr<Asset> asset = read_asset(src.string());
  ASSERT_TRUE(asset.ok());
  StatusOr<Json> stats = unwrap_asset(&*asset, fast_options());
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  for (const auto& key : {"faces", "angle_error_mean_rad", "termination", "notes", "asset", "meshes"}) {
    EXPECT_TRUE(stats->contains(key)) << key;
  }
  const fs::path dir = temp_dir(sample_name(src));

  // Plain output, same container.
  const fs::path plain = dir / ("plain" + ext);
  WriteOptions wo;
  wo.draco = DracoOutput::kOff;
  ASSERT_TRUE(write_asset(*asset, plain.string(), wo).ok());
  const Json report = validate(plain);
  EXPECT_EQ(report["errors"], 0) << report.dump();
  EXPECT_FALSE(has_draco(plain));
  StatusOr<Asset> back = read_asset(plain.string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  const int parameterized = check_round_trip(original->impl().model, back->impl().model, *stats);
  EXPECT_EQ(parameterized, (*stats)["asset"]["parameterized_primitives"].get<int>());
  // Every sample has triangles (discs, or surfaces the atlas cuts into discs): a round trip
  // that parameterizes nothing checks nothing above but pass-through bytes.
  std::cout << "[gltf] " << sample_name(src) << ": " << parameterized << " parameterized primitive(s)" << std::endl;
  EXPECT_GT(parameterized, 0) << src << ": no primitive parameterized";
  // The stats are in the asset too.
  const std::string text = read_file(plain);
  if (parameterized > 0) {
    EXPECT_NE(text.find("\"unfold\""), std::string::npos);
  }

  // Draco in -> Draco out (the default), decodable by gltf-transform with the same stats.
  if (original->had_draco()) {
    const fs::path draco = dir / ("draco" + ext);
    ASSERT_TRUE(write_asset(*asset, draco.string()).ok());
    EXPECT_TRUE(has_draco(draco));
    const Json dreport = validate(draco);
    EXPECT_EQ(dreport["errors"], 0) << dreport.dump();
    StatusOr<Asset> dback = read_asset(draco.string());
    ASSERT_TRUE(dback.ok()) << dback.status().ToString();
    EXPECT_TRUE(counts(original->impl().model) == counts(dback->impl().model));
    EXPECT_EQ(check_decoded_stats(draco, *stats), parameterized);
  }
}

INSTANTIATE_TEST_SUITE_P(Samples, GltfSample, ::testing::ValuesIn(sample_files()),
                         [](const ::testing::TestParamInfo<fs::path>& p) { return sample_name(p.param); });

TEST(GltfSamples, FixtureIsThere) { EXPECT_GE(sample_files().size(), 10u); }

// ---- the generated disc ----

// `asset` written to `out`, checked by the Khronos validator (no error, no warning), read back.
StatusOr<Asset> written_valid_and_read(const Asset& asset, const fs::path& out) {
  const Status written = write_asset(asset, out.string());
  EXPECT_TRUE(written.ok()) << written.ToString();
  if (!written.ok()) return written;
  const Json report = validate(out);
  EXPECT_EQ(report["errors"], 0) << report.dump();
  EXPECT_EQ(report["warnings"], 0) << report.dump();
  return read_asset(out.string());
}

TEST(GltfDisc, WeldsPrimitivesAndCarriesEveryAttribute) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("disc");
  write_file(dir / "disc.glb", make_disc_glb());
  StatusOr<Asset> original = read_asset((dir / "disc.glb").string());
  ASSERT_TRUE(original.ok()) << original.status().ToString();
  EXPECT_EQ(validate(dir / "disc.glb")["errors"], 0) << validate(dir / "disc.glb").dump();
  StatusOr<Asset> asset = read_asset((dir / "disc.glb").string());
  StatusOr<Json> stats = unwrap_asset(&*asset, fast_options());
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  const Json& prims = (*stats)["meshes"][0]["primitives"];
  ASSERT_EQ(prims.size(), 2u);
  for (const auto& pj : prims) {
    EXPECT_EQ(pj["status"], "parameterized") << stats->dump(1);
    EXPECT_EQ(pj["texcoord"], 2);  // 0 and 1 are taken
    EXPECT_EQ(pj["welded_with_mesh"], true);
    EXPECT_EQ(pj["stats"]["flipped_faces"], 0);
  }
  EXPECT_EQ((*stats)["meshes"][0]["status"], "parameterized");
  EXPECT_EQ((*stats)["faces"], 2 * 11 * 11);
  for (const char* ext : {".glb", ".gltf"}) {
    StatusOr<Asset> back = written_valid_and_read(*asset, dir / (std::string("out") + ext));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(check_round_trip(original->impl().model, back->impl().model, *stats), 2);
    // The material still samples TEXCOORD_0.
    EXPECT_EQ(back->impl().model.materials[0].pbrMetallicRoughness.baseColorTexture.texCoord, 0);
  }
  // --embed: one self-contained file.
  WriteOptions embed;
  embed.embed = true;
  ASSERT_TRUE(write_asset(*asset, (dir / "embedded.gltf").string(), embed).ok());
  const std::string text = read_file(dir / "embedded.gltf");
  EXPECT_NE(text.find("data:application/octet-stream;base64,"), std::string::npos);
  EXPECT_EQ(validate(dir / "embedded.gltf")["errors"], 0);
}

// A skinned disc (JOINTS_0 / WEIGHTS_0, a skin with inverse bind matrices, morph target too):
// parameterized, every skinning attribute carried corner by corner through the vertex map, the
// skin and its matrices unchanged, validator clean.
TEST(GltfDisc, SkinnedMeshKeepsItsSkin) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("disc_skinned");
  DiscOptions skinned;
  skinned.skinned = true;
  write_file(dir / "skinned.glb", make_disc_glb(skinned));
  const Json input_report = validate(dir / "skinned.glb");
  ASSERT_EQ(input_report["errors"], 0) << input_report.dump();
  // The fixture's only warning is its data-URI texture inside a GLB (the output embeds it).
  for (const Json& m : input_report["messages"])
    EXPECT_TRUE(m["severity"] != 1 || m["code"] == "DATA_URI_GLB") << m.dump();
  StatusOr<Asset> original = read_asset((dir / "skinned.glb").string());
  ASSERT_TRUE(original.ok()) << original.status().ToString();
  StatusOr<Asset> asset = read_asset((dir / "skinned.glb").string());
  StatusOr<Json> stats = unwrap_asset(&*asset, fast_options());
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  for (const char* ext : {".glb", ".gltf"}) {
    StatusOr<Asset> back = written_valid_and_read(*asset, dir / (std::string("out") + ext));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    const tinygltf::Model& in = original->impl().model;
    const tinygltf::Model& got = back->impl().model;
    EXPECT_EQ(check_round_trip(in, got, *stats), 2);
    ASSERT_EQ(got.skins.size(), 1u);
    EXPECT_EQ(got.skins[0].joints, in.skins[0].joints);
    EXPECT_EQ(got.skins[0].skeleton, in.skins[0].skeleton);
    EXPECT_EQ(got.nodes[0].skin, 0);
    AccessorData x, y;
    ASSERT_TRUE(read_accessor(in, in.skins[0].inverseBindMatrices, "inverse bind matrices", &x).ok());
    ASSERT_TRUE(read_accessor(got, got.skins[0].inverseBindMatrices, "inverse bind matrices", &y).ok());
    EXPECT_EQ(x.bytes, y.bytes);
    for (const auto& p : got.meshes[0].primitives) {
      EXPECT_TRUE(p.attributes.count("JOINTS_0") && p.attributes.count("WEIGHTS_0"));
    }
  }
}

TEST(GltfDisc, OverwriteMovesTheOldSetAndUpdatesTheMaterial) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("disc_overwrite");
  write_file(dir / "disc.glb", make_disc_glb());
  StatusOr<Asset> original = read_asset((dir / "disc.glb").string());
  StatusOr<Asset> asset = read_asset((dir / "disc.glb").string());
  UnwrapOptions o = fast_options();
  o.overwrite = true;
  StatusOr<Json> stats = unwrap_asset(&*asset, o);
  ASSERT_TRUE(stats.ok());
  for (const auto& pj : (*stats)["meshes"][0]["primitives"]) {
    EXPECT_EQ(pj["texcoord"], 0);
    EXPECT_EQ(pj["old_texcoord_0_moved_to"], 2);
  }
  ASSERT_TRUE(write_asset(*asset, (dir / "out.glb").string()).ok());
  EXPECT_EQ(validate(dir / "out.glb")["errors"], 0) << validate(dir / "out.glb").dump();
  StatusOr<Asset> back = read_asset((dir / "out.glb").string());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->impl().model.materials.size(), 1u);
  EXPECT_EQ(back->impl().model.materials[0].pbrMetallicRoughness.baseColorTexture.texCoord, 2);
  check_round_trip(original->impl().model, back->impl().model, *stats, /*overwrite=*/true);
}

// The JSON chunk of a GLB edited by `edit`, the BIN chunk kept.
std::string edit_glb_json(const std::string& glb, const std::function<void(Json*)>& edit) {
  uint32_t json_length;
  std::memcpy(&json_length, glb.data() + 12, 4);
  Json doc = Json::parse(glb.substr(20, json_length));
  edit(&doc);
  std::string json = doc.dump();
  while (json.size() % 4) json += ' ';
  const std::string rest = glb.substr(20 + json_length);
  std::string out = glb.substr(0, 20);
  const uint32_t total = static_cast<uint32_t>(20 + json.size() + rest.size());
  const uint32_t length = static_cast<uint32_t>(json.size());
  std::memcpy(&out[8], &total, 4);
  std::memcpy(&out[12], &length, 4);
  return out + json + rest;
}

TEST(GltfDisc, OverwriteClonesAMaterialSharedWithAnUnchangedPrimitive) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("disc_overwrite_shared");
  // A third primitive: the first one's vertices as POINTS, same material; it passes through.
  write_file(dir / "disc.glb", edit_glb_json(make_disc_glb(), [](Json* doc) {
               Json points = (*doc)["meshes"][0]["primitives"][0];
               points.erase("indices");
               points.erase("targets");
               points["mode"] = 0;
               (*doc)["meshes"][0]["primitives"].push_back(points);
               (*doc)["meshes"][0].erase("weights");
               (*doc)["meshes"][0]["primitives"][0].erase("targets");
               (*doc)["meshes"][0]["primitives"][1].erase("targets");
             }));
  ASSERT_EQ(validate(dir / "disc.glb")["errors"], 0) << validate(dir / "disc.glb").dump();
  StatusOr<Asset> asset = read_asset((dir / "disc.glb").string());
  ASSERT_TRUE(asset.ok()) << asset.status().ToString();
  UnwrapOptions o = fast_options();
  o.overwrite = true;
  StatusOr<Json> stats = unwrap_asset(&*asset, o);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ((*stats)["meshes"][0]["primitives"][2]["status"], "passed_through");
  ASSERT_TRUE(write_asset(*asset, (dir / "out.glb").string()).ok());
  EXPECT_EQ(validate(dir / "out.glb")["errors"], 0) << validate(dir / "out.glb").dump();
  StatusOr<Asset> back = read_asset((dir / "out.glb").string());
  ASSERT_TRUE(back.ok());
  const tinygltf::Model& m = back->impl().model;
  ASSERT_EQ(m.materials.size(), 2u);
  const auto& prims = m.meshes[0].primitives;
  EXPECT_EQ(prims[0].material, prims[1].material);
  EXPECT_NE(prims[0].material, prims[2].material);
  EXPECT_EQ(m.materials[prims[0].material].pbrMetallicRoughness.baseColorTexture.texCoord, 2);
  EXPECT_EQ(m.materials[prims[2].material].pbrMetallicRoughness.baseColorTexture.texCoord, 0);
}

TEST(GltfDisc, DracoOutputDecodesWithTheSameStats) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("disc_draco");
  DiscOptions d;
  d.morph_target = false;  // KHR_draco_mesh_compression has no morph targets
  write_file(dir / "disc.glb", make_disc_glb(d));
  StatusOr<Asset> asset = read_asset((dir / "disc.glb").string());
  ASSERT_TRUE(asset.ok());
  StatusOr<Json> stats = unwrap_asset(&*asset, fast_options());
  ASSERT_TRUE(stats.ok());
  WriteOptions wo;
  wo.draco = DracoOutput::kOn;
  for (const char* ext : {".glb", ".gltf"}) {
    const fs::path out = dir / (std::string("out") + ext);
    ASSERT_TRUE(write_asset(*asset, out.string(), wo).ok());
    EXPECT_TRUE(has_draco(out));
    EXPECT_EQ(validate(out)["errors"], 0) << validate(out).dump();
    StatusOr<Asset> back = read_asset(out.string());
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_TRUE(back->had_draco());
    EXPECT_EQ(check_decoded_stats(out, *stats), 2);
  }
}

// EXT_meshopt_compression (+ KHR_mesh_quantization, as gltf-transform writes it): decoded,
// unwrapped, written uncompressed and valid.
TEST(GltfMeshopt, DecodesAndWritesUncompressed) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("meshopt");
  write_file(dir / "disc.glb", make_disc_glb());
  for (const char* ext : {".glb", ".gltf"}) {
    const fs::path packed = dir / (std::string("packed") + ext);
    int rc = 0;
    const std::string log = run_capture(node_modules() + "/.bin/gltf-transform meshopt " +
                                            (dir / "disc.glb").string() + " " + packed.string() + " 2>&1",
                                        &rc);
    ASSERT_EQ(rc, 0) << log;
    ASSERT_NE(read_file(packed).find("EXT_meshopt_compression"), std::string::npos);
    StatusOr<Asset> asset = read_asset(packed.string());
    ASSERT_TRUE(asset.ok()) << asset.status().ToString();
    StatusOr<Asset> original = read_asset(packed.string());
    StatusOr<Json> stats = unwrap_asset(&*asset, fast_options());
    ASSERT_TRUE(stats.ok()) << stats.status().ToString();
    EXPECT_EQ((*stats)["asset"]["parameterized_primitives"], 2) << stats->dump(1);
    const fs::path out = dir / (std::string("out") + ext);
    ASSERT_TRUE(write_asset(*asset, out.string()).ok());
    EXPECT_EQ(read_file(out).find("EXT_meshopt_compression"), std::string::npos);
    const Json report = validate(out);
    EXPECT_EQ(report["errors"], 0) << report.dump();
    StatusOr<Asset> back = read_asset(out.string());
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(check_round_trip(original->impl().model, back->impl().model, *stats), 2);
  }
}

TEST(GltfBadFiles, CorruptMeshoptIsAnError) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("meshopt_bad");
  write_file(dir / "disc.glb", make_disc_glb());
  int rc = 0;
  run_capture(node_modules() + "/.bin/gltf-transform meshopt " +
                  (dir / "disc.glb").string() + " " + (dir / "packed.glb").string() + " 2>&1",
              &rc);
  ASSERT_EQ(rc, 0);
  std::string bytes = read_file(dir / "packed.glb");
  uint32_t json_length;
  std::memcpy(&json_length, &bytes[12], 4);
  for (std::size_t i = 20 + json_length + 8; i < bytes.size(); ++i) bytes[i] = char(0xff);
  expect_error(bytes, "meshopt");
}

// ---- bad files ----


TEST(GltfBadFiles, TruncatedAndWrongChunkLengths) {
  const std::string glb = make_disc_glb();
  for (std::size_t n : {std::size_t(0), std::size_t(4), std::size_t(11), std::size_t(12),
                        std::size_t(19), std::size_t(20), std::size_t(100), glb.size() / 2,
                        glb.size() - 1}) {
    const Status s = read_bytes(glb.substr(0, n));
    EXPECT_FALSE(s.ok()) << n;
  }
  expect_error(glb.substr(0, glb.size() - 4), "truncated");
  std::string wrong = glb;
  const uint32_t big = 1u << 30;
  std::memcpy(&wrong[12], &big, 4);  // JSON chunk length
  expect_error(wrong, "JSON chunk length");
  wrong = glb;
  const uint32_t v1 = 1;
  std::memcpy(&wrong[4], &v1, 4);
  expect_error(wrong, "only glTF 2.0");
}

TEST(GltfBadFiles, ClearErrorsNamingTheDefect) {
  expect_error(R"({"asset": {"version": "1.0"}})", "glTF 1.0");
  expect_error(R"({"meshes": []})", "asset.version");
  expect_error(std::string(100000, '[') + std::string(100000, ']'), "nests deeper");
  expect_error("{\"asset\": {\"version\": \"2.0\"", "invalid JSON");
  expect_error(R"({"asset": {"version": "2.0"}, "extensionsRequired": ["EXT_unknown_compression"],
                  "extensionsUsed": ["EXT_unknown_compression"]})",
               "required extension EXT_unknown_compression");
  DiscOptions nan;
  nan.nan_position = true;
  expect_error(make_disc_glb(nan), "not finite");
  DiscOptions past;
  past.index_past_end = 7;
  expect_error(make_disc_glb(past), "past the vertex count");
  // An accessor reaching past its buffer view.
  expect_error(R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": 12, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],
    "bufferViews": [{"buffer": 0, "byteLength": 12}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]})",
               "needs bytes up to 24");
  // Missing external buffer and image (read from a folder).
  const fs::path dir = temp_dir("missing");
  write_file(dir / "a.gltf", R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": 12, "uri": "missing.bin"}]})");
  StatusOr<Asset> a = read_asset((dir / "a.gltf").string());
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("missing.bin"), std::string::npos) << a.status().ToString();
  write_file(dir / "b.gltf", R"({"asset": {"version": "2.0"}, "images": [{"uri": "missing.png"}]})");
  StatusOr<Asset> b = read_asset((dir / "b.gltf").string());
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("missing.png"), std::string::npos) << b.status().ToString();
  EXPECT_FALSE(read_asset((dir / "nothing.glb").string()).ok());
}

TEST(GltfBadFiles, CorruptDracoIsAnErrorNotAnEmptyMesh) {
  const fs::path src = corpus::path("gltf/Box/glTF-Draco-Binary/Box_Draco.glb");
  ASSERT_TRUE(fs::exists(src)) << src << " missing (the test corpus)";
  std::string bytes = read_file(src);
  ASSERT_TRUE(read_bytes(bytes).ok());
  // Zero the BIN chunk (the Draco data) after its header.
  uint32_t json_length;
  std::memcpy(&json_length, &bytes[12], 4);
  const std::size_t bin = 20 + json_length + 8;
  for (std::size_t i = bin; i < bytes.size(); ++i) bytes[i] = 0;
  expect_error(bytes, "Draco");
}

// Deterministic corruptions of every small sample: each must be refused or processed
// without crashing (the sanitizer build checks for out-of-bounds reads).
TEST(GltfBadFiles, CorruptVariantsNeverCrash) {
  std::vector<std::string> inputs = {make_disc_glb()};
  for (const auto& f : sample_files()) {
    if (f.extension() == ".glb" && fs::file_size(f) < 300000) inputs.push_back(read_file(f));
  }
  uint64_t state = 12345;
  auto next = [&]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<uint32_t>(state >> 33);
  };
  const int variants = small_tests() ? 20 : 60;
  int read_ok = 0, total = 0;
  const fs::path dir = temp_dir("corrupt");
  for (const std::string& original : inputs) {
    uint32_t json_length = 0;
    std::memcpy(&json_length, original.data() + 12, 4);
    for (int v = 0; v < variants; ++v) {
      std::string bytes = original;
      const int flips = 1 + next() % 4;
      for (int k = 0; k < flips; ++k) {
        // Mostly in the JSON (numbers, lengths), sometimes in the binary data.
        const std::size_t span = (v % 3 == 0) ? bytes.size() : std::min<std::size_t>(bytes.size(), 20 + json_length);
        const std::size_t at = next() % span;
        bytes[at] = (v % 2) ? static_cast<char>(next()) : static_cast<char>('0' + next() % 10);
      }
      if (v % 7 == 0) bytes.resize(next() % bytes.size());
      ++total;
      StatusOr<Asset> asset = read_asset_from_memory(bytes, "");
      if (!asset.ok()) {
        EXPECT_FALSE(asset.status().message().empty());
        continue;
      }
      ++read_ok;
      // Under the sanitizers only the disc's variants are unwrapped; the samples' variants are
      // decoded (their atlases took over 600 s there). The Release run unwraps them all.
      if (small_tests() && &original != &inputs.front()) continue;
      UnwrapOptions o = fast_options();
      o.parameterize.solver.max_iterations = 5;
      StatusOr<Json> stats = unwrap_asset(&*asset, o);
      if (stats.ok()) {
        (void)write_asset(*asset, (dir / "out.glb").string());
      }
    }
  }
  std::printf("corrupt variants: %d of %d read\n", read_ok, total);
}

}  // namespace
}  // namespace unfold::gltf::test
