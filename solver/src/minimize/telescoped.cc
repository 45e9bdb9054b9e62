#include "minimize/telescoped.h"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include "minimize/cholmod_settings.h"
#include "trace.h"

namespace unfold::internal {
namespace {

// Below this many complex unknowns the primal system is factorised by Eigen's simplicial LL^H:
// CHOLMOD's supernodal set-up costs more than the factorisation there (the lscm preset, best of
// 5: grid.off 1.30 -> 0.78 ms, cat_head 1.36 -> 0.78 ms, woody 4.6 -> 3.8 ms; CGAL LSCM 1.0, 0.8,
// 5.1 ms in the README's table; best of 3 up to 6k vertices: alligator 22.3 -> 19.9 ms, maze
// 26.0 -> 23.2 ms; face.obj, 17k vertices, 155 -> 159 ms: CHOLMOD there).
constexpr int kSimplicialMaxUnknowns = 8000;

// From this many dual-point unknowns (real) on, CHOLMOD's supernodal Cholesky solves the dual
// points instead of Eigen's simplicial LDL^T (the numbers at the solve). Real systems stay
// simplicial longer than the complex primal one; below it, every disc of ../shared/meshes/disk
// (at most 52k faces) keeps the solver it had.
constexpr int kDualCholmodMinUnknowns = 50000;

enum class Kind { kFixed, kFree, kTied, kOther };

Kind kind_of(const LeastSquaresProblem& p, int u) {
  if (p.unknown_kind.empty()) return Kind::kOther;
  switch (p.unknown_kind[u]) {
    case LeastSquaresProblem::UnknownKind::kFree:
      return Kind::kFree;
    case LeastSquaresProblem::UnknownKind::kFixed:
      return Kind::kFixed;
    case LeastSquaresProblem::UnknownKind::kTied:
      return Kind::kTied;
    case LeastSquaresProblem::UnknownKind::kPartlyFixed:
      return Kind::kOther;
  }
  return Kind::kOther;
}

// A fixed unknown's value: its coordinates' constants, or `layout`'s value when given (a layout
// of the problem: to_z gives a fixed coordinate its constant exactly).
cplx fixed_value(const LeastSquaresProblem& p, const std::vector<cplx>* layout, int u) {
  if (layout) return (*layout)[u];
  return {p.coords[2 * u].constant, p.coords[2 * u + 1].constant};
}

// The fallback: the unknown dual points (known[u] == 0) by least squares on H with the primal
// vertices and the known dual points fixed, a real graph Laplacian on the dual graph factorised
// (1M real unknowns at 1M faces). Used only where integrate_dual_points gives up.
Status least_squares_dual_points(const DiscMesh& mesh, const ConformalStructure& cs,
                                 const std::vector<char>& known, std::vector<cplx>* zp) {
  const int nv = cs.num_primal;
  std::vector<int> col(cs.num_unknowns(), -1);
  int nd = 0;
  for (int u = nv; u < cs.num_unknowns(); ++u)
    if (!known[u]) col[u] = nd++;
  if (nd > 0) {
    TraceTimer trace("telescoped duals");
    std::vector<Eigen::Triplet<double>> at;
    Eigen::VectorXcd atb = Eigen::VectorXcd::Zero(nd);
    for (std::size_t e = 0; e < mesh.edges.size(); ++e) {
      const MeshEdge& me = mesh.edges[e];
      const int plus = nv + me.left,
                minus = me.right >= 0 ? nv + me.right : cs.edge_dual_of_edge[e];
      // Residual z_plus - z_minus - t = 0 with t = rho (z_j - z_i).
      cplx b = cs.edge_rho[e] * ((*zp)[me.j] - (*zp)[me.i]);
      if (col[plus] < 0) b -= (*zp)[plus];
      if (col[minus] < 0) b += (*zp)[minus];
      const int cp = col[plus], cm = col[minus];
      if (cp >= 0) {
        at.emplace_back(cp, cp, 1.0);
        atb[cp] += b;
      }
      if (cm >= 0) {
        at.emplace_back(cm, cm, 1.0);
        atb[cm] -= b;
      }
      if (cp >= 0 && cm >= 0) {
        at.emplace_back(cp, cm, -1.0);
        at.emplace_back(cm, cp, -1.0);
      }
    }
    Eigen::SparseMatrix<double> L(nd, nd);
    {
      TraceTimer t1("duals assemble");
      L.setFromTriplets(at.begin(), at.end());
    }
    Eigen::MatrixXd b(nd, 2), sol;
    b.col(0) = atb.real();
    b.col(1) = atb.imag();
    // Large systems: CHOLMOD's Cholesky factorisation (supernodal, BLAS; its default AMD
    // ordering: METIS and NESDIS cost more in the analysis than they saved, and a semi-definite
    // L, which it reports, goes to the LDL^T below). The 1M-face bumpy disc of
    // bench/large_meshes.sh, 1M dual unknowns: 1.7-2x faster than Eigen's simplicial LDL^T
    // (UNFOLD_TRACE's "telescoped duals", alternating runs on a loaded machine: 15.3 / 18.3 s ->
    // 7.8 / 10.8 s), the layout's bytes unchanged (the dual points do not enter it, only the
    // energy). Small systems, and the fallback: Eigen's simplicial LDL^T, both columns at once.
    bool solved = false;
    if (nd >= kDualCholmodMinUnknowns) {
      Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Upper> llt;
      configure_cholmod(&llt.cholmod());
      {
        TraceTimer t1("duals analyze");
        llt.analyzePattern(L);
      }
      {
        TraceTimer t1("duals factorize");
        llt.factorize(L);
      }
      if (trace_enabled())
        std::fprintf(stderr, "[unfold] duals n %d nnz(L) %.0f flops %.3g\n", nd, llt.cholmod().lnz,
                     llt.cholmod().fl);
      if (llt.info() == Eigen::Success) {
        TraceTimer t1("duals solve");
        sol = llt.solve(b);
        solved = sol.allFinite();
      }
    }
    if (!solved) {
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(L);
      if (ldlt.info() != Eigen::Success) return SolverFailed("the dual-point system is singular");
      sol = ldlt.solve(b);
    }
    for (int u = nv; u < cs.num_unknowns(); ++u)
      if (col[u] >= 0) (*zp)[u] = cplx(sol(col[u], 0), sol(col[u], 1));
  }
  return Status::Ok();
}

// H's dual graph (method.md §4): a node per dual unknown (face duals nv + f, boundary-edge duals)
// and an edge per mesh edge e, from `minus` (the right face, or the boundary edge's dual point)
// to `plus` (the left face); H's residual there is z_plus - z_minus - rho_e (z_j - z_i).
struct DualEdge {
  int plus, minus;
};

DualEdge dual_edge(const DiscMesh& mesh, const ConformalStructure& cs, std::size_t e) {
  const MeshEdge& me = mesh.edges[e];
  return {cs.num_primal + me.left,
          me.right >= 0 ? cs.num_primal + me.right : cs.edge_dual_of_edge[e]};
}

// Solves (D - W) psi = r for the unit-weight graph Laplacian of the mesh edges, psi = 0 at
// vertex 0 (r sums to zero up to rounding: the dropped equation). Eigen's simplicial LL^T below
// kSimplicialMaxUnknowns, CHOLMOD's supernodal one above; false when it fails.
bool solve_edge_graph_laplacian(const DiscMesh& mesh, int nv, const std::vector<cplx>& r,
                                std::vector<cplx>* psi) {
  const int n = nv - 1;  // unknowns: vertices 1 .. nv-1
  psi->assign(nv, 0.0);
  if (n <= 0) return true;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(3 * mesh.edges.size());
  for (const MeshEdge& me : mesh.edges) {
    const int a = me.i - 1, b = me.j - 1;
    if (a >= 0) trip.emplace_back(a, a, 1.0);
    if (b >= 0) trip.emplace_back(b, b, 1.0);
    if (a >= 0 && b >= 0) trip.emplace_back(std::min(a, b), std::max(a, b), -1.0);
  }
  Eigen::SparseMatrix<double> L(n, n);
  L.setFromTriplets(trip.begin(), trip.end());
  Eigen::MatrixXd b(n, 2), sol;
  for (int v = 1; v < nv; ++v) b.row(v - 1) << r[v].real(), r[v].imag();
  auto factor_and_solve = [&](auto& llt) {
    {
      TraceTimer t1("potential analyze");
      llt.analyzePattern(L);
    }
    {
      TraceTimer t1("potential factorize");
      llt.factorize(L);
    }
    if (llt.info() != Eigen::Success) return false;
    TraceTimer t1("potential solve");
    sol = llt.solve(b);
    return sol.allFinite();
  };
  bool ok = false;
  if (n < kSimplicialMaxUnknowns) {
    Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Upper> llt;
    ok = factor_and_solve(llt);
  } else {
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Upper> llt;
    configure_cholmod(&llt.cholmod());
    ok = factor_and_solve(llt);
    if (trace_enabled())
      std::fprintf(stderr, "[unfold] potential n %d nnz(L) %.0f flops %.3g\n", n, llt.cholmod().lnz,
                   llt.cholmod().fl);
  }
  if (!ok) return false;
  for (int v = 1; v < nv; ++v) (*psi)[v] = cplx(sol(v - 1, 0), sol(v - 1, 1));
  return true;
}

// The unknown dual points (known[u] == 0) that minimise H with the primal vertices and the known
// dual points fixed, without factorising the dual graph's Laplacian (1M real unknowns at 1M
// faces, 4-5 s there). Around primal vertex i, H's residuals r_e of the edges at i sum (with the
// edges' orientation, s_e = +1 when e leaves i) to
//   sum_e s_e r_e = -R_i,   R_i = sum_j rho_ij (z_j - z_i) + m_next(i) - m_prev(i),
// the residual of i's telescoped equation (zero where the primal solve holds it). The least-squares
// residuals are those orthogonal to the dual points' directions: zero divergence at every face,
// on a planar dual graph the gradient r_e = psi_j - psi_i of a potential on the primal vertices,
// which the sums above make the solution of (D - W) psi = R, the unit-weight graph Laplacian of
// the primal mesh (half the unknowns of the dual one, real). The dual points then follow exactly
// by integrating z_plus - z_minus = rho_e (z_j - z_i) + psi_j - psi_i along a breadth-first
// spanning forest of the dual graph grown from the known dual points (their values fix the free
// constant, as the least-squares system does; a shallow tree keeps the rounding that accumulates
// along its paths small). Where R = 0 (Proposition 1 (ii), or (iii) with the pins at the ends of
// one boundary edge, whose free dual point absorbs both pins' residuals) psi = 0 and H = 0: no
// solve at all. The potential is used only where no boundary-edge dual point is free (then no
// residual is forced to zero and every psi is admissible); elsewhere, or when the integration
// does not close (disconnected, nothing known, rounding), false and the caller solves by least
// squares.
bool integrate_dual_points(const DiscMesh& mesh, const ConformalStructure& cs,
                           const std::vector<char>& known, std::vector<cplx>* zp) {
  std::vector<cplx>& z = *zp;
  const int nv = cs.num_primal, nu = cs.num_unknowns(), nd = nu - nv;
  const std::size_t ne = mesh.edges.size();
  if (nd <= 0) return true;
  TraceTimer trace("telescoped duals");
  std::vector<DualEdge> de(ne);
  std::vector<cplx> target(ne);
  double target_max = 0;
  for (std::size_t e = 0; e < ne; ++e) {
    de[e] = dual_edge(mesh, cs, e);
    if (de[e].plus < nv || de[e].minus < nv) return false;  // no dual point on one side
    target[e] = cs.edge_rho[e] * (z[mesh.edges[e].j] - z[mesh.edges[e].i]);
    target_max = std::max(target_max, std::abs(target[e]));
  }
  // Incidence of the dual nodes (CSR) and the breadth-first forest from the known nodes, as the
  // order in which its edges reach new nodes.
  std::vector<int> first(nd + 1, 0), incident(2 * ne);
  for (const DualEdge& d : de) {
    ++first[d.plus - nv + 1];
    ++first[d.minus - nv + 1];
  }
  for (int u = 0; u < nd; ++u) first[u + 1] += first[u];
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (std::size_t e = 0; e < ne; ++e) {
      incident[fill[de[e].plus - nv]++] = static_cast<int>(e);
      incident[fill[de[e].minus - nv]++] = static_cast<int>(e);
    }
  }
  std::vector<char> reached(nd, 0);
  std::vector<int> queue;
  queue.reserve(nd);
  bool free_edge_dual = false;
  for (int u = nv; u < nu; ++u) {
    if (known[u]) {
      reached[u - nv] = 1;
      queue.push_back(u);
    } else if (u >= nv + cs.num_face_duals) {
      free_edge_dual = true;
    }
  }
  if (queue.empty()) return false;  // nothing fixes the constant
  std::vector<int> tree;            // edges in the order they reach a new node
  tree.reserve(nd);
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const int u = queue[q];
    for (int k = first[u - nv]; k < first[u - nv + 1]; ++k) {
      const int e = incident[k];
      const int other = de[e].plus == u ? de[e].minus : de[e].plus;
      if (reached[other - nv]) continue;
      reached[other - nv] = 1;
      queue.push_back(other);
      tree.push_back(e);
    }
  }
  if (static_cast<int>(queue.size()) != nd) return false;  // a dual node out of reach
  auto integrate = [&](const std::vector<cplx>& t) {
    for (int e : tree) {
      const DualEdge& d = de[e];
      // The node the edge reached is the one not yet set: the tree's order sets the other first.
      if (reached[d.plus - nv] == 1)
        z[d.minus] = z[d.plus] - t[e];
      else
        z[d.plus] = z[d.minus] + t[e];
      reached[d.plus - nv] = reached[d.minus - nv] = 1;
    }
  };
  auto max_residual = [&](const std::vector<cplx>& t) {
    double r = 0;
    for (std::size_t e = 0; e < ne; ++e)
      r = std::max(r, std::abs(z[de[e].plus] - z[de[e].minus] - t[e]));
    return r;
  };
  auto reset_reached = [&] {
    for (int u = 0; u < nd; ++u) reached[u] = known[nv + u] ? 1 : 2;
  };
  // An exact integration closes to rounding: a largest residual of 7e-15 against targets up to
  // 3e-3 on the 1M disc of bench/large_meshes.sh (UNFOLD_TRACE), 2e-12 of them; the residual a
  // pinned vertex's star leaves is of the order of the targets (9e-7 there).
  const double tolerance = 1e-9 * target_max;
  reset_reached();
  integrate(target);
  const double closed = max_residual(target);
  if (trace_enabled())
    std::fprintf(stderr, "[unfold] duals integrated: max residual %.3g of target %.3g\n", closed,
                 target_max);
  if (closed <= tolerance) return true;
  if (free_edge_dual) return false;
  // Not closed: the pinned vertices' telescoped residuals R_i, the potential psi, and the
  // least-squares targets.
  std::vector<cplx> R(nv, 0.0), psi;
  for (std::size_t e = 0; e < ne; ++e) {
    const MeshEdge& me = mesh.edges[e];
    R[me.i] += target[e];
    R[me.j] -= target[e];
    if (me.right < 0) {
      const cplx m = z[de[e].minus];
      R[me.i] += m;
      R[me.j] -= m;
    }
  }
  {
    TraceTimer t1("duals potential");
    if (!solve_edge_graph_laplacian(mesh, nv, R, &psi)) return false;
  }
  for (std::size_t e = 0; e < ne; ++e) target[e] += psi[mesh.edges[e].j] - psi[mesh.edges[e].i];
  reset_reached();
  integrate(target);
  const double closed2 = max_residual(target);
  if (trace_enabled())
    std::fprintf(stderr, "[unfold] duals with potential: max residual %.3g\n", closed2);
  return closed2 <= tolerance;
}
}  // namespace

