// Neutral scene -> glTF asset (scene_asset.h).
#include "unfold/gltf/scene_asset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "model.h"

namespace unfold::gltf {
namespace {

namespace fs = std::filesystem;

std::string sniff_image(const std::string& b) {
  if (b.size() >= 8 && static_cast<unsigned char>(b[0]) == 0x89 && b.compare(1, 3, "PNG") == 0)
    return "image/png";
  if (b.size() >= 3 && static_cast<unsigned char>(b[0]) == 0xff &&
      static_cast<unsigned char>(b[1]) == 0xd8 && static_cast<unsigned char>(b[2]) == 0xff)
    return "image/jpeg";
  return "";
}

// A column-major 4x4 as glTF's translation / rotation (unit quaternion) / scale, which the
// validator always accepts (a matrix must decompose to TRS exactly, and assimp's often carry
// float noise or shear). Returns the largest difference between the matrix and the recomposed
// TRS, relative to the matrix's largest linear entry: shear and projective rows show there.
double decompose_trs(const std::array<float, 16>& m, tinygltf::Node* node) {
  double c[3][3];
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) c[j][i] = m[4 * j + i];
  auto dot = [](const double* a, const double* b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  const double det = c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1]) -
                     c[1][0] * (c[0][1] * c[2][2] - c[0][2] * c[2][1]) +
                     c[2][0] * (c[0][1] * c[1][2] - c[0][2] * c[1][1]);
  double scale[3];
  for (int j = 0; j < 3; ++j) scale[j] = std::sqrt(dot(c[j], c[j]));
  if (det < 0) scale[0] = -scale[0];
  // Rotation: the columns over their scales, made orthonormal (Gram-Schmidt, right-handed).
  double r[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  if (scale[0] != 0 && scale[1] != 0 && scale[2] != 0) {
    for (int i = 0; i < 3; ++i) r[0][i] = c[0][i] / scale[0];
    const double d01 = dot(r[0], c[1]);
    for (int i = 0; i < 3; ++i) r[1][i] = c[1][i] - d01 * r[0][i];
    const double n1 = std::sqrt(dot(r[1], r[1]));
    if (n1 > 0) {
      for (int i = 0; i < 3; ++i) r[1][i] /= n1;
      r[2][0] = r[0][1] * r[1][2] - r[0][2] * r[1][1];
      r[2][1] = r[0][2] * r[1][0] - r[0][0] * r[1][2];
      r[2][2] = r[0][0] * r[1][1] - r[0][1] * r[1][0];
    } else {
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) r[j][i] = i == j ? 1 : 0;
    }
  }
  // Quaternion of r (columns r[j]; element (row i, column j) = r[j][i]).
  const double m00 = r[0][0], m11 = r[1][1], m22 = r[2][2];
  double q[4];  // x y z w
  const double tr = m00 + m11 + m22;
  if (tr > 0) {
    const double s = std::sqrt(tr + 1) * 2;
    q[3] = 0.25 * s, q[0] = (r[1][2] - r[2][1]) / s, q[1] = (r[2][0] - r[0][2]) / s,
    q[2] = (r[0][1] - r[1][0]) / s;
  } else if (m00 > m11 && m00 > m22) {
    const double s = std::sqrt(1 + m00 - m11 - m22) * 2;
    q[3] = (r[1][2] - r[2][1]) / s, q[0] = 0.25 * s, q[1] = (r[1][0] + r[0][1]) / s,
    q[2] = (r[2][0] + r[0][2]) / s;
  } else if (m11 > m22) {
    const double s = std::sqrt(1 + m11 - m00 - m22) * 2;
    q[3] = (r[2][0] - r[0][2]) / s, q[0] = (r[1][0] + r[0][1]) / s, q[1] = 0.25 * s,
    q[2] = (r[2][1] + r[1][2]) / s;
  } else {
    const double s = std::sqrt(1 + m22 - m00 - m11) * 2;
    q[3] = (r[0][1] - r[1][0]) / s, q[0] = (r[2][0] + r[0][2]) / s, q[1] = (r[2][1] + r[1][2]) / s,
    q[2] = 0.25 * s;
  }
  const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& v : q) v /= qn;
  node->translation = {m[12], m[13], m[14]};
  node->rotation = {q[0], q[1], q[2], q[3]};
  node->scale = {scale[0], scale[1], scale[2]};
  double largest = 0, diff = 0;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      largest = std::max(largest, std::abs(c[j][i]));
      diff = std::max(diff, std::abs(c[j][i] - r[j][i] * scale[j]));
    }
  for (int i = 0; i < 3; ++i) diff = std::max(diff, std::abs(double{m[4 * i + 3]}));
  diff = std::max(diff, std::abs(double{m[15]} - 1));
  return largest > 0 ? diff / largest : diff;
}

