// glibc malloc, seen from a process that solves one mesh after another (unfold-server's solver
// pool, the `unfold` CLI's factorisations and charts). By default glibc hands blocks from
// 128 KiB up (its dynamic threshold rises to 32 MiB as they are freed) straight to mmap, and
// gives the top of a heap back to the kernel once 2x that threshold is free. A solve then
// allocates its sparse factors, CHOLMOD workspaces and Eigen vectors, frees them, and the
// next solve page-faults on the same amounts again: on the shared VMs here page faults were
// 16-18% of a warm solve's profile (perf), and in one process the default preset took
// 67-75 -> 42 ms on hemisphere.obj, 5.6 -> 3.5 ms on cat_head.obj, 951 -> 789 ms on face.obj
// (bench/unfold_parameterize without and with --tune-allocator).
// configure_allocator() keeps blocks below 32 MiB in the heaps and lets a heap keep up to
// 128 MiB of free memory at its top before trimming: between jobs a worker's arena holds at most
// that much free memory beyond what fragmentation pins, and blocks of 32 MiB and more (factors
// of meshes past ~500k faces) still come from mmap and go back at once.
#pragma once

#include <cstddef>

#include <nlohmann/json.hpp>

namespace unfold::platform {

struct AllocatorInfo {
  bool applied = false;            // false: not glibc malloc (e.g. a sanitizer's), or left to GLIBC_TUNABLES
  std::size_t mmap_threshold = 0;  // bytes; 0 when not applied
  std::size_t trim_threshold = 0;
  nlohmann::json ToJson() const;
};

// Sets the thresholds above (mallopt), unless GLIBC_TUNABLES already sets a glibc.malloc
// threshold, which then wins. Call once at start, before the threads that allocate.
AllocatorInfo configure_allocator();

}  // namespace unfold::platform
