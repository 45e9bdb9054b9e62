#include "unfold/platform/blas_threads.h"

// Weak: resolved at load time against whichever OpenBLAS / OpenMP runtime CHOLMOD pulled in; null
// when there is none (reference BLAS, no OpenMP).
extern "C" {
int openblas_get_parallel(void) __attribute__((weak));
void openblas_set_num_threads(int) __attribute__((weak));
char* openblas_get_config(void) __attribute__((weak));
void omp_set_num_threads(int) __attribute__((weak));
}

namespace unfold::platform {

nlohmann::json BlasInfo::ToJson() const {
  return {{"blas", name}, {"thread_safe", thread_safe}, {"config", config}};
}

BlasInfo configure_blas() {
  BlasInfo info;
  if (openblas_get_parallel == nullptr) {
    // Not OpenBLAS: reference BLAS and the others keep no shared state between calls.
    info.name = "other";
    info.thread_safe = true;
    return info;
  }
  if (openblas_get_config != nullptr) info.config = openblas_get_config();
  switch (openblas_get_parallel()) {
    case 0:
      info.name = "openblas-serial";
      info.thread_safe = false;
      break;
    case 1:
      info.name = "openblas-pthread";
      info.thread_safe = true;
      break;
    default:
      info.name = "openblas-openmp";
      info.thread_safe = true;
      break;
  }
  if (info.thread_safe && openblas_set_num_threads != nullptr) openblas_set_num_threads(1);
  return info;
}

void configure_solver_thread() {
  if (omp_set_num_threads != nullptr) omp_set_num_threads(1);
}

}  // namespace unfold::platform