int add_floats(tinygltf::Model* model, const std::vector<float>& v, int components, int type,
               bool bounds) {
  AccessorData data =
      make_accessor_data(v.size() / components, components, TINYGLTF_COMPONENT_TYPE_FLOAT);
  std::memcpy(data.bytes.data(), v.data(), v.size() * sizeof(float));
  return add_accessor(model, data, type, true, bounds);
}

class Builder {
 public:
  Builder(const scene::Scene& scene, const SceneAssetOptions& options)
      : in_(scene), options_(options) {}

  StatusOr<Asset> build(nlohmann::json* conversion) {
    model_.asset.version = "2.0";
    model_.asset.generator = "unfold (assimp import)";
    dropped_ = {{"animations", in_.dropped.animations},
                {"skins", in_.dropped.skinned_meshes},
                {"cameras", in_.dropped.cameras},
                {"lights", in_.dropped.lights},
                {"point_and_line_meshes", in_.dropped.point_line_meshes},
                {"uv_sets", in_.dropped.uv_sets},
                {"textures", in_.dropped.textures},
                {"morph_targets", in_.dropped.morph_targets}};
    add_meshes();
    if (model_.meshes.empty()) {
      std::string what;
      for (const auto& [k, v] : dropped_) {
        if (v > 0) what += (what.empty() ? "" : ", ") + std::to_string(v) + " " + k;
      }
      return InvalidMesh("the file has no triangle mesh" +
                         (what.empty() ? std::string() : " (dropped: " + what + ")"));
    }
    add_materials();
    add_nodes();
    impl_->mesh_accessor.assign(model_.accessors.size(), true);
    impl_->images.assign(model_.images.size(), ImageSource{});
    impl_->mesh_extras.resize(model_.meshes.size());
    impl_->model = std::move(model_);
    if (conversion != nullptr) {
      nlohmann::json d = nlohmann::json::object();
      for (const auto& [k, v] : dropped_) {
        if (v > 0) d[k] = v;
      }
      *conversion = {{"meshes", impl_->model.meshes.size()},
                     {"nodes", impl_->model.nodes.size()},
                     {"materials", impl_->model.materials.size()},
                     {"textures", impl_->model.textures.size()},
                     {"dropped", d},
                     {"notes", notes_}};
      for (const std::string& n : in_.notes) (*conversion)["notes"].push_back(n);
    }
    return Asset(std::move(impl_));
  }

 private:
  void add_meshes() {
    mesh_map_.assign(in_.meshes.size(), -1);
    for (std::size_t i = 0; i < in_.meshes.size(); ++i) {
      const scene::Mesh& m = in_.meshes[i];
      if (m.num_triangles() == 0 || m.num_vertices() == 0) {
        ++dropped_["point_and_line_meshes"];
        continue;
      }
      tinygltf::Primitive prim;
      prim.mode = TINYGLTF_MODE_TRIANGLES;
      prim.attributes["POSITION"] = add_floats(&model_, m.positions, 3, TINYGLTF_TYPE_VEC3, true);
      if (!m.normals.empty())
        prim.attributes["NORMAL"] = add_floats(&model_, m.normals, 3, TINYGLTF_TYPE_VEC3, false);
      if (!m.colors.empty())
        prim.attributes["COLOR_0"] = add_floats(&model_, m.colors, 4, TINYGLTF_TYPE_VEC4, false);
      for (std::size_t s = 0; s < m.uv_sets.size(); ++s) {
        prim.attributes["TEXCOORD_" + std::to_string(s)] =
            add_floats(&model_, m.uv_sets[s], 2, TINYGLTF_TYPE_VEC2, false);
      }
      AccessorData idx =
          make_accessor_data(m.indices.size(), 1, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
      std::memcpy(idx.bytes.data(), m.indices.data(), m.indices.size() * 4);
      prim.indices = add_accessor(&model_, idx, TINYGLTF_TYPE_SCALAR, false, false);
      if (m.material >= 0) prim.material = m.material;  // remapped in add_materials
      tinygltf::Mesh mesh;
      mesh.name = m.name;
      mesh.primitives.push_back(std::move(prim));
      mesh_map_[i] = static_cast<int>(model_.meshes.size());
      model_.meshes.push_back(std::move(mesh));
      mesh_source_.push_back(i);
    }
  }

  // The image bytes of a texture reference, or "" (counted as dropped, with a note).
  std::string image_bytes(const scene::Texture& t) {
    if (!t.bytes.empty()) return sniff_image(t.bytes).empty() ? std::string() : t.bytes;
    if (options_.texture_dir.empty()) {
      note("external texture files are not read here (send them embedded): " +
           t.file.substr(0, 200));
      return "";
    }
    std::string name = t.file;
    std::replace(name.begin(), name.end(), '\\', '/');
    fs::path rel = fs::path(name).lexically_normal();
    if (rel.is_absolute() || rel.empty() || *rel.begin() == "..") rel = rel.filename();
    const fs::path path = fs::path(options_.texture_dir) / rel;
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec || size == 0 || size > options_.max_texture_file_bytes) {
      note("external texture not found or too large: " + rel.string().substr(0, 200));
      return "";
    }
    std::ifstream f(path, std::ios::binary);
    std::string bytes(static_cast<std::size_t>(size), '\0');
    if (!f.read(bytes.data(), static_cast<std::streamsize>(size))) return "";
    if (sniff_image(bytes).empty()) {
      note("external texture is not PNG or JPEG: " + rel.string().substr(0, 200));
      return "";
    }
    return bytes;
  }

