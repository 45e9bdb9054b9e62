// The counting malloc of alloc_counter.h: glibc's allocator (__libc_malloc and friends, which
// glibc exports for exactly this), with each thread's allocated bytes and their high-water mark
// kept in alloc_detail. Linked into the unfold-server executable only (server/CMakeLists.txt),
// and compiled to nothing under a sanitizer.
#include <malloc.h>

#include <cerrno>
#include <cstddef>

#include "alloc_counter.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define UNFOLD_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define UNFOLD_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef UNFOLD_COUNT_ALLOCATIONS
#define UNFOLD_COUNT_ALLOCATIONS 1
#endif

#if UNFOLD_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);
}

namespace {
using unfold::service::alloc_detail::live;
using unfold::service::alloc_detail::peak;
inline void counted(void* p) {
  if (p == nullptr) return;
  live += static_cast<std::int64_t>(malloc_usable_size(p));
  if (live > peak) peak = live;
}
inline void uncounted(void* p) {
  if (p != nullptr) live -= static_cast<std::int64_t>(malloc_usable_size(p));
}
// Counting is reported available once this file is part of the program.
[[maybe_unused]] const bool registered = (unfold::service::alloc_detail::wrappers_linked = true);
}  // namespace

extern "C" {
void* malloc(std::size_t n) noexcept {
  void* p = __libc_malloc(n);
  counted(p);
  return p;
}
void free(void* p) noexcept {
  uncounted(p);
  __libc_free(p);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  void* p = __libc_calloc(count, size);
  counted(p);
  return p;
}
void* realloc(void* p, std::size_t n) noexcept {
  const std::int64_t before = p != nullptr ? static_cast<std::int64_t>(malloc_usable_size(p)) : 0;
  void* q = __libc_realloc(p, n);
  if (q != nullptr) {
    live += static_cast<std::int64_t>(malloc_usable_size(q)) - before;
    if (live > peak) peak = live;
  } else if (n == 0) {
    live -= before;  // realloc(p, 0) freed p
  }
  return q;
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  void* p = __libc_memalign(alignment, n);
  counted(p);
  return p;
}
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  void* p = __libc_memalign(alignment, n);
  counted(p);
  return p;
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return ENOMEM;
  counted(p);
  *out = p;
  return 0;
}
void* valloc(std::size_t n) noexcept {
  void* p = __libc_valloc(n);
  counted(p);
  return p;
}
void* pvalloc(std::size_t n) noexcept {
  void* p = __libc_pvalloc(n);
  counted(p);
  return p;
}
}
#endif
