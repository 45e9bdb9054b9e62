// unfold_io: reading and writing polygon mesh files (Wavefront OBJ, OFF, PLY).
//
// Readers turn a file into a PolygonMesh (positions + CSR faces, face order = file order) plus
// enough of the source to write it back faithfully with new texture coordinates. Writers pair a
// MeshFile with one UV per mesh vertex.
//
// Errors: every failure is a Status. Malformed content is kInvalidMesh and names the defect with a
// line number (text formats) or element/row and byte offset (binary PLY); features that are valid
// but not handled (4OFF, binary OFF, PLY tristrips) are kUnsupported; files that cannot be opened
// or written are kIoError; bad writer arguments are kInvalidArgument. In messages, "vertex N" and
// "face N" are 0-based positions in file order; index values are quoted as written in the file.
//
// The readers never read out of bounds on any input and refuse header counts that the input is too
// small to hold before allocating. They do not check topology or geometry (repeated indices,
// zero-area faces, non-manifoldness): that is the solver's job.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/status.h"

namespace unfold::io {

enum class MeshFormat { kObj, kOff, kPly, kStl };  // OFF and STL are read only (no UVs)

// "obj", "off", "ply", "stl".
const char* MeshFormatName(MeshFormat format);

// Format named by a hint: "obj" / "OFF" / ".ply", or a file name or path whose extension is one of
// those (case-insensitive). nullopt for anything else.
std::optional<MeshFormat> MeshFormatFromName(std::string_view name_or_extension);

// Format recognised from the content: a binary STL (its size exactly what the triangle count after
// its 80-byte header takes), a "ply" magic line, ASCII STL's "solid" keyword, an
// [ST][C][N][4][n]OFF keyword, or a first statement that is an OBJ keyword (v, vn, vt, f, g, o,
// s, usemtl, mtllib, ...). Leading '#' comment lines and a UTF-8 BOM are skipped. nullopt when
// nothing matches.
std::optional<MeshFormat> SniffMeshFormat(std::string_view bytes);

// What an OBJ source holds beyond positions and faces, so the writer can reproduce it.
struct ObjSource {
  // Every statement of the file except `vt` and `f`/`fo`, verbatim and in order: `v` lines (so `w`
  // and vertex colours survive), `vn`, `g`, `o`, `s`, `mtllib`, `usemtl`, comments, blank lines and
  // unknown statements. Line endings are stripped; a continued line (`\` at the end) is stored
  // joined, the backslash and line break replaced by a space. (`l` / `p` statements are kept as
  // written; any vt references in them are not remapped.)
  std::vector<std::string> lines;
  // Face f was read after the first face_after_line[f] entries of `lines` (size = face count,
  // non-decreasing). Keeps g/usemtl/s statements between faces where they were.
  std::vector<int> face_after_line;
  // Per face corner, parallel to mesh.face_indices: the 0-based `vn` index, or -1 where the corner
  // names no normal. Empty when no face names a normal.
  std::vector<int> corner_normals;
  int num_normals = 0;    // `vn` statements
  int num_texcoords = 0;  // `vt` statements in the source (dropped; the writer emits new ones)
  // The source's `vt` u v (a w dropped), read for repacking (unfold/repack.h); the writers
  // ignore them.
  std::vector<Vec2d> texcoords;
  // Per face corner, parallel to mesh.face_indices: the 0-based `vt` index as written (a forward
  // or out-of-range index kept for the repack to reject), or -1 where the corner names none.
  // Empty when no face names a texture coordinate.
  std::vector<int> corner_texcoords;
};

enum class PlyEncoding { kAscii, kBinaryLittleEndian, kBinaryBigEndian };
enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

// A scalar per-vertex PLY property other than x, y, z, carried through to the writer.
struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  std::vector<double> values;  // one per vertex
};