  // A texture index for `t`, or -1. Images are shared by content.
  int texture_for(const scene::Texture& t) {
    const std::string bytes = image_bytes(t);
    if (bytes.empty()) {
      ++dropped_["textures"];
      return -1;
    }
    auto it = texture_by_bytes_.find(bytes);
    if (it != texture_by_bytes_.end()) return it->second;
    tinygltf::Image image;
    image.mimeType = sniff_image(bytes);
    image.bufferView = add_buffer_view(&model_, std::vector<uint8_t>(bytes.begin(), bytes.end()));
    model_.images.push_back(std::move(image));
    tinygltf::Texture tex;
    tex.source = static_cast<int>(model_.images.size()) - 1;
    model_.textures.push_back(std::move(tex));
    const int index = static_cast<int>(model_.textures.size()) - 1;
    texture_by_bytes_[bytes] = index;
    return index;
  }

  void add_materials() {
    // Only the materials some kept mesh uses, in their order; each texture's UV set must exist
    // on every mesh that uses the material, else the texture is dropped (glTF would be invalid).
    std::map<int, int> material_map;
    std::map<int, std::size_t> min_sets;
    for (std::size_t g = 0; g < model_.meshes.size(); ++g) {
      const scene::Mesh& m = in_.meshes[mesh_source_[g]];
      if (m.material < 0) continue;
      auto [it, fresh] = min_sets.emplace(m.material, m.uv_sets.size());
      if (!fresh) it->second = std::min(it->second, m.uv_sets.size());
    }
    for (const auto& entry : min_sets) {
      // Named copies, not a structured binding: the lambda below captures them (C++17).
      const auto src = entry.first;
      const auto sets = entry.second;
      const scene::Material& mat = in_.materials[static_cast<std::size_t>(src)];
      tinygltf::Material out;
      out.name = mat.name;
      out.pbrMetallicRoughness.baseColorFactor = {mat.base_color[0], mat.base_color[1],
                                                  mat.base_color[2], mat.base_color[3]};
      if (mat.base_color[3] < 1) out.alphaMode = "BLEND";
      out.pbrMetallicRoughness.metallicFactor = 0;
      auto slot = [&](scene::TextureSlot s) -> std::pair<int, int> {
        const scene::Texture& t = mat.textures[static_cast<int>(s)];
        if (!t.present()) return {-1, 0};
        if (t.uv_set >= sets) {
          ++dropped_["textures"];
          note(std::string("a ") + scene::TextureSlotName(s) +
               " texture on a UV set its mesh lacks was dropped");
          return {-1, 0};
        }
        return {texture_for(t), static_cast<int>(t.uv_set)};
      };
      if (auto [i, uv] = slot(scene::TextureSlot::kBaseColor); i >= 0) {
        out.pbrMetallicRoughness.baseColorTexture.index = i;
        out.pbrMetallicRoughness.baseColorTexture.texCoord = uv;
      }
      if (auto [i, uv] = slot(scene::TextureSlot::kMetallicRoughness); i >= 0) {
        out.pbrMetallicRoughness.metallicRoughnessTexture.index = i;
        out.pbrMetallicRoughness.metallicRoughnessTexture.texCoord = uv;
        out.pbrMetallicRoughness.metallicFactor = 1;
      }
      if (auto [i, uv] = slot(scene::TextureSlot::kNormal); i >= 0) {
        out.normalTexture.index = i;
        out.normalTexture.texCoord = uv;
      }
      if (auto [i, uv] = slot(scene::TextureSlot::kOcclusion); i >= 0) {
        out.occlusionTexture.index = i;
        out.occlusionTexture.texCoord = uv;
      }
      if (auto [i, uv] = slot(scene::TextureSlot::kEmissive); i >= 0) {
        out.emissiveTexture.index = i;
        out.emissiveTexture.texCoord = uv;
        out.emissiveFactor = {1, 1, 1};
      }
      material_map[src] = static_cast<int>(model_.materials.size());
      model_.materials.push_back(std::move(out));
    }
    for (auto& mesh : model_.meshes) {
      for (auto& prim : mesh.primitives) {
        if (prim.material >= 0) prim.material = material_map.at(prim.material);
      }
    }
  }

