// Wavefront OBJ reader and writer.
#include <climits>
#include <cmath>
#include <cstring>
#include <string>

#include "io_internal.h"

namespace unfold::io::internal {
namespace {

std::string At(long line) { return "line " + std::to_string(line) + ": "; }

// An absolute index that named an element not (yet) defined when its face was read. OBJ allows
// forward references in practice, so these are checked once the whole file is read.
struct PendingIndex {
  long line;
  std::size_t face;
  std::int64_t written;
  bool normal;
};

// `v` statement? Sets *rest to what follows the keyword.
bool IsVertexLine(std::string_view line, std::string_view* rest) {
  std::string_view r = line;
  const std::string_view keyword = NextToken(&r);
  if (keyword != "v") return false;
  *rest = r;
  return true;
}

}  // namespace

StatusOr<MeshFile> ReadObj(std::string_view data) {
  MeshFile file;
  file.format = MeshFormat::kObj;
  PolygonMesh& mesh = file.mesh;
  ObjSource& obj = file.obj;
  mesh.positions.reserve(data.size() / 96);
  mesh.face_indices.reserve(data.size() / 12);
  mesh.face_offsets.reserve(data.size() / 36);
  obj.face_after_line.reserve(data.size() / 36);
  obj.lines.reserve(data.size() / 96);

  const std::size_t n = data.size();
  std::size_t pos = 0;
  if (data.substr(0, 3) == "\xEF\xBB\xBF") pos = 3;  // UTF-8 byte order mark
  long line_no = 0;
  std::string joined;
  std::vector<PendingIndex> pending;
  std::vector<int> face_v;
  std::vector<int> face_n;
  bool normals_started = false;  // some face named a normal: corner_normals is kept from then on
  std::vector<int> face_t;
  bool any_texcoord = false;       // some corner named a texture coordinate
  bool texcoords_started = false;  // corner_texcoords is kept from then on

  while (pos < n) {
    // One logical line: physical lines joined where one ends in a backslash.
    const long first_line = line_no + 1;
    std::string_view line;
    bool continued = false;
    joined.clear();
    while (true) {
      const void* nl_ptr = std::memchr(data.data() + pos, '\n', n - pos);
      const std::size_t end =
          nl_ptr ? static_cast<std::size_t>(static_cast<const char*>(nl_ptr) - data.data()) : n;
      std::string_view phys = data.substr(pos, end - pos);
      pos = nl_ptr ? end + 1 : n;
      ++line_no;
      if (!phys.empty() && phys.back() == '\r') phys.remove_suffix(1);
      if (!phys.empty() && phys.back() == '\\') {
        phys.remove_suffix(1);
        joined.append(phys);
        joined.push_back(' ');
        continued = true;
        if (pos < n) continue;
        line = joined;
        break;
      }
      if (continued) {
        joined.append(phys);
        line = joined;
      } else {
        line = phys;
      }
      break;
    }
    if (std::memchr(line.data(), '\0', line.size()) != nullptr) {
      return MeshError(At(first_line) + "NUL byte in an OBJ file (binary data?)");
    }

    std::string_view rest = line;
    const std::string_view keyword = NextToken(&rest);
    if (keyword == "v") {
      const std::size_t vid = mesh.positions.size();
      double c[3] = {0, 0, 0};
      int k = 0;
      while (true) {
        const std::string_view token = NextToken(&rest);
        if (token.empty() || token[0] == '#') break;
        double value;
        if (!ParseDouble(token, &value)) {
          return MeshError(At(first_line) + "vertex " + std::to_string(vid) +
                           ": non-numeric token " + Quote(token));
        }
        if (k < 3) c[k] = value;
        ++k;
      }
      if (k < 3) {
        return MeshError(At(first_line) + "vertex " + std::to_string(vid) + " has " +
                         std::to_string(k) + " coordinate(s), x y z needed");
      }
      if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) {
        return MeshError(At(first_line) + "vertex " + std::to_string(vid) +
                         " has a non-finite coordinate");
      }
      if (vid >= static_cast<std::size_t>(INT_MAX))
        return MeshError(At(first_line) + "too many vertices");
      mesh.positions.push_back({c[0], c[1], c[2]});
      obj.lines.emplace_back(line);
    } else if (keyword == "vt") {
      ++obj.num_texcoords;  // not written back: the writer emits the new UVs
      double t[2] = {0, 0};
      for (double& value : t) {
        const std::string_view token = NextToken(&rest);
        if (token.empty() || token[0] == '#') break;
        if (!ParseDouble(token, &value)) {
          return MeshError(At(first_line) + "texture coordinate " +
                           std::to_string(obj.texcoords.size()) + ": non-numeric token " + Quote(token));
        }
      }
      obj.texcoords.push_back({t[0], t[1]});
    } else if (keyword == "f" || keyword == "fo") {
      const std::size_t face_id = mesh.num_faces();
      face_v.clear();
      face_n.clear();
      face_t.clear();
      bool any_normal = false;
      while (true) {
        const std::string_view token = NextToken(&rest);
        if (token.empty() || token[0] == '#') break;
        // v, v/vt, v//vn, v/vt/vn; v// (empty texture and normal references, as trimesh's
        // test models write them) is read as v.
        std::string_view vs = token, ts, ns;
        bool has_t = false, has_n = false, empty_refs = false;
        const std::size_t s1 = token.find('/');
        if (s1 != std::string_view::npos) {
          vs = token.substr(0, s1);
          std::string_view after = token.substr(s1 + 1);
          const std::size_t s2 = after.find('/');
          ts = after.substr(0, s2);
          has_t = !ts.empty();
          if (s2 != std::string_view::npos) {
            ns = after.substr(s2 + 1);
            has_n = !(ts.empty() && ns.empty());
            empty_refs = !has_n;
          }
        }
        std::int64_t vi = 0, ti = 0, ni = 0;
        if (!ParseInt64(vs, &vi) || (has_t && !ParseInt64(ts, &ti)) ||
            (has_n && !ParseInt64(ns, &ni)) || (s1 != std::string_view::npos && !has_t && !has_n && !empty_refs)) {
          return MeshError(At(first_line) + "face " + std::to_string(face_id) +
                           ": bad vertex reference " + Quote(token) +
                           " (expected v, v/vt, v//vn or v/vt/vn)");
        }
        // Resolve 1-based / negative (relative) indices against what is defined so far.
        auto resolve = [&](std::int64_t written, std::size_t count, bool normal,
                           int* out) -> Status {
          const char* what = normal ? "normal" : "vertex";
          if (written > 0) {
            if (written > INT_MAX) {
              return MeshError(At(first_line) + "face " + std::to_string(face_id) + ": " + what +
                               " index " + std::to_string(written) + " out of range");
            }
            *out = static_cast<int>(written - 1);
            if (static_cast<std::size_t>(written - 1) >= count) {
              pending.push_back({first_line, face_id, written, normal});
            }
            return Status::Ok();
          }
          if (written < 0) {
            const std::int64_t absolute = static_cast<std::int64_t>(count) + written;
            if (absolute < 0) {
              return MeshError(At(first_line) + "face " + std::to_string(face_id) + ": relative " +
                               what + " index " + std::to_string(written) +
                               " reaches before the first " + what + " (" + std::to_string(count) +
                               " defined so far)");
            }
            *out = static_cast<int>(absolute);
            return Status::Ok();
          }
          return MeshError(At(first_line) + "face " + std::to_string(face_id) + ": " + what +
                           " index 0 is invalid (OBJ indices start at 1)");
        };
        int v = 0;
        Status st = resolve(vi, mesh.positions.size(), false, &v);
        if (!st.ok()) return st;
        face_v.push_back(v);
        int nrm = -1;
        if (has_n) {
          st = resolve(ni, static_cast<std::size_t>(obj.num_normals), true, &nrm);
          if (!st.ok()) return st;
          any_normal = true;
        }
        face_n.push_back(nrm);
        // 1-based, or relative to the `vt` lines so far; 0 (invalid) and no vt are -1.
        const std::int64_t t = !has_t ? -1
                               : ti > 0 ? std::min<std::int64_t>(ti - 1, INT_MAX)
                                        : ti < 0 ? static_cast<std::int64_t>(obj.texcoords.size()) + ti : -1;
        face_t.push_back(static_cast<int>(std::max<std::int64_t>(t, -1)));
        any_texcoord = any_texcoord || has_t;
      }
      if (face_v.size() < 3) {
        return MeshError(At(first_line) + "face " + std::to_string(face_id) + " has " +
                         std::to_string(face_v.size()) + " vertices (at least 3 needed)");
      }
      if (mesh.face_indices.size() + face_v.size() > static_cast<std::size_t>(INT_MAX)) {
        return MeshError(At(first_line) + "too many face corners");
      }
      if (any_normal && !normals_started) {
        obj.corner_normals.assign(mesh.face_indices.size(), -1);
        normals_started = true;
      }
      if (normals_started) {
        obj.corner_normals.insert(obj.corner_normals.end(), face_n.begin(), face_n.end());
      }
      if (any_texcoord && !texcoords_started) {
        obj.corner_texcoords.assign(mesh.face_indices.size(), -1);
        texcoords_started = true;
      }
      if (texcoords_started) {
        obj.corner_texcoords.insert(obj.corner_texcoords.end(), face_t.begin(), face_t.end());
      }
      mesh.face_indices.insert(mesh.face_indices.end(), face_v.begin(), face_v.end());
      mesh.face_offsets.push_back(static_cast<int>(mesh.face_indices.size()));
      obj.face_after_line.push_back(static_cast<int>(obj.lines.size()));
    } else {
      if (keyword == "vn") ++obj.num_normals;
      if (obj.lines.size() >= static_cast<std::size_t>(INT_MAX)) {
        return MeshError(At(first_line) + "too many lines");
      }
      obj.lines.emplace_back(line);
    }
  }

