// Tests for unfold_io: OBJ / OFF / PLY readers and the OBJ / PLY writers.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "unfold/io/mesh_io.h"

#include "../corpus.h"

namespace unfold::io {
namespace {

namespace fs = std::filesystem;

// A corpus file ("disk/face.obj"; tests/corpus.h): tests/data's, or the optional corpus's.
std::string MeshPath(const std::string& rel) { return corpus::path(rel).string(); }

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Structural invariants every successfully read mesh must satisfy.
void ExpectWellFormed(const PolygonMesh& mesh, const std::string& what) {
  ASSERT_FALSE(mesh.face_offsets.empty()) << what;
  ASSERT_EQ(mesh.face_offsets.front(), 0) << what;
  ASSERT_EQ(static_cast<std::size_t>(mesh.face_offsets.back()), mesh.face_indices.size()) << what;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    ASSERT_GE(mesh.face_size(f), 3) << what << " face " << f;
  }
  for (int v : mesh.face_indices) {
    ASSERT_GE(v, 0) << what;
    ASSERT_LT(static_cast<std::size_t>(v), mesh.num_vertices()) << what;
  }
  for (const Vec3d& p : mesh.positions) {
    ASSERT_TRUE(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) << what;
  }
}

std::vector<Vec2d> SomeUv(const PolygonMesh& mesh) {
  std::vector<Vec2d> uv(mesh.num_vertices());
  for (std::size_t i = 0; i < uv.size(); ++i) {
    const Vec3d& p = mesh.positions[i];
    uv[i] = {0.5 + 0.25 * std::sin(p[0] + 2 * p[1]), 0.125 + 1e-3 * static_cast<double>(i)};
  }
  return uv;
}

std::map<int, int> FaceHistogram(const PolygonMesh& mesh) {
  std::map<int, int> h;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) ++h[mesh.face_size(f)];
  return h;
}

// Non-empty lines of a text.
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// The `vt` values and `f` corner references of an OBJ text, for checking the writer's output.
struct ObjOutput {
  std::vector<Vec2d> vt;
  std::vector<std::vector<std::string>> faces;  // corner tokens
};
ObjOutput ParseObjOutput(const std::string& text) {
  ObjOutput out;
  for (const std::string& line : Lines(text)) {
    std::istringstream in(line);
    std::string keyword;
    in >> keyword;
    if (keyword == "vt") {
      std::string u, v;
      in >> u >> v;
      out.vt.push_back({std::strtod(u.c_str(), nullptr), std::strtod(v.c_str(), nullptr)});
    } else if (keyword == "f") {
      std::vector<std::string> corners;
      std::string c;
      while (in >> c) corners.push_back(c);
      out.faces.push_back(corners);
    }
  }
  return out;
}

const PlyProperty* FindExtra(const MeshFile& file, const std::string& name) {
  for (const PlyProperty& p : file.ply.extra_vertex_properties) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

void ExpectSameGeometry(const PolygonMesh& a, const PolygonMesh& b) {
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  ASSERT_EQ(a.face_offsets, b.face_offsets);
  ASSERT_EQ(a.face_indices, b.face_indices);
  for (std::size_t i = 0; i < a.num_vertices(); ++i) {
    ASSERT_EQ(a.positions[i], b.positions[i]) << "vertex " << i;
  }
}

StatusOr<MeshFile> ReadText(const std::string& text, const std::string& hint) {
  return read_mesh_bytes(text, hint);
}

// Expects a read error of `code` whose message contains every one of `parts`.
void ExpectError(const StatusOr<MeshFile>& result, StatusCode code,
                 const std::vector<std::string>& parts) {
  ASSERT_FALSE(result.ok()) << "expected an error containing '" << (parts.empty() ? "" : parts[0])
                            << "'";
  EXPECT_EQ(result.status().code(), code) << result.status().ToString();
  for (const std::string& part : parts) {
    EXPECT_NE(result.status().message().find(part), std::string::npos)
        << "message '" << result.status().message() << "' lacks '" << part << "'";
  }
}

// ---- the shared mesh set -----------------------------------------------------------------------

TEST(IoMeshSet, EveryPolygonFileReads) {
  int files = 0;
  for (const char* folder :
       {"disk", "closed", "boundary_multi", "multi_component", "quad", "bad"}) {
    ASSERT_TRUE(fs::is_directory(corpus::in_repo_root() / folder)) << folder;
    for (const std::string& name : corpus::files(folder, corpus::mesh_extensions())) {
      ++files;
      const std::string path = MeshPath(std::string(folder) + "/" + name);
      StatusOr<MeshFile> file = read_mesh_file(path);
      if (std::string(folder) == "bad") {
        if (!file.ok()) {
          EXPECT_FALSE(file.status().message().empty()) << path;
          continue;
        }
      } else {
        ASSERT_TRUE(file.ok()) << path << ": " << file.status().ToString();
      }
      EXPECT_GT(file->mesh.num_vertices(), 0u) << path;
      EXPECT_GT(file->mesh.num_faces(), 0u) << path;
      ExpectWellFormed(file->mesh, path);
    }
  }
  EXPECT_GE(files, corpus::optional_present() ? 60 : 35);
}

// Every OBJ / OFF / PLY row of tests/data/README.md (and of the optional corpus's MANIFEST.md):
// V, F and the face-size histogram match.
int CheckManifest(const fs::path& manifest_path, const fs::path& root, int v_column) {
  std::ifstream manifest(manifest_path);
  EXPECT_TRUE(manifest) << manifest_path << " missing";
  std::string line;
  int checked = 0;
  while (std::getline(manifest, line)) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, '|')) cells.push_back(cell);
    if (static_cast<int>(cells.size()) < v_column + 3) continue;
    auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" `"));
      s.erase(s.find_last_not_of(" `") + 1);
      return s;
    };
    const std::string name = trim(cells[1]);
    const std::string ext = fs::path(name).extension().string();
    if (ext != ".obj" && ext != ".off" && ext != ".ply") continue;
    const long expected_v = std::strtol(trim(cells[v_column]).c_str(), nullptr, 10);
    const long expected_f = std::strtol(trim(cells[v_column + 1]).c_str(), nullptr, 10);
    std::map<int, int> expected_hist;
    std::stringstream hs(trim(cells[v_column + 2]));
    std::string item;
    while (std::getline(hs, item, ',')) {
      const std::size_t colon = item.find(':');
      EXPECT_NE(colon, std::string::npos) << line;
      if (colon == std::string::npos) return checked;
      expected_hist[std::atoi(item.substr(0, colon).c_str())] =
          std::atoi(item.substr(colon + 1).c_str());
    }
    StatusOr<MeshFile> file = read_mesh_file((root / name).string());
    EXPECT_TRUE(file.ok()) << name << ": " << file.status().ToString();
    if (!file.ok()) continue;
    EXPECT_EQ(static_cast<long>(file->mesh.num_vertices()), expected_v) << name;
    EXPECT_EQ(static_cast<long>(file->mesh.num_faces()), expected_f) << name;
    EXPECT_EQ(FaceHistogram(file->mesh), expected_hist) << name;
    ++checked;
  }
  return checked;
}

