// The pipeline of one parameterization (style.md data flow):
// validate -> conformal structure -> energies -> initial layout -> minimiser -> metrics.
// Each stage takes the previous stage's value; see the header for the paper sections.
#include "unfold/parameterize.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>

#include "structure/conformal_structure.h"
#include "structure/digital_structure.h"
#include "mesh/disc_mesh.h"
#include "start/initialization.h"
#include "minimize/least_squares.h"
#include "digital/surfel_normals.h"
#include "minimize/telescoped.h"
#include "unfold/digital.h"

namespace unfold {

using internal::cplx;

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

namespace {

using namespace internal;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

const char* structure_name(StructureKind k) {
  switch (k) {
    case StructureKind::kDual: return "dual";
    case StructureKind::kTriangle: return "triangle";
    case StructureKind::kQuad: return "quad";
  }
  return "unknown";
}

// The unknowns' real coordinates: free, fixed, or tied (a boundary-edge dual point at the
// midpoint of its edge).
class CoordinateSetup {
 public:
  explicit CoordinateSetup(int num_unknowns) : kind_(2 * num_unknowns, kFree), value_(2 * num_unknowns, 0.0),
                                               tie_(num_unknowns, {-1, -1}) {}
  void fix(int u, cplx z) { fix_coord(2 * u, z.real()); fix_coord(2 * u + 1, z.imag()); }
  void fix_coord(int c, double v) { kind_[c] = kFixed; value_[c] = v; }
  void tie_to_midpoint(int u, int a, int b) { tie_[u] = {a, b}; kind_[2 * u] = kind_[2 * u + 1] = kTied; }
  bool is_fixed(int u) const { return kind_[2 * u] == kFixed && kind_[2 * u + 1] == kFixed; }
  bool is_tied(int u) const { return tie_[u][0] >= 0; }

  // Builds problem.coords / num_dofs, and the starting x from the layout z0.
  Eigen::VectorXd apply(const std::vector<cplx>& z0, LeastSquaresProblem* p) const {
    const int n = static_cast<int>(tie_.size());
    p->coords.assign(2 * n, CoordMap{});
    p->unknown_kind.assign(n, LeastSquaresProblem::UnknownKind::kFree);
    for (int u = 0; u < n; ++u) {
      if (is_tied(u)) p->unknown_kind[u] = LeastSquaresProblem::UnknownKind::kTied;
      else if (is_fixed(u)) p->unknown_kind[u] = LeastSquaresProblem::UnknownKind::kFixed;
      else if (kind_[2 * u] == kFixed || kind_[2 * u + 1] == kFixed)
        p->unknown_kind[u] = LeastSquaresProblem::UnknownKind::kPartlyFixed;
    }
    p->num_dofs = 0;
    std::vector<double> x0;
    for (int c = 0; c < 2 * n; ++c) {
      if (kind_[c] == kFree) {
        CoordMap& m = p->coords[c];
        m.n = 1;
        m.dof[0] = p->num_dofs++;
        m.w[0] = 1;
        x0.push_back(c % 2 ? z0[c / 2].imag() : z0[c / 2].real());
      } else if (kind_[c] == kFixed) {
        p->coords[c].constant = value_[c];
      }
    }
    for (int u = 0; u < n; ++u) {
      if (!is_tied(u)) continue;
      for (int d = 0; d < 2; ++d) {
        CoordMap& m = p->coords[2 * u + d];
        m = CoordMap{};
        for (int e : tie_[u]) {
          const CoordMap& src = p->coords[2 * e + d];  // a primal vertex: free or fixed
          m.constant += 0.5 * src.constant;
          for (int t = 0; t < src.n; ++t) {
            m.dof[m.n] = src.dof[t];
            m.w[m.n] = 0.5 * src.w[t];
            ++m.n;
          }
        }
      }
    }
    return Eigen::Map<const Eigen::VectorXd>(x0.data(), static_cast<Eigen::Index>(x0.size()));
  }