bool is_square_conformal_system(const DiscMesh& mesh, const ConformalStructure& cs,
                                const LeastSquaresProblem& p) {
  if (cs.kind != StructureKind::kDual || cs.num_edge_duals == 0) return false;
  for (int t = 0; t < kNumTerms; ++t)
    if ((t == kTermConformal) != (p.scale[t] != 0)) return false;
  std::vector<char> on_boundary(mesh.num_vertices(), 0);
  for (int v : mesh.boundary) on_boundary[v] = 1;
  int fixed_boundary = 0, fixed_interior = 0;
  for (int v = 0; v < cs.num_primal; ++v) {
    const Kind k = kind_of(p, v);
    if (k != Kind::kFixed && k != Kind::kFree) return false;
    if (k == Kind::kFixed) (on_boundary[v] ? fixed_boundary : fixed_interior)++;
  }
  for (int f = 0; f < cs.num_face_duals; ++f)
    if (kind_of(p, cs.num_primal + f) != Kind::kFree) return false;
  int fixed_duals = 0, free_duals = 0, tied_duals = 0;
  const int first = cs.num_primal + cs.num_face_duals;
  for (int k = 0; k < cs.num_edge_duals; ++k) {
    const Kind kd = kind_of(p, first + k);
    if (kd == Kind::kFixed)
      ++fixed_duals;
    else if (kd == Kind::kTied)
      ++tied_duals;
    else if (kd == Kind::kFree) {
      ++free_duals;
      const auto& e = cs.edge_dual_ends[k];
      if (kind_of(p, e[0]) != Kind::kFixed || kind_of(p, e[1]) != Kind::kFixed) {
        if (fixed_boundary != static_cast<int>(mesh.boundary.size())) return false;
      }
    } else {
      return false;
    }
  }
  if (fixed_interior != 0) return false;
  const bool all_fixed = fixed_boundary == static_cast<int>(mesh.boundary.size());
  if (all_fixed) return fixed_duals == 1 && tied_duals == 0;  // Proposition 1 (ii)
  // Proposition 1 (iii): two boundary vertices fixed, every other boundary-edge dual point at
  // its edge's midpoint (a free one may only join the two fixed vertices).
  return fixed_boundary == 2 && free_duals <= 1 && fixed_duals == 0;
}