TEST(IoMeshSet, CountsMatchManifest) {
  // tests/data/README.md: | file | source | licence | V | F | faces | ...
  EXPECT_GE(CheckManifest(corpus::in_repo_root() / "README.md", corpus::in_repo_root(), 4), 35);
  // MANIFEST.md: | file | source | path | licence | V (used) | F | faces | ...
  if (corpus::optional_present()) {
    EXPECT_GE(CheckManifest(fs::path(UNFOLD_MESH_DIR) / "MANIFEST.md", UNFOLD_MESH_DIR, 5), 55);
  }
}

TEST(IoMeshSet, ExplicitCounts) {
  struct Case {
    const char* path;
    std::size_t v, f;
    MeshFormat format;
  };
  const Case cases[] = {
      {"disk/face.obj", 17157, 34144, MeshFormat::kObj},
      {"disk/lego.ply", 1649, 3072, MeshFormat::kPly},
      {"disk/camelhead.off", 11381, 22704, MeshFormat::kOff},                    // CRLF
      {"quad/inspired_mesh_quads_Conjugate.off", 1749, 1633, MeshFormat::kOff},  // wrapped faces
      {"quad/suzanne.obj", 507, 500, MeshFormat::kObj},
      {"multi_component/platonic_shelf.obj", 50, 50, MeshFormat::kObj},
      {"closed/spot.obj", 2930, 5856, MeshFormat::kObj},  // v/vt/vn
      {"quad/cube.off", 8, 6, MeshFormat::kOff},
  };
  for (const Case& c : cases) {
    if (!corpus::expected(c.path)) continue;
    StatusOr<MeshFile> file = read_mesh_file(MeshPath(c.path));
    ASSERT_TRUE(file.ok()) << c.path << ": " << file.status().ToString();
    EXPECT_EQ(file->format, c.format) << c.path;
    EXPECT_EQ(file->mesh.num_vertices(), c.v) << c.path;
    EXPECT_EQ(file->mesh.num_faces(), c.f) << c.path;
  }
  StatusOr<MeshFile> spot = read_mesh_file(MeshPath("closed/spot.obj"));
  ASSERT_TRUE(spot.ok());
  EXPECT_EQ(spot->obj.num_texcoords, 3225);
  EXPECT_TRUE(spot->obj.corner_normals.empty());
  StatusOr<MeshFile> box = read_mesh_file(MeshPath("quad/box.obj"));  // negative v/vt/vn, CRLF
  ASSERT_TRUE(box.ok());
  EXPECT_EQ(box->obj.num_normals, 6);
  EXPECT_EQ(box->obj.corner_normals.size(), box->mesh.face_indices.size());
  EXPECT_EQ(*std::min_element(box->obj.corner_normals.begin(), box->obj.corner_normals.end()), 0);
  StatusOr<MeshFile> lego = read_mesh_file(MeshPath("disk/lego.ply"));
  ASSERT_TRUE(lego.ok());
  EXPECT_EQ(lego->ply.encoding, PlyEncoding::kBinaryLittleEndian);
  EXPECT_EQ(lego->ply.position_type, PlyType::kFloat32);
}

