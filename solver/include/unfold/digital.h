// Digital surfaces (Cartade et al. 2013, §2.3 and §5.2; method.md §7): the boundary surfels of
// a voxel object as a quad mesh, and smooth surfel normals by convolution (Fourey & Malgouyres,
// "Normals estimation for digital surfaces based on convolutions", Computers & Graphics 2009).
//
// Data flow: VoxelVolume -> extract_surfels (quads, outward, a 2-manifold) -> the solver with
// Structure::kDigital, which calls estimate_surfel_normals and takes rho of each surfel's
// projection on its tangent plane (method.md §7). Closed objects need charts first (the atlas
// path); open surfel patches (a cap of a ball, a terrain) are discs and go straight in.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/status.h"

namespace unfold::digital {

// A dense voxel grid: value 0 is empty, anything else belongs to the object (for MagicaVoxel the
// palette index of the voxel's colour). Voxel (x, y, z) covers [x, x+1] x [y, y+1] x [z, z+1] in
// grid units; world position = origin + voxel_size * grid position. x varies fastest.
struct VoxelVolume {
  std::array<int, 3> size{0, 0, 0};
  std::vector<std::uint8_t> values;  // size[0] * size[1] * size[2]
  double voxel_size = 1;
  Vec3d origin{0, 0, 0};

  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * size[1] + y) * size[0] + x;
  }
  // 0 outside the grid: the volume is padded with empty voxels.
  std::uint8_t at(int x, int y, int z) const {
    if (x < 0 || y < 0 || z < 0 || x >= size[0] || y >= size[1] || z >= size[2]) return 0;
    return values[index(x, y, z)];
  }
  bool filled(int x, int y, int z) const { return at(x, y, z) != 0; }
  // kInvalidArgument when size has a negative entry or values has the wrong length.
  Status Validate() const;
};

// The six outward directions of a surfel: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z.
Vec3d direction_vector(int direction);

// The boundary surfels of a voxel object, as quads.
//
// Adjacency rule: the (6, 18) rule of digital topology (Herman 1998, "Geometry of Digital
// Spaces"; Kong & Rosenfeld 1989): the object is 6-connected (voxels that share only an edge or
// a vertex are NOT connected) and the background 18-connected. At a lattice edge shared by four
// surfels (two voxels touching along that edge only, the other two quadrants empty), each
// voxel's two surfels are paired with each other: the surface wraps around each voxel on its
// own. Every surfel edge is therefore paired with exactly one other, which makes the surfel
// set a closed 2-manifold (for the whole boundary) whose vertices are the cycles of surfel
// corners linked through those pairs: a lattice point where separate pieces touch (an edge or a
// vertex shared by two voxels only) gets one mesh vertex per piece. One exception keeps the
// mesh free of multi-edges: where the 6 rule would join the same two vertices by two edges (a
// diagonal pair of voxels closed up by 6-paths at both ends of their common edge), that edge's
// four surfels are paired across the empty quadrants instead (the 18 rule there), which splits
// both end vertices.
struct SurfelMesh {
  PolygonMesh mesh;                           // quads, counter-clockwise seen from outside
  std::vector<std::array<int, 3>> face_voxel;  // per face: the object voxel it bounds
  std::vector<int> face_direction;             // per face: outward direction 0..5
  std::vector<std::array<int, 3>> vertex_lattice;  // per vertex: its lattice point
  // Pairs of mesh vertices still joined by more than one surfel edge (a valid surface, but not
  // one a halfedge mesh can hold; the solver refuses it). The extraction removes them where it
  // can (see the rule above), so this is normally 0.
  int multi_edges = 0;
};

struct ExtractOptions {
  // Keep only the surfels with this outward direction mask (bit d for direction d); default all.
  unsigned direction_mask = 0x3f;
  // Drop surfels whose centre (in grid units) has a coordinate below this on the given axis
  // (axis -1: off). Used to cut caps (open patches) out of closed objects in tests and tools.
  int clip_axis = -1;
  double clip_below = 0;
};

// Every surfel between an object voxel and an empty one (or the outside of the grid).
StatusOr<SurfelMesh> extract_surfels(const VoxelVolume& volume, const ExtractOptions& options = {});

// The number of faces extract_surfels(volume) gives (default options), counted in one pass over
// the grid with no allocation: what a service checks against its limits before it extracts.
std::size_t count_surfels(const VoxelVolume& volume);

// Number of neighbour-averaging steps used when DigitalOptions::normal_steps is automatic:
// about r^2 / 4 for an object of the area of a ball of radius r (surfels / 76, at least 2, at
// most 1000): a kernel about r / 3 surfels wide.
int default_normal_steps(std::size_t num_surfels);

// Smoothed unit normal per face of a surfel (quad) mesh: start from the trivial normals (of
// each quad's plane, from its diagonals) and replace, `steps` times, each normal by the mean of
// itself and its edge neighbours' (faces sharing an edge), renormalised. Iterated averaging is a
// discrete convolution whose kernel widens as sqrt(steps): the Fourey-Malgouyres estimator.
// steps = 0 gives the trivial normals. Faces with fewer than 4 corners are allowed (their
// trivial normal from the first three corners).
std::vector<Vec3d> estimate_surfel_normals(const PolygonMesh& mesh, int steps);

// Normals estimated once on a whole surfel object, found again for the faces of any piece of it
// (the charts of the atlas path, whose faces and vertices the atlas renumbers): a surfel is
// keyed by its lowest corner (the component-wise minimum of its corner positions, exact copies of
// input coordinates, whatever the corner order) and the axis along which it is flat; no two
// surfels of an object share both. Hand it to a chart solve through
// DigitalOptions::object_normals so that chart boundaries do not bias the normals.
class SurfelNormalTable {
 public:
  // `normals[f]` is the unit normal of `object` face f (estimate_surfel_normals).
  SurfelNormalTable(const PolygonMesh& object, const std::vector<Vec3d>& normals);
  // The normal of `mesh` face f's surfel; false when the object has no surfel with its corners.
  bool find(const PolygonMesh& mesh, std::size_t f, Vec3d* normal) const;
  std::size_t size() const { return normals_.size(); }

 private:
  using Key = std::tuple<double, double, double, int>;
  static Key key_of(const PolygonMesh& mesh, std::size_t f);
  std::map<Key, Vec3d> normals_;
};

// True when every face is a quad whose sides are axis-aligned and of one common length h, and
// whose corners lie on the lattice origin + h Z^3 (origin: the first vertex): a surfel mesh.
bool is_digital_surface(const PolygonMesh& mesh);

}  // namespace unfold::digital