 private:
  enum Kind { kFree, kFixed, kTied };
  std::vector<Kind> kind_;
  std::vector<double> value_;
  std::vector<std::array<int, 2>> tie_;
};

// Area barrier on every flip triangle, target = its 3D area times `area_scale` (the UV/3D area
// ratio of the layout): residual target / area_uv - 1, infinite at a flip. Not a paper term:
// it steers the minimiser away from folds (SLIM-like) while its weight vanishes.
void add_barrier_blocks(const ConformalStructure& cs, double area_scale, LeastSquaresProblem* p) {
  for (const auto& tri : p->flip_triangles) {
    Block b;
    b.type = BlockType::kBarrier;
    b.term = kTermBarrier;
    b.nz = 3;
    b.var = {tri[0], tri[1], tri[2], 0};
    const Eigen::Vector3d& a = cs.position3d[tri[0]];
    b.target = (cs.position3d[tri[1]] - a).cross(cs.position3d[tri[2]] - a).norm() * area_scale;
    p->blocks.push_back(b);
  }
}

// Quad-mesh layout from a primal layout: dual points at the same barycentric combination of
// their face's UV corners, boundary-edge dual points at their edge's UV midpoint.
std::vector<cplx> extend_to_duals(const DiscMesh& mesh, const ConformalStructure& cs, const std::vector<cplx>& uv) {
  std::vector<cplx> z(cs.num_unknowns());
  std::copy(uv.begin(), uv.end(), z.begin());
  for (int f = 0; f < cs.num_face_duals; ++f) {
    const auto& w = cs.dual_barycentric[f];
    z[cs.num_primal + f] = w[0] * uv[mesh.corner(f, 0)] + w[1] * uv[mesh.corner(f, 1)] + w[2] * uv[mesh.corner(f, 2)];
  }
  for (int k = 0; k < cs.num_edge_duals; ++k) {
    const auto& e = cs.edge_dual_ends[k];
    z[cs.num_primal + cs.num_face_duals + k] = 0.5 * (uv[e[0]] + uv[e[1]]);
  }
  return z;
}

double uv_area(const DiscMesh& mesh, const std::vector<cplx>& uv) {
  double a = 0;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 1; k + 1 < mesh.face_size; ++k) {
      const cplx p = uv[mesh.corner(f, k)] - uv[mesh.corner(f, 0)], q = uv[mesh.corner(f, k + 1)] - uv[mesh.corner(f, 0)];
      a += 0.5 * (p.real() * q.imag() - p.imag() * q.real());
    }
  return a;
}

}  // namespace

