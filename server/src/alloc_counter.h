// The memory a job takes, counted by the allocator rather than read off the process RSS (which
// every worker shares). unfold-server replaces malloc and its family with thin wrappers around
// glibc's own (__libc_malloc, ...; glibc supports replacing malloc this way), which keep, per
// thread, the bytes allocated and not yet freed (malloc_usable_size) and their high-water mark.
// A job's figure is the high-water mark on its worker thread above what that thread held when
// the job began; memory freed on another thread than it was allocated on (a result handed to a
// request thread) drifts the per-thread baselines but not a job's rise. Sanitizer builds keep
// the sanitizer's malloc: counting is unavailable there (peak() returns -1).
//
// The wrappers live in alloc_counter_malloc.cc, linked into the unfold-server executable only
// (never into a library, a test or a fuzzer: a sanitizer runtime brings its own malloc).
#pragma once

#include <cstdint>

namespace unfold::service {

namespace alloc_detail {
extern __thread std::int64_t live;  // this thread's allocated bytes (malloc_usable_size)
extern __thread std::int64_t peak;  // their high-water mark since the last MemoryScope
extern bool wrappers_linked;        // set by alloc_counter_malloc.cc at start
}  // namespace alloc_detail

bool memory_counting_available();

// On one thread, for the scope of one stage (a decode, a job's run).
class MemoryScope {
 public:
  MemoryScope();
  // High-water mark of this thread's allocated bytes since construction, above the bytes it
  // held at construction; -1 when counting is unavailable.
  std::int64_t peak() const;

 private:
  std::int64_t start_ = 0;
};

}  // namespace unfold::service
