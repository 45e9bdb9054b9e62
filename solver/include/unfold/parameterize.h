// Generalized discrete conformal maps (Cartade, Mercat, Malgouyres, Samir, J Math Imaging Vis
// 46:1-11, 2013): the public entry point of the solver library.
//
// Data flow: PolygonMesh -> validate (disc?) -> conformal structure (quads, rho; §2, §3)
// -> energies (§4.1-4.3) -> minimiser (L-BFGS, Gauss-Newton/LM, or one linear solve)
// -> metrics. No HTTP, JSON or threads in here.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/metrics.h"
#include "unfold/status.h"

namespace unfold {

namespace digital {
class SurfelNormalTable;  // unfold/digital.h
}

// How the discrete conformal structure is built (method.md §1-2).
enum class Structure {
  kAuto,      // digital for surfel meshes (digital::is_digital_surface), quad if every face is a
              // quad, else dual (other faces triangulated); always dual with boundary_dual
              // midpoint (the lscm preset), which only the dual structure has
  kDual,      // triangles -> one quad per edge through face / boundary-edge dual points (Fig. 2)
  kTriangle,  // Remark 6: one residual per triangle, no dual points
  kQuad,      // native quads: rho from the diagonals (Remark 1 for non-planar quads)
  kDigital,   // surfels (§2.3, method.md §7): rho of each quad projected on the plane of its
              // normal estimated by convolution (unfold/digital.h); A, L, L', B on that geometry
};
enum class DualPoint { kCentroid, kCircumcenter, kIncenter };
enum class BoundaryMode {
  kFree,         // free boundary; rigid motion fixed by one point and the next edge's direction
  kRiemann,      // discrete Riemann map: boundary on the unit circle via C, two points fixed
  kFixedCircle,  // boundary fixed on the unit circle by arc length
};
// Boundary-edge dual points m_e: free unknowns, or tied to the midpoint of their edge's image
// (Proposition 1 (iii), the `lscm` preset).
enum class BoundaryDual { kFree, kMidpoint };
enum class Algorithm { kAuto, kLbfgs, kGaussNewton };
// Starting layout. kAuto: none for linear energies (solved exactly), the free-boundary
// conformal map (LSCM; for the dual structure the generalized LSCM of the same structure, H = 0)
// for a free boundary, else kCircle = the paper's §4.1 (boundary on the circle by arc length,
// then H with that boundary fixed). A start or result that folds triggers the injectivity
// safeguard (Tutte embedding + flip-free steps), see SolverOptions::prevent_flips.
enum class Initialization { kAuto, kLscm, kCircle, kTutte, kNone };

// E = sum_t weight_t * term_t / normaliser_t (method.md §5).
struct EnergyWeights {
  double conformal = 100;       // H
  double circle = 0;            // C
  double boundary_length = 0;   // L'
  double edge_length = 0;       // L
  double area = 1;              // A
  double boundary_angle = 0;    // B
};

struct Pin {
  int vertex = 0;   // input vertex index
  Vec2d uv{0, 0};
};

struct SolverOptions {
  Algorithm algorithm = Algorithm::kAuto;  // auto: one linear solve when E is linear LS, else GN/LM
  int max_iterations = 200;
  double tolerance = 1e-4;     // stop when the relative energy decrease of a step is below this
  double time_limit_s = 0;     // 0 = none
  bool prevent_flips = true;   // line search never crosses a triangle flip (from a flip-free start)
  // With prevent_flips: a minimum that still folds (its boundary crosses itself) restarts with
  // the injectivity safeguard. The atlas turns it off for charts it has an injective screening
  // layout of (it falls back to that layout, or splits the chart); not an options-JSON key.
  bool fold_safeguard = true;
  Initialization initialization = Initialization::kAuto;
};

// Structure::kDigital: the normal estimator (digital::estimate_surfel_normals).
struct DigitalOptions {
  static constexpr int kAutoSteps = -1;
  int normal_steps = kAutoSteps;  // neighbour-averaging steps; kAutoSteps: grows with the size
                                  // (digital::default_normal_steps); 0: trivial normals (rho = 1)
  // Each surfel is projected on the plane of its estimated normal n, bent towards the surfel's
  // own normal t until n.t >= min_tangent_cos (the projected parallelogram keeps its orientation
  // and at least this fraction of its width). kAutoTangentCos: kDiscTangentCos for a single
  // layout (parameterize), kAtlasTangentCos for the charts of an atlas (parameterize_atlas),
  // where a surfel a few hundredths wide gets no texel of a baked texture and its float32 UVs
  // may fold. Else a number in [0.001, 0.9].
  static constexpr double kAutoTangentCos = -1, kDiscTangentCos = 0.01, kAtlasTangentCos = 0.2;
  double min_tangent_cos = kAutoTangentCos;
  // Optional: one unit normal per input face, used instead of estimating them here. For charts
  // of a closed object (the atlas path), estimate them once on the whole object
  // (digital::estimate_surfel_normals) so that chart boundaries do not bias them. Not part of the
  // options JSON.
  std::vector<Vec3d> face_normals;
  // Optional (used when face_normals is empty): normals estimated on the whole object this mesh
  // was cut from, matched to its faces by surfel (digital::SurfelNormalTable). This is how the
  // charts of a closed voxel object get them through parameterize_atlas, which renumbers faces;
  // a face with no surfel in the table is kInvalidArgument. Not part of the options JSON.
  std::shared_ptr<const digital::SurfelNormalTable> object_normals;
};

struct ParameterizeOptions {
  EnergyWeights weights;
  Structure structure = Structure::kAuto;
  DualPoint dual_point = DualPoint::kCentroid;
  BoundaryMode boundary = BoundaryMode::kFree;
  BoundaryDual boundary_dual = BoundaryDual::kFree;
  DigitalOptions digital;
  std::vector<Pin> pins;
  SolverOptions solver;