TEST(IoMeshSet, LargeObjReadsFast) {
  if (!corpus::expected("closed/kitten_hires.obj"))
    GTEST_SKIP() << "kitten_hires.obj is in the optional corpus only";
  const auto start = std::chrono::steady_clock::now();
  StatusOr<MeshFile> file = read_mesh_file(MeshPath("closed/kitten_hires.obj"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->mesh.num_vertices(), 53123u);
  EXPECT_EQ(file->mesh.num_faces(), 106246u);
  std::printf("kitten_hires.obj (106k faces) read in %.3f s\n", seconds);
#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__)
  EXPECT_LT(seconds, 1.0);
#endif
}

// ---- OBJ reading -------------------------------------------------------------------------------

TEST(ObjRead, FaceFormsAndRelativeIndices) {
  const std::string text =
      "# all corner forms\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0 1.0\nv 2 1 0 0.1 0.2 0.3\n"
      "vt 0 0\nvt 1 0\nvt 1 1\n"
      "vn 0 0 1\n"
      "f 1 2 3\n"
      "f 1/1 3/3 4/2\n"
      "f 1//1 3//1 4//1\n"
      "f 2/1/1 5/2/1 6/3/1 3/1/1\n"
      "f -6 -5 -4 -3 -2 -1   # hexagon with relative indices\n";
  StatusOr<MeshFile> file = ReadText(text, "obj");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  const PolygonMesh& m = file->mesh;
  ASSERT_EQ(m.num_vertices(), 6u);
  ASSERT_EQ(m.num_faces(), 5u);
  EXPECT_EQ(FaceHistogram(m), (std::map<int, int>{{3, 3}, {4, 1}, {6, 1}}));
  EXPECT_EQ(std::vector<int>(m.face_begin(1), m.face_begin(1) + 3), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(std::vector<int>(m.face_begin(4), m.face_begin(4) + 6),
            (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(m.positions[5], (Vec3d{2, 1, 0}));
  EXPECT_EQ(file->obj.num_texcoords, 3);
  EXPECT_EQ(file->obj.num_normals, 1);
  ASSERT_EQ(file->obj.corner_normals.size(), m.face_indices.size());
  EXPECT_EQ(file->obj.corner_normals[0], -1);
  EXPECT_EQ(file->obj.corner_normals[6], 0);
  // The v lines are kept verbatim, colours and w included.
  EXPECT_NE(std::find(file->obj.lines.begin(), file->obj.lines.end(), "v 2 1 0 0.1 0.2 0.3"),
            file->obj.lines.end());
}

// The vt and each corner's vt index are kept for the repack (unfold/repack.h): 1-based and
// relative indices resolved, -1 where a corner names none, nothing before the first corner that does.
TEST(ObjRead, TexcoordsAndCornerTexcoords) {
  const std::string text =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "f 1 2 3\n"
      "vt 0.25 0.5 0.75\nvt 1 0\nvt 1 1\n"
      "f 1/1 3/3 4/2\n"
      "f 1 2/-1 3/-3\n";
  StatusOr<MeshFile> file = ReadText(text, "obj");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->obj.texcoords, (std::vector<Vec2d>{{0.25, 0.5}, {1, 0}, {1, 1}}));
  EXPECT_EQ(file->obj.corner_texcoords, (std::vector<int>{-1, -1, -1, 0, 2, 1, -1, 2, 0}));
  StatusOr<MeshFile> none = ReadText("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1 2 3\n", "obj");
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->obj.corner_texcoords.empty());
  EXPECT_EQ(none->obj.texcoords.size(), 1u);
}

TEST(ObjRead, ContinuationsCrlfAndComments) {
  const std::string text =
      "\xEF\xBB\xBF# BOM, CRLF and continuations\r\n"
      "v 0 0 0\r\n"
      "v 1 \\\r\n  0 0\r\n"
      "v 0 1 0 # trailing comment\r\n"
      "\r\n"
      "f 1 \\\n2 \\\n3\r\n";
  StatusOr<MeshFile> file = ReadText(text, "scan.OBJ");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  ASSERT_EQ(file->mesh.num_vertices(), 3u);
  EXPECT_EQ(file->mesh.positions[1], (Vec3d{1, 0, 0}));
  ASSERT_EQ(file->mesh.num_faces(), 1u);
  EXPECT_EQ(file->mesh.face_indices, (std::vector<int>{0, 1, 2}));
}

TEST(ObjRead, ForwardReferencesAreAccepted) {
  StatusOr<MeshFile> file = ReadText("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", "obj");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->mesh.num_faces(), 1u);
}

// trimesh's test models write faces "f 1// 2// 3// 4// 5//": empty texture and normal references
// (issue 23's real-file case), read as plain vertex references.
TEST(ObjRead, EmptyTextureAndNormalReferences) {
  StatusOr<MeshFile> file = ReadText(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 1.5 0\nv 0 1 0\nf 1// 2// 3// 4// 5//\n", "obj");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  ASSERT_EQ(file->mesh.num_faces(), 1u);
  EXPECT_EQ(file->mesh.face_size(0), 5);
  EXPECT_TRUE(file->obj.corner_normals.empty());
  EXPECT_TRUE(file->obj.corner_texcoords.empty());
}

TEST(ObjRead, DegenerateFacesAreNotTheReadersJob) {
  StatusOr<MeshFile> file = ReadText("v 0 0 0\nv 1 0 0\nf 1 2 2\nf 1 1 1\n", "obj");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->mesh.num_faces(), 2u);
}

// ---- OFF reading -------------------------------------------------------------------------------

TEST(OffRead, Variants) {
  struct Case {
    const char* name;
    std::string text;
  };
  const Case cases[] = {
      {"plain", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"},
      {"counts on header line, no edge count",
       "OFF 4 2\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"},
      {"comments everywhere",
       "# leading comment\nOFF # kw\n# before counts\n4 2 5 # counts\n0 0 0 # v0\n# between\n"
       "1 0 0\n\n1 1 0\n0 1 0\n3 0 1 2 # f0\n3 0 2 3\n"},
      {"COFF with vertex and face colours",
       "COFF\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n"
       "3 0 1 2 1 0 0\n3 0 2 3 0.5 0.5 0.5 1\n"},
      {"NOFF",
       "NOFF\n4 2 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n3 0 2 3\n"},
      {"NCOFF",
       "NCOFF\n4 2 0\n0 0 0 0 0 1 1 0 0 1\n1 0 0 0 0 1 1 0 0 1\n1 1 0 0 0 1 1 0 0 1\n"
       "0 1 0 0 0 1 1 0 0 1\n3 0 1 2\n3 0 2 3\n"},
      {"STOFF", "STOFF\n4 2 0\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n3 0 1 2\n3 0 2 3\n"},
      {"nOFF dim 3", "nOFF\n3\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"},
      {"wrapped faces, CRLF",
       "OFF\r\n4 2 0\r\n0 0 0\r\n1 0 0\r\n1 1 0\r\n0 1 0\r\n3 0\r\n1\r\n2\r\n3 0 2\r\n3"},
  };
  for (const Case& c : cases) {
    StatusOr<MeshFile> file = ReadText(c.text, "off");
    ASSERT_TRUE(file.ok()) << c.name << ": " << file.status().ToString();
    EXPECT_EQ(file->format, MeshFormat::kOff);
    EXPECT_EQ(file->mesh.num_vertices(), 4u) << c.name;
    EXPECT_EQ(file->mesh.face_indices, (std::vector<int>{0, 1, 2, 0, 2, 3})) << c.name;
    EXPECT_EQ(file->mesh.positions[2], (Vec3d{1, 1, 0})) << c.name;
    // Sniffed without a hint too.
    StatusOr<MeshFile> sniffed = ReadText(c.text, "");
    ASSERT_TRUE(sniffed.ok()) << c.name << ": " << sniffed.status().ToString();
    EXPECT_EQ(sniffed->format, MeshFormat::kOff) << c.name;
  }
}

TEST(OffRead, UnsupportedVariants) {
  ExpectError(ReadText("4OFF\n1 1 0\n0 0 0 0\n3 0 0 0\n", "off"), StatusCode::kUnsupported,
              {"4OFF"});
  ExpectError(ReadText("OFF BINARY\n", "off"), StatusCode::kInvalidMesh, {"binary OFF", "truncated counts"});
  ExpectError(ReadText("NOFF BINARY\n", "off"), StatusCode::kUnsupported, {"binary NOFF"});
  ExpectError(ReadText("nOFF\n2\n1 1 0\n0 0\n3 0 0 0\n", "off"), StatusCode::kUnsupported,
              {"dimension 2"});
}

// ---- PLY reading -------------------------------------------------------------------------------

TEST(PlyRead, AsciiAnyPropertyOrderAndSkippedElements) {
  const std::string text =
      "ply\r\n"
      "format ascii 1.0\r\n"
      "comment made by hand\r\n"
      "element material 1\r\n"
      "property list uchar float values\r\n"
      "property uchar id\r\n"
      "element vertex 4\r\n"
      "property double z\r\n"
      "property float confidence\r\n"
      "property list ushort int neighbours\r\n"
      "property float y\r\n"
      "property double x\r\n"
      "property uchar red\r\n"
      "element face 2\r\n"
      "property uchar flags\r\n"
      "property list ushort uint vertex_index\r\n"
      "property list uchar float texcoord\r\n"
      "element edge 1\r\n"
      "property int vertex1\r\n"
      "property int vertex2\r\n"
      "end_header\r\n"
      "3 0.5 0.25 0.125 7\r\n"
      "0 0.9 2 1 2 0 0 10\r\n"
      "0 0.8 0 0 1 20\r\n"
      "0 0.7 2 1 3 1 1 30\r\n"
      "0.5 0.6 0 1 0 40\r\n"
      "1 3 0 1 2 6 0 0 1 0 1 1\r\n"
      "0 3 0 2 3 0\r\n"
      "0 1\r\n";
  StatusOr<MeshFile> file = ReadText(text, "");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->format, MeshFormat::kPly);
  EXPECT_EQ(file->ply.encoding, PlyEncoding::kAscii);
  EXPECT_EQ(file->ply.position_type, PlyType::kFloat64);
  const PolygonMesh& m = file->mesh;
  ASSERT_EQ(m.num_vertices(), 4u);
  EXPECT_EQ(m.positions[0], (Vec3d{0, 0, 0}));
  EXPECT_EQ(m.positions[1], (Vec3d{1, 0, 0}));
  EXPECT_EQ(m.positions[2], (Vec3d{1, 1, 0}));
  EXPECT_EQ(m.positions[3], (Vec3d{0, 1, 0.5}));
  EXPECT_EQ(m.face_indices, (std::vector<int>{0, 1, 2, 0, 2, 3}));
  const PlyProperty* red = FindExtra(*file, "red");
  ASSERT_NE(red, nullptr);
  EXPECT_EQ(red->type, PlyType::kUint8);
  EXPECT_EQ(red->values, (std::vector<double>{10, 20, 30, 40}));
  ASSERT_NE(FindExtra(*file, "confidence"), nullptr);
  EXPECT_EQ(FindExtra(*file, "neighbours"), nullptr);  // lists are not carried
  ASSERT_EQ(file->ply.comments.size(), 1u);
  EXPECT_EQ(file->ply.comments[0], "comment made by hand");
}

// Hand-assembled binary PLY.
class PlyBuilder {
 public:
  explicit PlyBuilder(bool big) : big_(big) {}
  template <class T>
  PlyBuilder& Put(T value) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    if (big_) std::reverse(b, b + sizeof(T));
    body_.append(reinterpret_cast<const char*>(b), sizeof(T));
    return *this;
  }
  std::string body_;

 private:
  bool big_;
};

