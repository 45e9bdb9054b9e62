// Surfel mesh + UVs -> GLB with a baked colour texture (surfel_gltf.h). The JSON is built with
// nlohmann::json; the PNG is written by unfold/uvimage/png.h.
#include "unfold/voxel/surfel_gltf.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "unfold/uvimage/raster.h"

namespace unfold::voxel {
namespace {

void put_u32_le(std::string* s, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s->push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
void append_floats(std::string* bin, const std::vector<float>& v) {
  const std::size_t at = bin->size();
  bin->resize(at + 4 * v.size());
  std::memcpy(&(*bin)[at], v.data(), 4 * v.size());
}

void pad4(std::string* s, char fill) {
  while (s->size() % 4) s->push_back(fill);
}

}  // namespace

std::vector<Vec2d> normalized_texcoords(const std::vector<Vec2d>& uv, double margin) {
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto& p : uv)
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-300});
  const double scale = (1 - 2 * margin) / extent;
  std::vector<Vec2d> out(uv.size());
  for (std::size_t v = 0; v < uv.size(); ++v)
    out[v] = {margin + (uv[v][0] - lo[0]) * scale, 1 - (margin + (uv[v][1] - lo[1]) * scale)};
  return out;
}

Image bake_face_colors(const PolygonMesh& mesh, const std::vector<Vec2d>& tc,
                       const std::vector<std::array<std::uint8_t, 4>>& colors, int size, int gutter,
                       ProgressTicker* ticker) {
  auto stop = [ticker] { return ticker != nullptr && !ticker->tick(); };
  Image img;
  img.width = img.height = size;
  img.rgba.assign(static_cast<std::size_t>(size) * size * 4, 0);
  std::vector<char> painted(static_cast<std::size_t>(size) * size, 0);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (stop()) return img;
    const int* c = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) {
      const Vec2d p[3] = {{tc[c[0]][0] * size, tc[c[0]][1] * size},
                          {tc[c[k]][0] * size, tc[c[k]][1] * size},
                          {tc[c[k + 1]][0] * size, tc[c[k + 1]][1] * size}};
      uvimage::rasterize_triangle({p[0], p[1], p[2]}, size, size, 0.0,
                                  [&](int x, int y, double, double, double, double) {
                                    const std::size_t i = static_cast<std::size_t>(y) * size + x;
                                    std::memcpy(&img.rgba[4 * i], colors[f].data(), 4);
                                    painted[i] = 1;
                                  });
    }
  }
  // Faces smaller than a texel: the texel under the UV centre is the face's own.
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* c = mesh.face_begin(f);
    const int n = mesh.face_size(f);
    if (n < 3) continue;
    double u = 0, v = 0;
    for (int k = 0; k < n; ++k) u += tc[c[k]][0], v += tc[c[k]][1];
    const double x = std::floor(u / n * size), y = std::floor(v / n * size);
    if (!(x >= 0 && y >= 0 && x < size && y < size)) continue;
    const std::size_t i = static_cast<std::size_t>(y) * size + static_cast<std::size_t>(x);
    std::memcpy(&img.rgba[4 * i], colors[f].data(), 4);
    painted[i] = 1;
  }
  // Grow the painted texels `gutter` times into the empty neighbours (edge padding against
  // bleeding).
  uvimage::dilate_gutter(&img, &painted, gutter, ticker);
  return img;
}

