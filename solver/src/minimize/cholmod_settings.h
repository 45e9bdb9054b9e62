// CHOLMOD's settings for every factorisation of the solver: no messages, the simplicial or
// supernodal method chosen by CHOLMOD (CHOLMOD_AUTO), and a simplicial factor turned into LL^T
// so that an indefinite matrix is reported (info() != Success), as the supernodal one does.
#pragma once

struct cholmod_common_struct;  // CHOLMOD's cholmod_common

namespace unfold::internal {

void configure_cholmod(cholmod_common_struct* common);

}  // namespace unfold::internal
