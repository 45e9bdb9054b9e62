// Any 2-manifold (closed, genus > 0, several boundary loops, several components, and
// non-manifold input after repair) into one texture atlas in [0,1]^2.
//
// Data flow (style.md; the stages are also the source files):
//   PolygonMesh -> repair (repair.cc: drop degenerate / duplicate faces, orient, split
//   non-manifold edges and vertices) -> charts (charts.cc: disc charts grown by normal cone,
//   seams along creases; a disc component starts as one chart) -> merge (charts.cc: neighbours
//   whose union stays a nearly developable disc, kept as a merge forest) -> per chart an lscm
//   screening solve, then parameterize() (the core method, the chosen preset; the existing
//   validation verifies each chart is a disc) -> charts that fold or distort beyond
//   AtlasOptions::charts fall back to their merge parts or are split -> a second, verified merge
//   round of small charts -> pack (pack.cc: common texel density, rotation to the minimum-area
//   box, bitmap packing of the rasterised footprints, holes kept, with a gutter) -> Atlas
//   (atlas.cc).
// No HTTP, JSON or threads in here.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/metrics.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold {

struct ChartOptions {
  // A chart whose mean |UV angle - 3D angle| (radians) exceeds this is split.
  double max_angle_error = 0.12;
  // A chart whose area distortion 1 - area_ratio_mean (Metrics::area_ratio_mean) exceeds this
  // is split (0 = every triangle keeps its relative area).
  double max_area_distortion = 0.2;
  // Splitting stops once there are this many charts (0 = no limit). Charts needed to make every
  // piece a disc are always made.
  int max_charts = 0;
};

struct PackingOptions {
  int resolution = 1024;  // texels along each side of the square atlas, in [16, 16384]
  int padding = 4;        // gutter texels around every chart, in [0, 64]
};

// Runs independent tasks, each exactly once, and returns when all have finished. A caller
// with threads runs them side by side (the library makes none); the atlas is the same either way.
using TaskRunner = std::function<void(const std::vector<std::function<void()>>& tasks)>;

struct AtlasOptions {
  ChartOptions charts;
  PackingOptions packing;
  // Lays out the charts of each stage through this when set (not part of the options JSON);
  // otherwise one after the other. Progress reports still reach the callback one at a time.
  TaskRunner run_tasks;
  // OK, or kInvalidArgument naming the field ("charts.max_angle_error: must be > 0").
  Status Validate() const;
};

// One chart of the atlas, as parameterized (before packing scales it).
struct ChartStats {
  int faces = 0;            // input faces in the chart
  double area_3d = 0;       // surface area of its faces
  Summary summary;          // the chart's own parameterize() summary
  Metrics metrics;          // metrics of the chart's layout
};

struct Atlas {
  // Wedge UVs: uv[i] lies in [0,1]^2; uv_vertex[i] is the input vertex it belongs to (the
  // output -> input vertex map of the mesh split along seams: output vertex i = uv entry i).
  std::vector<Vec2d> uv;
  std::vector<int> uv_vertex;
  // Per input face corner, parallel to PolygonMesh::face_indices: index into uv.
  std::vector<int> corner_uv;
  // Per input face: its chart, or -1 for a face the repair dropped (its corners then point at
  // a UV of the same input vertex where one exists).
  std::vector<int> face_chart;
  // Per input face: 1 when the repair reversed it (inconsistent or inward orientation): its UVs
  // run counter-clockwise in the reversed corner order, which writers should use.
  std::vector<char> face_reversed;
  int charts = 0;
  std::vector<ChartStats> chart_stats;
  // The whole result: metrics of the split mesh (all charts together, UVs as stored: uv lies on
  // the 2^-24 grid that float32, glTF's 1 - v and OBJ's decimals hold exactly; flipped_faces and
  // overlapping_faces from measure_layout_defects, unfold/layout_defects.h) and a merged summary
  // (iterations and times summed; termination, algorithm ... "mixed" unless all charts agree).
  Summary summary;
  Metrics metrics;
  // Input faces wound against their surface neighbours (measure_layout_defects on the input's
  // winding): the repair reversed them, and their texels continue their neighbours'. A writer
  // that keeps the input's winding (glTF) stores their UVs turning the other way round.
  int input_inconsistent_winding_faces = 0;
  // Faces that rounding to the 2^-24 grid would have flipped or collapsed, nudged back.
  int quantization_fixes = 0;
  double seam_length_ratio = 0;   // 3D length of seam edges / 3D length of all edges
  double packing_efficiency = 0;  // UV area of all charts / area of [0,1]^2
  // Max / min over the charts of their texels per unit surface length, sqrt(UV area / 3D
  // area) (1: every chart at one texel density).
  double texel_density_spread = 0;
  std::vector<std::string> repairs;  // what the topology repair changed, one line each
};

// The mesh split along the seams: vertex i at the input position of uv_vertex[i], faces from
// corner_uv, reversed where face_reversed says so (faces the repair dropped are left out).
// UV i belongs to vertex i.
PolygonMesh split_mesh(const PolygonMesh& mesh, const Atlas& atlas);

// Errors: kInvalidArgument (options), kInvalidMesh (no usable face, non-finite coordinates),
// kCancelled (progress callback), kSolverFailed.
StatusOr<Atlas> parameterize_atlas(const PolygonMesh& mesh, const ParameterizeOptions& options,
                                   const AtlasOptions& atlas_options,
                                   const ProgressCallback& progress = {});

}  // namespace unfold
