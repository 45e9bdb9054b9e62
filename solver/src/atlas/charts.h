// Stage "charts" of the atlas (atlas.h): a repaired mesh -> disc-topology charts.
// Charts grow face by face from a seed (xatlas / Lévy et al. 2002 style region growing) while the
// face normals stay within a cone around the chart's mean normal, so seams fall on creases and
// each chart is close to a height field; a face joins only when the chart stays a topological
// disc (its shared edges with the chart form one run and its other corners are new). A
// component that already is a disc stays one chart. Grown charts then merge (merge()) where the
// cone cut a nearly developable surface at a crease.
#pragma once

#include <array>
#include <cmath>
#include <functional>
#include <utility>
#include <vector>

#include "mesh/repair.h"

namespace unfold::internal {

// A chart is planar when no vertex is farther from its plane than this fraction of its
// bounding-box diagonal (float32 positions of CAD parts are flat to about 1e-7).
constexpr double kPlanarTolerance = 1e-5;

struct ChartingParams {
  double cone_deg = 66;          // face normals within this angle of the chart's mean normal
  double relaxed_cone_deg = 85;  // when tiny charts are absorbed by their neighbours
  int min_chart_faces = 12;      // charts with fewer faces are dissolved into their neighbours
  int max_chart_faces = 0;       // a chart stops growing at this many faces (0: no limit)
  // Developable growth: a face may also join, whatever its normal, while the summed |angle
  // defect| (discrete Gaussian curvature) of the chart's interior vertices stays below this
  // (a flat-sided box unfolds into one net). Off (0) by default: on CAD parts (2CylinderEngine)
  // flat strips then wrap around whole prisms, fold, and are split into many more charts.
  double curvature_budget = 0;
};

// Merging of grown charts (ChartGrower::merge). Region growing by a normal cone cuts CAD parts at
// every crease and leaves many small charts at fillets and holes; most of those seams are not
// needed: two charts that meet along one run of edges, and whose union stays a disc that is
// nearly developable, flatten together with little distortion (a box's faces unfold into a net).
struct MergeParams {
  // The union's interior vertices may have a summed |angle defect| (discrete Gaussian
  // curvature, radians) of at most this; a cube corner has pi/2.
  double curvature_budget = M_PI / 2;
  // With a verifier (merge()'s `verify`): at most this many faces verified in all (the sum of
  // the unions' sizes), 0 = no limit; once spent, no further merges.
  long max_verified_faces = 0;
  // Only unions whose smaller chart has at most this fraction of their faces (1 = any): small
  // charts into their neighbours, not two large charts into one irregular one.
  double max_smaller_fraction = 1;
  // Only unions of at most this many faces (0: no limit).
  int max_faces = 0;
};

// A chart: repaired faces and its cuts, edges between two of its faces that are seams all the
// same (as corners: both half-edges of each cut edge). Its topology is that of the faces glued
// along every other shared edge; a vertex whose faces there form several fans (wedges) is one
// vertex per fan. A ring whose two halves were merged along one of their shared runs keeps the
// other run as a cut: a disc with a slit.
struct Chart {
  std::vector<int> faces;
  std::vector<int> cuts;
};

// Union-find over the corners of a mesh: a class per wedge, a fan of one vertex's corners
// joined across the glued edges of a chart (Chart). Corners start alone (reset).
class Wedges {
 public:
  explicit Wedges(const RepairedMesh& r) : r_(r), parent_(r.mesh.face_indices.size()) {
    for (std::size_t c = 0; c < parent_.size(); ++c) parent_[c] = static_cast<int>(c);
  }
  void reset(int c) { parent_[c] = c; }
  int of(int c) {
    int root = c;
    while (parent_[root] != root) root = parent_[root];
    while (parent_[c] != root) c = std::exchange(parent_[c], root);
    return root;
  }
  // Glues half-edge c to its opposite: joins the wedges at both of its ends.
  void glue(int c) {
    const int o = r_.opposite[c];
    parent_[of(c)] = of(next_corner(r_.mesh, r_.corner_face, o));
    parent_[of(next_corner(r_.mesh, r_.corner_face, c))] = of(o);
  }

