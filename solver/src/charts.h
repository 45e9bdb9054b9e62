// Stage "charts" of the atlas (atlas.h): a repaired mesh -> disc-topology charts.
// Charts grow face by face from a seed (xatlas / Lévy et al. 2002 style region growing) while the
// face normals stay within a cone around the chart's mean normal, so seams fall on creases and
// each chart is close to a height field; a face joins only when the chart stays a topological
// disc (its shared edges with the chart form one run and its other corners are new). A
// component that already is a disc stays one chart.
#pragma once

#include <vector>

#include "repair.h"

namespace unfold::internal {

struct ChartingParams {
  double cone_deg = 66;          // face normals within this angle of the chart's mean normal
  double relaxed_cone_deg = 85;  // when tiny charts are absorbed by their neighbours
  int min_chart_faces = 12;      // charts with fewer faces are dissolved into their neighbours
};

class ChartGrower {
 public:
  explicit ChartGrower(const RepairedMesh& mesh);

  // Segments the whole mesh; returns charts as lists of repaired faces.
  std::vector<std::vector<int>> segment(const ChartingParams& params);

  // Splits one chart (a disc or not) into at least two disc charts, grown together from two
  // faces far apart. A single face is returned as is.
  std::vector<std::vector<int>> split(const std::vector<int>& faces);

  const std::vector<Vec3d>& face_normals() const { return normal_; }
  const std::vector<double>& face_areas() const { return area_; }

 private:
  bool can_add(int f, int chart, const std::vector<int>& stamp, int value) const;
  void mark(int f, int chart, std::vector<int>* stamp, int value);
  // Grows `chart` (its faces in *members) over unassigned faces whose normal is within
  // acos(cos_cone) of the chart's mean normal, appending them to *members.
  void grow(int chart, std::vector<int>* members, double cos_cone);
  // True when `faces` (one component) is a topological disc.
  bool is_disc(const std::vector<int>& faces) const;

  const RepairedMesh& r_;
  std::vector<Vec3d> normal_;  // unit (Newell) normal per face
  std::vector<double> area_;
  std::vector<int> chart_;     // face -> chart, -1 unassigned
  std::vector<int> stamp_[2];  // per vertex: the stamp of the chart that last touched it
  int next_stamp_ = 0;
  int next_chart_ = 0;         // ids for the pieces of split charts
};

}  // namespace unfold::internal
