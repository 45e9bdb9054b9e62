// The options and names of one parameterization (parameterize.h): the presets of Table 1,
// Options::Validate, the stage and termination names, the summary's one-line report and the
// progress ticker.
#include "unfold/parameterize.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

namespace unfold {

const char* StageName(Stage stage) {
  switch (stage) {
    case Stage::kValidating: return "validating";
    case Stage::kStructure: return "structure";
    case Stage::kInitializing: return "initializing";
    case Stage::kSolving: return "solving";
    case Stage::kMetrics: return "metrics";
    case Stage::kCharting: return "charting";
    case Stage::kPacking: return "packing";
    case Stage::kBaking: return "baking";
    case Stage::kEncoding: return "encoding";
  }
  return "unknown";
}

double progress_fraction(const Progress& p) {
  if (p.faces_total <= 0) return -1;
  return std::clamp(static_cast<double>(p.faces_done) / static_cast<double>(p.faces_total), 0.0, 1.0);
}

double estimate_seconds_left(double fraction, double elapsed_s) {
  if (!(fraction >= kMinFractionForEstimate) || !(elapsed_s >= 0)) return -1;
  if (fraction >= 1) return 0;
  return elapsed_s * (1 - fraction) / fraction;
}

bool ProgressTicker::begin() { return cancelled_ ? false : report(true); }

bool ProgressTicker::report(bool now) {
  if (!progress_) return true;
  const double t =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  if (!now && last_ >= 0 && t - last_ < kIntervalSeconds) return true;
  last_ = t;
  const int items = static_cast<int>(std::min<long long>(ticks_, std::numeric_limits<int>::max()));
  if (!progress_({stage_, items, 0})) cancelled_ = true;
  return !cancelled_;
}

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kConverged: return "converged";
    case Termination::kLinearSolve: return "linear_solve";
    case Termination::kMaxIterations: return "max_iterations";
    case Termination::kTimeLimit: return "time_limit";
    case Termination::kNoProgress: return "no_progress";
    case Termination::kFlipBarrier: return "flip_barrier";
    case Termination::kCancelled: return "cancelled";
  }
  return "unknown";
}

std::string Summary::BriefReport() const {
  std::ostringstream os;
  os << "unfold: " << structure << " structure, " << unknowns << " unknowns, " << initialization << " start, "
     << algorithm << " " << iterations << " iterations, " << TerminationName(termination) << ", energy "
     << initial_energy.total << " -> " << final_energy.total;
  return os.str();
}

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"abf_like", "conformal_natural", "authalic",
                                                 "riemann",  "lscm",              "harmonic"};
  return names;
}

Status apply_preset(const std::string& name, ParameterizeOptions* o) {
  ParameterizeOptions d;  // library defaults = abf_like
  d.weights = EnergyWeights{0, 0, 0, 0, 0, 0};
  if (name == "abf_like") {
    d.weights.conformal = 100;  // Table 1: E = 100 H + A, "very similar to ABF"
    d.weights.area = 1;
  } else if (name == "conformal_natural") {
    d.weights.conformal = 1;  // E = H + L' + B: conformal, isometric along the boundary
    d.weights.boundary_length = 1;
    d.weights.boundary_angle = 1;
  } else if (name == "authalic") {
    d.weights.conformal = 1;  // E = H + 10 A
    d.weights.area = 10;
  } else if (name == "riemann") {
    d.weights.conformal = 1;  // E = H + C with two boundary points fixed: discrete Riemann map
    d.weights.circle = 1;
    d.boundary = BoundaryMode::kRiemann;
  } else if (name == "lscm") {
    d.weights.conformal = 1;  // Proposition 1 (iii): the free-boundary cotan map (LSCM)
    d.dual_point = DualPoint::kCircumcenter;
    d.boundary_dual = BoundaryDual::kMidpoint;
  } else if (name == "harmonic") {
    d.weights.conformal = 1;  // Proposition 1 (ii): the fixed-boundary cotan harmonic map
    d.dual_point = DualPoint::kCircumcenter;
    d.boundary = BoundaryMode::kFixedCircle;
  } else {
    std::string all;
    for (const auto& n : preset_names()) all += (all.empty() ? "" : ", ") + n;
    return InvalidArgument("preset: unknown preset '" + name + "' (expected one of " + all + ")");
  }
  *o = d;
  return Status::Ok();
}

Status ParameterizeOptions::Validate() const {
  const std::pair<const char*, double> w[] = {
      {"conformal", weights.conformal}, {"circle", weights.circle},
      {"boundary_length", weights.boundary_length}, {"edge_length", weights.edge_length},
      {"area", weights.area}, {"boundary_angle", weights.boundary_angle}};
  double sum = 0;
  for (const auto& [name, value] : w) {
    if (!std::isfinite(value) || value < 0)
      return InvalidArgument(std::string("weights.") + name + ": must be a finite number >= 0");
    sum += value;
  }
  if (!(sum > 0)) return InvalidArgument("weights: at least one weight must be positive");
  if (boundary == BoundaryMode::kRiemann && !(weights.circle > 0))
    return InvalidArgument("weights.circle: boundary riemann needs a positive circle weight (C)");
  if (digital.normal_steps < DigitalOptions::kAutoSteps)
    return InvalidArgument("digital.normal_steps: must be >= 0 (or automatic)");
  if (digital.min_tangent_cos != DigitalOptions::kAutoTangentCos &&
      !(digital.min_tangent_cos >= 0.001 && digital.min_tangent_cos <= 0.9))
    return InvalidArgument("digital.min_tangent_cos: must be in [0.001, 0.9] (or automatic)");
  if (solver.max_iterations < 1) return InvalidArgument("solver.max_iterations: must be >= 1");
  if (!(solver.tolerance > 0 && solver.tolerance < 1))
    return InvalidArgument("solver.tolerance: must be in (0, 1)");
  if (!(solver.time_limit_s >= 0) || !std::isfinite(solver.time_limit_s))
    return InvalidArgument("solver.time_limit_s: must be a finite number >= 0");
  std::set<int> seen;
  for (std::size_t k = 0; k < pins.size(); ++k) {
    const std::string name = "pins[" + std::to_string(k) + "]";
    if (pins[k].vertex < 0) return InvalidArgument(name + ".vertex: must be >= 0");
    if (!std::isfinite(pins[k].uv[0]) || !std::isfinite(pins[k].uv[1]))
      return InvalidArgument(name + ".uv: must be finite");
    if (!seen.insert(pins[k].vertex).second)
      return InvalidArgument(name + ".vertex: vertex " + std::to_string(pins[k].vertex) + " is pinned twice");
  }
  return Status::Ok();
}

}  // namespace unfold
