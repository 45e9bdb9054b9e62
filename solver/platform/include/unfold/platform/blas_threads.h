// The BLAS under CHOLMOD, seen from threads that solve side by side (unfold-server's solver
// pool, the `unfold` CLI's chart tasks). Debian's openblas-serial (0.3.21, built
// without USE_LOCKING) is not safe for calls from several threads at once: concurrent supernodal
// factorisations then give wrong results (measured: 4 of 20 concurrent jobs on woody.obj differed
// from the CLI's). OpenBLAS built with threads (openblas-pthread, openblas-openmp) and reference
// BLAS are. unfold-server and unfold link openblas-pthread when it is installed
// (solver/platform/CMakeLists.txt), so the check below normally finds a thread-safe BLAS; each
// solve then uses one BLAS thread, the solving threads being the parallelism.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace unfold::platform {

struct BlasInfo {
  std::string name;          // "openblas-pthread", "openblas-serial", "openblas-openmp", "other"
  bool thread_safe = false;  // concurrent calls from several threads are safe
  std::string config;        // openblas_get_config(), when OpenBLAS
  nlohmann::json ToJson() const;
};

// Detects the loaded BLAS and, for a threaded OpenBLAS, sets one BLAS thread per call (the
// solver threads run solves side by side); runs OpenMP regions (CHOLMOD's) on the calling thread.
// Call once at start, before any solve.
BlasInfo configure_blas();

// In each solver thread before its first solve: no OpenMP team (CHOLMOD's OpenMP regions on
// the calling thread), so N workers use N cores, not N x 4 threads.
void configure_solver_thread();

}  // namespace unfold::platform
