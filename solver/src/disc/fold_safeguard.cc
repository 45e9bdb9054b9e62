// The injectivity safeguard, see fold_safeguard.h.
#include "disc/fold_safeguard.h"

#include <algorithm>
#include <initializer_list>

#include "energy/barrier.h"
#include "minimize/flip_barrier.h"
#include "start/initialization.h"

namespace unfold::internal {

bool is_folded(const LeastSquaresProblem& problem, const std::vector<cplx>& z, const DiscMesh& mesh) {
  return count_flips(problem, z) > 0 || polyline_self_intersects(z, mesh.boundary);
}

namespace {

// One barrier descent from `layout` (primal positions) on the problem of `setup`: E plus the
// area barrier at each weight of `mus` in turn, every step flip-free. Adds to *iterations and
// *newton_from (counted over all the descents); *last is the last stage's result.
Status barrier_descent(const DiscSetup& setup, const std::vector<cplx>& layout,
                       const std::vector<cplx>* duals, std::initializer_list<double> mus,
                       const MinimizeOptions& stage, const ProgressCallback& progress,
                       std::vector<cplx>* zs, double* energy, MinimizeResult* last, int* iterations,
                       int* newton_from) {
  LeastSquaresProblem safe;
  auto xs_or = build_disc_problem(setup, layout, &safe, duals);
  if (!xs_or.ok()) return xs_or.status();
  Eigen::VectorXd xs = *xs_or;
  safe.boundary_loop = setup.mesh.boundary;
  safe.to_z(xs, zs);
  add_barrier_blocks(
      setup.cs,
      uv_area(setup.mesh, std::vector<cplx>(zs->begin(), zs->begin() + setup.nv)) / setup.area3d,
      &safe);
  for (double mu : mus) {
    safe.scale[kTermBarrier] = mu;
    auto sr = minimize(safe, &xs, stage, progress);
    if (!sr.ok()) return sr.status();
    if (sr->termination == Termination::kCancelled)
      return Cancelled("cancelled by the progress callback");
    if (sr->newton_from > 0 && *newton_from == 0) *newton_from = *iterations + sr->newton_from;
    *iterations += sr->iterations;
    *last = *sr;
  }
  safe.to_z(xs, zs);
  safe.scale[kTermBarrier] = 0;
  *energy = safe.total_energy(*zs);
  return Status::Ok();
}

}  // namespace

// The restart layout is the LSCM start itself when it is injective (it usually is, and it is
// far closer to the minimum: on kitten_hires' charts the restart from a Tutte embedding ended
// at 0.3-0.6 rad of angle error against 0.004 for LSCM, after 2-22 s each), else a Tutte
// embedding (also for the circle start of digital surfaces, whose barrier descent from the
// start was 3x slower on the teapot's charts).
//
// With free boundary-edge dual points m_e (the dual structure's default) a second descent runs
// from the same start with every m_e tied to its edge's midpoint (Proposition 1 (iii), as the
// lscm preset has them), then releases them and goes on flip-free; the injective layout of lower
// E of the two is kept. From free m_e alone the descent from a Tutte embedding can stop in a
// local minimum far from conformal: camel_b, default preset, E 95,093, angle error 0.454 rad,
// 262 triangles stretched more than 10:1, against E 25,792, 0.220 rad and 2 such triangles
// through the tied descent (authalic there: the free one is lower, 11,789 against 13,676).
// docs/benchmarks.md, "Default layout against BFF and ABF++".
Status run_fold_safeguard(const DiscSetup& s, const std::vector<cplx>& start, bool start_folded,
                          const MinimizeOptions& mo, const ProgressCallback& progress,
                          MinimizeResult* run, std::vector<cplx>* z, Summary* summary) {
  const bool from_start = !start_folded && summary->initialization == "lscm";
  std::vector<cplx> safe_start = start;
  if (!from_start) {
    auto tl = tutte_layout(s.mesh, s.circle);
    if (!tl.ok()) return tl.status();
    safe_start = *tl;
  }
  int iterations = run->iterations;
  int newton_from = run->newton_from;  // over all the stages
  MinimizeResult last;
  MinimizeOptions stage = mo;
  stage.max_iterations = std::min(mo.max_iterations, 60);
  std::vector<cplx> zs;
  double energy = 0;
  if (Status st = barrier_descent(s, safe_start, nullptr, {1.0, 1e-2, 1e-4, 0.0}, stage, progress,
                                  &zs, &energy, &last, &iterations, &newton_from);
      !st.ok())
    return st;
  const bool tied_too = s.cs.kind == StructureKind::kDual && s.cs.num_edge_duals > 0 && !s.midpoint;
  bool tied_kept = false;
  if (tied_too) {
    DiscSetup tied = s;
    tied.midpoint = true;
    std::vector<cplx> zt;
    double et = 0;
    MinimizeResult last_t;
    if (Status st = barrier_descent(tied, safe_start, nullptr, {1.0, 1e-2, 1e-4, 0.0}, stage,
                                    progress, &zt, &et, &last_t, &iterations, &newton_from);
        !st.ok())
      return st;
    const std::vector<cplx> tied_z = zt, tied_layout(zt.begin(), zt.begin() + s.nv);
    if (Status st = barrier_descent(s, tied_layout, &tied_z, {0.0}, stage, progress, &zt, &et,
                                    &last_t, &iterations, &newton_from);
        !st.ok())
      return st;
    if (et < energy) {
      tied_kept = true;
      zs.swap(zt);
      last = last_t;
    }
  }
  last.newton_from = newton_from;
  summary->notes.push_back(
      "the minimum from " + summary->initialization + " folded: restarted from " +
      (from_start ? "that start" : "a Tutte embedding") + " with the injectivity safeguard" +
      (tied_kept ? " (boundary dual points first at their edges' midpoints, then free)" : ""));
  summary->initialization = from_start ? "lscm_safeguard" : "tutte_safeguard";
  last.iterations = iterations;
  *run = last;
  *z = zs;
  return Status::Ok();
}

}  // namespace unfold::internal