StatusOr<Parameterization> parameterize(const PolygonMesh& input, const ParameterizeOptions& options,
                                        const ProgressCallback& progress) {
  const auto t_start = Clock::now();
  Parameterization result;
  Summary& summary = result.summary;
  auto report = [&](Stage s, int it, double e) { return !progress || progress({s, it, e}); };
  if (Status st = options.Validate(); !st.ok()) return st;
  if (!report(Stage::kValidating, 0, 0)) return Cancelled("cancelled while validating");

  // validate: the working mesh (a disc), quads for the quad structure, else triangles.
  auto t = Clock::now();
  StructureKind kind = StructureKind::kDual;
  bool digital = false;  // the quad structure with rho from smoothed normals (digital_structure.h)
  switch (options.structure) {
    case Structure::kAuto:
      // Boundary dual points tied to edge midpoints (the lscm preset) exist only in the dual
      // structure; on the quad structure H alone with a free boundary is rank-deficient (F
      // residuals for F + B/2 - 1 free vertices), so auto takes the dual one (quads fanned).
      if (options.boundary_dual == BoundaryDual::kMidpoint) break;
      digital = digital::is_digital_surface(input);
      kind = all_quads(input) ? StructureKind::kQuad : StructureKind::kDual;
      break;
    case Structure::kDual: kind = StructureKind::kDual; break;
    case Structure::kTriangle: kind = StructureKind::kTriangle; break;
    case Structure::kQuad: kind = StructureKind::kQuad; break;
    case Structure::kDigital: kind = StructureKind::kQuad; digital = true; break;
  }
  auto mesh_or = build_disc_mesh(input, kind == StructureKind::kQuad ? FaceMode::kQuads : FaceMode::kTriangles);
  if (!mesh_or.ok()) return mesh_or.status();
  const DiscMesh& mesh = *mesh_or;
  summary.notes = mesh.notes;
  summary.time_ms["validate"] = ms_since(t);

  // structure: quads and rho (§1-2).
  if (!report(Stage::kStructure, 0, 0)) return Cancelled("cancelled");
  t = Clock::now();
  StatusOr<ConformalStructure> cs_or = Status::Ok();
  if (digital) {
    std::string note;
    StatusOr<std::vector<Vec3d>> normals_or = resolve_surfel_normals(input, options.digital, &note);
    if (!normals_or.ok()) return normals_or.status();
    const std::vector<Vec3d>& normals = *normals_or;
    std::vector<Eigen::Vector3d> face_normals(mesh.num_faces());
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const Vec3d& n = normals[mesh.face_source[f]];
      face_normals[f] = Eigen::Vector3d(n[0], n[1], n[2]);
    }
    const double min_cos = options.digital.min_tangent_cos == DigitalOptions::kAutoTangentCos
                               ? DigitalOptions::kDiscTangentCos
                               : options.digital.min_tangent_cos;
    cs_or = build_digital_structure(mesh, face_normals, min_cos);
    summary.notes.push_back(note);
  } else {
    cs_or = build_conformal_structure(mesh, kind, options.dual_point);
  }
  if (!cs_or.ok()) return cs_or.status();
  const ConformalStructure& cs = *cs_or;
  summary.structure = digital ? "digital" : structure_name(kind);
  summary.unknowns = cs.num_unknowns();
  summary.time_ms["structure"] = ms_since(t);

  const EnergyWeights& w = options.weights;
  const bool metric = w.area > 0 || w.edge_length > 0 || w.boundary_length > 0;
  const bool scale_fixed = metric || w.circle > 0;
  const int nv = mesh.num_vertices();
  const int nb = static_cast<int>(mesh.boundary.size());
  std::vector<char> on_boundary(nv, 0);
  for (int v : mesh.boundary) on_boundary[v] = 1;

  // Pins, in compact indices.
  std::vector<std::pair<int, cplx>> pins;
  for (std::size_t k = 0; k < options.pins.size(); ++k) {
    const Pin& pin = options.pins[k];
    const std::string name = "pins[" + std::to_string(k) + "].vertex";
    if (pin.vertex >= static_cast<int>(input.num_vertices()))
      return InvalidArgument(name + ": vertex " + std::to_string(pin.vertex) + " does not exist (the mesh has " +
                             std::to_string(input.num_vertices()) + ")");
    const int c = mesh.from_input[pin.vertex];
    if (c < 0) return InvalidArgument(name + ": vertex " + std::to_string(pin.vertex) + " is not used by any face");
    if (options.boundary == BoundaryMode::kFixedCircle && on_boundary[c])
      return InvalidArgument(name + ": boundary vertex " + std::to_string(pin.vertex) +
                             " cannot be pinned with boundary fixed_circle");
    pins.emplace_back(c, cplx(pin.uv[0], pin.uv[1]));
  }
  const bool midpoint = kind == StructureKind::kDual && options.boundary_dual == BoundaryDual::kMidpoint;
  if (kind == StructureKind::kDual && options.boundary == BoundaryMode::kFree && !midpoint && !metric &&
      w.boundary_angle == 0 && w.circle == 0)
    return InvalidArgument(
        "weights: with a free boundary and free boundary dual points, the conformal term alone is rank-deficient "
        "(method.md §3): add boundary_length, boundary_angle, area or edge_length, or set boundary_dual_points to "
        "midpoint (preset lscm)");

  // initialize: the starting layout of the primal vertices.
  if (!report(Stage::kInitializing, 0, 0)) return Cancelled("cancelled");
  t = Clock::now();
  const double area3d = cs.mean_face_area * mesh.num_faces();
  Initialization init = options.solver.initialization;
  // Linear energies (H, B) are solved exactly whatever the start: no start layout needed.
  const bool linear_energy = !metric && w.circle == 0;
  // Digital surfaces start from the circle (§4.1: H of the digital structure with the boundary
  // fixed), not from LSCM, which would see the raw staircase.
  if (init == Initialization::kAuto)
    init = linear_energy ? Initialization::kNone
           : options.boundary == BoundaryMode::kFree && !digital ? Initialization::kLscm : Initialization::kCircle;
  // Scale-free energies with a free boundary and no pins: two boundary points far apart are
  // pinned (as LSCM does); the result is then scaled to the 3D area.
  const auto [fa, fb] = far_boundary_pair(mesh);
  const std::pair<int, int> auto_pins{mesh.boundary[fa], mesh.boundary[fb]};
  const bool use_auto_pins = options.boundary == BoundaryMode::kFree && !scale_fixed && pins.size() < 2;
  const double radius = (options.boundary != BoundaryMode::kRiemann && metric) ? std::sqrt(area3d / M_PI) : 1.0;
  std::vector<cplx> uv;
  std::vector<cplx> circle = circle_boundary(mesh, radius);
  if (init == Initialization::kNone) {
    uv.assign(nv, 0.0);
    const double d = (mesh.X[auto_pins.first] - mesh.X[auto_pins.second]).norm();
    uv[auto_pins.second] = d;
    summary.initialization = "none";
  } else if (init == Initialization::kLscm) {
    int a = mesh.boundary[fa], b = mesh.boundary[fb];
    if (pins.size() >= 2) { a = pins[0].first; b = pins[1].first; }
    auto l = lscm_layout(mesh, a, b);
    if (!l.ok()) return l.status();
    uv = *l;
    summary.initialization = "lscm";
  } else if (init == Initialization::kTutte) {
    auto tl = tutte_layout(mesh, circle);
    if (!tl.ok()) return tl.status();
    uv = *tl;
    summary.initialization = "tutte";
  } else {
    // §4.1: boundary on the circle by arc length, interior at 0, then (§4.2 step 1) H with
    // that boundary fixed: one linear solve.
    uv.assign(nv, 0.0);
    for (int k = 0; k < nb; ++k) uv[mesh.boundary[k]] = circle[k];
    CoordinateSetup step1(cs.num_unknowns());
    for (int k = 0; k < nb; ++k) step1.fix(mesh.boundary[k], circle[k]);
    for (const auto& [v, z] : pins)
      if (!on_boundary[v]) step1.fix(v, z);
    std::vector<cplx> z0 = extend_to_duals(mesh, cs, uv);
    if (cs.num_edge_duals > 0) step1.fix(cs.num_primal + cs.num_face_duals, z0[cs.num_primal + cs.num_face_duals]);
    LeastSquaresProblem p1;
    EnergyWeights h_only{1, 0, 0, 0, 0, 0};
    add_energy_blocks(cs, h_only, [&](int u) { return step1.is_fixed(u); }, &p1);
    Eigen::VectorXd x1 = step1.apply(z0, &p1);
    std::vector<cplx> z1;
    if (is_square_conformal_system(mesh, cs, p1)) {
      auto zt = solve_square_conformal_system(mesh, cs, p1);
      if (!zt.ok()) return zt.status();
      z1 = *zt;
    } else {
      auto r1 = minimize(p1, &x1, MinimizeOptions{}, {});
      if (!r1.ok()) return r1.status();
      p1.to_z(x1, &z1);
    }
    uv.assign(z1.begin(), z1.begin() + nv);
    summary.initialization = "circle";
  }
  // A metric energy wants the 3D scale: start with the UV area equal to the 3D area.
  auto match_area = [&](std::vector<cplx>* layout) {
    if (!(metric && options.boundary == BoundaryMode::kFree && pins.empty())) return;
    const double a = uv_area(mesh, *layout);
    if (a > 0) {
      const double s = std::sqrt(area3d / a);
      for (auto& zz : *layout) zz *= s;
    }
  };

  // The problem for a start layout: constraints of the boundary mode, pins and gauge, then the
  // energy blocks; returns the starting x.
  auto build_problem = [&](std::vector<cplx> layout, LeastSquaresProblem* problem) -> StatusOr<Eigen::VectorXd> {
    match_area(&layout);
    CoordinateSetup setup(cs.num_unknowns());
    int fixed_edge_dual = -1;
    for (const auto& [v, zz] : pins) layout[v] = zz;  // pins start where they end
    switch (options.boundary) {
      case BoundaryMode::kFree:
        if (pins.size() >= 2) {
          for (const auto& [v, zz] : pins) setup.fix(v, zz);
        } else if (use_auto_pins) {
          // Conformal terms alone are scale invariant: fix two points (as LSCM does).
          const int a = pins.empty() ? auto_pins.first : pins[0].first;
          int b = auto_pins.second;
          if (b == a) b = auto_pins.first;
          setup.fix(a, layout[a]);
          setup.fix(b, layout[b]);
        } else if (pins.size() == 1) {
          setup.fix(pins[0].first, pins[0].second);
        } else {
          // Rigid motion: one boundary point and the direction of the next boundary edge.
          const int a = mesh.boundary[0], b = mesh.boundary[1];
          const cplx d = layout[b] - layout[a];
          const cplx rot = std::abs(d) > 0 ? std::conj(d) / std::abs(d) : cplx(1, 0);
          const cplx origin = layout[a];
          for (auto& zz : layout) zz = (zz - origin) * rot;
          setup.fix(a, layout[a]);
          setup.fix_coord(2 * b + 1, layout[b].imag());
        }
        break;
      case BoundaryMode::kRiemann: {
        // Two boundary points fixed on the circle as far apart as possible (by arc length).
        std::vector<std::pair<int, cplx>> fixed = pins;
        if (fixed.empty()) {
          int half = 0;
          double best = 1e300;
          for (int k = 0; k < nb; ++k) {
            const double d = std::abs(std::abs(std::arg(circle[k])) - M_PI);
            if (d < best) { best = d; half = k; }
          }
          fixed.emplace_back(mesh.boundary[0], circle[0]);
          fixed.emplace_back(mesh.boundary[half], circle[half]);
        } else if (fixed.size() == 1) {
          return InvalidArgument("pins: boundary riemann needs two pinned points (or none for the default pair)");
        }
        for (const auto& [v, zz] : fixed) { setup.fix(v, zz); layout[v] = zz; }
        break;
      }
      case BoundaryMode::kFixedCircle:
        for (int k = 0; k < nb; ++k) { setup.fix(mesh.boundary[k], circle[k]); layout[mesh.boundary[k]] = circle[k]; }
        for (const auto& [v, zz] : pins) setup.fix(v, zz);
        if (cs.num_edge_duals > 0) fixed_edge_dual = cs.num_primal + cs.num_face_duals;
        break;
    }
    std::vector<cplx> z0 = extend_to_duals(mesh, cs, layout);
    if (fixed_edge_dual >= 0) setup.fix(fixed_edge_dual, z0[fixed_edge_dual]);
    if (midpoint) {
      // Proposition 1 (iii): m_e at the midpoint of its edge's image, except the edge whose two
      // ends are the two fixed points (the square case that is exactly LSCM).
      std::set<int> fixed_primal;
      for (int v = 0; v < nv; ++v)
        if (setup.is_fixed(v)) fixed_primal.insert(v);
      for (int k = 0; k < cs.num_edge_duals; ++k) {
        const int u = cs.num_primal + cs.num_face_duals + k;
        const auto& e = cs.edge_dual_ends[k];
        if (u == fixed_edge_dual) continue;
        if (fixed_primal.size() == 2 && fixed_primal.count(e[0]) && fixed_primal.count(e[1])) continue;
        setup.tie_to_midpoint(u, e[0], e[1]);
      }
    }
    add_energy_blocks(cs, w, [&](int u) { return setup.is_fixed(u); }, problem);
    problem->boundary_vertices = nb;
    for (int f = 0; f < mesh.num_faces(); ++f)
      for (int k = 1; k + 1 < mesh.face_size; ++k)
        problem->flip_triangles.push_back({mesh.corner(f, 0), mesh.corner(f, k), mesh.corner(f, k + 1)});
    return setup.apply(z0, problem);
  };
  summary.time_ms["initialize"] = ms_since(t);

  // solve.
  t = Clock::now();
  MinimizeOptions mo;
  mo.algorithm = options.solver.algorithm == Algorithm::kLbfgs ? Algorithm::kLbfgs : Algorithm::kGaussNewton;
  mo.max_iterations = options.solver.max_iterations;
  mo.tolerance = options.solver.tolerance;
  mo.time_limit_s = options.solver.time_limit_s;
  mo.prevent_flips = options.solver.prevent_flips;
  LeastSquaresProblem problem;
  auto x_or = build_problem(uv, &problem);
  if (!x_or.ok()) return x_or.status();
  Eigen::VectorXd x = *x_or;
  std::vector<cplx> z;
  problem.to_z(x, &z);
  summary.initial_energy = problem.energy(z);
  if (!report(Stage::kSolving, 0, summary.initial_energy.total)) return Cancelled("cancelled");
  const bool safeguard = options.solver.prevent_flips && options.solver.fold_safeguard &&
                         options.boundary == BoundaryMode::kFree && pins.size() < 3 &&
                         !problem.is_linear();
  // Folds of the start and of the minimum matter only to the safeguard (not checked without it).
  const bool start_folded = safeguard && (count_flips(problem, z) > 0 || polyline_self_intersects(z, mesh.boundary));
  MinimizeResult final_run;
  if (is_square_conformal_system(mesh, cs, problem)) {
    // H alone on a square system (Proposition 1 (ii), or (iii) with the pins at the ends of one
    // boundary edge): H = 0 exactly, through the primal-only telescoped system.
    auto zt = solve_square_conformal_system(mesh, cs, problem);
    if (!zt.ok()) return zt.status();
    z = *zt;
    final_run.algorithm = "telescoped";
    final_run.termination = Termination::kLinearSolve;
    final_run.iterations = 1;
  } else if (!start_folded) {
    auto mr = minimize(problem, &x, mo, progress);
    if (!mr.ok()) return mr.status();
    if (mr->termination == Termination::kCancelled) return Cancelled("cancelled by the progress callback");
    problem.to_z(x, &z);
    final_run = *mr;
  }

  // Injectivity safeguard (free boundary): when the minimum of E flips a triangle or folds the
  // boundary over itself, restart from an injective layout, minimise E plus a vanishing area
  // barrier with steps that never flip a triangle nor cross the boundary. That layout is the
  // LSCM start itself when it is injective (it usually is, and it is far closer to the minimum:
  // on kitten_hires' charts the restart from a Tutte embedding ended at 0.3-0.6 rad of angle
  // error against 0.004 for LSCM, after 2-22 s each), else a Tutte embedding (also for the
  // circle start of digital surfaces, whose barrier descent from the start was 3x slower on
  // the teapot's charts).
  const bool folded = safeguard && (count_flips(problem, z) > 0 || polyline_self_intersects(z, mesh.boundary));
  if (folded) {
    const bool from_start = !start_folded && summary.initialization == "lscm";
    std::vector<cplx> safe_start = uv;
    if (!from_start) {
      auto tl = tutte_layout(mesh, circle);
      if (!tl.ok()) return tl.status();
      safe_start = *tl;
    }
    LeastSquaresProblem safe;
    auto xs_or = build_problem(safe_start, &safe);
    if (!xs_or.ok()) return xs_or.status();
    Eigen::VectorXd xs = *xs_or;
    safe.boundary_loop = mesh.boundary;
    std::vector<cplx> zs;
    safe.to_z(xs, &zs);
    add_barrier_blocks(cs, uv_area(mesh, std::vector<cplx>(zs.begin(), zs.begin() + nv)) / area3d, &safe);
    int iterations = final_run.iterations;
    MinimizeResult last;
    int newton_from = final_run.newton_from;  // over all the stages
    MinimizeOptions stage = mo;
    stage.max_iterations = std::min(mo.max_iterations, 60);
    for (double mu : {1.0, 1e-2, 1e-4, 0.0}) {
      safe.scale[kTermBarrier] = mu;
      auto sr = minimize(safe, &xs, stage, progress);
      if (!sr.ok()) return sr.status();
      if (sr->termination == Termination::kCancelled) return Cancelled("cancelled by the progress callback");
      if (sr->newton_from > 0 && newton_from == 0) newton_from = iterations + sr->newton_from;
      iterations += sr->iterations;
      last = *sr;
    }
    last.newton_from = newton_from;
    safe.to_z(xs, &zs);
    summary.notes.push_back("the minimum from " + summary.initialization + " folded: restarted from " +
                            (from_start ? "that start" : "a Tutte embedding") + " with the injectivity safeguard");
    summary.initialization = from_start ? "lscm_safeguard" : "tutte_safeguard";
    last.iterations = iterations;
    final_run = last;
    z = zs;
  }
  for (const auto& zz : z)
    if (!std::isfinite(zz.real()) || !std::isfinite(zz.imag())) return SolverFailed("the solution is not finite");
  if (use_auto_pins && pins.empty()) {
    // The automatic pins only fix the similarity: give the layout the 3D surface's area.
    const double a = uv_area(mesh, std::vector<cplx>(z.begin(), z.begin() + nv));
    if (a > 0)
      for (auto& zz : z) zz *= std::sqrt(area3d / a);
  }
  if (final_run.newton_from > 0)
    summary.notes.push_back("full Newton steps from iteration " + std::to_string(final_run.newton_from) +
                            " (Gauss-Newton converged linearly or over-predicted a step)");
  summary.termination = final_run.termination;
  summary.algorithm = final_run.algorithm;
  summary.iterations = final_run.iterations;
  summary.records = final_run.records;
  summary.final_energy = problem.energy(z);
  summary.time_ms["solve"] = ms_since(t);

  // metrics, on the input mesh.
  if (!report(Stage::kMetrics, summary.iterations, summary.final_energy.total)) return Cancelled("cancelled");
  t = Clock::now();
  result.uv.assign(input.num_vertices(), Vec2d{0, 0});
  for (int v = 0; v < nv; ++v) result.uv[mesh.to_input[v]] = {z[v].real(), z[v].imag()};
  result.metrics = compute_metrics(input, result.uv);
  summary.time_ms["metrics"] = ms_since(t);
  summary.time_ms["total"] = ms_since(t_start);
  return result;
}

}  // namespace unfold