bool solve_hermitian_system(const Eigen::SparseMatrix<cplx>& upper, const Eigen::VectorXcd& rhs,
                            Eigen::VectorXcd* x) {
  auto factor_and_solve = [&](auto& llt) {
    {
      TraceTimer t1("primal analyze");
      llt.analyzePattern(upper);
    }
    {
      TraceTimer t1("primal factorize");
      llt.factorize(upper);
    }
    if (llt.info() != Eigen::Success) return false;
    TraceTimer t1("primal solve");
    *x = llt.solve(rhs);
    return x->allFinite();
  };
  // Small systems: Eigen's simplicial factorisation, without the supernodal set-up.
  if (upper.rows() < kSimplicialMaxUnknowns) {
    Eigen::SimplicialLLT<Eigen::SparseMatrix<cplx>, Eigen::Upper> llt;
    return factor_and_solve(llt);
  }
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<cplx>, Eigen::Upper> llt;
  configure_cholmod(&llt.cholmod());
  const bool ok = factor_and_solve(llt);
  if (trace_enabled())
    std::fprintf(stderr, "[unfold] primal n %d nnz(L) %.0f flops %.3g\n",
                 static_cast<int>(upper.rows()), llt.cholmod().lnz, llt.cholmod().fl);
  return ok;
}

