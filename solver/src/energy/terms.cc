// The energy terms of method.md §5 that a problem is made of, with their normalisers: the list
// of terms. A new term is its residual type (one header, see residuals.h), its Term and weight,
// and one line here.
#include "energy/problem.h"
#include "energy/residuals.h"

namespace unfold::internal {

// Energy blocks for the weights in `w` (zero weights add nothing), in this order.
void add_energy_blocks(const ConformalStructure& cs, const EnergyWeights& w,
                       const std::function<bool(int)>& is_fixed, LeastSquaresProblem* p) {
  p->num_unknowns = cs.num_unknowns();
  add_conformal_term(cs, w.conformal, p);
  add_boundary_angle_term(cs, w.boundary_angle, p);
  add_area_term(cs, w.area, p);
  add_circle_term(cs, w.circle, is_fixed, p);
  add_boundary_length_term(cs, w.boundary_length, p);
  add_edge_length_term(cs, w.edge_length, p);
}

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

}  // namespace unfold::internal
