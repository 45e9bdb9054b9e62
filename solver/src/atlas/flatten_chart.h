// Stage "flatten" of the atlas (atlas.h): one chart -> its layout. A chart's local mesh has a
// vertex per wedge (faces glued along their shared edges except the chart's cuts); a single face
// is laid out in its own plane, a planar chart by projection on its plane, any other by
// parameterize() (the disc pipeline) and brought to the scale of its 3D area.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "atlas/charts.h"
#include "mesh/repair.h"
#include "unfold/metrics.h"
#include "unfold/parameterize.h"

namespace unfold::internal {

// One chart laid out: its local mesh (wedges) and UVs at the chart's 3D scale, the solver's
// result and what the atlas judges it by.
struct ChartLayout {
  std::vector<int> faces;     // repaired faces
  std::vector<int> cuts;      // its cut half-edges (internal::Chart)
  std::vector<int> vertices;  // local vertex (a wedge: one fan of a vertex's corners) -> repaired vertex
  std::vector<int> corners;   // per corner of its faces, in order: the local vertex
  std::vector<Vec2d> uv;      // per local vertex, at the chart's 3D scale
  Parameterization result;
  // The metrics the split decision reads: result.metrics, except on digital surfaces, where the
  // angles and areas are those of the surfels' projected parallelograms (the smoothed geometry
  // the digital structure lays out), not of the staircase.
  Metrics judged;
  // The smallest (UV area / 3D area) of its triangles over the chart's mean, on the same
  // geometry as `judged`: a triangle squashed below kMinAreaScale is a sliver no texture
  // samples (and float32 texcoords may flip), so its chart is split like a folded one.
  double min_area_scale = 1;
  bool planar = false;        // a single face laid out in its own plane
  bool projected = false;     // a planar chart laid out by projection on its plane
  // Two copies of one vertex (the sides of a cut, or a pinch) on the same UVs in a layout that is
  // not a projection: the sides of a cut through a nearly flat part nearly meet, and float32
  // texcoords could not tell them apart (nor keep them from overlapping).
  bool copies_meet = false;
  double area_3d = 0;
  internal::Chart chart() const { return {faces, cuts}; }
};

class Flattener {
 public:
  // digital: judge layouts on the projected surfels (grower.face_normals() are then the smoothed
  // surfel normals).
  Flattener(const RepairedMesh& r, const ChartGrower& grower, bool digital, double min_tangent_cos,
            const ProgressCallback& progress)
      : r_(r), grower_(grower), digital_(digital), min_tangent_cos_(min_tangent_cos), progress_(progress),
        local_of_(r.mesh.face_indices.size(), -1), wedges_(r),
        cut_(r.mesh.face_indices.size(), 0), in_chart_(r.mesh.num_faces(), 0) {}

  // Lays out one chart: the core method, a single face in its own plane, or a planar chart
  // projected on its plane (below). Its local mesh has a vertex per wedge: faces glued along
  // their shared edges except the chart's cuts.
  StatusOr<ChartLayout> flatten(const internal::Chart& chart, const ParameterizeOptions& options);

 private:
  // True when two local vertices of one repaired vertex lie within kCopiesMeet of the layout's
  // size of each other.
  static bool copies_meet(const std::vector<int>& vertices, const std::vector<Vec2d>& uv);
  static std::vector<Vec2d> planar_layout(const PolygonMesh& cm, const Vec3d& n);
  // A copy of the chart whose every face is its own polygon, projected on its tangent plane
  // (tangent_plane.h) through its centroid: the digital structure's geometry.
  void projected_surfels(const PolygonMesh& cm, const std::vector<int>& faces, const std::vector<Vec2d>& uv,
                         PolygonMesh* soup_out, std::vector<Vec2d>* uv_out) const;

  const RepairedMesh& r_;
  const ChartGrower& grower_;
  const bool digital_;
  const double min_tangent_cos_;
  const ProgressCallback& progress_;
  std::vector<int> local_of_;  // per wedge (its root corner): the local vertex, -1 between calls
  internal::Wedges wedges_;    // over corners (only the current chart's are reset and used)
  std::vector<char> cut_, in_chart_;
};

// The piece of chart c's layout on its faces c.faces[which[..]]: the same UVs, its metrics
// recomputed. The first piece keeps c's solver summary; the others get none of its iterations,
// energies and times (the atlas sums them over its charts).
ChartLayout sub_layout(const RepairedMesh& r, const std::vector<double>& face_area, const ChartLayout& c,
                       const std::vector<int>& which, bool first);

// Flatteners handed out one per chart being laid out at a time (made on demand, kept for reuse).
class FlattenerPool {
 public:
  explicit FlattenerPool(std::function<std::unique_ptr<Flattener>()> make) : make_(std::move(make)) {}
  class Lease {
   public:
    Lease(FlattenerPool* pool, Flattener* f) : pool_(pool), f_(f) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() { pool_->give_back(f_); }
    Flattener* operator->() const { return f_; }

   private:
    FlattenerPool* pool_;
    Flattener* f_;
  };
  Lease lease() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) {
      all_.push_back(make_());
      return Lease(this, all_.back().get());
    }
    Flattener* f = free_.back();
    free_.pop_back();
    return Lease(this, f);
  }

 private:
  void give_back(Flattener* f) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(f);
  }
  std::function<std::unique_ptr<Flattener>()> make_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Flattener>> all_;
  std::vector<Flattener*> free_;
};

}  // namespace unfold::internal
