// The atlas pipeline (atlas.h): repair -> charts -> parameterize each chart -> split the charts
// that distort too much or fold -> pack -> wedge UVs on the input mesh. Each stage is its own
// file (mesh/repair.cc, charts.cc, flatten_chart.cc, pack.cc); this one only strings them together and keeps the xref
// from every output UV to its input vertex and corner.
#include "unfold/atlas.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <functional>
#include <iterator>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <tuple>
#include <unordered_map>

#include "atlas/chart_flattening.h"
#include "atlas/charts.h"
#include "atlas/cut_for_packing.h"
#include "atlas/flatten_chart.h"
#include "atlas/pack.h"
#include "mesh/repair.h"
#include "digital/surfel_normals.h"
#include "trace.h"
#include "unfold/digital.h"
#include "unfold/layout_defects.h"

namespace unfold {

Status AtlasOptions::Validate() const {
  if (!(std::isfinite(charts.max_angle_error) && charts.max_angle_error > 0))
    return InvalidArgument("charts.max_angle_error: must be a finite number > 0 (radians)");
  if (!(charts.max_area_distortion > 0 && charts.max_area_distortion <= 1))
    return InvalidArgument("charts.max_area_distortion: must be in (0, 1]");
  if (charts.max_charts < 0) return InvalidArgument("charts.max_charts: must be >= 0 (0 = no limit)");
  if (packing.resolution < 16 || packing.resolution > 16384)
    return InvalidArgument("packing.resolution: must be an integer in [16, 16384]");
  if (packing.padding < 0 || packing.padding > 64)
    return InvalidArgument("packing.padding: must be an integer in [0, 64]");
  return Status::Ok();
}

PolygonMesh split_mesh(const PolygonMesh& mesh, const Atlas& atlas) {
  PolygonMesh out;
  out.positions.resize(atlas.uv.size());
  for (std::size_t i = 0; i < atlas.uv.size(); ++i) out.positions[i] = mesh.positions[atlas.uv_vertex[i]];
  std::vector<int> face;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (f >= atlas.face_chart.size() || atlas.face_chart[f] < 0) continue;
    face.assign(atlas.corner_uv.begin() + mesh.face_offsets[f], atlas.corner_uv.begin() + mesh.face_offsets[f + 1]);
    if (f < atlas.face_reversed.size() && atlas.face_reversed[f]) std::reverse(face.begin(), face.end());
    out.add_face(face);
  }
  return out;
}

namespace {

using internal::ChartFlattening;
using internal::ChartGrower;
using internal::ChartLayout;
using internal::Flattener;
using internal::FlattenerPool;
using internal::sub_layout;
using internal::RepairedMesh;
using Clock = std::chrono::steady_clock;

using internal::kPlanarTolerance;  // planar charts are laid out by projection: distortion of its square
// The second, verified merge round only puts charts of at most this fraction of a union's faces
// into their neighbours (2CylinderEngine at padding 1, with cuts and strips: 0 (no round) ->
// 1295 charts, packing efficiency 0.576; 0.05 -> 1252, 0.575; 0.1 -> 1207, 0.576; 0.2 -> 1109,
// 0.568).
constexpr double kSecondRoundSmallerFraction = 0.1;
// Packing splits (see parameterize_atlas): a chart "spans" the atlas when its extent reaches
// this fraction of the resolution; a split is kept when the efficiency grows by this factor.
constexpr double kSpanningExtent = 0.9;
constexpr double kPackingSplitGain = 1.02;
constexpr int kMaxPackingSplits = 8;
// Strips (see parameterize_atlas): a chart at least kStripAspect times longer than wide and
// longer than kStripMinFraction of the atlas is cut across its length into pieces
// kStripPieceAspect times as long as wide, or kStripPieceFraction of the atlas if longer.
constexpr double kStripAspect = 6;
constexpr double kStripMinFraction = 0.3;
constexpr double kStripPieceAspect = 3;
constexpr double kStripPieceFraction = 0.3;
// The last packing's retries per scale and candidate columns per chart width (PackSearch;
// 2CylinderEngine: 8 columns 0.572, 12 0.569, 16 0.576; 2 retries 0.572, 4 0.576, 6 0.576 and
// 10% slower).
constexpr int kDenseRetries = 4;
constexpr int kDenseColumns = 16;
// The trial packings of charts split for packing only decide whether to keep the split: their
// scale to 2% (which makes the decision conservative: the packing they are compared with is
// found to 1%).
constexpr double kTrialPrecision = 1.02;
// Meshes of more faces than kLargeMeshFaces grow charts of at most 1 / kLargeMeshCharts of them
// (and kLargeMeshFaces / 16 at least). On the 1M-face bumpy torus (bench/make_bumpy_torus.py),
// 1/80 against 1/40: 53.6 s against 65.9 s on 2 threads, 383 charts against 219, packing 0.432
// against 0.459, angle error 0.00040 against 0.00049 rad.
constexpr std::size_t kLargeMeshFaces = 200000;
constexpr std::size_t kLargeMeshCharts = 80;

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }


// Irregular charts (see cut_irregular_charts): only atlases of at most kIrregularMaxCharts
// charts are searched (the closed meshes of few large charts; the engine's 1,205 charts would
// pay a trial packing per cut), up to kMaxIrregularCuts cuts, each kept when a packing of the
// charts with it is denser by kIrregularCutGain per chart it adds; per round the
// kIrregularTries charts whose cut saves the most rectangle area are tried.
constexpr std::size_t kIrregularMaxCharts = 48;
constexpr int kMaxIrregularCuts = 8;
constexpr int kIrregularTries = 3;
constexpr double kIrregularCutGain = 0.015;
// Only cuts that save at least this fraction of the charts' summed rectangle areas are tried
// (2CylinderEngine, 29 meshes: the stage took 3.1 s of 13 s with none, 62 trial packings).
constexpr double kIrregularMinSaving = 0.02;

