// assimp -> neutral scene (assimp_import.h).
#include "unfold/assimp/assimp_import.h"

#include <assimp/GltfMaterial.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/DefaultLogger.hpp>
#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstring>
#include <set>
#include <sstream>

namespace unfold::assimp {
namespace {

// The file system the importer sees: nothing. (ReadFileFromMemory serves the upload itself
// through its own MemoryIOSystem in front of this one.)
class NoFileSystem : public Assimp::IOSystem {
 public:
  bool Exists(const char*) const override { return false; }
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char*, const char*) override { return nullptr; }
  void Close(Assimp::IOStream* stream) override { delete stream; }
};

float clamp01(float v) { return std::isfinite(v) ? std::min(1.0f, std::max(0.0f, v)) : 0.0f; }

std::string mime_of(const aiTexture& tex) {
  const std::string hint = tex.achFormatHint;
  const auto* p = reinterpret_cast<const unsigned char*>(tex.pcData);
  const std::size_t n = tex.mWidth;
  if (n >= 8 && p[0] == 0x89 && p[1] == 'P' && p[2] == 'N' && p[3] == 'G') return "image/png";
  if (n >= 3 && p[0] == 0xff && p[1] == 0xd8 && p[2] == 0xff) return "image/jpeg";
  (void)hint;
  return "";
}

struct Converter {
  const aiScene& in;
  scene::Scene out;
  std::vector<int32_t> mesh_map;  // assimp mesh -> out mesh, -1 dropped
  std::set<std::string> notes;

  void note(const std::string& s) {
    if (notes.size() < 32) notes.insert(s);
  }

  void texture(const aiMaterial& m, std::initializer_list<aiTextureType> types, scene::Texture* t) {
    for (aiTextureType type : types) {
      if (m.GetTextureCount(type) == 0) continue;
      aiString path;
      unsigned int uv = 0;
      if (m.GetTexture(type, 0, &path, nullptr, &uv) != AI_SUCCESS) continue;
      t->uv_set = uv < 8 ? uv : 0;
      const std::string name = path.C_Str();
      if (const aiTexture* tex = in.GetEmbeddedTexture(name.c_str())) {
        if (tex->mHeight != 0) {
          ++out.dropped.textures;
          note("an embedded texture of raw texels was dropped (only PNG / JPEG are carried)");
          return;
        }
        t->mime = mime_of(*tex);
        if (t->mime.empty() || tex->mWidth == 0) {
          ++out.dropped.textures;
          note("an embedded texture that is not PNG or JPEG was dropped");
          return;
        }
        t->bytes.assign(reinterpret_cast<const char*>(tex->pcData), tex->mWidth);
        return;
      }
      if (name.empty() || name[0] == '*' || name.size() > 1024) {
        ++out.dropped.textures;
        return;
      }
      t->file = name;
      return;
    }
  }

  void materials() {
    for (unsigned i = 0; i < in.mNumMaterials; ++i) {
      const aiMaterial& m = *in.mMaterials[i];
      scene::Material mat;
      aiString name;
      if (m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS)
        mat.name = std::string(name.C_Str()).substr(0, 256);
      aiColor4D c(1, 1, 1, 1);
      if (m.Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS ||
          m.Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) {
        mat.base_color = {clamp01(c.r), clamp01(c.g), clamp01(c.b), clamp01(c.a)};
      }
      float opacity = 1;
      if (m.Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && std::isfinite(opacity) &&
          opacity < 1) {
        mat.base_color[3] = clamp01(std::min(mat.base_color[3], opacity));
      }
      using S = scene::TextureSlot;
      texture(m, {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE},
              &mat.textures[static_cast<int>(S::kBaseColor)]);
      texture(m, {aiTextureType_NORMALS, aiTextureType_NORMAL_CAMERA},
              &mat.textures[static_cast<int>(S::kNormal)]);
      texture(m, {aiTextureType_EMISSIVE, aiTextureType_EMISSION_COLOR},
              &mat.textures[static_cast<int>(S::kEmissive)]);
      texture(m, {aiTextureType_UNKNOWN, aiTextureType_METALNESS},
              &mat.textures[static_cast<int>(S::kMetallicRoughness)]);
      texture(m, {aiTextureType_AMBIENT_OCCLUSION, aiTextureType_LIGHTMAP},
              &mat.textures[static_cast<int>(S::kOcclusion)]);
      out.materials.push_back(std::move(mat));
    }
  }