  // OK, or kInvalidArgument naming the offending field ("weights.area must be >= 0").
  Status Validate() const;
};

// Preset names: abf_like (default), conformal_natural, authalic, riemann, lscm, harmonic.
const std::vector<std::string>& preset_names();
// Resets `options` to the preset's defaults. kInvalidArgument for an unknown name.
Status apply_preset(const std::string& name, ParameterizeOptions* options);

// The stages a progress report names. A parameterization runs validating .. metrics; an atlas
// also charting (repair, segmentation, the per-chart loops) and packing; the voxel and mesh
// outputs baking (the texture) and encoding (seam splitting, writing). (Appended after kMetrics
// so that the first five keep their values.)
enum class Stage { kValidating, kStructure, kInitializing, kSolving, kMetrics, kCharting, kPacking, kBaking, kEncoding };
const char* StageName(Stage stage);

struct Progress {
  Stage stage = Stage::kValidating;
  int iteration = 0;
  double energy = 0;
  // The whole job, filled by an atlas while it lays out charts (0 elsewhere): charts laid out
  // of the charts queued so far (the waves' real solves, splits and merges included), and the
  // mesh faces that have a layout of all of them (what progress_fraction reads).
  int charts_done = 0, charts_queued = 0;
  long long faces_done = 0, faces_total = 0;
};
// The fraction of the job done, faces_done / faces_total in [0, 1]; -1 when the report does not
// say (no face counts: a single disc, the stages before and after the charts).
double progress_fraction(const Progress& p);
// Seconds left at the pace so far, elapsed_s * (1 - fraction) / fraction; -1 (no estimate yet)
// below kMinFractionForEstimate or for an unknown fraction.
constexpr double kMinFractionForEstimate = 0.01;
double estimate_seconds_left(double fraction, double elapsed_s);
// Called at every stage change and minimiser iteration, and every ~50 ms inside the long loops
// of the other stages (ProgressTicker); return false to cancel.
using ProgressCallback = std::function<bool(const Progress&)>;

// For a loop over many items outside the minimiser (charts, texel columns, texture rows, faces):
// tick() per item is cheap (a clock read every kTicksPerClockRead ticks) and calls the callback
// at most every kInterval, with `iteration` = the items ticked so far, so that a cancel takes
// effect within a fraction of a second whatever the loop (the 16384-texel packing and baking of
// a 2 KB .vox ran 50 s and 100 s without one report). Once the callback has said stop, every
// later call returns false at once. Not thread-safe: one ticker per thread.
class ProgressTicker {
 public:
  static constexpr int kTicksPerClockRead = 64;
  static constexpr double kIntervalSeconds = 0.05;
  ProgressTicker(const ProgressCallback& progress, Stage stage) : progress_(progress), stage_(stage) {}
  // Reports the stage now (a stage change). False: cancelled.
  bool begin();
  // False: cancelled.
  bool tick() {
    if (cancelled_) return false;
    if (!progress_ || ++ticks_ % kTicksPerClockRead != 0) return true;
    return report(false);
  }
  bool cancelled() const { return cancelled_; }
  Stage stage() const { return stage_; }

 private:
  bool report(bool now);
  const ProgressCallback& progress_;
  Stage stage_;
  long long ticks_ = 0;
  double last_ = -1;  // seconds on the steady clock of the last report
  bool cancelled_ = false;
};

enum class Termination {
  kConverged,        // relative decrease below tolerance
  kLinearSolve,      // E was solved exactly as one linear least-squares problem
  kMaxIterations,
  kTimeLimit,
  kNoProgress,       // no step reduced E
  kFlipBarrier,      // E's minimum lies beyond a fold: the flip barrier stopped the descent
  kCancelled,
};
const char* TerminationName(Termination t);

// Energy terms at the solution, each already weighted and normalised.
struct EnergyBreakdown {
  double conformal = 0, circle = 0, boundary_length = 0, edge_length = 0, area = 0,
         boundary_angle = 0, total = 0;
};

struct IterationRecord {
  int iteration = 0;
  double energy = 0;
  double step = 0;     // accepted step fraction (line search / flip barrier)
  double lambda = 0;   // LM damping (0 for L-BFGS)
};

struct Summary {
  Termination termination = Termination::kConverged;
  std::string algorithm;         // "linear", "gauss_newton", "lbfgs"
  std::string initialization;    // "lscm", "tutte", "circle"
  std::string structure;         // "dual", "triangle", "quad", "digital"
  int iterations = 0;
  int unknowns = 0;              // complex unknowns (vertices + dual points)
  EnergyBreakdown initial_energy, final_energy;
  std::vector<IterationRecord> records;
  std::map<std::string, double> time_ms;  // per stage: validate, structure, initialize, solve, metrics
  std::vector<std::string> notes;         // e.g. "fanned 3 polygons with >4 sides into triangles"
  std::string BriefReport() const;
};

struct Parameterization {
  std::vector<Vec2d> uv;   // one per input vertex (isolated vertices get (0,0))
  Summary summary;
  Metrics metrics;
};

StatusOr<Parameterization> parameterize(const PolygonMesh& mesh, const ParameterizeOptions& options,
                                        const ProgressCallback& progress = {});

}  // namespace unfold