// A trial packing that failed is dropped, one that was cancelled ends the atlas.
bool is_cancelled(const StatusOr<internal::PackResult>& packed) {
  return !packed.ok() && packed.status().code() == StatusCode::kCancelled;
}

std::string join_counts(const std::map<std::string, int>& counts) {
  std::string s;
  for (const auto& [name, n] : counts) s += (s.empty() ? "" : ", ") + name + " " + std::to_string(n);
  return s;
}

// Digital surfaces: the smoothed surfel normals, estimated once on the whole repaired object,
// for the chart grower and for every chart's digital structure (chart_options).
Status prepare_digital_charts(const PolygonMesh& mesh, const RepairedMesh& r, const ParameterizeOptions& options,
                              ParameterizeOptions* chart_options_out, ChartGrower* grower_out) {
  ParameterizeOptions& chart_options = *chart_options_out;
  ChartGrower& grower = *grower_out;
  DigitalOptions on_repaired = options.digital;  // face_normals are per input face
  if (!on_repaired.face_normals.empty()) {
    if (on_repaired.face_normals.size() != mesh.num_faces())
      return InvalidArgument("digital.face_normals: " + std::to_string(on_repaired.face_normals.size()) +
                             " normals for " + std::to_string(mesh.num_faces()) + " faces");
    on_repaired.face_normals.resize(r.mesh.num_faces());
    for (std::size_t f = 0; f < r.mesh.num_faces(); ++f)
      on_repaired.face_normals[f] = options.digital.face_normals[r.face_to_input[f]];
  }
  StatusOr<std::vector<Vec3d>> normals_or = internal::resolve_surfel_normals(r.mesh, on_repaired);
  if (!normals_or.ok()) return normals_or.status();
  std::vector<Vec3d> normals = std::move(normals_or).value();
  for (Vec3d& n : normals) {
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    n = len > 0 && std::isfinite(len) ? Vec3d{n[0] / len, n[1] / len, n[2] / len} : Vec3d{0, 0, 1};
  }
  chart_options.structure = Structure::kDigital;
  if (chart_options.digital.min_tangent_cos == DigitalOptions::kAutoTangentCos)
    chart_options.digital.min_tangent_cos = DigitalOptions::kAtlasTangentCos;
  if (!options.digital.object_normals || !options.digital.face_normals.empty())
    chart_options.digital.object_normals = std::make_shared<const digital::SurfelNormalTable>(r.mesh, normals);
  chart_options.digital.face_normals.clear();  // per input face: charts renumber faces
  grower.set_face_normals(std::move(normals));
  return Status::Ok();
}

// The charts' layouts packed into the atlas (their faces fanned into triangles).
StatusOr<internal::PackResult> pack_chart_layouts(const RepairedMesh& r, const std::vector<ChartLayout>& charts,
                                                  const PackingOptions& packing, const internal::PackSearch& search,
                                                  const ProgressCallback& progress) {
  std::vector<internal::PackChart> pack_in(charts.size());
  for (std::size_t i = 0; i < charts.size(); ++i) {
    const ChartLayout& c = charts[i];
    pack_in[i].uv = c.uv;
    pack_in[i].area_3d = c.area_3d;
    const int* corner = c.corners.data();
    for (int f : c.faces) {
      const int n = r.mesh.face_size(f);
      for (int k = 1; k + 1 < n; ++k) pack_in[i].triangles.push_back({corner[0], corner[k], corner[k + 1]});
      corner += n;
    }
  }
  return internal::pack_charts(pack_in, packing, search, progress);
}

// Strips cut across their length into pieces that keep their part of the strip's layout (the
// pieces by each face's UV centroid along the long axis); *trial gets every chart, cut or not.
// Returns how many charts were added.
int cut_strips(const RepairedMesh& r, const ChartGrower& grower, const std::vector<ChartLayout>& done, double res,
               double per_unit, std::vector<ChartLayout>* trial_out) {
  std::vector<ChartLayout>& trial = *trial_out;
  int added = 0;
  for (const ChartLayout& c : done) {
    const internal::ChartAxis ax = internal::chart_axis(c.uv);
    const double piece = std::max(kStripPieceAspect * ax.width, kStripPieceFraction * res / per_unit);
    const int k = static_cast<int>(std::ceil(ax.length / piece - 1e-9));
    bool cut = c.cuts.empty() && !c.planar && ax.length >= kStripAspect * ax.width &&
               ax.length * per_unit >= kStripMinFraction * res && k >= 2 && c.faces.size() >= 2 * static_cast<std::size_t>(k);
    std::vector<std::vector<int>> bins;
    if (cut) {
      // By each face's UV centroid along the long axis.
      double lo = 1e300, hi = -1e300;
      for (const Vec2d& p : c.uv) {
        const double x = p[0] * ax.dir[0] + p[1] * ax.dir[1];
        lo = std::min(lo, x), hi = std::max(hi, x);
      }
      bins.resize(k);
      const int* corner = c.corners.data();
      for (std::size_t i = 0; i < c.faces.size(); ++i) {
        const int n = r.mesh.face_size(c.faces[i]);
        double x = 0;
        for (int j = 0; j < n; ++j) x += (c.uv[corner[j]][0] * ax.dir[0] + c.uv[corner[j]][1] * ax.dir[1]) / n;
        corner += n;
        bins[std::clamp(static_cast<int>((x - lo) / (hi - lo) * k), 0, k - 1)].push_back(static_cast<int>(i));
      }
      std::vector<int> faces;
      for (const auto& b : bins) {
        faces.clear();
        for (int i : b) faces.push_back(c.faces[i]);
        if (b.empty() || !grower.is_disc(faces)) cut = false;
      }
    }
    if (!cut) {
      trial.push_back(c);
      continue;
    }
    for (std::size_t b = 0; b < bins.size(); ++b) trial.push_back(sub_layout(r, grower.face_areas(), c, bins[b], b == 0));
    added += k - 1;
  }
  return added;
}