// What a PLY source holds beyond positions and faces. The defaults describe what the PLY writer
// produces for OBJ / OFF sources (binary little-endian, double positions).
struct PlySource {
  PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian;
  // Type the writer uses for x, y, z: kFloat32 when the source stored all three as float, else
  // kFloat64.
  PlyType position_type = PlyType::kFloat64;
  // Header `comment` / `obj_info` lines, verbatim (keyword included).
  std::vector<std::string> comments;
  // Scalar vertex properties other than x, y, z, in header order (normals, colours, quality, ...).
  // Vertex list properties, face properties other than the index list and other elements are not
  // carried.
  std::vector<PlyProperty> extra_vertex_properties;
};

struct MeshFile {
  MeshFormat format = MeshFormat::kObj;
  PolygonMesh mesh;  // positions + faces (CSR), face order = file order
  ObjSource obj;     // filled when format == kObj
  PlySource ply;     // filled when format == kPly; defaults otherwise
};

// Reads a .obj / .off / .ply / .stl file (format from the extension, else sniffed from the
// content). STL (binary or ASCII) has its corners welded by exact position into shared vertices
// and its zero-area triangles (corners at fewer than three distinct positions) dropped.
// Messages are prefixed with the path.
StatusOr<MeshFile> read_mesh_file(const std::string& path);

// Reads a mesh held in memory. The hint is a format name ("obj", "off", "ply", "stl") or a file name; when
// it names none of those (or is empty) the format is sniffed from the bytes.
StatusOr<MeshFile> read_mesh_bytes(const std::string& bytes,
                                   const std::string& name_or_format_hint);

// Encodes `source` with the texture coordinates `uv` (exactly one per mesh vertex, finite):
//  * kObj: the source's kept statements in order (when source.obj still matches the mesh: as many
//    `v` lines as vertices and one face_after_line per face; otherwise a fresh file of `v` lines),
//    one `vt u v` per vertex in vertex order (placed after the `v` lines, before the first face
//    that follows them), faces `f v/vt` or `f v/vt/vn` with absolute indices (vt index = v index),
//    keeping the source's normals. The source's own `vt` lines are dropped. A `v` line whose
//    coordinates no longer match mesh.positions is rewritten (its extra values, e.g. colours,
//    kept). Lines end in "\n".
//  * kPly: header comments, then vertex properties x y z (source.ply.position_type), the carried
//    extra vertex properties (except any old s/t/u/v/texture_u/texture_v/texture_s/texture_t), then
//    `property float s` / `property float t` (the UV, as 32-bit float); face element
//    `property list uchar int vertex_indices` (uint count when a face has > 255 corners). Encoding
//    from source.ply.encoding (the source's for PLY input, binary little-endian otherwise).
//  * kOff, kStl: kInvalidArgument "OFF (STL) cannot store texture coordinates".
StatusOr<std::string> encode_mesh(const MeshFile& source, const std::vector<Vec2d>& uv,
                                  MeshFormat format);

// encode_mesh() with the format from the extension of `path` (.obj / .ply; .off is refused as
// above, anything else is kInvalidArgument), then writes the file (kIoError on failure).
Status write_mesh_file(const MeshFile& source, const std::vector<Vec2d>& uv,
                       const std::string& path);

// Wedge texture coordinates (an atlas, unfold/atlas.h): `uv` holds any number of entries,
// `uv_vertex[i]` is the mesh vertex uv[i] belongs to, `corner_uv` one index into uv per face corner
// (parallel to mesh.face_indices).
//  * kObj: as encode_mesh, with one `vt` per uv entry (all before the first face) and faces
//    `f v/vt` or `f v/vt/vn`, the vt index from corner_uv.
//  * kPly: a vertex holds one UV, so the vertices are split: vertex i of the output is uv entry i,
//    at the position (and with the carried properties) of mesh vertex uv_vertex[i].
// kInvalidArgument for sizes or indices that do not match, or non-finite values.
StatusOr<std::string> encode_mesh_wedges(const MeshFile& source, const std::vector<Vec2d>& uv,
                                         const std::vector<int>& uv_vertex,
                                         const std::vector<int>& corner_uv, MeshFormat format);
Status write_mesh_file_wedges(const MeshFile& source, const std::vector<Vec2d>& uv,
                              const std::vector<int>& uv_vertex, const std::vector<int>& corner_uv,
                              const std::string& path);

}  // namespace unfold::io
