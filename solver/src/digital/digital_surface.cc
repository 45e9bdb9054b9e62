// Boundary surfels of a voxel object (digital.h): the (6, 18) surfel adjacency of Herman /
// Kong-Rosenfeld, which pairs every surfel edge with exactly one other, and mesh vertices as the
// cycles of surfel corners linked through those pairs (a lattice point where separate pieces
// touch becomes one vertex per piece). Paper §2.3: the faces of a digital surface are surfels.
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "unfold/digital.h"

namespace unfold::digital {
namespace {

using Lattice = std::array<int, 3>;

struct Surfel {
  Lattice voxel;
  int direction;  // 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z
};

int axis_of(int direction) { return direction / 2; }
int sign_of(int direction) { return direction % 2 == 0 ? 1 : -1; }
int direction_of(int axis, int sign) { return 2 * axis + (sign > 0 ? 0 : 1); }

// Lattice points of the surfel's four corners, counter-clockwise seen from outside.
std::array<Lattice, 4> corners(const Surfel& s) {
  const int a = axis_of(s.direction), b = (a + 1) % 3, c = (a + 2) % 3;
  static const int pos[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  static const int neg[4][2] = {{0, 0}, {0, 1}, {1, 1}, {1, 0}};
  const auto& off = sign_of(s.direction) > 0 ? pos : neg;
  std::array<Lattice, 4> out;
  for (int k = 0; k < 4; ++k) {
    Lattice p = s.voxel;
    if (sign_of(s.direction) > 0) p[a] += 1;
    p[b] += off[k][0];
    p[c] += off[k][1];
    out[k] = p;
  }
  return out;
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

Status VoxelVolume::Validate() const {
  for (int k = 0; k < 3; ++k)
    if (size[k] < 0) return InvalidArgument("voxel volume: negative size");
  const std::size_t n = static_cast<std::size_t>(size[0]) * size[1] * size[2];
  if (values.size() != n)
    return InvalidArgument("voxel volume: " + std::to_string(values.size()) + " values for " +
                           std::to_string(n) + " voxels");
  if (!(voxel_size > 0) || !std::isfinite(voxel_size))
    return InvalidArgument("voxel volume: voxel_size must be a positive finite number");
  return Status::Ok();
}

Vec3d direction_vector(int direction) {
  Vec3d v{0, 0, 0};
  v[axis_of(direction)] = sign_of(direction);
  return v;
}

std::size_t count_surfels(const VoxelVolume& volume) {
  if (!volume.Validate().ok()) return 0;
  std::size_t n = 0;
  for (int z = 0; z < volume.size[2]; ++z)
    for (int y = 0; y < volume.size[1]; ++y)
      for (int x = 0; x < volume.size[0]; ++x) {
        if (!volume.filled(x, y, z)) continue;
        n += !volume.filled(x + 1, y, z) + !volume.filled(x - 1, y, z) + !volume.filled(x, y + 1, z) +
             !volume.filled(x, y - 1, z) + !volume.filled(x, y, z + 1) + !volume.filled(x, y, z - 1);
      }
  return n;
}

StatusOr<SurfelMesh> extract_surfels(const VoxelVolume& volume, const ExtractOptions& options) {
  if (Status st = volume.Validate(); !st.ok()) return st;

  // 1. Every face between an object voxel and an empty one.
  std::vector<Surfel> surfels;
  std::unordered_map<std::int64_t, int> surfel_id;  // (voxel index * 6 + direction) -> surfel
  auto key = [&](const Lattice& v, int d) {
    return static_cast<std::int64_t>(volume.index(v[0], v[1], v[2])) * 6 + d;
  };
  for (int z = 0; z < volume.size[2]; ++z)
    for (int y = 0; y < volume.size[1]; ++y)
      for (int x = 0; x < volume.size[0]; ++x) {
        if (!volume.filled(x, y, z)) continue;
        for (int d = 0; d < 6; ++d) {
          Lattice n{x, y, z};
          n[axis_of(d)] += sign_of(d);
          if (volume.filled(n[0], n[1], n[2])) continue;
          surfel_id[key({x, y, z}, d)] = static_cast<int>(surfels.size());
          surfels.push_back({{x, y, z}, d});
        }
      }

  // 2. The (6, 18) pairing across each surfel edge; union the corners at the same lattice point.
  //    Where that joins two vertices by two edges (a diagonal pair of voxels closed up by
  //    6-paths at both ends of their common edge), the edge takes the 18 rule instead (its four
  //    surfels paired across the empty quadrants), which splits both end vertices in two; repeat
  //    until no such edge is left (or 8 rounds).
  const int ns = static_cast<int>(surfels.size());
  std::vector<int> parent(4 * static_cast<std::size_t>(ns));
  auto filled = [&](const Lattice& v) { return volume.filled(v[0], v[1], v[2]); };
  auto lattice_edge_key = [&](const Lattice& p, const Lattice& q) {
    const Lattice& m = p < q ? p : q;
    int axis = 0;
    while (p[axis] == q[axis]) ++axis;
    return ((static_cast<std::int64_t>(m[2]) * (volume.size[1] + 2) + m[1]) * (volume.size[0] + 2) + m[0]) * 3 + axis;
  };
  std::unordered_set<std::int64_t> across;  // lattice edges under the 18 rule
  for (int round = 0; round < 8; ++round) {
    for (std::size_t k = 0; k < parent.size(); ++k) parent[k] = static_cast<int>(k);
    for (int s = 0; s < ns; ++s) {
      const Surfel& sf = surfels[s];
      const auto cs = corners(sf);
      const int a = axis_of(sf.direction), sa = sign_of(sf.direction);
      for (int k = 0; k < 4; ++k) {
        const Lattice& p = cs[k];
        const Lattice& q = cs[(k + 1) % 4];
        // Side of the edge: the axis (other than a) along which the edge is off the surfel centre.
        int side_axis = -1, t = 0;
        for (int ax = 0; ax < 3; ++ax) {
          if (ax == a || p[ax] != q[ax]) continue;
          side_axis = ax;
          t = p[ax] > sf.voxel[ax] ? 1 : -1;
        }
        Lattice w2 = sf.voxel;
        w2[side_axis] += t;
        Lattice w1 = w2;
        w1[a] += sa;
        Surfel partner;
        if (filled(w2)) {
          partner = filled(w1) ? Surfel{w1, direction_of(side_axis, -t)} : Surfel{w2, sf.direction};
        } else if (filled(w1) && across.count(lattice_edge_key(p, q))) {
          partner = Surfel{w1, direction_of(side_axis, -t)};  // 18 rule: across the empty quadrant
        } else {
          partner = Surfel{sf.voxel, direction_of(side_axis, t)};  // wraps around this voxel
        }
        const auto it = surfel_id.find(key(partner.voxel, partner.direction));
        if (it == surfel_id.end()) return InvalidArgument("surfel pairing failed (internal error)");
        const auto pc = corners(partner);
        for (const Lattice& end : {p, q}) {
          const int mine = 4 * s + (end == p ? k : (k + 1) % 4);
          for (int l = 0; l < 4; ++l)
            if (pc[l] == end) parent[find_root(parent, mine)] = find_root(parent, 4 * it->second + l);
        }
      }
    }
    // Vertex pairs (corner-cycle roots) used by more than one pair of surfel edges.
    std::unordered_map<std::uint64_t, int> uses;
    auto pair_key = [&](int s, int k) {
      std::uint32_t u = static_cast<std::uint32_t>(find_root(parent, 4 * s + k));
      std::uint32_t v = static_cast<std::uint32_t>(find_root(parent, 4 * s + (k + 1) % 4));
      if (u > v) std::swap(u, v);
      return (static_cast<std::uint64_t>(u) << 32) | v;
    };
    for (int s = 0; s < ns; ++s)
      for (int k = 0; k < 4; ++k) ++uses[pair_key(s, k)];
    std::size_t added = 0;
    for (int s = 0; s < ns; ++s) {
      const auto cs = corners(surfels[s]);
      for (int k = 0; k < 4; ++k)
        if (uses[pair_key(s, k)] > 2) added += across.insert(lattice_edge_key(cs[k], cs[(k + 1) % 4])).second;
    }
    if (added == 0) break;
  }

  // 3. The kept faces and their vertices (one per corner cycle).
  SurfelMesh out;
  std::unordered_map<int, int> vertex_of_root;
  for (int s = 0; s < ns; ++s) {
    const Surfel& sf = surfels[s];
    if (!(options.direction_mask >> sf.direction & 1u)) continue;
    if (options.clip_axis >= 0 && options.clip_axis < 3) {
      const Vec3d d = direction_vector(sf.direction);
      const double centre = sf.voxel[options.clip_axis] + 0.5 + 0.5 * d[options.clip_axis];
      if (centre < options.clip_below) continue;
    }
    const auto cs = corners(sf);
    std::vector<int> face(4);
    for (int k = 0; k < 4; ++k) {
      const int root = find_root(parent, 4 * s + k);
      auto [it, inserted] = vertex_of_root.emplace(root, static_cast<int>(out.vertex_lattice.size()));
      if (inserted) {
        out.vertex_lattice.push_back(cs[k]);
        Vec3d p;
        for (int c = 0; c < 3; ++c) p[c] = volume.origin[c] + volume.voxel_size * cs[k][c];
        out.mesh.positions.push_back(p);
      }
      face[k] = it->second;
    }
    out.mesh.add_face(face);
    out.face_voxel.push_back(sf.voxel);
    out.face_direction.push_back(sf.direction);
  }

  // 4. Vertex pairs joined by more than one surfel edge.
  std::unordered_map<std::uint64_t, int> uses;
  for (std::size_t f = 0; f < out.mesh.num_faces(); ++f) {
    const int* c = out.mesh.face_begin(f);
    for (int k = 0; k < 4; ++k) {
      int u = c[k], v = c[(k + 1) % 4];
      if (u > v) std::swap(u, v);
      ++uses[(static_cast<std::uint64_t>(u) << 32) | static_cast<std::uint32_t>(v)];
    }
  }
  for (const auto& [edge, n] : uses)
    if (n > 2) ++out.multi_edges;
  return out;
}

bool is_digital_surface(const PolygonMesh& mesh) {
  if (mesh.num_faces() == 0 || mesh.face_indices.empty()) return false;
  const int first = mesh.face_indices[0];
  if (first < 0 || first >= static_cast<int>(mesh.num_vertices())) return false;
  const Vec3d& o = mesh.positions[first];
  double h = -1;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (mesh.face_size(f) != 4) return false;
    const int* c = mesh.face_begin(f);
    for (int k = 0; k < 4; ++k) {
      const int i = c[k], j = c[(k + 1) % 4];
      if (i < 0 || j < 0 || i >= static_cast<int>(mesh.num_vertices()) ||
          j >= static_cast<int>(mesh.num_vertices()))
        return false;
      const Vec3d& p = mesh.positions[i];
      const Vec3d& q = mesh.positions[j];
      // One moving coordinate (the others equal up to rounding), of the common length h.
      double len = 0, off_axis = 0;
      for (int a = 0; a < 3; ++a) {
        const double d = std::abs(q[a] - p[a]);
        if (!std::isfinite(d)) return false;
        off_axis += std::min(d, len);
        len = std::max(d, len);
      }
      if (h < 0) h = len;
      if (!(h > 0) || off_axis > 1e-6 * h || std::abs(len - h) > 1e-6 * h) return false;
      for (int a = 0; a < 3; ++a) {
        const double g = (p[a] - o[a]) / h;
        if (std::abs(g - std::round(g)) > 1e-6) return false;
      }
    }
  }
  return true;
}

}  // namespace unfold::digital
