// Start layouts of one disc parameterization, see start_layout.h.
#include "disc/start_layout.h"

#include "minimize/minimize.h"
#include "minimize/telescoped.h"
#include "start/initialization.h"

namespace unfold::internal {
namespace {

// Resolves Initialization::kAuto. Linear energies (H, B) are solved exactly whatever the start:
// no start layout needed. Digital surfaces start from the circle (§4.1: H of the digital
// structure with the boundary fixed), not from LSCM, which would see the raw staircase.
Initialization resolve_initialization(const DiscSetup& s) {
  const EnergyWeights& w = s.options.weights;
  Initialization init = s.options.solver.initialization;
  const bool linear_energy = !s.metric && w.circle == 0;
  if (init == Initialization::kAuto)
    init = linear_energy ? Initialization::kNone
           : s.options.boundary == BoundaryMode::kFree && !s.digital ? Initialization::kLscm : Initialization::kCircle;
  return init;
}

// §4.1: boundary on the circle by arc length, interior at 0, then (§4.2 step 1) H with that
// boundary fixed: one linear solve.
StatusOr<std::vector<cplx>> circle_start(const DiscSetup& s) {
  const DiscMesh& mesh = s.mesh;
  const ConformalStructure& cs = s.cs;
  std::vector<cplx> uv(s.nv, 0.0);
  for (int k = 0; k < s.nb; ++k) uv[mesh.boundary[k]] = s.circle[k];
  CoordinateSetup step1(cs.num_unknowns());
  for (int k = 0; k < s.nb; ++k) step1.fix(mesh.boundary[k], s.circle[k]);
  for (const auto& [v, z] : s.pins)
    if (!s.on_boundary[v]) step1.fix(v, z);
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
  uv.assign(z1.begin(), z1.begin() + s.nv);
  return uv;
}

}  // namespace

StatusOr<std::vector<cplx>> start_layout(const DiscSetup& s, std::string* name) {
  const DiscMesh& mesh = s.mesh;
  const Initialization init = resolve_initialization(s);
  if (init == Initialization::kNone) {
    std::vector<cplx> uv(s.nv, 0.0);
    const double d = (mesh.X[s.auto_pins.first] - mesh.X[s.auto_pins.second]).norm();
    uv[s.auto_pins.second] = d;
    *name = "none";
    return uv;
  }
  if (init == Initialization::kLscm) {
    int a = s.auto_pins.first, b = s.auto_pins.second;
    if (s.pins.size() >= 2) { a = s.pins[0].first; b = s.pins[1].first; }
    auto l = lscm_layout(mesh, a, b);
    if (!l.ok()) return l.status();
    *name = "lscm";
    return *l;
  }
  if (init == Initialization::kTutte) {
    auto tl = tutte_layout(mesh, s.circle);
    if (!tl.ok()) return tl.status();
    *name = "tutte";
    return *tl;
  }
  auto uv = circle_start(s);
  if (uv.ok()) *name = "circle";
  return uv;
}

}  // namespace unfold::internal
