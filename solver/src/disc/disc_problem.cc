// Constraints and energy blocks of one disc parameterization, see disc_problem.h.
#include "disc/disc_problem.h"

#include <cmath>
#include <set>
#include <string>

#include "start/initialization.h"

namespace unfold::internal {

Eigen::VectorXd CoordinateSetup::apply(const std::vector<cplx>& z0, LeastSquaresProblem* p) const {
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

StatusOr<DiscSetup> make_disc_setup(const PolygonMesh& input, const ParameterizeOptions& options, const DiscMesh& mesh,
                                    const ConformalStructure& cs, StructureKind kind, bool digital) {
  DiscSetup s(input, options, mesh, cs);
  s.digital = digital;
  const EnergyWeights& w = options.weights;
  s.metric = w.area > 0 || w.edge_length > 0 || w.boundary_length > 0;
  s.scale_fixed = s.metric || w.circle > 0;
  s.nv = mesh.num_vertices();
  s.nb = static_cast<int>(mesh.boundary.size());
  s.on_boundary.assign(s.nv, 0);
  for (int v : mesh.boundary) s.on_boundary[v] = 1;

  // Pins, in compact indices.
  for (std::size_t k = 0; k < options.pins.size(); ++k) {
    const Pin& pin = options.pins[k];
    const std::string name = "pins[" + std::to_string(k) + "].vertex";
    if (pin.vertex >= static_cast<int>(input.num_vertices()))
      return InvalidArgument(name + ": vertex " + std::to_string(pin.vertex) + " does not exist (the mesh has " +
                             std::to_string(input.num_vertices()) + ")");
    const int c = mesh.from_input[pin.vertex];
    if (c < 0) return InvalidArgument(name + ": vertex " + std::to_string(pin.vertex) + " is not used by any face");
    if (options.boundary == BoundaryMode::kFixedCircle && s.on_boundary[c])
      return InvalidArgument(name + ": boundary vertex " + std::to_string(pin.vertex) +
                             " cannot be pinned with boundary fixed_circle");
    s.pins.emplace_back(c, cplx(pin.uv[0], pin.uv[1]));
  }
  s.midpoint = kind == StructureKind::kDual && options.boundary_dual == BoundaryDual::kMidpoint;
  if (kind == StructureKind::kDual && options.boundary == BoundaryMode::kFree && !s.midpoint && !s.metric &&
      w.boundary_angle == 0 && w.circle == 0)
    return InvalidArgument(
        "weights: with a free boundary and free boundary dual points, the conformal term alone is rank-deficient "
        "(method.md §3): add boundary_length, boundary_angle, area or edge_length, or set boundary_dual_points to "
        "midpoint (preset lscm)");
  return s;
}

void add_boundary_facts(DiscSetup* s) {
  const DiscMesh& mesh = s->mesh;
  s->area3d = s->cs.mean_face_area * mesh.num_faces();
  // Scale-free energies with a free boundary and no pins: two boundary points far apart are
  // pinned (as LSCM does); the result is then scaled to the 3D area.
  s->far_pair = far_boundary_pair(mesh);
  s->auto_pins = {mesh.boundary[s->far_pair.first], mesh.boundary[s->far_pair.second]};
  s->use_auto_pins = s->options.boundary == BoundaryMode::kFree && !s->scale_fixed && s->pins.size() < 2;
  const double radius =
      (s->options.boundary != BoundaryMode::kRiemann && s->metric) ? std::sqrt(s->area3d / M_PI) : 1.0;
  s->circle = circle_boundary(mesh, radius);
}

namespace {

// A metric energy wants the 3D scale: start with the UV area equal to the 3D area.
void match_area(const DiscSetup& s, std::vector<cplx>* layout) {
  if (!(s.metric && s.options.boundary == BoundaryMode::kFree && s.pins.empty())) return;
  const double a = uv_area(s.mesh, *layout);
  if (a > 0) {
    const double sc = std::sqrt(s.area3d / a);
    for (auto& zz : *layout) zz *= sc;
  }
}

// Free boundary: the pins, else the automatic pins (scale-free energies), else the rigid motion.
void fix_free_boundary_gauge(const DiscSetup& s, std::vector<cplx>& layout, CoordinateSetup* setup) {
  const auto& pins = s.pins;
  if (pins.size() >= 2) {
    for (const auto& [v, zz] : pins) setup->fix(v, zz);
  } else if (s.use_auto_pins) {
    // Conformal terms alone are scale invariant: fix two points (as LSCM does).
    const int a = pins.empty() ? s.auto_pins.first : pins[0].first;
    int b = s.auto_pins.second;
    if (b == a) b = s.auto_pins.first;
    setup->fix(a, layout[a]);
    setup->fix(b, layout[b]);
  } else if (pins.size() == 1) {
    setup->fix(pins[0].first, pins[0].second);
  } else {
    // Rigid motion: one boundary point and the direction of the next boundary edge.
    const int a = s.mesh.boundary[0], b = s.mesh.boundary[1];
    const cplx d = layout[b] - layout[a];
    const cplx rot = std::abs(d) > 0 ? std::conj(d) / std::abs(d) : cplx(1, 0);
    const cplx origin = layout[a];
    for (auto& zz : layout) zz = (zz - origin) * rot;
    setup->fix(a, layout[a]);
    setup->fix_coord(2 * b + 1, layout[b].imag());
  }
}

// Riemann boundary: two boundary points fixed on the circle as far apart as possible (by arc
// length), or the two pins.
Status fix_riemann_pair(const DiscSetup& s, std::vector<cplx>& layout, CoordinateSetup* setup) {
  std::vector<std::pair<int, cplx>> fixed = s.pins;
  if (fixed.empty()) {
    int half = 0;
    double best = 1e300;
    for (int k = 0; k < s.nb; ++k) {
      const double d = std::abs(std::abs(std::arg(s.circle[k])) - M_PI);
      if (d < best) { best = d; half = k; }
    }
    fixed.emplace_back(s.mesh.boundary[0], s.circle[0]);
    fixed.emplace_back(s.mesh.boundary[half], s.circle[half]);
  } else if (fixed.size() == 1) {
    return InvalidArgument("pins: boundary riemann needs two pinned points (or none for the default pair)");
  }
  for (const auto& [v, zz] : fixed) { setup->fix(v, zz); layout[v] = zz; }
  return Status::Ok();
}

// Proposition 1 (iii): m_e at the midpoint of its edge's image, except the edge whose two ends
// are the two fixed points (the square case that is exactly LSCM).
void tie_edge_duals_to_midpoints(const DiscSetup& s, int fixed_edge_dual, CoordinateSetup* setup) {
  const ConformalStructure& cs = s.cs;
  std::set<int> fixed_primal;
  for (int v = 0; v < s.nv; ++v)
    if (setup->is_fixed(v)) fixed_primal.insert(v);
  for (int k = 0; k < cs.num_edge_duals; ++k) {
    const int u = cs.num_primal + cs.num_face_duals + k;
    const auto& e = cs.edge_dual_ends[k];
    if (u == fixed_edge_dual) continue;
    if (fixed_primal.size() == 2 && fixed_primal.count(e[0]) && fixed_primal.count(e[1])) continue;
    setup->tie_to_midpoint(u, e[0], e[1]);
  }
}

}  // namespace

StatusOr<Eigen::VectorXd> build_disc_problem(const DiscSetup& s, std::vector<cplx> layout,
                                             LeastSquaresProblem* problem, const std::vector<cplx>* duals) {
  const DiscMesh& mesh = s.mesh;
  const ConformalStructure& cs = s.cs;
  if (duals == nullptr) match_area(s, &layout);
  CoordinateSetup setup(cs.num_unknowns());
  int fixed_edge_dual = -1;
  for (const auto& [v, zz] : s.pins) layout[v] = zz;  // pins start where they end
  switch (s.options.boundary) {
    case BoundaryMode::kFree:
      fix_free_boundary_gauge(s, layout, &setup);
      break;
    case BoundaryMode::kRiemann:
      if (Status st = fix_riemann_pair(s, layout, &setup); !st.ok()) return st;
      break;
    case BoundaryMode::kFixedCircle:
      for (int k = 0; k < s.nb; ++k) { setup.fix(mesh.boundary[k], s.circle[k]); layout[mesh.boundary[k]] = s.circle[k]; }
      for (const auto& [v, zz] : s.pins) setup.fix(v, zz);
      if (cs.num_edge_duals > 0) fixed_edge_dual = cs.num_primal + cs.num_face_duals;
      break;
  }
  std::vector<cplx> z0 = extend_to_duals(mesh, cs, layout);
  if (duals != nullptr && duals->size() == z0.size())
    std::copy(duals->begin() + cs.num_primal, duals->end(), z0.begin() + cs.num_primal);
  if (fixed_edge_dual >= 0) setup.fix(fixed_edge_dual, z0[fixed_edge_dual]);
  if (s.midpoint) tie_edge_duals_to_midpoints(s, fixed_edge_dual, &setup);
  add_energy_blocks(cs, s.options.weights, [&](int u) { return setup.is_fixed(u); }, problem);
  problem->boundary_vertices = s.nb;
  if (cs.kind == StructureKind::kDual && cs.num_face_duals == mesh.num_faces() && mesh.face_size == 3) {
    problem->dual_prediction.assign(cs.num_unknowns(), {});
    for (int f = 0; f < cs.num_face_duals; ++f) {
      auto& d = problem->dual_prediction[cs.num_primal + f];
      d.n = 3;
      for (int k = 0; k < 3; ++k) {
        d.var[k] = mesh.corner(f, k);
        d.w[k] = cs.dual_barycentric[f][k];
      }
    }
    for (int k = 0; k < cs.num_edge_duals; ++k) {
      auto& d = problem->dual_prediction[cs.num_primal + cs.num_face_duals + k];
      d.n = 2;
      d.var = {cs.edge_dual_ends[k][0], cs.edge_dual_ends[k][1], 0};
      d.w = {0.5, 0.5, 0};
    }
  }
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 1; k + 1 < mesh.face_size; ++k)
      problem->flip_triangles.push_back({mesh.corner(f, 0), mesh.corner(f, k), mesh.corner(f, k + 1)});
  return setup.apply(z0, problem);
}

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

}  // namespace unfold::internal