// Wedge UVs on the input mesh: every chart's UVs as packed, each input corner pointing at its
// wedge's UV, each UV knowing its input vertex (xref). Faces the repair dropped: a duplicate
// takes its original's UVs; a degenerate face gets its own UVs, all at one point of the atlas
// (a UV triangle of zero area overlaps nothing).
void wedge_uvs(const PolygonMesh& mesh, const RepairedMesh& r, const std::vector<ChartLayout>& done,
               const internal::PackResult& packed, Atlas* atlas_out) {
  Atlas& atlas = *atlas_out;
  atlas.charts = static_cast<int>(done.size());
  atlas.corner_uv.assign(mesh.face_indices.size(), -1);
  atlas.face_chart.assign(mesh.num_faces(), -1);
  atlas.face_reversed.assign(mesh.num_faces(), 0);
  for (std::size_t f = 0; f < r.mesh.num_faces(); ++f) atlas.face_reversed[r.face_to_input[f]] = r.reversed[f];
  for (std::size_t i = 0; i < done.size(); ++i) {
    const ChartLayout& c = done[i];
    const int base = static_cast<int>(atlas.uv.size());
    for (std::size_t k = 0; k < c.vertices.size(); ++k) {
      atlas.uv.push_back(packed.uv[i][k]);
      atlas.uv_vertex.push_back(r.vertex_to_input[c.vertices[k]]);
    }
    const int* corner = c.corners.data();
    for (int f : c.faces) {
      atlas.face_chart[r.face_to_input[f]] = static_cast<int>(i);
      for (int cc = r.mesh.face_offsets[f]; cc < r.mesh.face_offsets[f + 1]; ++cc)
        atlas.corner_uv[r.corner_to_input[cc]] = base + *corner++;
    }
  }
  // Faces the repair dropped.
  std::vector<int> any_uv(mesh.num_vertices(), -1);
  for (std::size_t i = 0; i < atlas.uv_vertex.size(); ++i)
    if (any_uv[atlas.uv_vertex[i]] < 0) any_uv[atlas.uv_vertex[i]] = static_cast<int>(i);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (atlas.face_chart[f] >= 0) continue;
    const int d = r.duplicate_of[f];
    if (d >= 0) {
      // Same vertices as face d: reversed like d, and once more if it runs the other way round.
      const int n = mesh.face_size(f);
      const int* fv = mesh.face_begin(f);
      const int* dv = mesh.face_begin(d);
      int k = 0;
      while (k < n && fv[k] != dv[0]) ++k;
      const bool opposite = k < n && n > 2 && fv[(k + 1) % n] != dv[1];
      atlas.face_reversed[f] = static_cast<char>(atlas.face_reversed[d] ^ (opposite ? 1 : 0));
    }
    for (int c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      const int v = mesh.face_indices[c];
      if (d >= 0) {
        for (int e = mesh.face_offsets[d]; e < mesh.face_offsets[d + 1]; ++e)
          if (mesh.face_indices[e] == v) atlas.corner_uv[c] = atlas.corner_uv[e];
      }
      if (atlas.corner_uv[c] >= 0) continue;
      Vec2d at{0, 0};
      for (int e = mesh.face_offsets[f]; e < mesh.face_offsets[f + 1]; ++e)
        if (any_uv[mesh.face_indices[e]] >= 0) {
          at = atlas.uv[any_uv[mesh.face_indices[e]]];
          break;
        }
      for (int e = mesh.face_offsets[f]; e < mesh.face_offsets[f + 1]; ++e) {
        atlas.corner_uv[e] = static_cast<int>(atlas.uv.size());
        atlas.uv.push_back(at);
        atlas.uv_vertex.push_back(mesh.face_indices[e]);
      }
      break;
    }
  }
}