  void meshes() {
    mesh_map.assign(in.mNumMeshes, -1);
    for (unsigned i = 0; i < in.mNumMeshes; ++i) {
      const aiMesh& m = *in.mMeshes[i];
      if (m.HasBones()) ++out.dropped.skinned_meshes;
      out.dropped.morph_targets += m.mNumAnimMeshes;
      if (!(m.mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || m.mNumVertices == 0) {
        ++out.dropped.point_line_meshes;
        continue;
      }
      scene::Mesh mesh;
      mesh.name = std::string(m.mName.C_Str()).substr(0, 256);
      mesh.material =
          m.mMaterialIndex < in.mNumMaterials ? static_cast<int32_t>(m.mMaterialIndex) : -1;
      const unsigned n = m.mNumVertices;
      mesh.positions.reserve(3 * std::size_t{n});
      for (unsigned v = 0; v < n; ++v) {
        for (float f : {m.mVertices[v].x, m.mVertices[v].y, m.mVertices[v].z})
          mesh.positions.push_back(f);
      }
      if (m.HasNormals()) {
        // glTF wants unit normals: a mesh with a zero or non-finite one keeps none.
        bool ok = true;
        for (unsigned v = 0; v < n && ok; ++v) {
          aiVector3D nv = m.mNormals[v];
          const float len = nv.Length();
          if (!std::isfinite(len) || len < 1e-12f) {
            ok = false;
            break;
          }
          nv /= len;
          for (float f : {nv.x, nv.y, nv.z}) mesh.normals.push_back(f);
        }
        if (!ok) {
          mesh.normals.clear();
          note("a mesh's normals were dropped: some were zero or not finite");
        }
      }
      if (m.HasVertexColors(0)) {
        for (unsigned v = 0; v < n; ++v) {
          const aiColor4D& c = m.mColors[0][v];
          for (float f : {c.r, c.g, c.b, c.a}) mesh.colors.push_back(clamp01(f));
        }
      }
      for (unsigned s = 0; s < AI_MAX_NUMBER_OF_TEXTURECOORDS; ++s) {
        if (!m.HasTextureCoords(s)) continue;
        if (s >= 8) {
          ++out.dropped.uv_sets;
          continue;
        }
        if (m.mNumUVComponents[s] == 3) ++out.dropped.uv_sets;  // the w axis
        std::vector<float> set;
        set.reserve(2 * std::size_t{n});
        bool finite = true;
        for (unsigned v = 0; v < n; ++v) {
          const aiVector3D& t = m.mTextureCoords[s][v];
          finite = finite && std::isfinite(t.x) && std::isfinite(t.y);
          set.push_back(t.x);
          set.push_back(t.y);
        }
        if (!finite) {
          ++out.dropped.uv_sets;
          continue;
        }
        // Sets stay in their slots: a material's uv_set names them. A gap is filled with zeros.
        while (mesh.uv_sets.size() < s) mesh.uv_sets.emplace_back(2 * std::size_t{n}, 0.0f);
        mesh.uv_sets.push_back(std::move(set));
      }
      for (unsigned f = 0; f < m.mNumFaces; ++f) {
        const aiFace& face = m.mFaces[f];
        if (face.mNumIndices != 3) continue;  // SortByPType leaves mixed meshes' points/lines
        for (unsigned k = 0; k < 3; ++k) mesh.indices.push_back(face.mIndices[k]);
      }
      if (mesh.indices.empty()) {
        ++out.dropped.point_line_meshes;
        continue;
      }
      mesh_map[i] = static_cast<int32_t>(out.meshes.size());
      out.meshes.push_back(std::move(mesh));
    }
  }

  void nodes(const aiNode* root) {
    // Depth first, with an explicit stack (a deep hierarchy must not overflow ours).
    std::vector<std::pair<const aiNode*, int32_t>> stack = {{root, -1}};
    std::size_t visited = 0;
    while (!stack.empty()) {
      auto [node, parent] = stack.back();
      stack.pop_back();
      if (++visited > 1'000'000) break;  // SceneLimits::max_nodes
      scene::Node n;
      n.name = std::string(node->mName.C_Str()).substr(0, 256);
      n.parent = parent;
      const aiMatrix4x4& t = node->mTransformation;
      const float rows[4][4] = {{t.a1, t.a2, t.a3, t.a4},
                                {t.b1, t.b2, t.b3, t.b4},
                                {t.c1, t.c2, t.c3, t.c4},
                                {t.d1, t.d2, t.d3, t.d4}};
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) n.matrix[4 * c + r] = rows[r][c];
      for (unsigned k = 0; k < node->mNumMeshes; ++k) {
        const unsigned m = node->mMeshes[k];
        if (m < mesh_map.size() && mesh_map[m] >= 0)
          n.meshes.push_back(static_cast<uint32_t>(mesh_map[m]));
      }
      const int32_t self = static_cast<int32_t>(out.nodes.size());
      out.nodes.push_back(std::move(n));
      for (unsigned k = node->mNumChildren; k-- > 0;) {
        if (node->mChildren[k] != nullptr) stack.push_back({node->mChildren[k], self});
      }
    }
  }
};

}  // namespace

