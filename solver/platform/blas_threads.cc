#include "unfold/platform/blas_threads.h"

// Weak: resolved at load time against whichever OpenBLAS / OpenMP runtime CHOLMOD pulled in; null
// when there is none (reference BLAS, no OpenMP).
extern "C" {
int openblas_get_parallel(void) __attribute__((weak));
void openblas_set_num_threads(int) __attribute__((weak));
char* openblas_get_config(void) __attribute__((weak));
void omp_set_num_threads(int) __attribute__((weak));
void omp_set_max_active_levels(int) __attribute__((weak));
}

namespace unfold::platform {

nlohmann::json BlasInfo::ToJson() const {
  return {{"blas", name}, {"thread_safe", thread_safe}, {"config", config}};
}

// CHOLMOD's supernodal factorisation (Debian's SuiteSparse 5.12) opens its OpenMP regions with
// num_threads(CHOLMOD_OMP_NUM_THREADS), a constant 4 compiled in, which omp_set_num_threads
// does not lower: every solve ran a team of 4 threads on this 2-core machine, per solving
// thread, handing each supernode's assembly to them and back (105k voluntary context switches
// and 3.4 s of system time in the lscm preset on the 1M disc of bench/large_meshes.sh). No active
// parallel level at all (max-active-levels 0, process-wide) runs every region on the calling
// thread, with the same results (the 1M disc's output compared with cmp): 10.2 -> 7.7 s wall,
// system time 3.4 -> 2.3 s (docs/benchmarks.md, Large meshes).
void serial_openmp() {
  if (omp_set_max_active_levels != nullptr) omp_set_max_active_levels(0);
  if (omp_set_num_threads != nullptr) omp_set_num_threads(1);
}

BlasInfo configure_blas() {
  serial_openmp();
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

void configure_solver_thread() { serial_openmp(); }

}  // namespace unfold::platform
