// CHOLMOD's settings for every factorisation (cholmod_settings.h).
#include "minimize/cholmod_settings.h"

#include <cholmod.h>

namespace unfold::internal {

// CHOLMOD's settings for every factorisation here: no messages (failures are reported through
// info()), and the simplicial or supernodal method by the flops per entry of L (CHOLMOD_AUTO,
// supernodal from 40): the supernodal set-up dominated on small systems (the default preset,
// in one process, best of 50: cat_head 5.50 -> 4.37 ms; camel_b's safeguard stages, best of 5,
// 474 -> 344 ms; snail, woody, grid unchanged). The simplicial factor is turned into LL^T
// (final_ll): CHOLMOD's simplicial LDL^T accepts an indefinite matrix, which the full Newton
// steps must see as a failed factorisation (EnergyGradient.CholmodReportsIndefinite).
void configure_cholmod(cholmod_common_struct* common) {
  common->print = 0;
  common->supernodal = CHOLMOD_AUTO;
  common->final_ll = 1;
}

}  // namespace unfold::internal
