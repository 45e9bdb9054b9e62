// unfold/platform/blas_threads.h: after configure_blas(), a solve runs on its own thread only.
// Debian's CHOLMOD opens its supernodal OpenMP regions with num_threads(4), which
// omp_set_num_threads(1) does not lower; configure_blas() leaves no active parallel level.
#include <dirent.h>
#include <gtest/gtest.h>

#include <vector>

#include "test_meshes.h"
#include "unfold/parameterize.h"
#include "unfold/platform/blas_threads.h"

namespace unfold {
namespace {

// The threads of this process (/proc/self/task), -1 when it cannot be read.
int thread_count() {
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return -1;
  int n = 0;
  while (const dirent* e = readdir(dir)) {
    if (e->d_name[0] != '.') ++n;
  }
  closedir(dir);
  return n;
}

// A disc of 19k vertices (CHOLMOD's supernodal factorisation, with supernodes large enough for
// its parallel regions): the lscm preset's solve starts no thread. Without configure_blas(),
// libgomp starts a team of 3 more threads at the first large supernode and keeps them.
TEST(OpenMpThreads, ASupernodalSolveStartsNoThread) {
  platform::configure_blas();
  std::vector<Vec2d> params;
  const PolygonMesh disc = testing::polar_disc(80, &params);
  ASSERT_GT(disc.num_vertices(), 15000);
  ParameterizeOptions options;
  ASSERT_TRUE(apply_preset("lscm", &options).ok());
  const int before = thread_count();
  ASSERT_GT(before, 0);
  StatusOr<Parameterization> p = parameterize(disc, options);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(thread_count(), before);
}

}  // namespace
}  // namespace unfold
