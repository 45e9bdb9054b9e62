// Every residual type of the problem, behind one dispatch: the value and gradient rows of a
// block, its energy, and, for the quadratic residuals (A, C, L, L'), their constant second
// derivatives, over the real coordinates (Re z_var0, Im z_var0, Re z_var1, ...) or as a
// Hermitian form over the block's complex unknowns. A residual type is one header (linear.h,
// area.h, circle.h, length.h, barrier.h) plus its line in visit_block.
#pragma once

#include <type_traits>
#include <vector>

#include "energy/area.h"
#include "energy/barrier.h"
#include "energy/circle.h"
#include "energy/length.h"
#include "energy/linear.h"
#include "energy/problem.h"

namespace unfold::internal {

// f(Kind{}) for the residual type of block b: the list of residual types.
template <typename F>
decltype(auto) visit_block(const Block& b, const F& f) {
  switch (b.type) {
    case BlockType::kLinear: return f(LinearBlocks{});
    case BlockType::kArea: return f(AreaBlocks{});
    case BlockType::kCircle: return f(CircleBlocks{});
    case BlockType::kLength: return f(LengthBlocks{});
    case BlockType::kBarrier: return f(BarrierBlocks{});
  }
  return decltype(f(LinearBlocks{}))();
}

// Residual rows of a block of p and their gradients w.r.t. the block's real coordinates.
// Returns the number of rows (1 or 2).
inline int eval_block(const LeastSquaresProblem& p, const Block& b, const std::vector<cplx>& z,
                      double r[2], double g[2][8]) {
  return visit_block(b, [&](auto kind) {
    using Kind = decltype(kind);
    if constexpr (std::is_same_v<Kind, LinearBlocks>)
      return Kind::eval(b, p.coefs[b.coef], z, r, g);
    else
      return Kind::eval(b, z, r, g);
  });
}

// The squared residuals of a block of p, unscaled.
inline double block_energy(const LeastSquaresProblem& p, const Block& b,
                           const std::vector<cplx>& z) {
  return visit_block(b, [&](auto kind) {
    using Kind = decltype(kind);
    if constexpr (std::is_same_v<Kind, LinearBlocks>)
      return Kind::energy(b, p.coefs[b.coef], z);
    else
      return Kind::energy(b, z);
  });
}

inline bool has_second_derivatives(BlockType t) {
  Block b;
  b.type = t;
  return visit_block(b, [](auto kind) { return decltype(kind)::kHasSecondDerivatives; });
}

// The blocks whose residual is a quadratic polynomial of z (A, C, L, L'): their second
// derivatives are constant, so the exact Hessian of E is J^T J plus sum_rows s r nabla^2 r
// (full Newton), where Gauss-Newton keeps only J^T J. Visits the non-zero entries of
// nabla^2 r over the block's real coordinates, upper and lower alike: f(c1, c2, value).
template <typename F>
void for_each_second_derivative(const Block& b, const F& f) {
  visit_block(b, [&](auto kind) { decltype(kind)::second_derivatives(f); });
}

// The same second-order term as a Hermitian form over the block's complex unknowns:
// 1/2 dx^T nabla^2 r dx = dz^H M dz, f(k, l, M_kl) for every non-zero entry (both triangles).
template <typename F>
void for_each_hermitian_second_derivative(const Block& b, const F& f) {
  visit_block(b, [&](auto kind) { decltype(kind)::hermitian_second_derivatives(f); });
}

}  // namespace unfold::internal