// The UVs as the writers store them (round_to_stored_grid), and the defects measured on them as the
// files hold them: every face the writers write (the ones the repair dropped too, with the UVs
// wedge_uvs gave them), wound as OBJ and PLY wind them (reversed faces reversed). The distortion
// metrics stay those of the split mesh. The input's winding is measured as well: faces wound
// against their neighbours (not whole components the repair turned outward).
void measure_as_stored(const PolygonMesh& mesh, Atlas* atlas_out) {
  Atlas& atlas = *atlas_out;
  auto written = [&](bool reversed_as_repaired) {
    PolygonMesh out;
    out.positions.resize(atlas.uv.size());
    for (std::size_t i = 0; i < atlas.uv.size(); ++i) out.positions[i] = mesh.positions[atlas.uv_vertex[i]];
    std::vector<int> face;
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      face.assign(atlas.corner_uv.begin() + mesh.face_offsets[f], atlas.corner_uv.begin() + mesh.face_offsets[f + 1]);
      if (reversed_as_repaired && atlas.face_reversed[f]) std::reverse(face.begin(), face.end());
      out.add_face(face);
    }
    return out;
  };
  const PolygonMesh as_written = written(true);
  atlas.quantization_fixes = round_to_stored_grid(as_written, &atlas.uv);
  // Flips and overlaps those of the file, counted once.
  atlas.metrics = compute_metrics(split_mesh(mesh, atlas), atlas.uv, 0, Overlaps::kSkip);
  const LayoutDefects defects = measure_layout_defects(as_written, atlas.uv);
  atlas.metrics.flipped_faces = defects.flipped_faces;
  atlas.metrics.overlapping_faces = defects.overlapping_faces;
  // The input's winding: the file's, unless the repair reversed faces.
  const bool reversed = std::any_of(atlas.face_reversed.begin(), atlas.face_reversed.end(), [](char r) { return r != 0; });
  atlas.input_inconsistent_winding_faces =
      reversed ? count_inconsistent_winding_faces(written(false), atlas.uv) : defects.inconsistent_winding_faces;
}

// Seams: edges whose two faces lie in different charts, or cut within one, by 3D length.
double seam_length_ratio(const RepairedMesh& r, const std::vector<ChartLayout>& done, const Atlas& atlas) {
  std::vector<int> chart_of_repaired(r.mesh.num_faces());
  for (std::size_t f = 0; f < r.mesh.num_faces(); ++f) chart_of_repaired[f] = atlas.face_chart[r.face_to_input[f]];
  std::vector<char> is_cut(r.mesh.face_indices.size(), 0);
  for (const ChartLayout& c : done)
    for (int cc : c.cuts) is_cut[cc] = 1;
  double all_length = 0, seam_length = 0;
  for (std::size_t c = 0; c < r.mesh.face_indices.size(); ++c) {
    const int o = r.opposite[c];
    if (o >= 0 && o < static_cast<int>(c)) continue;
    const Vec3d& a = r.mesh.positions[r.mesh.face_indices[c]];
    const Vec3d& b = r.mesh.positions[r.mesh.face_indices[internal::next_corner(r.mesh, r.corner_face, static_cast<int>(c))]];
    const double len = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    all_length += len;
    if (o >= 0 && (is_cut[c] || chart_of_repaired[r.corner_face[c]] != chart_of_repaired[r.corner_face[o]])) seam_length += len;
  }
  return all_length > 0 ? seam_length / all_length : 0;
}


// What the charts' summaries add up to (atlas.chart_stats, the atlas summary's counts and
// energies) and what the atlas notes report of them.
struct ChartTally {
  std::map<std::string, int> terminations;
  std::set<std::string> notes;
  int planar = 0, projected = 0;
};

// Per-chart stats and the merged summary, in chart order.
ChartTally summarize_charts(const std::vector<ChartLayout>& done, Atlas* atlas_out) {
  Atlas& atlas = *atlas_out;
  Summary& summary = atlas.summary;
  ChartTally tally;
  std::map<std::string, int>& terminations = tally.terminations;
  std::set<std::string> algorithms, initializations, structures;
  std::set<std::string>& notes = tally.notes;
  int largest = -1;
  int& planar = tally.planar;
  int& projected = tally.projected;
  for (std::size_t i = 0; i < done.size(); ++i) {
    const ChartLayout& c = done[i];
    ChartStats st;
    st.faces = static_cast<int>(c.faces.size());
    st.area_3d = c.area_3d;
    st.summary = c.result.summary;
    st.metrics = c.result.metrics;
    if (c.planar) {
      st.summary.algorithm = "planar";
      st.summary.initialization = "none";
      st.summary.structure = "face";
      ++planar;
    } else if (c.projected) {
      st.summary.algorithm = "projection";
      st.summary.initialization = "none";
      st.summary.structure = "plane";
      ++projected;
    } else {
      const Summary& s = c.result.summary;
      ++terminations[TerminationName(s.termination)];
      algorithms.insert(s.algorithm);
      initializations.insert(s.initialization);
      structures.insert(s.structure);
      for (const auto& n : s.notes) notes.insert(n);
      summary.iterations += s.iterations;
      summary.unknowns += s.unknowns;
      auto add = [](EnergyBreakdown* to, const EnergyBreakdown& e) {
        to->conformal += e.conformal, to->circle += e.circle, to->boundary_length += e.boundary_length;
        to->edge_length += e.edge_length, to->area += e.area, to->boundary_angle += e.boundary_angle;
        to->total += e.total;
      };
      add(&summary.initial_energy, s.initial_energy);
      add(&summary.final_energy, s.final_energy);
      for (const auto& [stage, ms] : s.time_ms)
        if (stage != "total") summary.time_ms["chart_" + stage] += ms;
      if (largest < 0 || c.faces.size() > done[largest].faces.size()) largest = static_cast<int>(i);
    }
    atlas.chart_stats.push_back(std::move(st));
  }
  auto merged = [](const std::set<std::string>& names, const char* none) {
    return names.empty() ? std::string(none) : names.size() == 1 ? *names.begin() : std::string("mixed");
  };
  summary.algorithm = merged(algorithms, "planar");
  summary.initialization = merged(initializations, "none");
  summary.structure = merged(structures, "face");
  summary.termination = largest >= 0 ? done[largest].result.summary.termination : Termination::kLinearSolve;
  return tally;
}

