// glTF repack (unfold/gltf/gltf_repack.h) of CesiumMilkTruck, whose TEXCOORD_0 is an artist's
// atlas: written, passed through the Khronos validator, read back; the old set is kept, the new
// one lies in [0,1]^2 and every island (welded by position and UV, as the test welds it) is the
// old one moved by a similarity, to 1e-6 in texture units (the UVs are 32-bit floats).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <numeric>

#include "gltf_test_util.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/gltf/gltf_repack.h"

namespace unfold::gltf::test {
namespace {

const fs::path kTruck = corpus::path("gltf/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb");

// Largest residual of the best similarity from `old_uv` to `new_uv` over each island (components
// of the corners' welded (position, old UV) vertices sharing a triangle).
double worst_island_residual(const tinygltf::Model& model, const tinygltf::Primitive& prim,
                             const std::string& old_set, const std::string& new_set) {
  AccessorData pos, a, b;
  EXPECT_TRUE(read_accessor(model, prim.attributes.at("POSITION"), "POSITION", &pos).ok());
  EXPECT_TRUE(read_accessor(model, prim.attributes.at(old_set), old_set, &a).ok());
  EXPECT_TRUE(read_accessor(model, prim.attributes.at(new_set), new_set, &b).ok());
  std::map<std::array<double, 5>, int> weld;
  std::vector<int> id(pos.count);
  for (int v = 0; v < pos.count; ++v) {
    const std::array<double, 5> key = {pos.get(v, 0), pos.get(v, 1), pos.get(v, 2), a.get(v, 0),
                                       a.get(v, 1)};
    id[v] = weld.emplace(key, static_cast<int>(weld.size())).first->second;
  }
  std::vector<int> parent(weld.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  const std::vector<uint32_t> corners = triangle_corners(model, prim);
  for (std::size_t t = 0; t + 2 < corners.size(); t += 3) {
    parent[root(id[corners[t + 1]])] = root(id[corners[t]]);
    parent[root(id[corners[t + 2]])] = root(id[corners[t]]);
  }
  std::map<int, std::vector<int>> islands;  // root -> vertices
  for (uint32_t v : corners) islands[root(id[v])].push_back(static_cast<int>(v));
  double worst = 0;
  for (const auto& [r, vs] : islands) {
    double pc[2] = {0, 0}, qc[2] = {0, 0};
    for (int v : vs)
      for (int k = 0; k < 2; ++k) {
        pc[k] += a.get(v, k) / vs.size();
        qc[k] += b.get(v, k) / vs.size();
      }
    double dot = 0, crs = 0, norm = 0;
    for (int v : vs) {
      const double px = a.get(v, 0) - pc[0], py = a.get(v, 1) - pc[1], qx = b.get(v, 0) - qc[0],
                   qy = b.get(v, 1) - qc[1];
      dot += px * qx + py * qy;
      crs += px * qy - py * qx;
      norm += px * px + py * py;
    }
    const double c = norm > 0 ? dot / norm : 0, s = norm > 0 ? crs / norm : 0;
    for (int v : vs) {
      const double px = a.get(v, 0) - pc[0], py = a.get(v, 1) - pc[1];
      worst = std::max(worst, std::hypot(c * px - s * py + qc[0] - b.get(v, 0),
                                         s * px + c * py + qc[1] - b.get(v, 1)));
    }
  }
  return worst;
}

TEST(RepackGltf, MilkTruckIsValidAndKeepsItsIslands) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  StatusOr<Asset> asset = read_asset(kTruck.string());
  ASSERT_TRUE(asset.ok()) << asset.status().ToString();
  RepackAssetOptions options;
  options.repack.packing.resolution = 512;
  StatusOr<Json> stats = repack_asset(&*asset, options);
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  EXPECT_GT((*stats)["islands"].get<int>(), 1);
  EXPECT_GE((*stats)["packing_efficiency"].get<double>(), 0.0);
  EXPECT_LT((*stats)["max_shape_error"].get<double>(), 1e-9);
  // The truck's windows and glass have no TEXCOORD_0: they pass through, the rest is repacked.
  EXPECT_EQ((*stats)["asset"]["passed_through_primitives"], 2) << stats->dump();
  EXPECT_EQ((*stats)["asset"]["repacked_primitives"], 2) << stats->dump();
  EXPECT_GT((*stats)["stacks"].get<int>(), 0) << "the wheels share their texture";

  const fs::path out = temp_dir("repack_truck") / "out.glb";
  ASSERT_TRUE(write_asset(*asset, out.string()).ok());
  const Json report = validate(out);
  EXPECT_EQ(report["errors"], 0) << report.dump();
  StatusOr<Asset> back = read_asset(out.string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  StatusOr<Asset> original = read_asset(kTruck.string());
  const tinygltf::Model& model = back->impl().model;
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    for (std::size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      const Json& pj = (*stats)["meshes"][m]["primitives"][p];
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      ASSERT_EQ(pj["status"], prim.attributes.count("TEXCOORD_0") ? "repacked" : "passed_through")
          << pj.dump();
      if (pj["status"] != "repacked") continue;
      const std::string set = pj["texcoord_attribute"];
      EXPECT_NE(set, "TEXCOORD_0");
      AccessorData uv, old_uv, source_uv;
      ASSERT_TRUE(read_accessor(model, prim.attributes.at(set), set, &uv).ok());
      for (int v = 0; v < uv.count; ++v) {
        ASSERT_TRUE(uv.get(v, 0) >= 0 && uv.get(v, 0) <= 1 && uv.get(v, 1) >= 0 &&
                    uv.get(v, 1) <= 1)
            << set << " " << v;
      }
      // The old set is untouched.
      ASSERT_TRUE(read_accessor(model, prim.attributes.at("TEXCOORD_0"), "old", &old_uv).ok());
      const tinygltf::Model& source = original->impl().model;
      ASSERT_TRUE(read_accessor(source, source.meshes[m].primitives[p].attributes.at("TEXCOORD_0"),
                                "source", &source_uv)
                      .ok());
      EXPECT_EQ(old_uv.bytes, source_uv.bytes);
      EXPECT_LT(worst_island_residual(model, prim, "TEXCOORD_0", set), 1e-6)
          << "mesh " << m << " primitive " << p;
    }
  }
}

TEST(RepackGltf, OverwriteMovesTheOldSetAndItsMaterials) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  StatusOr<Asset> asset = read_asset(kTruck.string());
  ASSERT_TRUE(asset.ok());
  RepackAssetOptions options;
  options.overwrite = true;
  options.repack.packing.resolution = 256;
  StatusOr<Json> stats = repack_asset(&*asset, options);
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  const fs::path out = temp_dir("repack_truck_overwrite") / "out.gltf";
  ASSERT_TRUE(write_asset(*asset, out.string()).ok());
  EXPECT_EQ(validate(out)["errors"], 0);
  const tinygltf::Model& model = asset->impl().model;
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    for (std::size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      const Json& pj = (*stats)["meshes"][m]["primitives"][p];
      if (pj["status"] != "repacked") continue;
      EXPECT_EQ(pj["texcoord_attribute"], "TEXCOORD_0");
      const int moved = pj["old_texcoord_0_moved_to"];
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      EXPECT_LT(
          worst_island_residual(model, prim, "TEXCOORD_" + std::to_string(moved), "TEXCOORD_0"),
          1e-6);
      if (prim.material >= 0) {
        const auto& base = model.materials[prim.material].pbrMetallicRoughness.baseColorTexture;
        if (base.index >= 0) {
          EXPECT_EQ(base.texCoord, moved) << "the texture must keep its UVs";
        }
      }
    }
  }
}

TEST(RepackGltf, MissingSetIsAnInvalidMesh) {
  StatusOr<Asset> asset = read_asset(kTruck.string());
  ASSERT_TRUE(asset.ok());
  RepackAssetOptions options;
  options.source_texcoord = 3;
  StatusOr<Json> stats = repack_asset(&*asset, options);
  ASSERT_FALSE(stats.ok());
  EXPECT_EQ(stats.status().code(), StatusCode::kInvalidMesh);
  EXPECT_NE(stats.status().message().find("TEXCOORD_3"), std::string::npos);
}

}  // namespace
}  // namespace unfold::gltf::test