StatusOr<scene::Scene> import_scene(const std::string& bytes, const std::string& hint) {
  Assimp::Importer importer;
  importer.SetIOHandler(new NoFileSystem);  // the importer owns it
  importer.SetPropertyInteger(AI_CONFIG_PP_FD_REMOVE, 1);
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_SortByPType | aiProcess_FindDegenerates |
                         aiProcess_FindInvalidData | aiProcess_FlipUVs |
                         aiProcess_ValidateDataStructure;
  const aiScene* in = importer.ReadFileFromMemory(bytes.data(), bytes.size(), flags, hint.c_str());
  if (in == nullptr) {
    const std::string why = importer.GetErrorString();
    return InvalidMesh(why.empty() ? "assimp could not import the file" : why);
  }
  if (in->mRootNode == nullptr) return InvalidMesh("the file has no scene graph");
  Converter conv{*in, {}, {}, {}};
  conv.out.dropped.animations = in->mNumAnimations;
  conv.out.dropped.cameras = in->mNumCameras;
  conv.out.dropped.lights = in->mNumLights;
  conv.materials();
  conv.meshes();
  conv.nodes(in->mRootNode);
  if (in->mFlags & AI_SCENE_FLAGS_INCOMPLETE) conv.note("assimp marked the scene incomplete");
  if (in->mFlags & AI_SCENE_FLAGS_VALIDATION_WARNING)
    conv.note("assimp's validation warned about the scene");
  conv.out.notes.assign(conv.notes.begin(), conv.notes.end());
  return std::move(conv.out);
}

std::string extension_list() {
  Assimp::Importer importer;
  std::string list;
  importer.GetExtensionList(list);  // "*.3d;*.3ds;..."
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ';')) {
    if (item.rfind("*.", 0) == 0) item = item.substr(2);
    std::transform(item.begin(), item.end(), item.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (!item.empty()) out.push_back(item);
  }
  std::sort(out.begin(), out.end());
  std::string joined;
  for (const auto& e : out) joined += e + "\n";
  return joined;
}

}  // namespace unfold::assimp