// The charts grown on the repaired mesh and, while nearly developable, merged: the merge
// forest whose roots are the charts to lay out, and how many were grown.
struct GrownCharts {
  internal::ChartMerges merges;
  int grown = 0;
  internal::MergeParams merging;  // the limits of the merges (the second round keeps max_faces)
};

StatusOr<GrownCharts> grow_charts(const RepairedMesh& r, bool digital, ChartGrower* grower, ProgressTicker* ticker) {
  GrownCharts out;
  internal::ChartMerges& merges = out.merges;
  internal::MergeParams& merging = out.merging;
  std::vector<internal::Chart> initial;
  // Large meshes grow charts of at most a fraction of their faces: each chart's solve grows faster
  // than its size, and a large chart that overlaps itself is only found out after its screening
  // solve (the 1M-face torus: 8 grown charts of up to 416k faces, 13 of them or their pieces
  // split again after screening).
  internal::ChartingParams charting;
  if (r.mesh.num_faces() > kLargeMeshFaces) {
    charting.max_chart_faces = std::max<int>(kLargeMeshFaces / 16, static_cast<int>(r.mesh.num_faces() / kLargeMeshCharts));
    merging.max_faces = charting.max_chart_faces;
  }
  for (auto& faces : grower->segment(charting, ticker)) initial.push_back({std::move(faces), {}});
  if (ticker->cancelled()) return Cancelled("cancelled while charting");
  const int grown = out.grown = static_cast<int>(initial.size());
  // Merged while nearly developable (not on digital surfaces: their staircase corners carry the
  // curvature of every voxel step). A merged chart that distorts or folds below falls back to the
  // two charts it was made of.
  if (!digital) {
    merges = grower->merge(std::move(initial), merging, {}, ticker);
    if (ticker->cancelled()) return Cancelled("cancelled while charting");
  } else {
    merges.children.assign(initial.size(), {-1, -1});
    merges.own_cuts.assign(initial.size(), {});
    for (int k = 0; k < grown; ++k) merges.roots.push_back(k);
    merges.leaves = std::move(initial);
  }
  return out;
}


// The second merge round: the laid-out charts (split pieces and charts taken apart included)
// merge again, each union verified by its screening layout before it is kept; *done_out then
// holds the layouts of the new roots.
struct MergeCounts {
  int merges = 0, cut_merges = 0;
};

StatusOr<MergeCounts> merge_laid_out_charts(const RepairedMesh& r, const internal::MergeParams& merging,
                                            ChartGrower* grower_out, ChartFlattening* flattening_out,
                                            ProgressTicker* charting_ticker_out, std::vector<ChartLayout>* done_out) {
  ChartGrower& grower = *grower_out;
  ChartFlattening& flattening = *flattening_out;
  std::vector<ChartLayout>& done = *done_out;
  const bool screen = flattening.screen();
  MergeCounts out;
  std::vector<internal::Chart> laid;
  for (const ChartLayout& c : done) laid.push_back(c.chart());
  internal::MergeParams params;
  params.max_verified_faces = 4 * static_cast<long>(r.mesh.num_faces());
  params.max_smaller_fraction = kSecondRoundSmallerFraction;
  params.max_faces = merging.max_faces;
  std::unordered_map<int, ChartLayout> known;
  std::unordered_map<int, std::shared_ptr<ChartLayout>> screen_of;
  internal::ChartMerges again = grower.merge(std::move(laid), params, [&](int id, const internal::Chart& chart) {
    StatusOr<ChartLayout> layout = flattening.serial_flattener().flatten(chart, flattening.options_for(screen));
    const ChartFlattening::Verdict v = flattening.judge(layout, screen, true);
    if (v.invalid || v.distorted) return false;
    if (!screen) known.emplace(id, std::move(layout).value());
    else if (layout->projected) known.emplace(id, std::move(layout).value());
    else screen_of.emplace(id, std::make_shared<ChartLayout>(std::move(layout).value()));
    return true;
  }, charting_ticker_out);
  if (charting_ticker_out->cancelled()) return Cancelled("cancelled while charting");
  out.merges = again.merges;
  out.cut_merges = again.cut_merges;
  flattening.total -= again.merges;
  std::deque<ChartFlattening::Todo> todo;
  for (std::size_t k = 0; k < done.size(); ++k) known.emplace(static_cast<int>(k), std::move(done[k]));
  done.clear();
  for (int root : again.roots) {
    auto it = screen_of.find(root);
    todo.push_back({again.chart(root), true, root, it == screen_of.end() ? nullptr : it->second});
  }
  if (Status s = flattening.flatten_all(std::move(todo), again, &known, done_out); !s.ok()) return s;
  return out;
}