  void add_nodes() {
    const std::size_t n = in_.nodes.size();
    std::vector<bool> used(model_.meshes.size(), false);
    static const std::array<float, 16> kIdentity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    for (std::size_t i = 0; i < n; ++i) {
      const scene::Node& src = in_.nodes[i];
      tinygltf::Node node;
      // tinygltf writes a node with nothing in it as null: every node gets a name.
      node.name = src.name.empty() ? "node_" + std::to_string(i) : src.name;
      if (src.matrix != kIdentity && decompose_trs(src.matrix, &node) > 1e-4) {
        note(
            "node matrices with shear or a projective row were replaced by their translation, "
            "rotation and scale");
      }
      model_.nodes.push_back(std::move(node));
    }
    std::vector<int> roots;
    for (std::size_t i = 0; i < n; ++i) {
      const scene::Node& src = in_.nodes[i];
      if (src.parent < 0) {
        roots.push_back(static_cast<int>(i));
      } else {
        model_.nodes[static_cast<std::size_t>(src.parent)].children.push_back(static_cast<int>(i));
      }
      std::vector<int> meshes;
      for (uint32_t m : src.meshes) {
        if (mesh_map_[m] >= 0) meshes.push_back(mesh_map_[m]);
      }
      if (meshes.size() == 1) {
        model_.nodes[i].mesh = meshes[0];
      } else {
        for (int m : meshes) {
          tinygltf::Node child;
          child.mesh = m;
          child.name = model_.meshes[static_cast<std::size_t>(m)].name;
          model_.nodes[i].children.push_back(static_cast<int>(model_.nodes.size()));
          model_.nodes.push_back(std::move(child));
        }
      }
      for (int m : meshes) used[static_cast<std::size_t>(m)] = true;
    }
    // A mesh no node places (the scene graph did not name it) still goes into the scene.
    for (std::size_t m = 0; m < used.size(); ++m) {
      if (used[m]) continue;
      tinygltf::Node node;
      node.mesh = static_cast<int>(m);
      node.name = "unplaced_mesh_" + std::to_string(m);
      roots.push_back(static_cast<int>(model_.nodes.size()));
      model_.nodes.push_back(std::move(node));
    }
    tinygltf::Scene scene;
    scene.nodes = roots;
    model_.scenes.push_back(std::move(scene));
    model_.defaultScene = 0;
  }

  void note(const std::string& s) {
    if (notes_.size() < 16 && std::find(notes_.begin(), notes_.end(), s) == notes_.end()) {
      notes_.push_back(s);
    }
  }

  const scene::Scene& in_;
  const SceneAssetOptions& options_;
  std::unique_ptr<Asset::Impl> impl_ = std::make_unique<Asset::Impl>();
  tinygltf::Model model_;
  std::vector<int> mesh_map_;             // scene mesh -> glTF mesh, -1 dropped
  std::vector<std::size_t> mesh_source_;  // glTF mesh -> scene mesh
  std::map<std::string, int> texture_by_bytes_;
  std::map<std::string, uint32_t> dropped_;
  std::vector<std::string> notes_;
};

}  // namespace

StatusOr<Asset> scene_asset(const scene::Scene& scene, const SceneAssetOptions& options,
                            nlohmann::json* conversion) {
  if (Status s = scene::validate_scene(scene); !s.ok()) return s;
  return Builder(scene, options).build(conversion);
}

}  // namespace unfold::gltf
