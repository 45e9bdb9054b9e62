// Validation and the halfedge model (OpenMesh). The paper maps topological discs (§3):
// here we check that, and say precisely what is wrong otherwise.
#include "mesh/disc_mesh.h"

#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "trace.h"

namespace unfold::internal {
namespace {

using OMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

double triangle_area(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// 1. Per-face checks and compaction of referenced vertices.
Status compact_vertices(const PolygonMesh& mesh, FaceMode mode, DiscMesh* out_mesh) {
  const int nv_in = static_cast<int>(mesh.num_vertices());
  const int nf_in = static_cast<int>(mesh.num_faces());
  DiscMesh& out = *out_mesh;
  out.from_input.assign(nv_in, -1);
  for (int f = 0; f < nf_in; ++f) {
    const int n = mesh.face_size(f);
    const int* idx = mesh.face_begin(f);
    if (n < 3)
      return InvalidMesh("face " + std::to_string(f) + " has " + std::to_string(n) + " corners");
    if (mode == FaceMode::kQuads && n != 4)
      return InvalidArgument("structure quad needs an all-quad mesh: face " + std::to_string(f) +
                             " has " + std::to_string(n) + " sides (use structure auto or dual)");
    for (int k = 0; k < n; ++k) {
      const int v = idx[k];
      if (v < 0 || v >= nv_in)
        return InvalidMesh("face " + std::to_string(f) + " uses vertex " + std::to_string(v) +
                           " of " + std::to_string(nv_in));
      for (int l = 0; l < k; ++l)
        if (idx[l] == v)
          return InvalidMesh("face " + std::to_string(f) + " repeats vertex " + std::to_string(v));
      const Vec3d& p = mesh.positions[v];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        return InvalidMesh("vertex " + std::to_string(v) + " has a non-finite coordinate");
      if (out.from_input[v] < 0) {
        out.from_input[v] = static_cast<int>(out.to_input.size());
        out.to_input.push_back(v);
        out.X.emplace_back(p[0], p[1], p[2]);
      }
    }
  }
  const int isolated = nv_in - static_cast<int>(out.to_input.size());
  if (isolated > 0)
    out.notes.push_back("ignored " + std::to_string(isolated) + " isolated vertices");

  return Status::Ok();
}

// Scale for "zero area": relative to the bounding box, so units do not matter.
StatusOr<double> zero_area_scale(const DiscMesh& out) {
  Eigen::Vector3d lo = out.X[0], hi = out.X[0];
  for (const auto& p : out.X) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double diag = (hi - lo).norm();
  if (!(diag > 0)) return InvalidMesh("all vertices coincide");
  return 1e-14 * diag * diag;
}

// 2. Working faces (triangles or quads), each with its source face.
Status working_faces(const PolygonMesh& mesh, FaceMode mode, double area_eps, DiscMesh* out_mesh) {
  const int nf_in = static_cast<int>(mesh.num_faces());
  int fanned = 0, split_quads = 0;
  DiscMesh& out = *out_mesh;
  out.faces.reserve(nf_in);
  out.face_source.reserve(nf_in);
  std::vector<int> c;  // the face's corners, reused
  for (int f = 0; f < nf_in; ++f) {
    const int n = mesh.face_size(f);
    const int* idx = mesh.face_begin(f);
    c.resize(n);
    for (int k = 0; k < n; ++k) c[k] = out.from_input[idx[k]];
    double area = 0;
    for (int k = 1; k + 1 < n; ++k)
      area += triangle_area(out.X[c[0]], out.X[c[k]], out.X[c[k + 1]]);
    if (!(area > area_eps)) return InvalidMesh("face " + std::to_string(f) + " has zero area");
    if (mode == FaceMode::kQuads) {
      out.faces.push_back({c[0], c[1], c[2], c[3]});
      out.face_source.push_back(f);
      continue;
    }
    if (n == 3) {
      out.faces.push_back({c[0], c[1], c[2], -1});
      out.face_source.push_back(f);
    } else if (n == 4) {
      // Split along the shorter diagonal (better-shaped triangles).
      ++split_quads;
      const double d02 = (out.X[c[0]] - out.X[c[2]]).squaredNorm();
      const double d13 = (out.X[c[1]] - out.X[c[3]]).squaredNorm();
      if (d02 <= d13) {
        out.faces.push_back({c[0], c[1], c[2], -1});
        out.faces.push_back({c[0], c[2], c[3], -1});
      } else {
        out.faces.push_back({c[1], c[2], c[3], -1});
        out.faces.push_back({c[1], c[3], c[0], -1});
      }
      out.face_source.push_back(f);
      out.face_source.push_back(f);
    } else {
      ++fanned;
      for (int k = 1; k + 1 < n; ++k) {
        out.faces.push_back({c[0], c[k], c[k + 1], -1});
        out.face_source.push_back(f);
      }
    }
  }
  out.face_size = mode == FaceMode::kQuads ? 4 : 3;
  for (int f = 0; f < out.num_faces(); ++f) {
    const auto& w = out.faces[f];
    for (int k = 1; k + 1 < out.face_size; ++k)
      if (!(triangle_area(out.X[w[0]], out.X[w[k]], out.X[w[k + 1]]) > area_eps) &&
          out.face_size == 3)
        return InvalidMesh("face " + std::to_string(out.face_source[f]) +
                           " has a zero-area triangle");
  }
  if (split_quads > 0 && mode == FaceMode::kTriangles)
    out.notes.push_back("split " + std::to_string(split_quads) + " quads into triangles");
  if (fanned > 0)
    out.notes.push_back("fanned " + std::to_string(fanned) +
                        " polygons with more than 4 sides into triangles");

  return Status::Ok();
}

// 3. Edge manifoldness and orientation, with messages naming the edge. Edges are numbered in the
// order of their first halfedge (face by face, corner by corner). The halfedges are bucketed by
// their smaller vertex (a counting sort, in halfedge order), so finding an edge's first halfedge
// scans a vertex's few halfedges instead of hashing (the 1M-face disc of
// bench/large_meshes.sh, UNFOLD_TRACE's "validate edges": 330-420 -> 210 ms on a loaded machine).
Status build_edges(DiscMesh* out_mesh) {
  DiscMesh& out = *out_mesh;
  const int nv = out.num_vertices(), nf = out.num_faces(), fs = out.face_size;
  const std::size_t nh = static_cast<std::size_t>(nf) * fs;
  auto ends = [&](std::size_t h, int* a, int* b) {
    const int f = static_cast<int>(h / fs), k = static_cast<int>(h % fs);
    *a = out.faces[f][k];
    *b = out.faces[f][(k + 1) % fs];
  };
  std::vector<int> start(static_cast<std::size_t>(nv) + 1, 0);
  for (std::size_t h = 0; h < nh; ++h) {
    int a, b;
    ends(h, &a, &b);
    ++start[std::min(a, b) + 1];
  }
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<int> bucket(nh), fill(start.begin(), start.end() - 1);
  for (std::size_t h = 0; h < nh; ++h) {
    int a, b;
    ends(h, &a, &b);
    bucket[fill[std::min(a, b)]++] = static_cast<int>(h);
  }
  std::vector<int> edge_of(nh, -1);
  out.edges.reserve(nh / 2 + static_cast<std::size_t>(nv));
  for (std::size_t h = 0; h < nh; ++h) {
    int a, b;
    ends(h, &a, &b);
    const int f = static_cast<int>(h / fs);
    // The first halfedge of this edge: the bucket holds halfedges in increasing order.
    int first = -1;
    const int lo = std::min(a, b), hi = std::max(a, b);
    for (int s = start[lo]; s < start[lo + 1]; ++s) {
      int c, d;
      ends(bucket[s], &c, &d);
      if (std::max(c, d) == hi) {
        first = bucket[s];
        break;
      }
    }
    if (first == static_cast<int>(h)) {
      edge_of[h] = static_cast<int>(out.edges.size());
      out.edges.push_back({a, b, f, -1});
      continue;
    }
    const int id = edge_of[first];
    edge_of[h] = id;
    MeshEdge& e = out.edges[id];
    if (e.right < 0 && e.i != a) {  // the common case: the edge's second face, opposite direction
      e.right = f;
      continue;
    }
    const std::string name =
        "edge (" + std::to_string(out.to_input[a]) + ", " + std::to_string(out.to_input[b]) + ")";
    if (e.right >= 0)
      return InvalidMesh("non-manifold " + name + ": shared by more than two faces");
    return InvalidMesh("faces " + std::to_string(out.face_source[e.left]) + " and " +
                       std::to_string(out.face_source[f]) +
                       " have inconsistent orientation across " + name +
                       " (non-orientable or flipped face)");
  }

  return Status::Ok();
}

// 4. Vertex manifoldness: the faces around each vertex form one fan.
Status check_vertex_fans(const DiscMesh& out) {
  const int nv = out.num_vertices(), nf = out.num_faces(), fs = out.face_size;
  {
    std::vector<int> parent(static_cast<std::size_t>(nf) * fs);
    std::iota(parent.begin(), parent.end(), 0);
    // Corner id = f*fs+k. Join the two corners at each end of every interior edge.
    auto corner_of = [&](int f, int v) {
      for (int k = 0; k < fs; ++k)
        if (out.faces[f][k] == v) return f * fs + k;
      return -1;
    };
    for (const MeshEdge& e : out.edges) {
      if (e.right < 0) continue;
      for (int v : {e.i, e.j}) {
        const int a = find_root(parent, corner_of(e.left, v)),
                  b = find_root(parent, corner_of(e.right, v));
        if (a != b) parent[a] = b;
      }
    }
    std::vector<int> fan_of(nv, -1);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < fs; ++k) {
        const int v = out.faces[f][k], r = find_root(parent, f * fs + k);
        if (fan_of[v] < 0)
          fan_of[v] = r;
        else if (fan_of[v] != r)
          return InvalidMesh("non-manifold vertex " + std::to_string(out.to_input[v]) +
                             ": its faces form more than one fan");
      }
  }

  return Status::Ok();
}

// 5. The OpenMesh halfedge model: boundary loops and components (one disc), the boundary loop
// with the surface on its left.
Status check_disc_topology(DiscMesh* out_mesh) {
  DiscMesh& out = *out_mesh;
  const int nv = out.num_vertices(), nf = out.num_faces(), fs = out.face_size;
  OMesh om;
  om.reserve(nv, out.edges.size(), nf);
  for (int v = 0; v < nv; ++v)
    om.add_vertex(OMesh::Point(out.X[v].x(), out.X[v].y(), out.X[v].z()));
  std::vector<OMesh::VertexHandle> fv;
  for (int f = 0; f < nf; ++f) {
    fv.clear();
    for (int k = 0; k < fs; ++k) fv.push_back(om.vertex_handle(out.faces[f][k]));
    if (!om.add_face(fv).is_valid())
      return InvalidMesh("face " + std::to_string(out.face_source[f]) +
                         " cannot join the halfedge mesh (non-manifold)");
  }
  int components = 0;
  {
    std::vector<int> parent(nv);
    std::iota(parent.begin(), parent.end(), 0);
    for (const MeshEdge& e : out.edges) {
      const int a = find_root(parent, e.i), b = find_root(parent, e.j);
      if (a != b) parent[a] = b;
    }
    for (int v = 0; v < nv; ++v) components += find_root(parent, v) == v;
  }
  std::vector<std::vector<int>> loops;
  {
    std::vector<char> seen(om.n_halfedges(), 0);
    for (auto h : om.halfedges()) {
      if (!om.is_boundary(h) || seen[h.idx()]) continue;
      std::vector<int> loop;
      auto cur = h;
      do {
        seen[cur.idx()] = 1;
        loop.push_back(om.from_vertex_handle(cur).idx());
        cur = om.next_halfedge_handle(cur);
      } while (cur != h && loop.size() <= om.n_halfedges());
      // OpenMesh's boundary halfedges run clockwise; the solver wants the surface on the left.
      std::reverse(loop.begin(), loop.end());
      loops.push_back(std::move(loop));
    }
  }
  const int chi = nv - static_cast<int>(out.edges.size()) + nf;
  if (components != 1 || loops.size() != 1 || chi != 1) {
    std::string what = "not a topological disc: " + std::to_string(components) +
                       " connected component(s), " + std::to_string(loops.size()) +
                       " boundary loop(s), Euler characteristic " + std::to_string(chi);
    if (components == 1) {
      const int genus2 = 2 - chi - static_cast<int>(loops.size());
      if (genus2 >= 0 && genus2 % 2 == 0) what += ", genus " + std::to_string(genus2 / 2);
    }
    return NotADisc(what);
  }
  // The loop from OpenMesh after reversal starts one step off; rebuild it from the face
  // halfedges so boundary[k] -> boundary[k+1] is a face's edge.
  out.boundary = std::move(loops[0]);
  {
    // Verify orientation: consecutive boundary vertices must be a face edge i->j (left face).
    const int a = out.boundary[0], b = out.boundary[1 % out.boundary.size()];
    const auto e = std::find_if(out.edges.begin(), out.edges.end(), [&](const MeshEdge& m) {
      return (m.i == a && m.j == b) || (m.i == b && m.j == a);
    });
    if (e != out.edges.end() && e->i != a) std::reverse(out.boundary.begin(), out.boundary.end());
  }
  return Status::Ok();
}

}  // namespace

bool all_quads(const PolygonMesh& mesh) {
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    if (mesh.face_size(f) != 4) return false;
  return mesh.num_faces() > 0;
}

StatusOr<DiscMesh> build_disc_mesh(const PolygonMesh& mesh, FaceMode mode) {
  const int nf_in = static_cast<int>(mesh.num_faces());
  if (nf_in == 0) return InvalidMesh("the mesh has no faces");
  if (mesh.face_offsets.empty() ||
      mesh.face_offsets.back() != static_cast<int>(mesh.face_indices.size()))
    return InvalidMesh("inconsistent face index arrays");

  DiscMesh out;
  {
    TraceTimer trace("validate faces");
    if (Status s = compact_vertices(mesh, mode, &out); !s.ok()) return s;
    StatusOr<double> area_eps = zero_area_scale(out);
    if (!area_eps.ok()) return area_eps.status();
    if (Status s = working_faces(mesh, mode, *area_eps, &out); !s.ok()) return s;
  }
  {
    TraceTimer trace("validate edges");
    if (Status s = build_edges(&out); !s.ok()) return s;
  }
  {
    TraceTimer trace("validate fans");
    if (Status s = check_vertex_fans(out); !s.ok()) return s;
  }
  TraceTimer trace("validate topology");
  if (Status s = check_disc_topology(&out); !s.ok()) return s;
  return out;
}

}  // namespace unfold::internal