// When the longest chart alone sets the texel scale (it spans the atlas: a spring's strip, a
// rod), it is split across its length and the charts packed again, kept while that fills the
// atlas better. Returns the number of such splits.
StatusOr<int> split_spanning_charts(const RepairedMesh& r, const internal::ChartMerges& merges,
                                    const AtlasOptions& atlas_options, const ProgressCallback& progress,
                                    ChartGrower* grower, ChartFlattening* flattening,
                                    std::vector<ChartLayout>* done_out, internal::PackResult* packed_out) {
  std::vector<ChartLayout>& done = *done_out;
  internal::PackResult& packed = *packed_out;
  const bool screen = flattening->screen();
  const ChartOptions& co = atlas_options.charts;
  auto pack_layouts = [&](const std::vector<ChartLayout>& charts, const internal::PackSearch& search) {
    return pack_chart_layouts(r, charts, atlas_options.packing, search, progress);
  };
  int split_packing = 0;
  for (int round = 0; round < kMaxPackingSplits && (co.max_charts == 0 || flattening->total < co.max_charts); ++round) {
    int longest = -1;
    double extent = 0;
    for (std::size_t i = 0; i < done.size(); ++i) {
      const double e = internal::packed_extent(done[i].uv);
      if (e > extent) extent = e, longest = static_cast<int>(i);
    }
    if (internal::trace_enabled())
      std::fprintf(stderr, "[unfold] packing: longest chart %d (%zu faces) spans %.0f texels, efficiency %.3f\n", longest,
                   longest < 0 ? 0 : done[longest].faces.size(), extent * packed.texels_per_unit, packed.efficiency);
    if (longest < 0 || done[longest].faces.size() < 2 ||
        extent * packed.texels_per_unit < kSpanningExtent * atlas_options.packing.resolution)
      break;
    std::deque<ChartFlattening::Todo> todo;
    for (auto& p : grower->split(done[longest].faces)) todo.push_back({{std::move(p), {}}, !screen, -1, nullptr});
    if (todo.size() < 2) break;
    std::vector<ChartLayout> trial;
    for (std::size_t i = 0; i < done.size(); ++i)
      if (static_cast<int>(i) != longest) trial.push_back(done[i]);
    const int total_before = flattening->total;
    flattening->total += static_cast<int>(todo.size()) - 1;
    if (Status s = flattening->flatten_all(std::move(todo), merges, nullptr, &trial); !s.ok()) return s;
    StatusOr<internal::PackResult> repacked = pack_layouts(trial, {packed.texels_per_unit, 0, 8, kTrialPrecision});
    if (is_cancelled(repacked)) return repacked.status();
    if (!repacked.ok() || !(repacked->efficiency > packed.efficiency * kPackingSplitGain)) {
      flattening->total = total_before;
      break;
    }
    done = std::move(trial);
    packed = std::move(repacked).value();
    ++split_packing;
  }
  return split_packing;
}

// Strips (tube walls, rods, bands) are as long as rings are wide and too long for their holes
// and for the gaps between large charts: cut across their length into pieces that keep their
// part of the strip's layout, and the charts packed again, kept when the atlas fills better.
// Returns the number of charts added.
StatusOr<int> cut_and_pack_strips(const RepairedMesh& r, const ChartGrower& grower, const AtlasOptions& atlas_options,
                                  const ProgressCallback& progress, ChartFlattening* flattening,
                                  std::vector<ChartLayout>* done_out, internal::PackResult* packed_out) {
  std::vector<ChartLayout>& done = *done_out;
  internal::PackResult& packed = *packed_out;
  const ChartOptions& co = atlas_options.charts;
  auto pack_layouts = [&](const std::vector<ChartLayout>& charts, const internal::PackSearch& search) {
    return pack_chart_layouts(r, charts, atlas_options.packing, search, progress);
  };
  int strip_pieces = 0;
  const double res = atlas_options.packing.resolution, per_unit = packed.texels_per_unit;
  std::vector<ChartLayout> trial;
  const int added = cut_strips(r, grower, done, res, per_unit, &trial);
  if (added > 0 && (co.max_charts == 0 || flattening->total + added <= co.max_charts)) {
    StatusOr<internal::PackResult> repacked = pack_layouts(trial, {packed.texels_per_unit, 0, 8, kTrialPrecision});
    if (is_cancelled(repacked)) return repacked.status();
    if (internal::trace_enabled())
      std::fprintf(stderr, "[unfold] strips: %d more charts, efficiency %.3f -> %.3f\n", added, packed.efficiency,
                   repacked.ok() ? repacked->efficiency : 0.0);
    if (repacked.ok() && repacked->efficiency > packed.efficiency * kPackingSplitGain) {
      done = std::move(trial);
      packed = std::move(repacked).value();
      flattening->total += added;
      strip_pieces = added;
    }
  }
  return strip_pieces;
}

