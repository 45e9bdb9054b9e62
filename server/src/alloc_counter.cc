#include "alloc_counter.h"

#include <malloc.h>

#include <cerrno>
#include <cstddef>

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

namespace {
// Plain integers in the executable's static TLS: no constructor, safe to touch from malloc at
// any point of a thread's life.
thread_local std::int64_t t_live = 0;
thread_local std::int64_t t_peak = 0;
}  // namespace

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
inline void counted(void* p) {
  if (p == nullptr) return;
  t_live += static_cast<std::int64_t>(malloc_usable_size(p));
  if (t_live > t_peak) t_peak = t_live;
}
inline void uncounted(void* p) {
  if (p != nullptr) t_live -= static_cast<std::int64_t>(malloc_usable_size(p));
}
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
    t_live += static_cast<std::int64_t>(malloc_usable_size(q)) - before;
    if (t_live > t_peak) t_peak = t_live;
  } else if (n == 0) {
    t_live -= before;  // realloc(p, 0) freed p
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

namespace unfold::service {

bool memory_counting_available() { return UNFOLD_COUNT_ALLOCATIONS != 0; }

MemoryScope::MemoryScope() : start_(t_live) { t_peak = t_live; }

std::int64_t MemoryScope::peak() const {
  if (!memory_counting_available()) return -1;
  return t_peak > start_ ? t_peak - start_ : 0;
}

}  // namespace unfold::service
