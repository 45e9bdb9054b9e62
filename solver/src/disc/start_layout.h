// Stage "start" of one disc parameterization (parameterize.cc): the starting layout of the
// primal vertices (method.md §4.1, §9): none for linear energies, the free-boundary LSCM, a
// Tutte embedding, or the paper's circle followed by H with that boundary fixed (§4.2 step 1).
#pragma once

#include <string>
#include <vector>

#include "disc/disc_problem.h"

namespace unfold::internal {

// The start layout for s.options.solver.initialization (auto resolved here); *name is its
// name as the summary reports it ("none", "lscm", "tutte", "circle").
StatusOr<std::vector<cplx>> start_layout(const DiscSetup& s, std::string* name);

}  // namespace unfold::internal