// Charts that fill little of their rectangle (C shapes, Ls, rings: the torus' annulus sectors)
// cut along a straight line of their layout into pieces that fill theirs better
// (cut_for_packing.h), each cut kept when the atlas then packs denser (the trial packings'
// search, not the last dense one's: judged by dense packings, torus, fandisk, bob_small and
// double-torus ended at 0.646, 0.709, 0.672, 0.582 against 0.594, 0.727, 0.665, 0.596, in
// 15.8 s against 10.1 s for the four, in one loaded bench run each). Few charts only
// (kIrregularMaxCharts). Returns the number of charts added.
StatusOr<int> cut_irregular_charts(const RepairedMesh& r, const ChartGrower& grower, const AtlasOptions& atlas_options,
                                   const ProgressCallback& progress, ChartFlattening* flattening,
                                   std::vector<ChartLayout>* done_out, internal::PackResult* packed_out) {
  std::vector<ChartLayout>& done = *done_out;
  internal::PackResult& packed = *packed_out;
  const ChartOptions& co = atlas_options.charts;
  if (done.size() > kIrregularMaxCharts) return 0;
  auto pack_layouts = [&](const std::vector<ChartLayout>& charts) {
    return pack_chart_layouts(r, charts, atlas_options.packing, {packed.texels_per_unit, 0, 8, kTrialPrecision},
                              progress);
  };
  // The best cut per chart, by its first face and size (charts are kept or replaced whole).
  std::map<std::pair<int, std::size_t>, internal::RectangularCut> cuts;
  std::set<std::pair<int, std::size_t>> rejected;
  auto key = [](const ChartLayout& c) { return std::make_pair(c.faces.front(), c.faces.size()); };
  int added = 0;
  for (int round = 0; round < kMaxIrregularCuts; ++round) {
    std::vector<std::pair<double, int>> candidates;  // (rectangle area saved, chart)
    internal::RectangularCutOptions cut_options;
    for (const ChartLayout& c : done) {
      const internal::ChartAxis ax = internal::chart_axis(c.uv);
      cut_options.min_saving += kIrregularMinSaving * ax.length * ax.width;
    }
    for (std::size_t i = 0; i < done.size(); ++i) {
      if (done[i].faces.empty() || rejected.count(key(done[i]))) continue;
      auto it = cuts.find(key(done[i]));
      if (it == cuts.end()) it = cuts.emplace(key(done[i]), internal::best_rectangular_cut(r, done[i], cut_options)).first;
      if (!it->second.pieces.empty() && it->second.chart_rect_area - it->second.rect_area < cut_options.min_saving) continue;
      const internal::RectangularCut& cut = it->second;
      if (cut.pieces.empty()) continue;
      if (co.max_charts > 0 && flattening->total + static_cast<int>(cut.pieces.size()) - 1 > co.max_charts) continue;
      candidates.push_back({cut.chart_rect_area - cut.rect_area, static_cast<int>(i)});
    }
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    bool kept = false;
    for (int t = 0; t < kIrregularTries && t < static_cast<int>(candidates.size()) && !kept; ++t) {
      const int i = candidates[t].second;
      const internal::RectangularCut& cut = cuts.at(key(done[i]));
      std::vector<ChartLayout> trial;
      for (std::size_t j = 0; j < done.size(); ++j)
        if (static_cast<int>(j) != i) trial.push_back(done[j]);
      for (ChartLayout& piece : internal::cut_layouts(r, grower.face_areas(), done[i], cut)) trial.push_back(std::move(piece));
      StatusOr<internal::PackResult> repacked = pack_layouts(trial);
      if (is_cancelled(repacked)) return repacked.status();
      if (internal::trace_enabled())
        std::fprintf(stderr, "[unfold] irregular chart %d (%zu faces, rectangle %.3g -> %.3g in %zu pieces): efficiency %.3f -> %.3f\n",
                     i, done[i].faces.size(), cut.chart_rect_area, cut.rect_area, cut.pieces.size(), packed.efficiency,
                     repacked.ok() ? repacked->efficiency : 0.0);
      const int more = static_cast<int>(cut.pieces.size()) - 1;
      if (repacked.ok() && repacked->efficiency > packed.efficiency * (1 + kIrregularCutGain * more)) {
        done = std::move(trial);
        packed = std::move(repacked).value();
        flattening->total += more;
        added += more;
        kept = true;
      } else {
        rejected.insert(key(done[i]));
      }
    }
    if (!kept) break;
  }
  return added;
}
}  // namespace

