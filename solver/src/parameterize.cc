// The pipeline of one parameterization (style.md data flow):
// validate -> structure -> problem -> start -> minimise -> safeguard -> metrics.
// Each stage takes the previous stage's value; see the header for the paper sections. The
// problem, start and safeguard stages live in disc/, the minimisers in minimize/.
#include "unfold/parameterize.h"

#include <chrono>
#include <cmath>
#include <string>
#include <utility>

#include "digital/surfel_normals.h"
#include "disc/disc_problem.h"
#include "disc/fold_safeguard.h"
#include "disc/start_layout.h"
#include "mesh/disc_mesh.h"
#include "minimize/minimize.h"
#include "minimize/telescoped.h"
#include "structure/conformal_structure.h"
#include "structure/digital_structure.h"
#include "unfold/digital.h"

namespace unfold {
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

// Which structure the options ask for on this mesh: quads for the quad structure (digital: with
// rho from smoothed normals, digital_structure.h), else triangles with their dual points.
struct StructureChoice {
  StructureKind kind = StructureKind::kDual;
  bool digital = false;
};

StructureChoice choose_structure(const PolygonMesh& input, const ParameterizeOptions& options) {
  StructureChoice c;
  switch (options.structure) {
    case Structure::kAuto:
      // Boundary dual points tied to edge midpoints (the lscm preset) exist only in the dual
      // structure; on the quad structure H alone with a free boundary is rank-deficient (F
      // residuals for F + B/2 - 1 free vertices), so auto takes the dual one (quads fanned).
      if (options.boundary_dual == BoundaryDual::kMidpoint) break;
      c.digital = digital::is_digital_surface(input);
      c.kind = all_quads(input) ? StructureKind::kQuad : StructureKind::kDual;
      break;
    case Structure::kDual: c.kind = StructureKind::kDual; break;
    case Structure::kTriangle: c.kind = StructureKind::kTriangle; break;
    case Structure::kQuad: c.kind = StructureKind::kQuad; break;
    case Structure::kDigital: c.kind = StructureKind::kQuad; c.digital = true; break;
  }
  return c;
}

// Stage "validate": the working mesh (a disc).
StatusOr<DiscMesh> validate(const PolygonMesh& input, const StructureChoice& choice) {
  return build_disc_mesh(input, choice.kind == StructureKind::kQuad ? FaceMode::kQuads : FaceMode::kTriangles);
}

// Stage "structure": quads and rho (§1-2), or the digital structure on the surfel normals.
StatusOr<ConformalStructure> build_structure(const PolygonMesh& input, const ParameterizeOptions& options,
                                             const DiscMesh& mesh, const StructureChoice& choice,
                                             std::vector<std::string>* notes) {
  if (!choice.digital) return build_conformal_structure(mesh, choice.kind, options.dual_point);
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
  StatusOr<ConformalStructure> cs = build_digital_structure(mesh, face_normals, min_cos);
  notes->push_back(note);
  return cs;
}

MinimizeOptions minimize_options(const SolverOptions& o) {
  MinimizeOptions mo;
  mo.algorithm = o.algorithm == Algorithm::kLbfgs ? Algorithm::kLbfgs : Algorithm::kGaussNewton;
  mo.max_iterations = o.max_iterations;
  mo.tolerance = o.tolerance;
  mo.time_limit_s = o.time_limit_s;
  mo.prevent_flips = o.prevent_flips;
  return mo;
}

template <class T>
void release(std::vector<T>* v) {
  std::vector<T>().swap(*v);
}

// Before the telescoped solve (its factorisations are the run's peak of memory): what it and
// the stages after it do not read. It reads the mesh, the structure's rho and boundary-edge
// duals, the problem's unknown kinds and scales, and the fixed unknowns' values from the start's
// layout z (not from the coordinate map); the final energy reads the problem's blocks (copies of
// the structure's H residuals); the metrics, the input mesh. At 1M faces the released vectors
// held about 0.5 GB (docs/benchmarks.md, Large meshes).
// The structure's per-element vectors that neither the telescoped solve nor the minimiser read.
void release_element_vectors(ConformalStructure* cs) {
  release(&cs->position3d);
  release(&cs->dual_barycentric);
  release(&cs->conformal);
  release(&cs->area_triangles);
  release(&cs->circle_vertices);
  release(&cs->boundary_edges);
  release(&cs->all_edges);
  release(&cs->boundary_angles);
}

void release_for_telescoped_solve(ConformalStructure* cs, LeastSquaresProblem* p,
                                  Eigen::VectorXd* x) {
  release_element_vectors(cs);
  release(&p->flip_triangles);
  release(&p->boundary_loop);
  release(&p->dual_prediction);
  release(&p->coords);
  *x = Eigen::VectorXd();
}

// Before the minimiser (not the telescoped solve): the structure's vectors, which the
// minimiser does not read (the problem's blocks are copies of its residuals) and which stay
// allocated through its peak of memory (about 0.3 GB at 1M faces). The fold safeguard, which
// builds problems of its own from the structure, gets it built again (the same values).
void release_structure(ConformalStructure* cs) {
  release_element_vectors(cs);
  release(&cs->edge_dual_ends);
  release(&cs->edge_dual_of_edge);
  release(&cs->edge_rho);
}

// Stage "minimise": from x (z its layout), H alone on a square system through the telescoped
// system, else the minimiser (nothing when the start is folded: the safeguard restarts).
StatusOr<MinimizeResult> minimise(const DiscSetup& s, const LeastSquaresProblem& problem,
                                  bool telescoped, bool start_folded, const MinimizeOptions& mo,
                                  const ProgressCallback& progress, Eigen::VectorXd* x,
                                  std::vector<cplx>* z) {
  MinimizeResult run;
  if (telescoped) {
    // H alone on a square system (Proposition 1 (ii), or (iii) with the pins at the ends of one
    // boundary edge): H = 0 exactly, through the primal-only telescoped system.
    auto zt = solve_square_conformal_system(s.mesh, s.cs, problem, z);
    if (!zt.ok()) return zt.status();
    *z = std::move(*zt);
    run.algorithm = "telescoped";
    run.termination = Termination::kLinearSolve;
    run.iterations = 1;
  } else if (!start_folded) {
    auto mr = minimize(problem, x, mo, progress);
    if (!mr.ok()) return mr.status();
    if (mr->termination == Termination::kCancelled) return Cancelled("cancelled by the progress callback");
    problem.to_z(*x, z);
    run = *mr;
  }
  return run;
}

// After the minimiser: the layout must be finite; the automatic pins only fix the similarity,
// so such a layout gets the 3D surface's area.
Status finish_layout(const DiscSetup& s, std::vector<cplx>* z) {
  for (const auto& zz : *z)
    if (!std::isfinite(zz.real()) || !std::isfinite(zz.imag())) return SolverFailed("the solution is not finite");
  if (s.use_auto_pins && s.pins.empty()) {
    const double a = uv_area(s.mesh, std::vector<cplx>(z->begin(), z->begin() + s.nv));
    if (a > 0)
      for (auto& zz : *z) zz *= std::sqrt(s.area3d / a);
  }
  return Status::Ok();
}

void record_run(const MinimizeResult& run, Summary* summary) {
  if (run.newton_from > 0)
    summary->notes.push_back("full Newton steps from iteration " + std::to_string(run.newton_from) +
                             " (Gauss-Newton converged linearly or over-predicted a step)");
  summary->termination = run.termination;
  summary->algorithm = run.algorithm;
  summary->iterations = run.iterations;
  summary->records = run.records;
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

  // validate
  auto t = Clock::now();
  const StructureChoice choice = choose_structure(input, options);
  auto mesh_or = validate(input, choice);
  if (!mesh_or.ok()) return mesh_or.status();
  const DiscMesh& mesh = *mesh_or;
  summary.notes = mesh.notes;
  summary.time_ms["validate"] = ms_since(t);

  // structure
  if (!report(Stage::kStructure, 0, 0)) return Cancelled("cancelled");
  t = Clock::now();
  StatusOr<ConformalStructure> cs_or = build_structure(input, options, mesh, choice, &summary.notes);
  if (!cs_or.ok()) return cs_or.status();
  ConformalStructure& cs = *cs_or;
  summary.structure = choice.digital ? "digital" : structure_name(choice.kind);
  summary.unknowns = cs.num_unknowns();
  summary.time_ms["structure"] = ms_since(t);

  // problem: pins and the boundary conditions
  auto setup_or = make_disc_setup(input, options, mesh, cs, choice.kind, choice.digital);
  if (!setup_or.ok()) return setup_or.status();
  DiscSetup& setup = *setup_or;

  // start
  if (!report(Stage::kInitializing, 0, 0)) return Cancelled("cancelled");
  t = Clock::now();
  add_boundary_facts(&setup);
  auto uv_or = start_layout(setup, &summary.initialization);
  if (!uv_or.ok()) return uv_or.status();
  const std::vector<cplx>& uv = *uv_or;
  summary.time_ms["initialize"] = ms_since(t);

  // minimise
  t = Clock::now();
  const MinimizeOptions mo = minimize_options(options.solver);
  LeastSquaresProblem problem;
  auto x_or = build_disc_problem(setup, uv, &problem);
  if (!x_or.ok()) return x_or.status();
  Eigen::VectorXd x = std::move(*x_or);
  std::vector<cplx> z;
  problem.to_z(x, &z);
  summary.initial_energy = problem.energy(z);
  if (!report(Stage::kSolving, 0, summary.initial_energy.total)) return Cancelled("cancelled");
  const bool safeguard = options.solver.prevent_flips && options.solver.fold_safeguard &&
                         options.boundary == BoundaryMode::kFree && setup.pins.size() < 3 && !problem.is_linear();
  // Folds of the start and of the minimum matter only to the safeguard (not checked without it).
  const bool start_folded = safeguard && is_folded(problem, z, mesh);
  // The telescoped system has H alone: a linear problem, no safeguard.
  const bool telescoped = is_square_conformal_system(mesh, cs, problem);
  if (telescoped) release_for_telescoped_solve(&cs, &problem, &x);
  const bool structure_released = !telescoped && !start_folded;
  if (structure_released) release_structure(&cs);
  auto run_or = minimise(setup, problem, telescoped, start_folded, mo, progress, &x, &z);
  if (!run_or.ok()) return run_or.status();
  MinimizeResult run = *run_or;

  // safeguard
  if (safeguard && is_folded(problem, z, mesh)) {
    if (structure_released) {
      std::vector<std::string> notes;  // already in the summary
      StatusOr<ConformalStructure> again = build_structure(input, options, mesh, choice, &notes);
      if (!again.ok()) return again.status();
      cs = std::move(*again);
    }
    if (Status st = run_fold_safeguard(setup, uv, start_folded, mo, progress, &run, &z, &summary); !st.ok()) return st;
  }
  if (Status st = finish_layout(setup, &z); !st.ok()) return st;
  record_run(run, &summary);
  summary.final_energy = problem.energy(z);
  summary.time_ms["solve"] = ms_since(t);

  // metrics, on the input mesh.
  if (!report(Stage::kMetrics, summary.iterations, summary.final_energy.total)) return Cancelled("cancelled");
  t = Clock::now();
  result.uv.assign(input.num_vertices(), Vec2d{0, 0});
  for (int v = 0; v < setup.nv; ++v) result.uv[mesh.to_input[v]] = {z[v].real(), z[v].imag()};
  result.metrics = compute_metrics(input, result.uv);
  summary.time_ms["metrics"] = ms_since(t);
  summary.time_ms["total"] = ms_since(t_start);
  return result;
}

}  // namespace unfold