StatusOr<std::string> encode_surfel_glb(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                                        const std::vector<std::array<std::uint8_t, 4>>& colors,
                                        const SurfelGlbOptions& options) {
  if (uv.size() != mesh.num_vertices()) return InvalidArgument("glb: one uv per vertex");
  if (!colors.empty() && colors.size() != mesh.num_faces()) return InvalidArgument("glb: one colour per face");
  for (const auto& p : uv)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return InvalidArgument("glb: non-finite uv");
  if (mesh.num_faces() == 0) return InvalidArgument("glb: no faces");
  if (options.gutter_texels < 0) return InvalidArgument("glb: gutter_texels must be >= 0");
  if (options.texture_size < 0 || options.texture_size > 16384)
    return InvalidArgument("glb: texture_size must be in [0, 16384]");
  std::vector<Vec2d> tc;
  if (options.normalize_uv) {
    tc = normalized_texcoords(uv, options.margin);
  } else {
    tc.resize(uv.size());
    for (std::size_t v = 0; v < uv.size(); ++v) {
      if (!(uv[v][0] >= 0 && uv[v][0] <= 1 && uv[v][1] >= 0 && uv[v][1] <= 1))
        return InvalidArgument("glb: uv " + std::to_string(v) + " outside [0,1]^2");
      tc[v] = {uv[v][0], 1 - uv[v][1]};
    }
  }

  std::string bin;
  std::vector<float> pos, tex;
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    for (int a = 0; a < 3; ++a) {
      const float x = static_cast<float>(mesh.positions[v][a]);
      pos.push_back(x);
      lo[a] = std::min(lo[a], x);
      hi[a] = std::max(hi[a], x);
    }
    tex.push_back(static_cast<float>(tc[v][0]));
    tex.push_back(static_cast<float>(tc[v][1]));
  }
  std::vector<std::uint32_t> idx;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* c = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) {
      idx.push_back(static_cast<std::uint32_t>(c[0]));
      idx.push_back(static_cast<std::uint32_t>(c[k]));
      idx.push_back(static_cast<std::uint32_t>(c[k + 1]));
    }
  }
  using Json = nlohmann::json;
  Json views = Json::array();
  auto add_view = [&](std::size_t offset, std::size_t length, int target) {
    Json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
    if (target) v["target"] = target;
    views.push_back(v);
    return static_cast<int>(views.size()) - 1;
  };
  const std::size_t pos_at = bin.size();
  append_floats(&bin, pos);
  const int pos_view = add_view(pos_at, bin.size() - pos_at, 34962);
  const std::size_t tex_at = bin.size();
  append_floats(&bin, tex);
  const int tex_view = add_view(tex_at, bin.size() - tex_at, 34962);
  const std::size_t idx_at = bin.size();
  bin.resize(idx_at + 4 * idx.size());
  std::memcpy(&bin[idx_at], idx.data(), 4 * idx.size());
  const int idx_view = add_view(idx_at, bin.size() - idx_at, 34963);

  const std::size_t nv = mesh.num_vertices();
  Json accessors = Json::array({
      {{"bufferView", pos_view}, {"componentType", 5126}, {"count", nv}, {"type", "VEC3"},
       {"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}},
      {{"bufferView", tex_view}, {"componentType", 5126}, {"count", nv}, {"type", "VEC2"}},
      {{"bufferView", idx_view}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}},
  });
  Json material = {{"name", "voxels"},
                   {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}},
                   {"doubleSided", false}};
  Json doc = {{"asset", {{"version", "2.0"}, {"generator", "unfold (surfel_gltf)"}}},
              {"scene", 0},
              {"scenes", Json::array({{{"nodes", {0}}}})},
              {"nodes", Json::array({{{"mesh", 0}, {"name", "surfels"}}})},
              {"meshes", Json::array({{{"name", "surfels"},
                                       {"primitives", Json::array({{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}},
                                                                    {"indices", 2},
                                                                    {"material", 0},
                                                                    {"mode", 4}}})}}})},
              {"accessors", accessors}};
  if (!colors.empty()) {
    int size = options.texture_size;
    if (size <= 0) {
      // About 4 x 4 texels per surfel over the atlas (which the layout fills about halfway).
      const double want = std::sqrt(static_cast<double>(mesh.num_faces()) * 32.0);
      size = 64;
      while (size < want && size < 4096) size *= 2;
    }
    ProgressTicker baking(options.progress, Stage::kBaking);
    if (!baking.begin()) return Cancelled("cancelled while baking the texture");
    const Image image = bake_face_colors(mesh, tc, colors, size, options.gutter_texels, &baking);
    if (baking.cancelled()) return Cancelled("cancelled while baking the texture");
    ProgressTicker encoding(options.progress, Stage::kEncoding);
    if (!encoding.begin()) return Cancelled("cancelled while encoding the texture");
    const std::string png = encode_png(image, &encoding);
    if (encoding.cancelled()) return Cancelled("cancelled while encoding the texture");
    pad4(&bin, '\0');
    const std::size_t img_at = bin.size();
    bin += png;
    const int img_view = add_view(img_at, png.size(), 0);
    doc["images"] = Json::array({{{"bufferView", img_view}, {"mimeType", "image/png"}}});
    doc["samplers"] = Json::array({{{"magFilter", 9728}, {"minFilter", 9728}, {"wrapS", 33071}, {"wrapT", 33071}}});
    doc["textures"] = Json::array({{{"sampler", 0}, {"source", 0}}});
    material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  }
  pad4(&bin, '\0');
  doc["materials"] = Json::array({material});
  doc["bufferViews"] = views;
  doc["buffers"] = Json::array({{{"byteLength", bin.size()}}});
  std::string json = doc.dump();
  pad4(&json, ' ');

  std::string out = "glTF";
  put_u32_le(&out, 2);
  put_u32_le(&out, static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  put_u32_le(&out, static_cast<std::uint32_t>(json.size()));
  out += "JSON";
  out += json;
  put_u32_le(&out, static_cast<std::uint32_t>(bin.size()));
  out += std::string("BIN\0", 4);
  out += bin;
  return out;
}

}  // namespace unfold::voxel