StatusOr<Atlas> parameterize_atlas(const PolygonMesh& mesh, const ParameterizeOptions& options,
                                   const AtlasOptions& atlas_options, const ProgressCallback& progress) {
  const auto t_start = Clock::now();
  if (Status s = options.Validate(); !s.ok()) return s;
  if (Status s = atlas_options.Validate(); !s.ok()) return s;
  if (progress && !progress({Stage::kValidating, 0, 0})) return Cancelled("cancelled while validating");
  ParameterizeOptions chart_options = options;
  chart_options.pins.clear();  // input-vertex pins mean nothing once the mesh is cut

  Atlas atlas;
  Summary& summary = atlas.summary;
  auto t = Clock::now();
  // Repair and charting report Stage::kCharting (the per-chart loops below tick it too).
  ProgressTicker charting_ticker(progress, Stage::kCharting);
  if (!charting_ticker.begin()) return Cancelled("cancelled while charting");
  StatusOr<RepairedMesh> repaired = internal::repair_mesh(mesh, &charting_ticker);
  if (!repaired.ok()) return repaired.status();
  if (!charting_ticker.begin()) return Cancelled("cancelled while charting");
  const RepairedMesh& r = *repaired;
  atlas.repairs = r.repairs;
  summary.time_ms["repair"] = ms_since(t);

  t = Clock::now();
  ChartGrower grower(r);
  // Digital surfaces (surfel meshes): charts grow by the smoothed surfel normals, estimated once
  // on the whole object and handed to every chart's digital structure, and are judged on the
  // projected surfels. With the raw, axis-aligned normals every chart would be a flat patch of
  // one staircase direction, and every layout of the smooth shape would look distorted against
  // the staircase (most charts ended as single surfels).
  // (As in parameterize: auto with boundary dual points on edge midpoints, the lscm preset,
  // takes the dual structure. Sheets the repair joined across non-manifold edges, such as the
  // walls of a hex grid, bound no voxel object: their charts are not judged by its normals.)
  const bool digital = options.structure == Structure::kDigital ||
                       (options.structure == Structure::kAuto && options.boundary_dual != BoundaryDual::kMidpoint &&
                        r.sheet_joins == 0 && digital::is_digital_surface(r.mesh));
  if (digital) {
    if (Status st = prepare_digital_charts(mesh, r, options, &chart_options, &grower); !st.ok()) return st;
  }
  StatusOr<GrownCharts> grown_or = grow_charts(r, digital, &grower, &charting_ticker);
  if (!grown_or.ok()) return grown_or.status();
  const internal::ChartMerges& merges = grown_or->merges;
  const internal::MergeParams& merging = grown_or->merging;
  const int grown = grown_or->grown;
  summary.time_ms["charts"] = ms_since(t);

  // Flatten; split what folds (always) or distorts too much (up to max_charts).
  t = Clock::now();
  // Charts are screened with one linear solve (the lscm preset: cheap, and as conformal as the
  // others) so that a chart that must be split does not cost a full nonlinear solve first.
  ParameterizeOptions screen_options;
  if (Status s = apply_preset("lscm", &screen_options); !s.ok()) return s;
  ChartFlattening flattening(r, grower, digital, chart_options, screen_options, atlas_options, progress,
                             static_cast<int>(merges.roots.size()));
  const bool screen = flattening.screen();
  std::vector<ChartLayout> done;
  {
    std::deque<ChartFlattening::Todo> todo;
    for (int root : merges.roots) todo.push_back({merges.chart(root), !screen, root, nullptr});
    if (Status s = flattening.flatten_all(std::move(todo), merges, nullptr, &done); !s.ok()) return s;
  }
  MergeCounts second;
  if (!digital && done.size() > 1) {
    StatusOr<MergeCounts> counts = merge_laid_out_charts(r, merging, &grower, &flattening, &charting_ticker, &done);
    if (!counts.ok()) return counts.status();
    second = *counts;
  }
  summary.time_ms["parameterize"] = ms_since(t);

  // Pack.
  t = Clock::now();
  auto pack_layouts = [&](const std::vector<ChartLayout>& charts, const internal::PackSearch& search) {
    return pack_chart_layouts(r, charts, atlas_options.packing, search, progress);
  };
  StatusOr<internal::PackResult> packed = pack_layouts(done, {});
  if (!packed.ok()) return packed.status();
  StatusOr<int> split_packing_or =
      split_spanning_charts(r, merges, atlas_options, progress, &grower, &flattening, &done, &*packed);
  if (!split_packing_or.ok()) return split_packing_or.status();
  const int split_packing = *split_packing_or;
  int strip_pieces = 0;
  if (!digital) {
    StatusOr<int> pieces = cut_and_pack_strips(r, grower, atlas_options, progress, &flattening, &done, &*packed);
    if (!pieces.ok()) return pieces.status();
    strip_pieces = *pieces;
  }
  // (Not on digital surfaces, as strips: their charts are judged and scaled on the projected
  // surfels, while a piece would be scaled to its staircase's area.)
  int irregular_pieces = 0;
  if (!digital) {
    internal::TraceTimer irregular_timer("irregular charts");
    StatusOr<int> pieces = cut_irregular_charts(r, grower, atlas_options, progress, &flattening, &done, &*packed);
    if (!pieces.ok()) return pieces.status();
    irregular_pieces = *pieces;
  }
  // The charts settled, a last, denser packing from the scale found: twice the candidate
  // columns, and charts that do not fit go first and the packing is tried again.
  {
    internal::TraceTimer dense_timer("dense packing");
    StatusOr<internal::PackResult> dense = pack_layouts(done, {packed->texels_per_unit, kDenseRetries, kDenseColumns});
    if (is_cancelled(dense)) return dense.status();
    if (dense.ok() && dense->efficiency > packed->efficiency) packed = std::move(dense);
  }
  summary.time_ms["pack"] = ms_since(t);

  // Wedge UVs on the input mesh.
  t = Clock::now();
  wedge_uvs(mesh, r, done, *packed, &atlas);

  atlas.seam_length_ratio = seam_length_ratio(r, done, atlas);
  atlas.packing_efficiency = packed->efficiency;
  atlas.texel_density_spread = packed->texel_density_spread;

  // Per-chart stats and the merged summary.
  const ChartTally tally = summarize_charts(done, &atlas);
  for (const auto& line : r.repairs) summary.notes.push_back("repair: " + line);
  summary.notes.push_back(std::to_string(atlas.charts) + " charts from " + std::to_string(grown) + " grown, " +
                          std::to_string(merges.merges + second.merges - flattening.unmerged) + " merges kept of " +
                          std::to_string(merges.merges + second.merges) + ", " + std::to_string(second.merges) +
                          " of them verified (" + std::to_string(flattening.split_distortion) +
                          " splits for distortion, " +
                          std::to_string(flattening.split_invalid) + " for folds or failures, " + std::to_string(split_packing) +
                          " for packing, " + std::to_string(strip_pieces) + " strip pieces, " +
                          std::to_string(irregular_pieces) + " pieces of irregular charts, " +
                          std::to_string(tally.planar) + " single faces laid flat, " +
                          std::to_string(tally.projected) + " planar charts projected; " +
                          std::to_string(merges.cut_merges + second.cut_merges) + " merges along one of several shared runs)");
  if (tally.terminations.size() > 1) summary.notes.push_back("chart terminations: " + join_counts(tally.terminations));
  for (const auto& n : tally.notes) summary.notes.push_back(n);
  for (const auto& n : packed->notes) summary.notes.push_back(n);
  if (progress && !progress({Stage::kMetrics, summary.iterations, summary.final_energy.total}))
    return Cancelled("cancelled");
  measure_as_stored(mesh, &atlas);
  summary.time_ms["metrics"] = ms_since(t);
  summary.time_ms["total"] = ms_since(t_start);
  return atlas;
}

}  // namespace unfold
