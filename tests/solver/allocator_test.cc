// unfold/platform/allocator.h: blocks of a solve's sizes stay in malloc's heaps, the largest go
// to mmap (and back to the kernel at once).
#include "unfold/platform/allocator.h"

#include <gtest/gtest.h>

#include <malloc.h>

#include <cstdlib>
#include <cstring>

namespace {

// Whether a new block of `bytes` came from mmap: glibc's count of mmapped bytes (hblkhd) grows
// by at least its size.
[[maybe_unused]] bool allocates_from_mmap(std::size_t bytes) {
  const std::size_t before = mallinfo2().hblkhd;
  void* block = std::malloc(bytes);
  if (!block) return false;
  static_cast<volatile char*>(block)[0] = 1;
  const bool mmapped = mallinfo2().hblkhd >= before + bytes;
  std::free(block);
  return mmapped;
}

TEST(Allocator, KeepsSolveSizedBlocksInTheHeap) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && std::strstr(tunables, "malloc.")) GTEST_SKIP() << "GLIBC_TUNABLES sets malloc";
  const unfold::platform::AllocatorInfo info = unfold::platform::configure_allocator();
#if defined(__SANITIZE_ADDRESS__)
  EXPECT_FALSE(info.applied) << "AddressSanitizer's malloc takes no mallopt";
#else
  ASSERT_TRUE(info.applied);
  EXPECT_EQ(info.mmap_threshold, std::size_t{32} << 20);
  EXPECT_EQ(info.ToJson().at("tuned"), true);
  // glibc's default would mmap both (its threshold starts at 128 KiB).
  EXPECT_FALSE(allocates_from_mmap(std::size_t{8} << 20));  // a factor of a ~100k-face disc
  EXPECT_TRUE(allocates_from_mmap(std::size_t{64} << 20));
#endif
}

}  // namespace
