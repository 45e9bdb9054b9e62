// Stage "safeguard" of one disc parameterization (parameterize.cc), free boundary only: when
// the minimum of E flips a triangle or folds the boundary over itself, restart from an injective
// layout and minimise E plus a vanishing area barrier with steps that never flip a triangle nor
// cross the boundary (not a paper term: SLIM-like, Smith & Schaefer 2015's step bound).
#pragma once

#include <vector>

#include "disc/disc_problem.h"
#include "minimize/minimize.h"

namespace unfold::internal {

// True when z flips one of the problem's triangles or the disc's boundary crosses itself.
bool is_folded(const LeastSquaresProblem& problem, const std::vector<cplx>& z, const DiscMesh& mesh);

// The restart: from `start` (the start layout) when it is the LSCM one and was not folded, else
// from a Tutte embedding. Replaces *run (iterations and newton_from over all the runs) and *z,
// and says so in summary->notes and summary->initialization.
Status run_fold_safeguard(const DiscSetup& s, const std::vector<cplx>& start, bool start_folded,
                          const MinimizeOptions& mo, const ProgressCallback& progress, MinimizeResult* run,
                          std::vector<cplx>* z, Summary* summary);

}  // namespace unfold::internal