std::string BinaryQuadPly(bool big) {
  std::string header = std::string("ply\nformat ") +
                       (big ? "binary_big_endian" : "binary_little_endian") +
                       " 1.0\n"
                       "element vertex 4\n"
                       "property short flags\n"
                       "property float y\n"
                       "property float x\n"
                       "property float z\n"
                       "element face 1\n"
                       "property int16 material\n"
                       "property list uint32 uint16 vertex_indices\n"
                       "element extra 2\n"
                       "property list int8 double stuff\n"
                       "end_header\n";
  PlyBuilder b(big);
  const float xy[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (auto& p : xy) b.Put<std::int16_t>(-7).Put<float>(p[1]).Put<float>(p[0]).Put<float>(2.5f);
  b.Put<std::int16_t>(3).Put<std::uint32_t>(4);
  for (std::uint16_t i = 0; i < 4; ++i) b.Put<std::uint16_t>(i);
  b.Put<std::int8_t>(2).Put<double>(1.0).Put<double>(2.0);
  b.Put<std::int8_t>(0);
  return header + b.body_;
}

TEST(PlyRead, BinaryBothEndiannesses) {
  for (bool big : {false, true}) {
    StatusOr<MeshFile> file = ReadText(BinaryQuadPly(big), "x.ply");
    ASSERT_TRUE(file.ok()) << big << ": " << file.status().ToString();
    EXPECT_EQ(file->ply.encoding,
              big ? PlyEncoding::kBinaryBigEndian : PlyEncoding::kBinaryLittleEndian);
    ASSERT_EQ(file->mesh.num_vertices(), 4u);
    EXPECT_EQ(file->mesh.positions[2], (Vec3d{1, 1, 2.5}));
    EXPECT_EQ(file->mesh.face_indices, (std::vector<int>{0, 1, 2, 3}));
    const PlyProperty* flags = FindExtra(*file, "flags");
    ASSERT_NE(flags, nullptr);
    EXPECT_EQ(flags->values, (std::vector<double>{-7, -7, -7, -7}));
  }
}

// ---- writing
// -------------------------------------------------------------------------------------

TEST(ObjWrite, KeepsStatementsNormalsAndGroups) {
  const std::string text =
      "# header comment\n"
      "mtllib scene.mtl\n"
      "o thing\n"
      "v 0 0 0 1 0 0\n"
      "v 1 0 0 0 1 0\n"
      "v 1 1 0\n"
      "v 0 1 0\n"
      "vt 0 0\n"
      "vt 1 0\n"
      "vn 0 0 1\n"
      "g top\n"
      "usemtl red\n"
      "s 1\n"
      "f 1/1/1 2/2/1 3/1/1\n"
      "usemtl blue\n"
      "f -4//-1 -2//-1 -1//-1\n"
      "f 2 3 4\n"
      "unknown_statement 42\n";
  StatusOr<MeshFile> file = ReadText(text, "in.obj");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  const std::vector<Vec2d> uv = {{0.25, 0.5}, {0.75, 0.5}, {0.75, 1}, {0.25, 1}};
  StatusOr<std::string> out = encode_mesh(*file, uv, MeshFormat::kObj);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  const std::string expected =
      "# header comment\n"
      "mtllib scene.mtl\n"
      "o thing\n"
      "v 0 0 0 1 0 0\n"
      "v 1 0 0 0 1 0\n"
      "v 1 1 0\n"
      "v 0 1 0\n"
      "vn 0 0 1\n"
      "g top\n"
      "usemtl red\n"
      "s 1\n"
      "vt 0.25 0.5\n"
      "vt 0.75 0.5\n"
      "vt 0.75 1\n"
      "vt 0.25 1\n"
      "f 1/1/1 2/2/1 3/3/1\n"
      "usemtl blue\n"
      "f 1/1/1 3/3/1 4/4/1\n"
      "f 2/2 3/3 4/4\n"
      "unknown_statement 42\n";
  EXPECT_EQ(*out, expected);

  // Reading the output back gives the same mesh, and writing again is stable.
  StatusOr<MeshFile> again = ReadText(*out, "obj");
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  ExpectSameGeometry(file->mesh, again->mesh);
  EXPECT_EQ(again->obj.corner_normals, file->obj.corner_normals);
  StatusOr<std::string> out2 = encode_mesh(*again, uv, MeshFormat::kObj);
  ASSERT_TRUE(out2.ok());
  EXPECT_EQ(*out2, *out);
}

TEST(ObjWrite, MovedVertexLineIsRewrittenKeepingColours) {
  StatusOr<MeshFile> file = ReadText("v 0 0 0 0.5 0.5 0.5\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "obj");
  ASSERT_TRUE(file.ok());
  file->mesh.positions[0] = {0.5, -1, 2};
  StatusOr<std::string> out = encode_mesh(*file, {{0, 0}, {1, 0}, {0, 1}}, MeshFormat::kObj);
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(Lines(*out)[0], "v 0.5 -1 2 0.5 0.5 0.5");
  EXPECT_EQ(Lines(*out)[1], "v 1 0 0");
}

TEST(ObjWrite, InterleavedObjectsGetTexcoordsBeforeTheirFaces) {
  const std::string text =
      "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
      "o b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf -3 -2 -1\n";
  StatusOr<MeshFile> file = ReadText(text, "obj");
  ASSERT_TRUE(file.ok());
  StatusOr<std::string> out = encode_mesh(*file, SomeUv(file->mesh), MeshFormat::kObj);
  ASSERT_TRUE(out.ok());
  // Every face only refers to vt lines that precede it.
  int vt_seen = 0;
  for (const std::string& line : Lines(*out)) {
    if (line.rfind("vt ", 0) == 0) ++vt_seen;
    if (line.rfind("f ", 0) == 0) {
      std::istringstream in(line.substr(2));
      std::string corner;
      while (in >> corner) {
        const int vt = std::atoi(corner.substr(corner.find('/') + 1).c_str());
        EXPECT_LE(vt, vt_seen) << line;
      }
    }
  }
  EXPECT_EQ(vt_seen, 6);
  StatusOr<MeshFile> again = ReadText(*out, "obj");
  ASSERT_TRUE(again.ok());
  ExpectSameGeometry(file->mesh, again->mesh);
}

TEST(ObjWrite, RoundTripRealFiles) {
  for (const char* name : {"disk/face.obj", "closed/spot.obj", "quad/suzanne.obj", "quad/box.obj"}) {
    if (!corpus::expected(name)) continue;
    StatusOr<MeshFile> file = read_mesh_file(MeshPath(name));
    ASSERT_TRUE(file.ok()) << name;
    const std::vector<Vec2d> uv = SomeUv(file->mesh);
    const std::string path = testing::TempDir() + "/unfold_io_rt.obj";
    ASSERT_TRUE(write_mesh_file(*file, uv, path).ok()) << name;
    StatusOr<MeshFile> back = read_mesh_file(path);
    ASSERT_TRUE(back.ok()) << name << ": " << back.status().ToString();
    ExpectSameGeometry(file->mesh, back->mesh);
    EXPECT_EQ(back->obj.num_texcoords, static_cast<int>(file->mesh.num_vertices())) << name;
    EXPECT_EQ(back->obj.corner_normals, file->obj.corner_normals) << name;
    const ObjOutput parsed = ParseObjOutput(ReadBytes(path));
    ASSERT_EQ(parsed.vt.size(), uv.size()) << name;
    for (std::size_t i = 0; i < uv.size(); ++i) ASSERT_EQ(parsed.vt[i], uv[i]) << name << " " << i;
    for (const auto& face : parsed.faces) {
      for (const std::string& corner : face) {
        const std::size_t slash = corner.find('/');
        ASSERT_NE(slash, std::string::npos) << corner;
        const std::string rest = corner.substr(slash + 1);
        EXPECT_EQ(corner.substr(0, slash), rest.substr(0, rest.find('/'))) << corner;
      }
    }
    std::remove(path.c_str());
  }
}

TEST(PlyWrite, RoundTripBinaryAndAsciiInput) {
  StatusOr<MeshFile> lego = read_mesh_file(MeshPath("disk/lego.ply"));
  ASSERT_TRUE(lego.ok());
  const std::vector<Vec2d> uv = SomeUv(lego->mesh);
  for (PlyEncoding encoding :
       {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii, PlyEncoding::kBinaryBigEndian}) {
    MeshFile source = *lego;
    source.ply.encoding = encoding;
    // First pass: produces a PLY in `encoding` (the ascii one is then an ascii *input*).
    StatusOr<std::string> first = encode_mesh(source, uv, MeshFormat::kPly);
    ASSERT_TRUE(first.ok());
    StatusOr<MeshFile> input = ReadText(*first, "ply");
    ASSERT_TRUE(input.ok()) << input.status().ToString();
    EXPECT_EQ(input->ply.encoding, encoding);
    // Second pass through a file, with new uv: s/t replaced, not duplicated.
    std::vector<Vec2d> uv2 = uv;
    for (Vec2d& t : uv2) t = {t[1], t[0]};
    const std::string path = testing::TempDir() + "/unfold_io_rt.ply";
    ASSERT_TRUE(write_mesh_file(*input, uv2, path).ok());
    StatusOr<MeshFile> back = read_mesh_file(path);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->ply.encoding, encoding);
    EXPECT_EQ(back->ply.position_type, PlyType::kFloat32);
    ExpectSameGeometry(lego->mesh, back->mesh);
    const PlyProperty* s = FindExtra(*back, "s");
    const PlyProperty* t = FindExtra(*back, "t");
    ASSERT_NE(s, nullptr);
    ASSERT_NE(t, nullptr);
    EXPECT_EQ(back->ply.extra_vertex_properties.size(), 2u);
    for (std::size_t i = 0; i < uv2.size(); ++i) {
      ASSERT_EQ(s->values[i], static_cast<double>(static_cast<float>(uv2[i][0])));
      ASSERT_EQ(t->values[i], static_cast<double>(static_cast<float>(uv2[i][1])));
    }
    std::remove(path.c_str());
  }
}

TEST(PlyWrite, CarriesExtraPropertiesAndLargeFaces) {
  StatusOr<MeshFile> file = ReadText(BinaryQuadPly(true), "ply");
  ASSERT_TRUE(file.ok());
  StatusOr<std::string> out = encode_mesh(*file, SomeUv(file->mesh), MeshFormat::kPly);
  ASSERT_TRUE(out.ok());
  EXPECT_NE(out->find("format binary_big_endian 1.0\n"), std::string::npos);
  EXPECT_NE(out->find("property short flags\nproperty float s\nproperty float t\n"),
            std::string::npos);
  StatusOr<MeshFile> back = ReadText(*out, "ply");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSameGeometry(file->mesh, back->mesh);
  ASSERT_NE(FindExtra(*back, "flags"), nullptr);
  EXPECT_EQ(FindExtra(*back, "flags")->values, FindExtra(*file, "flags")->values);

  // A 300-gon needs a wider list count than uchar.
  MeshFile big;
  big.format = MeshFormat::kObj;
  std::vector<int> ring;
  for (int i = 0; i < 300; ++i) {
    big.mesh.positions.push_back({std::cos(i * 0.02), std::sin(i * 0.02), 0});
    ring.push_back(i);
  }
  big.mesh.add_face(ring);
  out = encode_mesh(big, SomeUv(big.mesh), MeshFormat::kPly);
  ASSERT_TRUE(out.ok());
  back = ReadText(*out, "ply");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSameGeometry(big.mesh, back->mesh);
  EXPECT_EQ(back->ply.position_type, PlyType::kFloat64);
}

TEST(IoWrite, OffSourceToObjAndPly) {
  StatusOr<MeshFile> cube = read_mesh_file(MeshPath("quad/cube.off"));
  ASSERT_TRUE(cube.ok());
  const std::vector<Vec2d> uv = SomeUv(cube->mesh);
  for (MeshFormat format : {MeshFormat::kObj, MeshFormat::kPly}) {
    StatusOr<std::string> out = encode_mesh(*cube, uv, format);
    ASSERT_TRUE(out.ok());
    StatusOr<MeshFile> back = ReadText(*out, MeshFormatName(format));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectSameGeometry(cube->mesh, back->mesh);
  }
}

TEST(IoWrite, Errors) {
  StatusOr<MeshFile> cube = read_mesh_file(MeshPath("quad/cube.off"));
  ASSERT_TRUE(cube.ok());
  const std::vector<Vec2d> uv = SomeUv(cube->mesh);
  Status st = write_mesh_file(*cube, uv, testing::TempDir() + "/x.off");
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(st.message(), "OFF cannot store texture coordinates");
  EXPECT_EQ(write_mesh_file(*cube, uv, testing::TempDir() + "/x.stl").code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(write_mesh_file(*cube, {{0, 0}}, testing::TempDir() + "/x.obj").code(),
            StatusCode::kInvalidArgument);
  std::vector<Vec2d> bad_uv = uv;
  bad_uv[3][1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(encode_mesh(*cube, bad_uv, MeshFormat::kPly).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(write_mesh_file(*cube, uv, "/nonexistent-dir/x.obj").code(), StatusCode::kIoError);
}

// ---- formats and hints
// ---------------------------------------------------------------------------

TEST(IoFormat, NamesHintsAndSniffing) {
  EXPECT_EQ(MeshFormatFromName("obj"), MeshFormat::kObj);
  EXPECT_EQ(MeshFormatFromName(".PLY"), MeshFormat::kPly);
  EXPECT_EQ(MeshFormatFromName("/a.b/model.Off"), MeshFormat::kOff);
  EXPECT_EQ(MeshFormatFromName("model.stl"), MeshFormat::kStl);
  EXPECT_EQ(MeshFormatFromName("model.3mf"), std::nullopt);
  EXPECT_EQ(MeshFormatFromName("dir.obj/model"), std::nullopt);
  EXPECT_EQ(SniffMeshFormat("ply\nformat ascii 1.0\n"), MeshFormat::kPly);
  EXPECT_EQ(SniffMeshFormat("# c\n\n  COFF\n"), MeshFormat::kOff);
  EXPECT_EQ(SniffMeshFormat("# exported\nmtllib a.mtl\nv 1 2 3\n"), MeshFormat::kObj);
  EXPECT_EQ(SniffMeshFormat("solid cube\n"), MeshFormat::kStl);
  EXPECT_EQ(SniffMeshFormat("solidity\n"), std::nullopt);
  StatusOr<MeshFile> file = read_mesh_bytes(ReadBytes(MeshPath("quad/box.obj")), "upload.bin");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->format, MeshFormat::kObj);
  EXPECT_EQ(file->mesh.num_faces(), 36u);
}

// ---- malformed input ---------------------------------------------------------------------------

TEST(IoMalformed, ClearErrors) {
  const StatusCode kBad = StatusCode::kInvalidMesh;
  ExpectError(ReadText("", "obj"), kBad, {"empty"});
  ExpectError(read_mesh_file(MeshPath("no/such/file.obj")), StatusCode::kIoError,
              {"cannot open", "file.obj"});
  ExpectError(read_mesh_file(MeshPath("disk")), StatusCode::kIoError, {"cannot read"});
  ExpectError(ReadText(std::string("\x00\xff\x13\x37garbage\x01\x02", 13), ""), kBad,
              {"unknown mesh format"});
  ExpectError(ReadText(std::string("\x00\xff\x13\x37garbage\x01\x02", 13), "x.obj"), kBad,
              {"line 1", "NUL"});

  // OBJ
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "obj"), kBad,
              {"line 4", "face 0", "vertex index 9", "the file has 3 vertices"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 -4 2\n", "obj"), kBad,
              {"line 5", "face 1", "-4", "before the first vertex"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "obj"), kBad, {"index 0"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//2 2//1 3//1\nvn 0 0 1\n", "obj"), kBad,
              {"line 4", "normal index 2"});
  ExpectError(ReadText("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "obj"), kBad,
              {"line 2", "vertex 1 has a non-finite coordinate"});
  ExpectError(ReadText("v 0 0 0\nv 1 1e999 0\nv 0 1 0\nf 1 2 3\n", "obj"), kBad, {"non-finite"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n", "obj"), kBad,
              {"line 3", "non-numeric", "'zero'"});
  ExpectError(ReadText("v 0 0\n", "obj"), kBad, {"line 1", "x y z"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nf 1 2\n", "obj"), kBad,
              {"line 3", "face 0 has 2 vertices"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x3\n", "obj"), kBad,
              {"line 4", "bad vertex reference", "'x3'"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", "obj"), kBad, {"'1/'"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/ 2 3\n", "obj"), kBad, {"'1/2/'"});
  ExpectError(ReadText("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "obj"), kBad, {"no faces"});
  ExpectError(ReadText("v 0 0 0\nf 99999999999 1 1\n", "obj"), kBad, {"out of range"});

  // OFF
  ExpectError(ReadText("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "off"), kBad,
              {"line 6", "face 0", "vertex index 3", "3 vertices"});
  ExpectError(ReadText("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "off"), kBad,
              {"vertex index -1"});
  ExpectError(ReadText("OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n", "off"), kBad,
              {"line 4", "vertex 1 has a non-finite coordinate"});
  ExpectError(ReadText("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "off"), kBad,
              {"line 6", "face 0 has 2 vertices"});
  ExpectError(ReadText("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "off"), kBad,
              {"line 2", "header claims 3 vertices and 2 faces", "truncated"});
  ExpectError(ReadText("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# padding comment\n", "off"),
              kBad, {"truncated", "1 of 2 faces"});
  ExpectError(ReadText("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "off"), kBad,
              {"truncated", "2 of 3 indices"});
  ExpectError(ReadText("OFF\n1000000000 1000000000 0\n0 0 0\n", "off"), kBad,
              {"line 2", "header claims 1000000000 vertices"});
  ExpectError(ReadText("OFF\n99999999999999 1 0\n", "off"), kBad, {"bad vertex count"});
  ExpectError(ReadText("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2000000000 0 1 2\n", "off"), kBad,
              {"face 0 claims 2000000000 vertices"});
  ExpectError(ReadText("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 zz\n3 0 1 2\n", "off"), kBad,
              {"line 5", "non-numeric", "'zz'"});
  ExpectError(ReadText("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "off"), kBad, {"no faces"});
  ExpectError(ReadText("hello 3 1 0\n", "off"), kBad, {"expected an OFF header", "'hello'"});

  // PLY
  const std::string good = BinaryQuadPly(false);
  ExpectError(ReadText(good.substr(0, good.size() - 10), "ply"), kBad,
              {"truncated", "byte offset", "element 'extra' row 0"});
  ExpectError(ReadText(good.substr(0, good.size() - 30), "ply"), kBad,
              {"element 'face' claims 1 rows", "truncated"});
  ExpectError(ReadText(good.substr(0, 40), "ply"), kBad, {"no end_header"});
  ExpectError(ReadText("ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\n"
                       "property float y\nproperty float z\nelement face 1\n"
                       "property list uchar int vertex_indices\nend_header\n0 0 0\n",
                       "ply"),
              kBad, {"line 3", "1000000000000 rows"});
  ExpectError(ReadText("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                       "property float y\nproperty float z\nelement face 4000000000\n"
                       "property list uchar int vertex_indices\nend_header\n" +
                           std::string(36, '\0'),
                       "ply"),
              kBad, {"element 'face' claims 4000000000 rows"});
  const std::string ascii_head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  ExpectError(ReadText(ascii_head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "ply"), kBad,
              {"face 0", "vertex index 7", "3 vertices"});
  ExpectError(ReadText(ascii_head + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "ply"), kBad,
              {"vertex 1 has a non-finite coordinate"});
  ExpectError(ReadText(ascii_head + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "ply"), kBad,
              {"bad vertex index -1"});
  ExpectError(ReadText(ascii_head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n          \n", "ply"), kBad,
              {"face 0 has 2 vertices"});
  ExpectError(ReadText(ascii_head + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "ply"), kBad,
              {"line 11", "non-numeric", "'zero'"});
  ExpectError(ReadText(ascii_head + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n          \n", "ply"), kBad,
              {"truncated", "row 0"});
  ExpectError(
      ReadText("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n", "ply"),
      kBad, {"lacks a scalar x, y or z"});
  ExpectError(
      ReadText("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "ply"),
      kBad, {"line 4", "unknown property type 'quad'"});
  ExpectError(
      ReadText("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n0 0 0\n",
               "ply"),
      kBad, {"no faces"});
  ExpectError(
      ReadText("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nelement tristrips 1\nproperty list int int vertex_indices\n"
               "end_header\n0 0 0\n3 0 0 0\n",
               "ply"),
      StatusCode::kUnsupported, {"tristrips"});
}

// Truncations and byte flips of real files: the readers must never crash, read out of bounds
// (ASan / UBSan builds check this) or hand back a structurally invalid mesh.
TEST(IoFuzz, TruncatedAndFlippedFilesNeverCrash) {
  std::vector<std::pair<std::string, std::string>> inputs;  // bytes, hint
  for (const char* name :
       {"closed/bob_small.ply", "quad/cube.off", "disk/2triangles.off",
        "multi_component/platonic_shelf.obj", "quad/dodecahedron_poly.obj", "disk/planexy.off",
        "quad/hole_capsule.off", "disk/cat_head.obj"}) {
    if (!corpus::expected(name)) continue;
    inputs.emplace_back(ReadBytes(MeshPath(name)), name);
  }
  {
    StatusOr<MeshFile> bob = read_mesh_file(MeshPath("closed/bob_small.ply"));
    ASSERT_TRUE(bob.ok());
    MeshFile source = *bob;
    source.ply.encoding = PlyEncoding::kAscii;
    inputs.emplace_back(*encode_mesh(source, SomeUv(source.mesh), MeshFormat::kPly), "ply");
    source.ply.encoding = PlyEncoding::kBinaryBigEndian;
    inputs.emplace_back(*encode_mesh(source, SomeUv(source.mesh), MeshFormat::kPly), "");
  }
  inputs.emplace_back(BinaryQuadPly(false), "ply");
  inputs.emplace_back(BinaryQuadPly(true), "ply");

  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto next = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<std::uint32_t>(state >> 33);
  };
  const char kBytes[] = {'\0', '\xff', '\n', ' ', '-', '9', '/', '#', '.', 'e', '\x80', '\r'};
  int reads = 0, ok_reads = 0;
  auto check = [&](const std::string& bytes, const std::string& hint) {
    StatusOr<MeshFile> file = read_mesh_bytes(bytes, hint);
    ++reads;
    if (file.ok()) {
      ++ok_reads;
      ExpectWellFormed(file->mesh, hint);
    } else {
      EXPECT_FALSE(file.status().message().empty());
    }
  };
  for (const auto& [bytes, hint] : inputs) {
    const std::size_t n = bytes.size();
    // Every truncation inside the first 600 bytes (headers), then 150 spread over the rest.
    for (std::size_t len = 0; len < std::min<std::size_t>(n, 600); ++len)
      check(bytes.substr(0, len), hint);
    for (int i = 0; i < 150; ++i) check(bytes.substr(0, next() % (n + 1)), hint);
    // 400 mutated copies: 1-3 bytes replaced, random bit flips or special characters.
    for (int i = 0; i < 400; ++i) {
      std::string mutated = bytes;
      const int edits = 1 + static_cast<int>(next() % 3);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = (i < 200 ? next() % std::min<std::size_t>(n, 400) : next() % n);
        mutated[at] = (next() % 2) ? static_cast<char>(mutated[at] ^ (1 << (next() % 8)))
                                   : kBytes[next() % sizeof(kBytes)];
      }
      check(mutated, hint);
      check(mutated, "");
    }
  }
  EXPECT_GT(reads, 10000);
  EXPECT_GT(ok_reads, 100);  // plenty of harmless mutations still read
}

// ---- binary OFF --------------------------------------------------------------------------------

// "OFF BINARY" as PMP writes it (pmp::write_off with use_binary: native little-endian uint32
// counts and indices, float coordinates, no colour counts; issue 23's real-file case, refused
// before as "NUL byte at byte offset 13") and as Geomview specifies it (big-endian, each face
// followed by a colour count and its floats): both read as the text OFF of the same mesh.
std::string BinaryOff(const PolygonMesh& mesh, bool geomview) {
  std::string out = "OFF BINARY\n";
  auto word = [&](std::uint32_t w) {
    for (int k = 0; k < 4; ++k) {
      const int shift = geomview ? 8 * (3 - k) : 8 * k;
      out.push_back(static_cast<char>((w >> shift) & 0xff));
    }
  };
  auto scalar = [&](double x) {
    const float f = static_cast<float>(x);
    std::uint32_t w = 0;
    std::memcpy(&w, &f, 4);
    word(w);
  };
  word(static_cast<std::uint32_t>(mesh.num_vertices()));
  word(static_cast<std::uint32_t>(mesh.num_faces()));
  word(0);
  for (const Vec3d& p : mesh.positions)
    for (int d = 0; d < 3; ++d) scalar(p[d]);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    word(static_cast<std::uint32_t>(mesh.face_size(f)));
    for (int k = 0; k < mesh.face_size(f); ++k) word(static_cast<std::uint32_t>(mesh.face_begin(f)[k]));
    if (geomview) {
      word(f % 2 ? 3 : 0);  // an RGB colour on every other face
      if (f % 2)
        for (double c : {0.5, 0.25, 1.0}) scalar(c);
    }
  }
  return out;
}

TEST(OffRead, BinaryPmpAndGeomviewLayouts) {
  StatusOr<MeshFile> text = read_mesh_file(MeshPath("quad/hole_capsule.off"));
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  for (const bool geomview : {false, true}) {
    const std::string bytes = BinaryOff(text->mesh, geomview);
    StatusOr<MeshFile> file = read_mesh_bytes(bytes, "");
    ASSERT_TRUE(file.ok()) << (geomview ? "geomview: " : "pmp: ") << file.status().ToString();
    EXPECT_EQ(file->format, MeshFormat::kOff);
    EXPECT_EQ(file->mesh.face_indices, text->mesh.face_indices);
    EXPECT_EQ(file->mesh.face_offsets, text->mesh.face_offsets);
    ASSERT_EQ(file->mesh.num_vertices(), text->mesh.num_vertices());
    for (std::size_t v = 0; v < file->mesh.num_vertices(); ++v)
      for (int d = 0; d < 3; ++d)
        ASSERT_NEAR(file->mesh.positions[v][d], text->mesh.positions[v][d], 1e-6);
    // Truncated or with a face index out of range: an error naming binary OFF, no crash.
    StatusOr<MeshFile> cut = read_mesh_bytes(bytes.substr(0, bytes.size() - 3), "a.off");
    ASSERT_FALSE(cut.ok());
    EXPECT_NE(std::string(cut.status().message()).find("binary OFF"), std::string::npos);
    for (std::size_t i = 11; i < bytes.size(); i += 7) {
      std::string m = bytes;
      m[i] = static_cast<char>(m[i] ^ 0xff);
      (void)read_mesh_bytes(m, "a.off");
    }
  }
  EXPECT_EQ(read_mesh_bytes("COFF BINARY\n" + std::string(12, '\0'), "a.off").status().code(),
            StatusCode::kUnsupported);
}

// ---- STL ---------------------------------------------------------------------------------------

// `mesh`'s faces (fanned) as binary STL: every triangle with its three corners repeated, as STL
// stores them, behind an 80-byte header that begins with `header` (binary STL files that start
// with "solid" exist: the size decides).
std::string BinaryStl(const PolygonMesh& mesh, const std::string& header = "unfold test") {
  std::string out = header;
  out.resize(80, ' ');
  std::string tris;
  std::uint32_t count = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* c = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k, ++count) {
      float rec[12] = {0, 0, 0};
      int i = 3;
      for (int v : {c[0], c[k], c[k + 1]})
        for (int d = 0; d < 3; ++d) rec[i++] = static_cast<float>(mesh.positions[v][d]);
      tris.append(reinterpret_cast<const char*>(rec), sizeof rec);
      tris.append(2, '\0');
    }
  }
  out.append(reinterpret_cast<const char*>(&count), 4);
  return out + tris;
}

std::string AsciiStl(const PolygonMesh& mesh) {
  std::ostringstream out;
  out.precision(9);
  out << "solid test\n";
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* c = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) {
      out << "  facet normal 0 0 1\n    outer loop\n";
      for (int v : {c[0], c[k], c[k + 1]}) {
        const Vec3d p = mesh.positions[v];
        out << "      vertex " << static_cast<float>(p[0]) << ' ' << static_cast<float>(p[1]) << ' '
            << static_cast<float>(p[2]) << "\n";
      }
      out << "    endloop\n  endfacet\n";
    }
  }
  out << "endsolid test\n";
  return out.str();
}

// Binary and ASCII STL of a corpus mesh read back as the same welded surface: as many vertices
// and triangles as the OBJ (every corner welded back by position), the same triangles with the
// same winding (positions equal to float precision), sniffed from the bytes alone.
TEST(StlRead, BinaryAndAsciiWeldBackToTheObjSurface) {
  StatusOr<MeshFile> obj = read_mesh_file(MeshPath("closed/spot.obj"));
  ASSERT_TRUE(obj.ok()) << obj.status().ToString();
  const PolygonMesh& want = obj->mesh;
  for (const std::string& bytes :
       {BinaryStl(want), BinaryStl(want, "solid but binary"), AsciiStl(want)}) {
    ASSERT_EQ(SniffMeshFormat(bytes), MeshFormat::kStl);
    StatusOr<MeshFile> stl = read_mesh_bytes(bytes, "");
    ASSERT_TRUE(stl.ok()) << stl.status().ToString();
    EXPECT_EQ(stl->format, MeshFormat::kStl);
    const PolygonMesh& got = stl->mesh;
    ASSERT_EQ(got.num_vertices(), want.num_vertices());
    ASSERT_EQ(got.num_faces(), want.num_faces());  // spot.obj is all triangles
    for (std::size_t f = 0; f < got.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const Vec3d& a = got.positions[got.face_begin(f)[k]];
        const Vec3d& b = want.positions[want.face_begin(f)[k]];
        for (int d = 0; d < 3; ++d) ASSERT_NEAR(a[d], b[d], 1e-6) << "face " << f;
      }
    }
  }
  EXPECT_EQ(MeshFormatFromName("part.STL"), MeshFormat::kStl);
  EXPECT_STREQ(MeshFormatName(MeshFormat::kStl), "stl");
}

// A triangle whose corners weld into fewer than three vertices is dropped; -0 welds with +0.
TEST(StlRead, CollapsedTrianglesDroppedAndSignedZeroWelded) {
  const std::string stl =
      "solid t\n"
      "facet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet\n"
      "facet normal 0 0 1 outer loop vertex 1 0 0 vertex 1 1 0 vertex -0 1 0 endloop endfacet\n"
      "facet normal 0 0 1 outer loop vertex 1 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet\n"
      "endsolid t\n";
  StatusOr<MeshFile> file = read_mesh_bytes(stl, "x.stl");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->mesh.num_vertices(), 4u);
  EXPECT_EQ(file->mesh.num_faces(), 2u);
}

// Bad files get a message naming the defect, never a crash.
TEST(StlRead, DefectsAreNamed) {
  PolygonMesh quad;
  quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.add_face({0, 1, 2, 3});
  const std::string good = BinaryStl(quad);
  auto error_of = [](const std::string& bytes, const std::string& hint) {
    StatusOr<MeshFile> file = read_mesh_bytes(bytes, hint);
    EXPECT_FALSE(file.ok());
    return file.ok() ? std::string() : std::string(file.status().message());
  };
  // Truncated binary: the header's count does not match the size.
  EXPECT_NE(error_of(good.substr(0, good.size() - 1), "a.stl").find("2 triangles, which take 184 bytes"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(10, '\x01'), "a.stl").find("shorter than its 84-byte header"),
            std::string::npos);
  // A count that would need terabytes is refused by the size check before any allocation.
  std::string huge = good;
  const std::uint32_t big = 0xFFFFFFFFu;
  std::memcpy(&huge[80], &big, 4);
  EXPECT_NE(error_of(huge, "a.stl").find("4294967295 triangles"), std::string::npos);
  EXPECT_NE(error_of(good.substr(0, 80) + std::string(4, '\0'), "a.stl").find("no triangle"),
            std::string::npos);
  // Non-finite coordinates.
  std::string nan = good;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[84 + 12], &q, 4);
  EXPECT_NE(error_of(nan, "a.stl").find("not finite"), std::string::npos);
  const std::string head = "solid t\nfacet normal 0 0 1\nouter loop\n";
  EXPECT_NE(error_of(head + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\nendloop\n"
                            "endfacet\nendsolid\n",
                     "")
                .find("STL facets are triangles"),
            std::string::npos);
  EXPECT_NE(error_of(head + "vertex 0 0 zero\n", "").find("bad vertex coordinate 'zero'"),
            std::string::npos);
  EXPECT_NE(error_of(head + "vertex 0 0 0\n", "").find("expected 'vertex', found the end of the file"),
            std::string::npos);
  EXPECT_NE(error_of("solid t\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 "
                     "0 endloop endfacet\n",
                     "")
                .find("no 'endsolid'"),
            std::string::npos);
  EXPECT_NE(error_of("solid t\nendsolid t\n", "").find("no triangle"), std::string::npos);
  EXPECT_NE(error_of("solid t\nvertex 0 0 0\n", "").find("expected 'facet'"), std::string::npos);
  // Every 1-byte truncation and flipped byte of the ASCII and binary files reads or fails cleanly.
  const std::string ascii = AsciiStl(quad);
  for (const std::string* src : {&good, &ascii}) {
    for (std::size_t i = 0; i < src->size(); ++i) {
      (void)read_mesh_bytes(src->substr(0, i), "a.stl");
      std::string m = *src;
      m[i] = static_cast<char>(m[i] ^ 0x5a);
      (void)read_mesh_bytes(m, "a.stl");
    }
  }
  // STL cannot hold UVs: the writers refuse it as they refuse OFF.
  StatusOr<MeshFile> file = read_mesh_bytes(good, "a.stl");
  ASSERT_TRUE(file.ok());
  StatusOr<std::string> enc =
      encode_mesh(*file, std::vector<Vec2d>(file->mesh.num_vertices(), Vec2d{0, 0}), MeshFormat::kStl);
  ASSERT_FALSE(enc.ok());
  EXPECT_NE(std::string(enc.status().message()).find("STL cannot store texture coordinates"),
            std::string::npos);
}

// A million-triangle binary STL (50 MB, a grid of 500k vertices) reads and welds; the time is
// printed, not asserted (the large-meshes bench owns speed).
TEST(StlRead, MillionTriangleBinary) {
  if (std::getenv("UNFOLD_SMALL_TESTS") != nullptr) GTEST_SKIP() << "UNFOLD_SMALL_TESTS";
  const int n = 708;  // 707 x 707 x 2 = 999,698 triangles
  PolygonMesh grid;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) grid.positions.push_back({i * 0.01, j * 0.01, 0.001 * ((i * j) % 7)});
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      grid.add_face({a, a + 1, a + n + 1});
      grid.add_face({a, a + n + 1, a + n});
    }
  const std::string bytes = BinaryStl(grid);
  const auto start = std::chrono::steady_clock::now();
  StatusOr<MeshFile> file = read_mesh_bytes(bytes, "");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->mesh.num_faces(), 999698u);
  EXPECT_EQ(file->mesh.num_vertices(), static_cast<std::size_t>(n) * n);
  std::printf("binary STL of %zu triangles (%.1f MB) read and welded in %.3f s\n",
              file->mesh.num_faces(), bytes.size() / 1e6, seconds);
}

}  // namespace
}  // namespace unfold::io
