// PLY reader and writer (ascii, binary_little_endian, binary_big_endian).
#include <algorithm>
#include <cfloat>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

#include "io_internal.h"

namespace unfold::io::internal {
namespace {

struct PropDef {
  std::string name;
  bool is_list = false;
  PlyType type = PlyType::kFloat32;      // value type (item type for lists)
  PlyType count_type = PlyType::kUint8;  // lists only
};

struct ElemDef {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PropDef> props;
  long line = 0;
};

bool HostIsLittleEndian() {
  const std::uint16_t probe = 1;
  unsigned char byte;
  std::memcpy(&byte, &probe, 1);
  return byte == 1;
}

// Converts raw bytes (already in host order) of `type` to double.
double Decode(const unsigned char* b, PlyType type) {
  switch (type) {
    case PlyType::kInt8: {
      std::int8_t v;
      std::memcpy(&v, b, 1);
      return v;
    }
    case PlyType::kUint8:
      return b[0];
    case PlyType::kInt16: {
      std::int16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case PlyType::kUint16: {
      std::uint16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case PlyType::kInt32: {
      std::int32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::kUint32: {
      std::uint32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::kFloat32: {
      float v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::kFloat64: {
      double v;
      std::memcpy(&v, b, 8);
      return v;
    }
  }
  return 0;
}

class BinaryReader {
 public:
  BinaryReader(std::string_view data, std::size_t pos, bool big_endian)
      : data_(data), pos_(pos), swap_(big_endian == HostIsLittleEndian()) {}

  bool Read(PlyType type, double* out, std::string* error) {
    const std::size_t size = PlyTypeSize(type);
    if (size > data_.size() - pos_) {
      *error = "the data ends at byte offset " + std::to_string(data_.size()) + " (truncated file)";
      return false;
    }
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, size);
    if (swap_) {
      for (std::size_t i = 0; i < size / 2; ++i) std::swap(b[i], b[size - 1 - i]);
    }
    *out = Decode(b, type);
    pos_ += size;
    return true;
  }
  bool Skip(PlyType type, std::size_t n, std::string* error) {
    const std::size_t size = PlyTypeSize(type);
    if (n > (data_.size() - pos_) / size) {
      *error = "the data ends at byte offset " + std::to_string(data_.size()) + " (truncated file)";
      return false;
    }
    pos_ += n * size;
    return true;
  }
  std::string Where() const { return "byte offset " + std::to_string(pos_); }
  std::size_t remaining() const { return data_.size() - pos_; }

 private:
  std::string_view data_;
  std::size_t pos_;
  bool swap_;
};

class AsciiReader {
 public:
  AsciiReader(std::string_view data, std::size_t pos, long line)
      : cur_(data, pos, line, /*hash_comments=*/false) {}

  bool Read(PlyType type, double* out, std::string* error) {
    const std::string_view token = cur_.Token();
    if (token.empty()) {
      *error = "the data ends at line " + std::to_string(cur_.line()) + " (truncated file)";
      return false;
    }
    if (!ParseDouble(token, out)) {
      *error = "line " + std::to_string(cur_.line()) + ": non-numeric token " + Quote(token);
      return false;
    }
    // Honour the declared precision, as a binary file would (finite values beyond float range
    // become inf and fail the finiteness check where it matters).
    if (type == PlyType::kFloat32 && std::isfinite(*out)) {
      *out = std::fabs(*out) > static_cast<double>(FLT_MAX)
                 ? (*out > 0 ? HUGE_VAL : -HUGE_VAL)
                 : static_cast<double>(static_cast<float>(*out));
    }
    return true;
  }
  bool Skip(PlyType type, std::size_t n, std::string* error) {
    double ignored;
    for (std::size_t i = 0; i < n; ++i) {
      if (!Read(type, &ignored, error)) return false;
    }
    return true;
  }
  std::string Where() const { return "line " + std::to_string(cur_.line()); }
  std::size_t remaining() const { return cur_.remaining(); }

 private:
  TextCursor cur_;
};

bool IsIntegral(double v) { return std::isfinite(v) && v == std::floor(v); }

struct BodyPlan {
  int vertex_elem = -1;
  int face_elem = -1;
  int x = -1, y = -1, z = -1;   // property slots in the vertex element
  int index_list = -1;          // property slot in the face element
  std::vector<int> extra_slot;  // vertex property -> index into extra_vertex_properties, or -1
};

template <class Reader>
Status ReadBody(Reader& r, const std::vector<ElemDef>& elems, const BodyPlan& plan,
                MeshFile* file) {
  PolygonMesh& mesh = file->mesh;
  std::vector<PlyProperty>& extras = file->ply.extra_vertex_properties;
  std::string error;
  for (std::size_t e = 0; e < elems.size(); ++e) {
    const ElemDef& elem = elems[e];
    if (elem.props.empty()) continue;  // rows hold nothing
    const bool is_vertex = static_cast<int>(e) == plan.vertex_elem;
    const bool is_face = static_cast<int>(e) == plan.face_elem;
    for (std::uint64_t row = 0; row < elem.count; ++row) {
      auto fail = [&](const std::string& what) {
        return MeshError("PLY element '" + elem.name + "' row " + std::to_string(row) + " (" +
                         r.Where() + "): " + what);
      };
      double c[3] = {0, 0, 0};
      for (std::size_t p = 0; p < elem.props.size(); ++p) {
        const PropDef& prop = elem.props[p];
        if (prop.is_list) {
          double count = 0;
          if (!r.Read(prop.count_type, &count, &error)) return fail(error);
          if (!IsIntegral(count) || count < 0 || count > static_cast<double>(r.remaining())) {
            return fail("bad list length " + std::to_string(count) + " for property '" + prop.name +
                        "'");
          }
          const std::size_t n = static_cast<std::size_t>(count);
          if (is_face && static_cast<int>(p) == plan.index_list) {
            if (n < 3) {
              return fail("face " + std::to_string(row) + " has " + std::to_string(n) +
                          " vertices (at least 3 needed)");
            }
            if (mesh.face_indices.size() + n > static_cast<std::size_t>(INT_MAX)) {
              return fail("too many face corners");
            }
            for (std::size_t k = 0; k < n; ++k) {
              double index = 0;
              if (!r.Read(prop.type, &index, &error)) return fail(error);
              if (!IsIntegral(index) || index < 0 || index > static_cast<double>(INT_MAX)) {
                return fail("face " + std::to_string(row) + ": bad vertex index " +
                            std::to_string(index));
              }
              mesh.face_indices.push_back(static_cast<int>(index));
            }
          } else if (!r.Skip(prop.type, n, &error)) {
            return fail(error);
          }
        } else {
          double value = 0;
          if (!r.Read(prop.type, &value, &error)) return fail(error);
          if (is_vertex) {
            const int slot = static_cast<int>(p);
            if (slot == plan.x) {
              c[0] = value;
            } else if (slot == plan.y) {
              c[1] = value;
            } else if (slot == plan.z) {
              c[2] = value;
            } else if (plan.extra_slot[p] >= 0) {
              extras[plan.extra_slot[p]].values.push_back(value);
            }
          }
        }
      }
      if (is_vertex) {
        if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) {
          return MeshError("PLY vertex " + std::to_string(row) + " has a non-finite coordinate (" +
                           r.Where() + ")");
        }
        mesh.positions.push_back({c[0], c[1], c[2]});
      } else if (is_face) {
        mesh.face_offsets.push_back(static_cast<int>(mesh.face_indices.size()));
      }
    }
  }
  return Status::Ok();
}

std::string HeaderAt(long line) { return "PLY header line " + std::to_string(line) + ": "; }

}  // namespace

StatusOr<MeshFile> ReadPly(std::string_view data) {
  const std::size_t n = data.size();
  std::size_t pos = 0;
  long line_no = 0;
  bool last_line_complete = true;
  auto next_line = [&](std::string_view* out) {
    if (pos >= n) return false;
    const std::size_t nl = data.find('\n', pos);
    last_line_complete = nl != std::string_view::npos;
    const std::size_t end = nl == std::string_view::npos ? n : nl;
    *out = data.substr(pos, end - pos);
    if (!out->empty() && out->back() == '\r') out->remove_suffix(1);
    pos = nl == std::string_view::npos ? n : nl + 1;
    ++line_no;
    return true;
  };

  std::string_view line;
  if (!next_line(&line) || line != "ply") {
    return MeshError("not a PLY file: the first line is " + Quote(line) + ", not 'ply'");
  }
  MeshFile file;
  file.format = MeshFormat::kPly;
  bool have_format = false;
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<ElemDef> elems;
  while (true) {
    if (!next_line(&line)) return MeshError("PLY header is truncated: no end_header line");
    std::string_view rest = line;
    const std::string_view keyword = NextToken(&rest);
    if (!last_line_complete && keyword != "end_header") {
      return MeshError(HeaderAt(line_no) + "PLY header is truncated: no end_header line");
    }
    if (keyword.empty()) continue;
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info") {
      file.ply.comments.emplace_back(line);
      continue;
    }
    if (keyword == "format") {
      const std::string_view enc = NextToken(&rest);
      if (enc == "ascii") {
        encoding = PlyEncoding::kAscii;
      } else if (enc == "binary_little_endian") {
        encoding = PlyEncoding::kBinaryLittleEndian;
      } else if (enc == "binary_big_endian") {
        encoding = PlyEncoding::kBinaryBigEndian;
      } else {
        return MeshError(HeaderAt(line_no) + "unknown format " + Quote(enc));
      }
      have_format = true;
      continue;
    }
    if (keyword == "element") {
      ElemDef elem;
      elem.name = std::string(NextToken(&rest));
      const std::string_view count_token = NextToken(&rest);
      std::int64_t count = 0;
      if (elem.name.empty() || !ParseInt64(count_token, &count) || count < 0) {
        return MeshError(HeaderAt(line_no) + "bad element line " + Quote(line));
      }
      elem.count = static_cast<std::uint64_t>(count);
      elem.line = line_no;
      elems.push_back(std::move(elem));
      continue;
    }
    if (keyword == "property") {
      if (elems.empty()) return MeshError(HeaderAt(line_no) + "property before any element");
      PropDef prop;
      std::string_view type_name = NextToken(&rest);
      if (type_name == "list") {
        prop.is_list = true;
        const std::string_view count_type = NextToken(&rest);
        if (!ParsePlyType(count_type, &prop.count_type) || !PlyTypeIsInteger(prop.count_type)) {
          return MeshError(HeaderAt(line_no) + "bad list count type " + Quote(count_type));
        }
        type_name = NextToken(&rest);
      }
      if (!ParsePlyType(type_name, &prop.type)) {
        return MeshError(HeaderAt(line_no) + "unknown property type " + Quote(type_name));
      }
      prop.name = std::string(NextToken(&rest));
      if (prop.name.empty()) return MeshError(HeaderAt(line_no) + "property without a name");
      elems.back().props.push_back(std::move(prop));
      continue;
    }
    return MeshError(HeaderAt(line_no) + "unknown header keyword " + Quote(keyword));
  }
  if (!have_format) return MeshError("PLY header has no format line");
  file.ply.encoding = encoding;
  const std::size_t data_start = pos;
  const long data_line = line_no + 1;

  // Plan: which elements / properties matter, and refuse counts the data cannot hold.
  BodyPlan plan;
  std::uint64_t budget = n - data_start + (encoding == PlyEncoding::kAscii ? 1 : 0);
  for (std::size_t e = 0; e < elems.size(); ++e) {
    const ElemDef& elem = elems[e];
    // Smallest possible row: scalars, list lengths, and the 3 indices every face needs.
    std::uint64_t min_row = 0;
    for (const PropDef& prop : elem.props) {
      const bool face_list = elem.name == "face" && prop.is_list &&
                             (prop.name == "vertex_indices" || prop.name == "vertex_index");
      if (encoding == PlyEncoding::kAscii) {
        // Each value takes a character and a separator (the file's very last one may lack it).
        min_row += face_list ? 8 : 2;
      } else {
        min_row += PlyTypeSize(prop.is_list ? prop.count_type : prop.type) +
                   (face_list ? 3 * PlyTypeSize(prop.type) : 0);
      }
    }
    if (min_row > 0 && elem.count > budget / min_row) {
      return MeshError(HeaderAt(elem.line) + "element '" + elem.name + "' claims " +
                       std::to_string(elem.count) + " rows, but only " +
                       std::to_string(n - data_start) +
                       " bytes of data follow the header (truncated file?)");
    }
    budget -= elem.count * min_row;
    if (elem.name == "vertex" && plan.vertex_elem < 0) plan.vertex_elem = static_cast<int>(e);
    if (elem.name == "face" && plan.face_elem < 0) plan.face_elem = static_cast<int>(e);
  }
  if (plan.vertex_elem < 0) return MeshError("PLY file has no 'vertex' element");
  const ElemDef& velem = elems[plan.vertex_elem];
  if (velem.count > static_cast<std::uint64_t>(INT_MAX)) {
    return MeshError(HeaderAt(velem.line) + "too many vertices");
  }
  plan.extra_slot.assign(velem.props.size(), -1);
  for (std::size_t p = 0; p < velem.props.size(); ++p) {
    const PropDef& prop = velem.props[p];
    int* slot = nullptr;
    if (prop.name == "x") slot = &plan.x;
    if (prop.name == "y") slot = &plan.y;
    if (prop.name == "z") slot = &plan.z;
    if (slot && *slot < 0 && !prop.is_list) {
      *slot = static_cast<int>(p);
    } else if (!prop.is_list) {
      plan.extra_slot[p] = static_cast<int>(file.ply.extra_vertex_properties.size());
      PlyProperty extra;
      extra.name = prop.name;
      extra.type = prop.type;
      extra.values.reserve(static_cast<std::size_t>(velem.count));
      file.ply.extra_vertex_properties.push_back(std::move(extra));
    }
  }
  if (plan.x < 0 || plan.y < 0 || plan.z < 0) {
    return MeshError(HeaderAt(velem.line) + "the vertex element lacks a scalar x, y or z property");
  }
  const bool all_float = velem.props[plan.x].type == PlyType::kFloat32 &&
                         velem.props[plan.y].type == PlyType::kFloat32 &&
                         velem.props[plan.z].type == PlyType::kFloat32;
  file.ply.position_type = all_float ? PlyType::kFloat32 : PlyType::kFloat64;

  if (plan.face_elem < 0 || elems[plan.face_elem].count == 0) {
    for (const ElemDef& elem : elems) {
      if (elem.name == "tristrips" && elem.count > 0) {
        return Unsupported("PLY triangle strips (element 'tristrips') are not supported");
      }
    }
    return MeshError("no faces (the PLY file has no non-empty 'face' element)");
  }
  const ElemDef& felem = elems[plan.face_elem];
  if (felem.count > static_cast<std::uint64_t>(INT_MAX)) {
    return MeshError(HeaderAt(felem.line) + "too many faces");
  }
  for (std::size_t p = 0; p < felem.props.size(); ++p) {
    const PropDef& prop = felem.props[p];
    if (prop.is_list && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
      plan.index_list = static_cast<int>(p);
      break;
    }
  }
  if (plan.index_list < 0) {
    return MeshError(HeaderAt(felem.line) +
                     "the face element has no 'vertex_indices' / 'vertex_index' list property");
  }

  PolygonMesh& mesh = file.mesh;
  mesh.positions.reserve(static_cast<std::size_t>(velem.count));
  mesh.face_offsets.reserve(static_cast<std::size_t>(felem.count) + 1);
  mesh.face_indices.reserve(static_cast<std::size_t>(felem.count) * 3);
  Status status;
  if (encoding == PlyEncoding::kAscii) {
    AsciiReader reader(data, data_start, data_line);
    status = ReadBody(reader, elems, plan, &file);
  } else {
    BinaryReader reader(data, data_start, encoding == PlyEncoding::kBinaryBigEndian);
    status = ReadBody(reader, elems, plan, &file);
  }
  if (!status.ok()) return status;

  const std::size_t nv = mesh.num_vertices();
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    for (int c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      if (static_cast<std::size_t>(mesh.face_indices[c]) >= nv) {
        return MeshError("PLY face " + std::to_string(f) + ": vertex index " +
                         std::to_string(mesh.face_indices[c]) + " out of range (the file has " +
                         std::to_string(nv) + " vertices)");
      }
    }
  }
  return file;
}

// ---- writer ------------------------------------------------------------------------------------

namespace {

bool IsTexcoordName(const std::string& name) {
  static constexpr const char* kNames[] = {"s",         "t",         "u",         "v",
                                           "texture_u", "texture_v", "texture_s", "texture_t"};
  for (const char* k : kNames) {
    if (name == k) return true;
  }
  return false;
}

bool IsPlainName(const std::string& name) {
  if (name.empty()) return false;
  for (char c : name) {
    if (IsBlank(c) || c == '\n' || c == '\0') return false;
  }
  return true;
}

template <class T>
void PutRaw(std::string* out, T value, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (swap) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  out->append(reinterpret_cast<const char*>(b), sizeof(T));
}

template <class T>
T ClampTo(double v) {
  if (!(v == v)) return T(0);
  if (v <= static_cast<double>(std::numeric_limits<T>::lowest()))
    return std::numeric_limits<T>::lowest();
  if (v >= static_cast<double>(std::numeric_limits<T>::max())) return std::numeric_limits<T>::max();
  return static_cast<T>(v);
}

float ToFloat(double v) {
  if (std::isfinite(v) && std::fabs(v) > static_cast<double>(FLT_MAX)) {
    return v > 0 ? FLT_MAX : -FLT_MAX;
  }
  return static_cast<float>(v);
}

void PutValue(std::string* out, PlyType type, double v, PlyEncoding encoding) {
  if (encoding == PlyEncoding::kAscii) {
    switch (type) {
      case PlyType::kFloat32:
        AppendFloat(out, ToFloat(v));
        return;
      case PlyType::kFloat64:
        AppendDouble(out, v);
        return;
      case PlyType::kInt8:
        AppendInt(out, ClampTo<std::int8_t>(v));
        return;
      case PlyType::kUint8:
        AppendInt(out, ClampTo<std::uint8_t>(v));
        return;
      case PlyType::kInt16:
        AppendInt(out, ClampTo<std::int16_t>(v));
        return;
      case PlyType::kUint16:
        AppendInt(out, ClampTo<std::uint16_t>(v));
        return;
      case PlyType::kInt32:
        AppendInt(out, ClampTo<std::int32_t>(v));
        return;
      case PlyType::kUint32:
        AppendInt(out, ClampTo<std::uint32_t>(v));
        return;
    }
    return;
  }
  const bool swap = (encoding == PlyEncoding::kBinaryBigEndian) == HostIsLittleEndian();
  switch (type) {
    case PlyType::kFloat32:
      PutRaw(out, ToFloat(v), swap);
      return;
    case PlyType::kFloat64:
      PutRaw(out, v, swap);
      return;
    case PlyType::kInt8:
      PutRaw(out, ClampTo<std::int8_t>(v), swap);
      return;
    case PlyType::kUint8:
      PutRaw(out, ClampTo<std::uint8_t>(v), swap);
      return;
    case PlyType::kInt16:
      PutRaw(out, ClampTo<std::int16_t>(v), swap);
      return;
    case PlyType::kUint16:
      PutRaw(out, ClampTo<std::uint16_t>(v), swap);
      return;
    case PlyType::kInt32:
      PutRaw(out, ClampTo<std::int32_t>(v), swap);
      return;
    case PlyType::kUint32:
      PutRaw(out, ClampTo<std::uint32_t>(v), swap);
      return;
  }
}

}  // namespace

std::string EncodePly(const MeshFile& source, const std::vector<Vec2d>& uv) {
  const PolygonMesh& mesh = source.mesh;
  const PlySource& ply = source.ply;
  const std::size_t nv = mesh.num_vertices();
  const std::size_t nf = mesh.num_faces();
  const PlyEncoding encoding = ply.encoding;
  const PlyType ptype =
      ply.position_type == PlyType::kFloat32 ? PlyType::kFloat32 : PlyType::kFloat64;

  std::vector<const PlyProperty*> extras;
  for (const PlyProperty& prop : ply.extra_vertex_properties) {
    if (prop.values.size() == nv && IsPlainName(prop.name) && !IsTexcoordName(prop.name) &&
        prop.name != "x" && prop.name != "y" && prop.name != "z") {
      extras.push_back(&prop);
    }
  }
  int max_face = 0;
  for (std::size_t f = 0; f < nf; ++f) max_face = std::max(max_face, mesh.face_size(f));
  const PlyType count_type = max_face > 255 ? PlyType::kUint32 : PlyType::kUint8;

  std::string out;
  out.reserve(512 + nv * (3 * PlyTypeSize(ptype) + 8 + extras.size() * 8) + nf * 16 +
              mesh.face_indices.size() * 4);
  out += "ply\nformat ";
  out += encoding == PlyEncoding::kAscii             ? "ascii"
         : encoding == PlyEncoding::kBinaryBigEndian ? "binary_big_endian"
                                                     : "binary_little_endian";
  out += " 1.0\n";
  for (const std::string& comment : ply.comments) {
    if (comment.find_first_of("\r\n") != std::string::npos) continue;
    std::string_view rest = comment;
    const std::string_view keyword = NextToken(&rest);
    if (keyword != "comment" && keyword != "obj_info") continue;
    out += comment;
    out += '\n';
  }
  out += "element vertex " + std::to_string(nv) + "\n";
  for (const char* axis : {"x", "y", "z"}) {
    out += std::string("property ") + PlyTypeName(ptype) + " " + axis + "\n";
  }
  for (const PlyProperty* prop : extras) {
    out += std::string("property ") + PlyTypeName(prop->type) + " " + prop->name + "\n";
  }
  out += "property float s\nproperty float t\n";
  out += "element face " + std::to_string(nf) + "\n";
  out += std::string("property list ") + PlyTypeName(count_type) + " int vertex_indices\n";
  out += "end_header\n";

  const bool ascii = encoding == PlyEncoding::kAscii;
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3d& p = mesh.positions[i];
    for (int k = 0; k < 3; ++k) {
      if (ascii && k > 0) out += ' ';
      PutValue(&out, ptype, p[k], encoding);
    }
    for (const PlyProperty* prop : extras) {
      if (ascii) out += ' ';
      PutValue(&out, prop->type, prop->values[i], encoding);
    }
    for (int k = 0; k < 2; ++k) {
      if (ascii) out += ' ';
      PutValue(&out, PlyType::kFloat32, uv[i][k], encoding);
    }
    if (ascii) out += '\n';
  }
  for (std::size_t f = 0; f < nf; ++f) {
    PutValue(&out, count_type, mesh.face_size(f), encoding);
    for (int c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      if (ascii) out += ' ';
      PutValue(&out, PlyType::kInt32, mesh.face_indices[c], encoding);
    }
    if (ascii) out += '\n';
  }
  return out;
}

}  // namespace unfold::io::internal
