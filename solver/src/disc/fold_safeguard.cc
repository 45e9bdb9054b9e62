// The injectivity safeguard, see fold_safeguard.h.
#include "disc/fold_safeguard.h"

#include <algorithm>

#include "energy/barrier.h"
#include "minimize/flip_barrier.h"
#include "start/initialization.h"

namespace unfold::internal {

bool is_folded(const LeastSquaresProblem& problem, const std::vector<cplx>& z, const DiscMesh& mesh) {
  return count_flips(problem, z) > 0 || polyline_self_intersects(z, mesh.boundary);
}

// The restart layout is the LSCM start itself when it is injective (it usually is, and it is
// far closer to the minimum: on kitten_hires' charts the restart from a Tutte embedding ended
// at 0.3-0.6 rad of angle error against 0.004 for LSCM, after 2-22 s each), else a Tutte
// embedding (also for the circle start of digital surfaces, whose barrier descent from the
// start was 3x slower on the teapot's charts).
Status run_fold_safeguard(const DiscSetup& s, const std::vector<cplx>& start, bool start_folded,
                          const MinimizeOptions& mo, const ProgressCallback& progress, MinimizeResult* run,
                          std::vector<cplx>* z, Summary* summary) {
  const bool from_start = !start_folded && summary->initialization == "lscm";
  std::vector<cplx> safe_start = start;
  if (!from_start) {
    auto tl = tutte_layout(s.mesh, s.circle);
    if (!tl.ok()) return tl.status();
    safe_start = *tl;
  }
  LeastSquaresProblem safe;
  auto xs_or = build_disc_problem(s, safe_start, &safe);
  if (!xs_or.ok()) return xs_or.status();
  Eigen::VectorXd xs = *xs_or;
  safe.boundary_loop = s.mesh.boundary;
  std::vector<cplx> zs;
  safe.to_z(xs, &zs);
  add_barrier_blocks(s.cs, uv_area(s.mesh, std::vector<cplx>(zs.begin(), zs.begin() + s.nv)) / s.area3d, &safe);
  int iterations = run->iterations;
  MinimizeResult last;
  int newton_from = run->newton_from;  // over all the stages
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
  summary->notes.push_back("the minimum from " + summary->initialization + " folded: restarted from " +
                           (from_start ? "that start" : "a Tutte embedding") + " with the injectivity safeguard");
  summary->initialization = from_start ? "lscm_safeguard" : "tutte_safeguard";
  last.iterations = iterations;
  *run = last;
  *z = zs;
  return Status::Ok();
}

}  // namespace unfold::internal
