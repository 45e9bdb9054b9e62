// The flip barrier (the step bound of Smith & Schaefer 2015): every step of the minimisers is
// cut so that no UV triangle changes orientation, and, where the problem has a boundary loop,
// so that the boundary does not cross itself.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "energy/problem.h"

namespace unfold::internal {

// Linear part of the coordinate map: dz for a step dx.
void step_to_dz(const LeastSquaresProblem& p, const Eigen::VectorXd& dx, std::vector<cplx>* dz);

// Largest step fraction in (0, 1] that keeps every flip triangle positively oriented
// (0.8 of the first root of its signed area along the step).
double flip_free_step(const LeastSquaresProblem& p, const std::vector<cplx>& z, const std::vector<cplx>& dz);

// True when the closed polyline z[loop[0]], z[loop[1]], ... crosses itself.
bool polyline_self_intersects(const std::vector<cplx>& z, const std::vector<int>& loop);

// Number of flip_triangles with non-positive signed area.
int count_flips(const LeastSquaresProblem& problem, const std::vector<cplx>& z);

}  // namespace unfold::internal