  for (const PendingIndex& p : pending) {
    const std::size_t count =
        p.normal ? static_cast<std::size_t>(obj.num_normals) : mesh.positions.size();
    if (static_cast<std::size_t>(p.written - 1) >= count) {
      const char* what = p.normal ? "normal" : "vertex";
      const char* plural =
          p.normal ? (count == 1 ? "normal" : "normals") : (count == 1 ? "vertex" : "vertices");
      return MeshError(At(p.line) + "face " + std::to_string(p.face) + ": " + what + " index " +
                       std::to_string(p.written) + " out of range (the file has " +
                       std::to_string(count) + " " + plural + ")");
    }
  }
  if (mesh.num_faces() == 0) {
    return MeshError("no faces (" + std::to_string(mesh.num_vertices()) + " vertices, " +
                     std::to_string(line_no) + " lines read)");
  }
  return file;
}

std::string EncodeObj(const MeshFile& source, const std::vector<Vec2d>& uv,
                      const std::vector<int>* corner_uv) {
  const PolygonMesh& mesh = source.mesh;
  const ObjSource& obj = source.obj;
  const std::size_t nv = mesh.num_vertices();
  const std::size_t nf = mesh.num_faces();

  // Reproduce the source's statements when they still describe this mesh.
  bool faithful = source.format == MeshFormat::kObj && obj.face_after_line.size() == nf;
  if (faithful) {
    std::size_t v_lines = 0;
    std::string_view rest;
    for (const std::string& line : obj.lines) v_lines += IsVertexLine(line, &rest) ? 1 : 0;
    int previous = 0;
    for (int after : obj.face_after_line) {
      if (after < previous || static_cast<std::size_t>(after) > obj.lines.size()) faithful = false;
      previous = after;
    }
    faithful = faithful && v_lines == nv;
  }
  const bool normals = faithful && obj.corner_normals.size() == mesh.face_indices.size();

  std::string out;
  out.reserve(nv * 64 + mesh.face_indices.size() * 16 + 64);
  std::size_t vt_done = 0;
  std::size_t v_seen = 0;
  auto put_vt = [&](std::size_t upto) {
    for (; vt_done < upto; ++vt_done) {
      out += "vt ";
      AppendDouble(&out, uv[vt_done][0]);
      out += ' ';
      AppendDouble(&out, uv[vt_done][1]);
      out += '\n';
    }
  };
  const std::size_t nvt = corner_uv ? uv.size() : nv;
  auto put_face = [&](std::size_t f) {
    put_vt(corner_uv ? nvt : v_seen);
    out += 'f';
    for (int c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      const int v = mesh.face_indices[c] + 1;
      out += ' ';
      AppendInt(&out, v);
      out += '/';
      AppendInt(&out, corner_uv ? (*corner_uv)[c] + 1 : v);
      if (normals) {
        const int nrm = obj.corner_normals[c];
        if (nrm >= 0 && nrm < obj.num_normals) {
          out += '/';
          AppendInt(&out, nrm + 1);
        }
      }
    }
    out += '\n';
  };
  auto put_position = [&](const Vec3d& p) {
    AppendDouble(&out, p[0]);
    out += ' ';
    AppendDouble(&out, p[1]);
    out += ' ';
    AppendDouble(&out, p[2]);
  };

  if (faithful) {
    auto put_line = [&](const std::string& line) {
      std::string_view rest;
      if (!IsVertexLine(line, &rest)) {
        out += line;
        out += '\n';
        return;
      }
      const Vec3d& p = mesh.positions[v_seen++];
      bool same = true;
      for (int k = 0; k < 3; ++k) {
        double value;
        const std::string_view token = NextToken(&rest);
        if (!ParseDouble(token, &value) || value != p[k]) same = false;
      }
      if (same) {
        out += line;
      } else {
        out += "v ";
        put_position(p);
        out += rest;  // w / colours, if any
      }
      out += '\n';
    };
    std::size_t li = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      while (li < static_cast<std::size_t>(obj.face_after_line[f])) put_line(obj.lines[li++]);
      put_face(f);
    }
    while (li < obj.lines.size()) put_line(obj.lines[li++]);
    put_vt(nvt);
  } else {
    out += "# written by unfold\n";
    for (const Vec3d& p : mesh.positions) {
      out += "v ";
      put_position(p);
      out += '\n';
    }
    v_seen = nv;
    put_vt(nvt);
    for (std::size_t f = 0; f < nf; ++f) put_face(f);
  }
  return out;
}

}  // namespace unfold::io::internal
