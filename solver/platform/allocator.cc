#include "unfold/platform/allocator.h"

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace unfold::platform {

nlohmann::json AllocatorInfo::ToJson() const {
  return {{"tuned", applied}, {"mmap_threshold", mmap_threshold}, {"trim_threshold", trim_threshold}};
}

AllocatorInfo configure_allocator() {
  AllocatorInfo info;
#if defined(__GLIBC__)
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && (std::strstr(tunables, "malloc.mmap_threshold") || std::strstr(tunables, "malloc.trim_threshold")))
    return info;
  constexpr std::size_t kMmapThreshold = std::size_t{32} << 20;
  constexpr std::size_t kTrimThreshold = std::size_t{128} << 20;
  // mallopt returns 1 on success; a sanitizer's malloc intercepts it and returns 0.
  if (mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMmapThreshold)) == 1 &&
      mallopt(M_TRIM_THRESHOLD, static_cast<int>(kTrimThreshold)) == 1) {
    info.applied = true;
    info.mmap_threshold = kMmapThreshold;
    info.trim_threshold = kTrimThreshold;
  }
#endif
  return info;
}

}  // namespace unfold::platform