StatusOr<std::vector<cplx>> solve_square_conformal_system(const DiscMesh& mesh,
                                                          const ConformalStructure& cs,
                                                          const LeastSquaresProblem& p,
                                                          const std::vector<cplx>* layout) {
  if (layout && static_cast<int>(layout->size()) != cs.num_unknowns())
    return SolverFailed("internal: the telescoped system's layout has the wrong size");
  const int nv = cs.num_primal, first = cs.num_primal + cs.num_face_duals;
  std::vector<int> row(nv, -1);
  int n = 0;
  for (int v = 0; v < nv; ++v)
    if (kind_of(p, v) == Kind::kFree) row[v] = n++;
  std::vector<cplx> z(cs.num_unknowns(), 0.0);
  for (int v = 0; v < nv; ++v)
    if (row[v] < 0) z[v] = fixed_value(p, layout, v);
  using SpC = Eigen::SparseMatrix<cplx>;
  std::vector<Eigen::Triplet<cplx>> trip;
  Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(n);
  // Adds coef * z_u to the equation of vertex i (constants go to the right-hand side).
  auto add = [&](int i, int u, cplx coef) {
    if (row[i] < 0) return;
    if (row[u] >= 0)
      trip.emplace_back(row[i], row[u], coef);
    else
      rhs[row[i]] -= coef * z[u];
  };
  for (std::size_t e = 0; e < mesh.edges.size(); ++e) {
    const MeshEdge& me = mesh.edges[e];
    const cplx rho = cs.edge_rho[e];
    // sum_j rho_ij (z_j - z_i) at both ends.
    add(me.i, me.j, rho);
    add(me.i, me.i, -rho);
    add(me.j, me.i, rho);
    add(me.j, me.j, -rho);
    if (me.right >= 0) continue;
    // Boundary edge a -> b: + m_e in a's equation, - m_e in b's; m_e = (z_a + z_b) / 2 when tied.
    const int m = cs.edge_dual_of_edge[e];
    const Kind km = kind_of(p, m);
    for (auto [vert, sign] :
         {std::pair<int, double>{me.i, 1.0}, std::pair<int, double>{me.j, -1.0}}) {
      if (row[vert] < 0) continue;
      if (km == Kind::kTied) {
        add(vert, me.i, 0.5 * sign);
        add(vert, me.j, 0.5 * sign);
      } else if (km == Kind::kFixed) {
        rhs[row[vert]] -= sign * fixed_value(p, layout, m);
      } else {
        return SolverFailed("internal: a free boundary dual point touches a free vertex");
      }
    }
  }
  if (n > 0) {
    TraceTimer trace("telescoped primal");
    SpC A(n, n);
    {
      TraceTimer t1("primal assemble");
      A.setFromTriplets(trip.begin(), trip.end());
      // Before the factorisation, the run's peak of memory (144 MB of triplets at 1M faces).
      std::vector<Eigen::Triplet<cplx>>().swap(trip);
    }
    Eigen::VectorXcd x;
    // With circumcenters every rho is i w (w real, the cotan weights; up to rounding in the
    // hinge unfolding, about 1e-10 relative on face.obj): i A is then a real
    // symmetric positive semi-definite matrix plus an antisymmetric real part from the midpoints,
    // whose real 2n x 2n form is symmetric (the cotan Laplacian, or LSCM's E_D - A): a Cholesky
    // solve. Other dual points give a general complex matrix: sparse LU.
    // (Measured against the mean |rho|: an edge whose two opposite angles sum to pi, four
    // co-circular points, has rho = 0 up to rounding, real part included: snail.obj, alligator.)
    double mean_rho = 0;
    for (const cplx& r : cs.edge_rho) mean_rho += std::abs(r);
    mean_rho /= std::max<std::size_t>(cs.edge_rho.size(), 1);
    bool imaginary = true;
    for (const cplx& r : cs.edge_rho)
      imaginary = imaginary && std::abs(r.real()) <= 1e-8 * mean_rho;
    bool solved = false;
    if (imaginary) {
      // i A: real part symmetric, imaginary part antisymmetric, i.e. Hermitian: a complex
      // Cholesky factorisation of its upper triangle (half the work of the real 2n x 2n form).
      const SpC M = SpC((cplx(0, 1) * A).triangularView<Eigen::Upper>());
      // Guard against a numerically indefinite matrix: accept only a true solution.
      solved = solve_hermitian_system(M, cplx(0, 1) * rhs, &x) &&
               (A * x - rhs).norm() <= 1e-8 * (rhs.norm() + 1e-300);
      if (trace_enabled())
        std::fprintf(stderr, "[unfold] telescoped: Cholesky %s\n", solved ? "solved" : "failed");
    }
    if (!solved) {
      Eigen::SparseLU<SpC> lu;
      lu.compute(A);
      if (lu.info() != Eigen::Success)
        return SolverFailed("the telescoped conformal system is singular");
      x = lu.solve(rhs);
    }
    if (!x.allFinite())
      return SolverFailed("the telescoped conformal system produced non-finite values");
    for (int v = 0; v < nv; ++v)
      if (row[v] >= 0) z[v] = x[row[v]];
  }
  // Boundary-edge dual points that are tied or fixed are known now.
  std::vector<char> known(cs.num_unknowns(), 0);
  for (int v = 0; v < nv; ++v) known[v] = 1;
  for (int k = 0; k < cs.num_edge_duals; ++k) {
    const int m = first + k;
    const Kind km = kind_of(p, m);
    if (km == Kind::kTied) {
      z[m] = 0.5 * (z[cs.edge_dual_ends[k][0]] + z[cs.edge_dual_ends[k][1]]);
      known[m] = 1;
    } else if (km == Kind::kFixed) {
      z[m] = fixed_value(p, layout, m);
      known[m] = 1;
    }
  }
  // The dual points that are still unknown (face duals, free boundary-edge duals) minimise H
  // with the primal vertices fixed.
  if (integrate_dual_points(mesh, cs, known, &z)) return z;
  if (Status st = least_squares_dual_points(mesh, cs, known, &z); !st.ok()) return st;
  return z;
}

}  // namespace unfold::internal