 private:
  const RepairedMesh& r_;
  std::vector<int> parent_;
};

// A merge forest over the charts given to merge(): nodes [0, n) are those charts; every later
// node is the union of its two children, which are kept so that a merged chart that distorts or
// folds falls back to the two charts it was made of. roots: the charts after merging.
struct ChartMerges {
  std::vector<Chart> leaves;                  // nodes [0, n)
  std::vector<std::array<int, 2>> children;   // per node, {-1, -1} for a leaf
  std::vector<std::vector<int>> own_cuts;     // per node: the shared edges its merge left cut
  std::vector<int> roots;
  int merges = 0;
  int cut_merges = 0;                         // merges that left some shared edges cut
  // The repaired faces of a node (its leaves' faces, in leaf order) and all its cuts.
  Chart chart(int node) const;
};

class ChartGrower {
 public:
  explicit ChartGrower(const RepairedMesh& mesh);

  // Segments the whole mesh; returns charts as lists of repaired faces.
  // Cut short (the charts so far) once `ticker`, ticked per chart grown, says stop.
  std::vector<std::vector<int>> segment(const ChartingParams& params, ProgressTicker* ticker = nullptr);

  // Merges adjacent disc charts greedily (the longest shared seam relative to the smaller
  // chart's perimeter first) while each union stays a disc within params.curvature_budget. Two
  // charts glue along all their shared edges when that gives a disc, else along their longest
  // shared run alone, the other shared edges becoming cuts (two halves of a ring, of a plate
  // with a hole, of a tube). With `verify`, a union that passes those tests merges only when
  // verify(id, chart) accepts it (id: the node it would become).
  // Stops merging once `ticker`, ticked per candidate pair, says stop.
  ChartMerges merge(std::vector<Chart> charts, const MergeParams& params,
                    const std::function<bool(int, const Chart&)>& verify = {},
                    ProgressTicker* ticker = nullptr) const;

  // Splits one chart (a disc or not) into at least two disc charts, grown together from two
  // faces far apart. A single face is returned as is.
  std::vector<std::vector<int>> split(const std::vector<int>& faces);

  // True when `faces` (edges to other faces count as boundary) form a topological disc.
  bool is_disc(const std::vector<int>& faces) const;

  // The plane of some faces: their area-weighted mean (own) normal, normal . x = offset through
  // the centroid of their vertices, and their bounding box; planar when every vertex is within
  // kPlanarTolerance of the box's diagonal from it. Merging and the projection layout both ask it.
  struct Plane {
    bool planar = false;
    Vec3d normal{0, 0, 0}, lo{0, 0, 0}, hi{0, 0, 0};
    double offset = 0;
  };
  Plane plane(const std::vector<int>& faces) const;

  const std::vector<Vec3d>& face_normals() const { return normal_; }
  // Replaces the (Newell) face normals that charts grow by, e.g. with the smoothed normals of a
  // digital surface, whose raw normals are axis-aligned (one per staircase direction). Call
  // before segment(); one unit normal per repaired face.
  void set_face_normals(std::vector<Vec3d> normals) {
    own_normal_ = std::move(normal_);
    normal_ = std::move(normals);
  }
  // Each face's own (Newell) normal, whatever set_face_normals gave.
  const std::vector<Vec3d>& own_face_normals() const { return own_normal_.empty() ? normal_ : own_normal_; }
  const std::vector<double>& face_areas() const { return area_; }

 private:
  bool can_add(int f, int chart, const std::vector<int>& stamp, int value) const;
  void mark(int f, int chart, std::vector<int>* stamp, int value);
  // Grows `chart` (its faces in *members) over unassigned faces whose normal is within
  // acos(cos_cone) of the chart's mean normal, appending them to *members.
  void grow(int chart, std::vector<int>* members, double cos_cone, double budget = 0);
  // Summed |angle defect| of the corners of f that adding it to `chart` makes interior.
  double interior_defect(int f, int chart) const;

  const RepairedMesh& r_;
  std::vector<Vec3d> normal_;  // unit (Newell) normal per face, or as set_face_normals gave
  std::vector<Vec3d> own_normal_;  // the Newell normals after set_face_normals
  std::vector<double> area_;
  std::vector<double> defect_;  // per vertex: |2 pi - angle sum| (0 on the mesh boundary)
  std::vector<int> chart_;     // face -> chart, -1 unassigned
  std::vector<int> stamp_[2];  // per vertex: the stamp of the chart that last touched it
  int next_stamp_ = 0;
  int next_chart_ = 0;         // ids for the pieces of split charts
  std::size_t max_grow_ = 0;   // segment()'s max_chart_faces while it grows, else 0
};

}  // namespace unfold::internal
