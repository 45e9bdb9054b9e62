#include "alloc_counter.h"

#include <cstddef>

namespace unfold::service::alloc_detail {
// Plain integers in static TLS (__thread: no constructor, no TLS wrapper call), safe to touch
// from malloc at any point of a thread's life.
__thread std::int64_t live = 0;
__thread std::int64_t peak = 0;
bool wrappers_linked = false;
}  // namespace unfold::service::alloc_detail

namespace unfold::service {

bool memory_counting_available() { return alloc_detail::wrappers_linked; }

MemoryScope::MemoryScope() : start_(alloc_detail::live) { alloc_detail::peak = alloc_detail::live; }

std::int64_t MemoryScope::peak() const {
  if (!memory_counting_available()) return -1;
  return alloc_detail::peak > start_ ? alloc_detail::peak - start_ : 0;
}

}  // namespace unfold::service
