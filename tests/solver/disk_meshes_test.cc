// End-to-end checks of unfold::parameterize on the test corpus (tests/corpus.h: tests/data, and
// ${UNFOLD_MESH_DIR} when it exists).
//
//  * DiskMeshes/*: every disc in disk/ x every preset. The solve must finish,
//    every UV must be finite, and the reported metrics must agree with an independent
//    recomputation written here (Eigen, law of cosines; compute_metrics is never called).
//    The default preset (abf_like) must also be injective: no flipped and no overlapping faces.
//    Each case must also stop the way its row of kExpectedOutcomes says (converged, flip
//    barrier, linear solve, max_iterations), within a slack of the minimum a tight-tolerance
//    solve reaches, and stay injective where it is injective today.
//  * BadMeshFiles/*: every file in bad/ fails cleanly (a message) or maps to
//    finite UVs; never a crash.
//  * BadMeshes.*: hand-built defects with the exact status the API promises.
//
// With UNFOLD_SMALL_TESTS=1 (sanitizer CI) discs with more than 2000 faces are skipped.
// Per-case wall times are printed for information; nothing asserts on time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "unfold/io/mesh_io.h"
#include "unfold/mesh.h"
#include "unfold/metrics.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

#include "../corpus.h"

namespace unfold {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kSmallTestMaxFaces = 2000;     // UNFOLD_SMALL_TESTS=1: skip larger discs
constexpr std::size_t kOverlapCheckMaxFaces = 4000;  // own overlap count only up to this size
constexpr double kRelTol = 0.01;                     // metrics: 1% relative ...
constexpr double kAbsTol = 1e-6;                     // ... or 1e-6 absolute near 0
// The tight-tolerance solve behind the recorded minima (UNFOLD_DISK_RECORD=1 reruns it).
constexpr double kTightTolerance = 1e-12;
constexpr int kTightMaxIterations = 3000;
constexpr double kTightTimeLimit = 120;  // s

bool small_tests() {
  const char* env = std::getenv("UNFOLD_SMALL_TESTS");
  return env != nullptr && std::string(env) == "1";
}

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// Files of `folder` in the corpus: meshes, or every file (bad/ holds odd extensions too).
std::vector<std::string> mesh_files(const std::string& folder, bool any_extension) {
  return corpus::files(folder, any_extension ? std::vector<std::string>{} : corpus::mesh_extensions());
}

// gtest parameter names: alphanumerics and '_' only.
std::string sanitize_name(const std::string& s) {
  std::string r;
  for (unsigned char c : s) r += std::isalnum(c) ? static_cast<char>(c) : '_';
  return r.empty() ? std::string("unnamed") : r;
}

bool all_finite(const std::vector<Vec2d>& uv) {
  return std::all_of(uv.begin(), uv.end(), [](const Vec2d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); });
}

// ---------------------------------------------------------------------------------------------
// Independent recomputation of the reported metrics (method.md §8).
//
// Differs from the library on purpose: Eigen vectors, corner angles from the law of cosines on
// edge lengths, edges deduplicated through a std::map, overlaps by a sweep over sorted boxes with
// a separating-axis test. Faces are fanned from their first corner (metrics.h); 3D-degenerate
// triangles (twice the area <= 1e-12 x longest edge^2) are left out of every per-triangle figure,
// as metrics.h documents.

struct Tri3 {
  int v[3];
  int face;
};

std::vector<Tri3> fan_triangles(const PolygonMesh& mesh) {
  std::vector<Tri3> tris;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* idx = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) tris.push_back({{idx[0], idx[k], idx[k + 1]}, static_cast<int>(f)});
  }
  return tris;
}

Eigen::Vector3d P(const PolygonMesh& mesh, int v) {
  return Eigen::Vector3d(mesh.positions[v][0], mesh.positions[v][1], mesh.positions[v][2]);
}
Eigen::Vector2d Q(const std::vector<Vec2d>& uv, int v) { return Eigen::Vector2d(uv[v][0], uv[v][1]); }

// Interior angle opposite side `a`, between sides b and c (law of cosines); 0 when b or c is 0.
double corner_angle(double a, double b, double c) {
  if (!(b > 0) || !(c > 0)) return 0;
  const double cosine = (b * b + c * c - a * a) / (2 * b * c);
  return std::acos(std::clamp(cosine, -1.0, 1.0));
}

struct OwnMetrics {
  int faces = 0, vertices = 0;
  double angle_mean = 0, angle_max = 0, area_ratio = 0, length_ratio = 0;
  int flipped = 0;
  int overlapping = -1;  // -1: not computed
};

// Faces whose UV triangles' interiors intersect another face's triangle. Sweep along u over the
// triangles' boxes; each candidate pair gets a separating-axis test on the six edge normals,
// penetration up to 1e-9 x the larger triangle counting as touching.
int own_overlap_count(const PolygonMesh& mesh, const std::vector<Tri3>& tris, const std::vector<Vec2d>& uv) {
  struct Box {
    Eigen::Vector2d p[3];
    double lo[2], hi[2], size;
    int face;
  };
  std::vector<Box> boxes;
  for (const Tri3& t : tris) {
    Box b;
    for (int k = 0; k < 3; ++k) b.p[k] = Q(uv, t.v[k]);
    if (!b.p[0].allFinite() || !b.p[1].allFinite() || !b.p[2].allFinite()) continue;
    Eigen::Matrix2d m;
    m << b.p[1] - b.p[0], b.p[2] - b.p[0];
    b.size = std::max({(b.p[1] - b.p[0]).norm(), (b.p[2] - b.p[1]).norm(), (b.p[0] - b.p[2]).norm()});
    if (!(std::fabs(m.determinant()) > 1e-14 * b.size * b.size)) continue;  // no interior
    for (int d = 0; d < 2; ++d) {
      b.lo[d] = std::min({b.p[0][d], b.p[1][d], b.p[2][d]});
      b.hi[d] = std::max({b.p[0][d], b.p[1][d], b.p[2][d]});
    }
    b.face = t.face;
    boxes.push_back(b);
  }
  std::sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.lo[0] < b.lo[0]; });
  auto separated_on = [](const Eigen::Vector2d& axis, const Box& s, const Box& t, double tol) {
    double s_lo = std::numeric_limits<double>::infinity(), s_hi = -s_lo, t_lo = s_lo, t_hi = -s_lo;
    for (int k = 0; k < 3; ++k) {
      const double a = axis.dot(s.p[k]), b = axis.dot(t.p[k]);
      s_lo = std::min(s_lo, a);
      s_hi = std::max(s_hi, a);
      t_lo = std::min(t_lo, b);
      t_hi = std::max(t_hi, b);
    }
    return std::min(s_hi, t_hi) - std::max(s_lo, t_lo) <= tol;
  };
  auto overlap = [&](const Box& s, const Box& t) {
    const double tol = 1e-9 * std::max(s.size, t.size);
    for (const Box* b : {&s, &t})
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d e = b->p[(k + 1) % 3] - b->p[k];
        const Eigen::Vector2d n = Eigen::Vector2d(-e.y(), e.x()).normalized();
        if (separated_on(n, s, t, tol)) return false;
      }
    return true;
  };
  std::vector<char> hit(mesh.num_faces(), 0);
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box& s = boxes[i];
    for (std::size_t j = i + 1; j < boxes.size() && boxes[j].lo[0] < s.hi[0]; ++j) {
      const Box& t = boxes[j];
      if (s.face == t.face || (hit[s.face] && hit[t.face])) continue;
      if (!(t.lo[1] < s.hi[1] && s.lo[1] < t.hi[1])) continue;
      if (overlap(s, t)) hit[s.face] = hit[t.face] = 1;
    }
  }
  return static_cast<int>(std::count(hit.begin(), hit.end(), 1));
}

OwnMetrics own_metrics(const PolygonMesh& mesh, const std::vector<Vec2d>& uv, bool with_overlaps) {
  OwnMetrics m;
  m.faces = static_cast<int>(mesh.num_faces());
  {
    std::vector<int> refs(mesh.face_indices);
    std::sort(refs.begin(), refs.end());
    m.vertices = static_cast<int>(std::unique(refs.begin(), refs.end()) - refs.begin());
  }
  const std::vector<Tri3> tris = fan_triangles(mesh);
  std::vector<Tri3> good;
  std::vector<double> a3, auv;  // 3D area, |UV area| per kept triangle
  std::vector<char> face_flipped(mesh.num_faces(), 0);
  double total3 = 0, total_uv = 0;
  for (const Tri3& t : tris) {
    const Eigen::Vector3d p0 = P(mesh, t.v[0]), p1 = P(mesh, t.v[1]), p2 = P(mesh, t.v[2]);
    const double lmax2 = std::max({(p1 - p0).squaredNorm(), (p2 - p1).squaredNorm(), (p0 - p2).squaredNorm()});
    const double twice3 = (p1 - p0).cross(p2 - p0).norm();
    if (!(twice3 > 1e-12 * lmax2)) continue;
    Eigen::Matrix2d j;
    j.col(0) = Q(uv, t.v[1]) - Q(uv, t.v[0]);
    j.col(1) = Q(uv, t.v[2]) - Q(uv, t.v[0]);
    const double signed_uv = 0.5 * j.determinant();
    if (!(signed_uv > 0)) face_flipped[t.face] = 1;
    good.push_back(t);
    a3.push_back(0.5 * twice3);
    auv.push_back(std::fabs(signed_uv));
    total3 += 0.5 * twice3;
    total_uv += std::fabs(signed_uv);
  }
  m.flipped = static_cast<int>(std::count(face_flipped.begin(), face_flipped.end(), 1));
  const double area_scale = (total3 > 0 && total_uv > 0) ? total3 / total_uv : 1.0;
  const double len_scale = std::sqrt(area_scale);

  double angle_sum = 0, ratio_sum = 0;
  std::map<std::pair<int, int>, char> edges;
  for (std::size_t i = 0; i < good.size(); ++i) {
    const Tri3& t = good[i];
    double l3[3], luv[3];  // side k is opposite corner k
    for (int k = 0; k < 3; ++k) {
      const int a = t.v[(k + 1) % 3], b = t.v[(k + 2) % 3];
      l3[k] = (P(mesh, a) - P(mesh, b)).norm();
      luv[k] = (Q(uv, a) - Q(uv, b)).norm();
      edges[{std::min(a, b), std::max(a, b)}] = 1;
    }
    for (int k = 0; k < 3; ++k) {
      const double g3 = corner_angle(l3[k], l3[(k + 1) % 3], l3[(k + 2) % 3]);
      const double guv = corner_angle(luv[k], luv[(k + 1) % 3], luv[(k + 2) % 3]);
      const double err = std::fabs(guv - g3);
      angle_sum += err;
      m.angle_max = std::max(m.angle_max, err);
    }
    const double r = auv[i] * area_scale / a3[i];
    ratio_sum += r > 0 ? std::sqrt(std::min(r, 1 / r)) : 0.0;
  }
  if (!good.empty()) {
    m.angle_mean = angle_sum / (3.0 * static_cast<double>(good.size()));
    m.area_ratio = ratio_sum / static_cast<double>(good.size());
  }
  double len_sum = 0;
  int len_count = 0;
  for (const auto& kv : edges) {
    const double l3 = (P(mesh, kv.first.first) - P(mesh, kv.first.second)).norm();
    if (!(l3 > 0)) continue;
    const double luv = (Q(uv, kv.first.first) - Q(uv, kv.first.second)).norm() * len_scale;
    len_sum += luv > 0 ? std::min(luv / l3, l3 / luv) : 0.0;
    ++len_count;
  }
  if (len_count > 0) m.length_ratio = len_sum / len_count;
  if (with_overlaps) m.overlapping = own_overlap_count(mesh, tris, uv);
  return m;
}

// |reported - expected| within 1% of expected, or 1e-6 absolute.
::testing::AssertionResult Agrees(const char* what, double reported, double expected) {
  const double diff = std::fabs(reported - expected);
  if (std::isfinite(reported) && diff <= std::max(kRelTol * std::fabs(expected), kAbsTol))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << what << ": reported " << std::setprecision(10) << reported
                                       << ", recomputed " << expected << " (diff " << diff << ")";
}

void ExpectMetricsAgree(const PolygonMesh& mesh, const Parameterization& r, const OwnMetrics& own) {
  const Metrics& m = r.metrics;
  EXPECT_EQ(m.faces, own.faces);
  EXPECT_EQ(m.vertices, own.vertices);
  EXPECT_TRUE(Agrees("angle_error_mean_rad", m.angle_error_mean_rad, own.angle_mean));
  EXPECT_TRUE(Agrees("angle_error_max_rad", m.angle_error_max_rad, own.angle_max));
  EXPECT_TRUE(Agrees("area_ratio_mean", m.area_ratio_mean, own.area_ratio));
  EXPECT_TRUE(Agrees("length_ratio_mean", m.length_ratio_mean, own.length_ratio));
  EXPECT_EQ(m.flipped_faces, own.flipped) << "flipped_faces";
  if (own.overlapping >= 0) {
    EXPECT_EQ(m.overlapping_faces, own.overlapping) << "overlapping_faces";
  }
  (void)mesh;
}

std::string metrics_line(const Metrics& m) {
  std::ostringstream os;
  os << std::setprecision(4) << "angle_mean=" << m.angle_error_mean_rad << " angle_max=" << m.angle_error_max_rad
     << " area=" << m.area_ratio_mean << " length=" << m.length_ratio_mean << " flipped=" << m.flipped_faces
     << " overlapping=" << m.overlapping_faces;
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// Discs x presets.

// Meshes read once per process (each preset of a disc reuses it).
const StatusOr<io::MeshFile>& load(const std::string& path) {
  static std::mutex mu;
  static std::map<std::string, std::unique_ptr<StatusOr<io::MeshFile>>> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto& slot = cache[path];
  if (!slot) slot = std::make_unique<StatusOr<io::MeshFile>>(io::read_mesh_file(path));
  return *slot;
}

// ---------------------------------------------------------------------------------------------
// The expected outcome of every disc x preset: how the minimiser stops, a bound on the energy it
// reaches, and whether the layout is injective.
//
// e_min: the same preset's final E (summary.final_energy.total) from a tight-tolerance solve:
// solver.tolerance 1e-12, max_iterations 3000, time_limit_s 120 (kTight* above), at commit
// 26f244a, Release, GCC 12.2, x86-64. UNFOLD_DISK_RECORD=1 reruns it beside each case and prints
// "[record] file preset termination iterations E tight termination iterations E ...".
// The solve must reach E <= e_min * (1 + slack) + kAbsSlack, slack kRelSlack where the row says
// "-". The measured E / e_min - 1 of the default solves at that commit: at most 6.3e-4 (snail
// abf_like) for every row with "-" (0 for the linear solves, which are exact minima), and in the
// rows with their own slack:
//   cat_head, face / conformal_natural: 0.039, 0.0060 (flip barriers: the
//     tight solve slides further along the barrier);
//   snail / riemann 0.0018, woody / riemann 0.17, alligator / riemann 20 ("converged" at 138
//     of the tight solve's 2201 iterations), spothead / riemann 646 ("converged" after 6
//     iterations at E 8.5e-6, the tight solve reaches 1.3e-8 in 126: E = H + C is near 0
//     there and the relative-decrease test stops early);
//   maze / riemann: slack 0, the tight solve ends higher (max_iterations, E 6.95e-3 against
//     the default's 9.0e-4), so it only bounds the default from above.
// camel_b abf_like and conformal_natural: re-recorded on branch layout22 (issue 22), where the
//   injectivity safeguard also descends with the boundary dual points tied to their edges'
//   midpoints and keeps the lower E (abf_like 95093.9 -> 25792.4, its tight solve 25829.4;
//   conformal_natural 3162.3 -> 2645.33, tight 2645.33).
// riemann on camel_b (decided here): the minimum of E = H + C with two boundary points fixed
// folds on this long, thin disc: the tight solve converges in 417 iterations to E 1.673e-5
// with 1031 flipped faces. riemann makes no injectivity promise (only abf_like does), so on
// camel_b it is expected to stop at max_iterations (200) folded, at E 3.72e-5 (2.2x the
// minimum; slack 1.5); maze / riemann and alligator / riemann fold too. A solver change that
// makes it converge or stay injective there must update its row, which is the point.
// layout: injective (no flipped, no overlapping face: asserted), overlaps (no flipped face,
// but the boundary overlaps itself: flipped == 0 asserted), folds (nothing asserted).
constexpr double kRelSlack = 1e-3;  // measured at most 6.3e-4 (above)
constexpr double kAbsSlack = 1e-8;  // planar discs end at E ~ 0: at most 2.4e-9 (maze abf_like)

// file preset termination e_min slack layout
const char* const kExpectedOutcomes = R"(
2triangles.off  abf_like           converged       5.927024775e-29     -       injective
2triangles.off  authalic           converged       6.376971407e-30     -       injective
2triangles.off  conformal_natural  converged       3.002007975e-30     -       injective
2triangles.off  harmonic           linear_solve    1.117963482e-31     -       injective
2triangles.off  lscm               linear_solve    3.420306417e-31     -       injective
2triangles.off  riemann            converged       0.01274501154       -       injective
alligator.obj   abf_like           converged       9.851251885e-15     -       injective
alligator.obj   authalic           converged       9.844369174e-14     -       injective
alligator.obj   conformal_natural  converged       9.423822706e-16     -       injective
alligator.obj   harmonic           linear_solve    1.746192306e-25     -       injective
alligator.obj   lscm               linear_solve    2.191080299e-22     -       injective
alligator.obj   riemann            converged       3.047058454e-07     25      folds
camel_b.obj     abf_like           flip_barrier    25829.43561         -       injective
camel_b.obj     authalic           flip_barrier    11789.09363         -       injective
camel_b.obj     conformal_natural  flip_barrier    2645.331011         -       injective
camel_b.obj     harmonic           linear_solve    1.719529675e-26     -       injective
camel_b.obj     lscm               linear_solve    0.3675603714        -       folds
camel_b.obj     riemann            max_iterations  1.67290392e-05      1.5     folds
camelhead.off   abf_like           flip_barrier    669621.7918         -       injective
camelhead.off   authalic           flip_barrier    8865330.226         -       injective
camelhead.off   conformal_natural  flip_barrier    6242.007865         -       injective
camelhead.off   harmonic           linear_solve    1.502320828e-21     -       injective
camelhead.off   lscm               linear_solve    2.950577972         -       injective
camelhead.off   riemann            converged       0.00316728413       -       injective
cat_head.obj    abf_like           converged       261.6487951         -       injective
cat_head.obj    authalic           flip_barrier    5144.00252          -       injective
cat_head.obj    conformal_natural  flip_barrier    10.41126065         0.05    injective
cat_head.obj    harmonic           linear_solve    6.660533242e-28     -       injective
cat_head.obj    lscm               linear_solve    2.584997697         -       injective
cat_head.obj    riemann            converged       3.541662243e-11     -       injective
face.obj        abf_like           converged       11110.49333         -       injective
face.obj        authalic           flip_barrier    392126.9922         -       injective
face.obj        conformal_natural  flip_barrier    0.4807372413        0.008   injective
face.obj        harmonic           linear_solve    2.078876204e-20     -       injective
face.obj        lscm               linear_solve    0.009855830091      -       injective
face.obj        riemann            converged       9.209309388e-05     -       injective
grid.off        abf_like           converged       2.016777642e-22     -       injective
grid.off        authalic           converged       1.862751148e-21     -       injective
grid.off        conformal_natural  converged       4.291344488e-23     -       injective
grid.off        harmonic           linear_solve    1.18973688e-26      -       injective
grid.off        lscm               linear_solve    8.534896771e-27     -       injective
grid.off        riemann            converged       4.544905378e-05     -       injective
hemisphere.obj  abf_like           converged       762.3385324         -       injective
hemisphere.obj  authalic           converged       581.292092          -       injective
hemisphere.obj  conformal_natural  converged       0.9174136598        -       injective
hemisphere.obj  harmonic           linear_solve    1.221494333e-23     -       injective
hemisphere.obj  lscm               linear_solve    0.002059844604      -       injective
hemisphere.obj  riemann            converged       4.01942537e-06      -       injective
lego.ply        abf_like           converged       3.692294221e-19     -       injective
lego.ply        authalic           converged       3.68748952e-18      -       injective
lego.ply        conformal_natural  converged       3.13561186e-20      -       injective
lego.ply        harmonic           linear_solve    5.133723409e-22     -       injective
lego.ply        lscm               linear_solve    5.96038132e-24      -       injective
lego.ply        riemann            flip_barrier    24937.33364         -       injective
lilium.obj      abf_like           converged       195.9240053         -       injective
lilium.obj      authalic           converged       156.4969034         -       injective
lilium.obj      conformal_natural  converged       0.1386626288        -       injective
lilium.obj      harmonic           linear_solve    5.62649918e-24      -       injective
lilium.obj      lscm               linear_solve    0.0002099401571     -       injective
lilium.obj      riemann            flip_barrier    7.64042407          -       injective
maze.obj        abf_like           converged       2.361928383e-09     -       injective
maze.obj        authalic           converged       1.198768074e-09     -       injective
maze.obj        conformal_natural  converged       5.145351488e-11     -       injective
maze.obj        harmonic           linear_solve    1.134783625e-17     -       injective
maze.obj        lscm               linear_solve    9.558066598e-22     -       injective
maze.obj        riemann            max_iterations  0.006953795653      -       folds
planexy.off     abf_like           converged       1.42476579e-26      -       injective
planexy.off     authalic           converged       4.265822455e-26     -       injective
planexy.off     conformal_natural  converged       4.086171056e-27     -       injective
planexy.off     harmonic           linear_solve    9.296225235e-30     -       injective
planexy.off     lscm               linear_solve    8.023555246e-29     -       injective
planexy.off     riemann            converged       0.0001510542317     -       injective
snail.obj       abf_like           converged       66.45203981         -       injective
snail.obj       authalic           converged       50.01081741         -       injective
snail.obj       conformal_natural  converged       0.4161571958        -       injective
snail.obj       harmonic           linear_solve    1.594781133e-25     -       injective
snail.obj       lscm               linear_solve    0.0003176619367     -       injective
snail.obj       riemann            flip_barrier    13.0121647          0.0025  overlaps
spothead.obj    abf_like           converged       17095.62974         -       injective
spothead.obj    authalic           flip_barrier    400858.9252         -       injective
spothead.obj    conformal_natural  converged       1.542529219         -       injective
spothead.obj    harmonic           linear_solve    4.070622194e-24     -       injective
spothead.obj    lscm               linear_solve    0.6228857717        -       injective
spothead.obj    riemann            converged       1.307376078e-08     800     injective
woody.obj       abf_like           converged       1.287167891e-19     -       injective
woody.obj       authalic           converged       1.272072327e-18     -       injective
woody.obj       conformal_natural  converged       1.230593919e-20     -       injective
woody.obj       harmonic           linear_solve    4.031915336e-29     -       injective
woody.obj       lscm               linear_solve    3.931843678e-25     -       injective
woody.obj       riemann            converged       1.519830426e-05     0.2     injective
)";

struct Expected {
  std::string termination;
  double e_min = 0, slack = kRelSlack;
  std::string layout;
};

const std::map<std::pair<std::string, std::string>, Expected>& expected_outcomes() {
  static const auto* table = [] {
    auto* t = new std::map<std::pair<std::string, std::string>, Expected>;
    std::istringstream in(kExpectedOutcomes);
    std::string file, preset, slack;
    Expected e;
    while (in >> file >> preset >> e.termination >> e.e_min >> slack >> e.layout) {
      e.slack = slack == "-" ? kRelSlack : std::stod(slack);
      (*t)[{file, preset}] = e;
    }
    return t;
  }();
  return *table;
}

using DiskParam = std::tuple<std::string, std::string>;  // file in disk/, preset

class DiskMeshes : public ::testing::TestWithParam<DiskParam> {};

TEST_P(DiskMeshes, SolvesAndReportsTrueMetrics) {
  const auto& [file, preset] = GetParam();
  const std::string path = corpus::path("disk/" + file).string();
  const auto& read = load(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  const PolygonMesh& mesh = read->mesh;
  if (small_tests() && mesh.num_faces() > kSmallTestMaxFaces)
    GTEST_SKIP() << file << ": " << mesh.num_faces() << " faces > " << kSmallTestMaxFaces << " (UNFOLD_SMALL_TESTS=1)";

  ParameterizeOptions options;
  ASSERT_TRUE(apply_preset(preset, &options).ok());
  const auto t0 = Clock::now();
  const StatusOr<Parameterization> r = parameterize(mesh, options);
  const double solve_ms = ms_since(t0);
  ASSERT_TRUE(r.ok()) << file << " / " << preset << ": " << r.status().ToString();
  ASSERT_EQ(r->uv.size(), mesh.num_vertices());
  for (std::size_t v = 0; v < r->uv.size(); ++v)
    ASSERT_TRUE(std::isfinite(r->uv[v][0]) && std::isfinite(r->uv[v][1])) << "uv[" << v << "] is not finite";

  const auto t1 = Clock::now();
  const OwnMetrics own = own_metrics(mesh, r->uv, mesh.num_faces() <= kOverlapCheckMaxFaces);
  const double check_ms = ms_since(t1);
  ExpectMetricsAgree(mesh, *r, own);

  if (preset == "abf_like") {  // the default preset's injectivity guarantee
    EXPECT_EQ(r->metrics.flipped_faces, 0);
    EXPECT_EQ(r->metrics.overlapping_faces, 0);
  }

  // How it stopped and how low it got (the table above).
  const auto it = expected_outcomes().find({file, preset});
  ASSERT_NE(it, expected_outcomes().end()) << file << " / " << preset << ": no expected outcome recorded";
  const Expected& want = it->second;
  EXPECT_EQ(std::string(TerminationName(r->summary.termination)), want.termination)
      << file << " / " << preset << " after " << r->summary.iterations << " iterations";
  const double e = r->summary.final_energy.total;
  const double bound = want.e_min * (1 + want.slack) + kAbsSlack;
  EXPECT_LE(e, bound) << std::setprecision(10) << file << " / " << preset << ": E " << e << ", minimum " << want.e_min
                      << " (E / minimum - 1 = " << (want.e_min > 0 ? e / want.e_min - 1 : 0) << ", slack "
                      << want.slack << ")";
  if (want.layout == "injective" || want.layout == "overlaps") {
    EXPECT_EQ(r->metrics.flipped_faces, 0) << file << " / " << preset;
  }
  if (want.layout == "injective") {
    EXPECT_EQ(r->metrics.overlapping_faces, 0) << file << " / " << preset;
  }

  if (const char* rec = std::getenv("UNFOLD_DISK_RECORD"); rec != nullptr && std::string(rec) == "1") {
    ParameterizeOptions tight = options;
    tight.solver.tolerance = kTightTolerance;
    tight.solver.max_iterations = kTightMaxIterations;
    tight.solver.time_limit_s = kTightTimeLimit;
    const auto t2 = Clock::now();
    const StatusOr<Parameterization> m = parameterize(mesh, tight);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    std::cout << std::setprecision(12) << "[record] " << file << " " << preset << " "
              << TerminationName(r->summary.termination) << " " << r->summary.iterations << " "
              << r->summary.final_energy.total << " tight " << TerminationName(m->summary.termination) << " "
              << m->summary.iterations << " " << m->summary.final_energy.total << " flipped "
              << m->metrics.flipped_faces << " angle " << m->metrics.angle_error_mean_rad << " ms "
              << ms_since(t2) << std::endl;
  }

  std::cout << "[disk] " << file << " / " << preset << ": " << mesh.num_faces() << " faces, parameterize "
            << std::fixed << std::setprecision(1) << solve_ms << " ms (check " << check_ms << " ms)"
            << std::defaultfloat << "; " << r->summary.initialization << " start, " << r->summary.algorithm << " "
            << r->summary.iterations << " it, " << TerminationName(r->summary.termination) << "; "
            << metrics_line(r->metrics) << "; own overlaps "
            << (own.overlapping >= 0 ? std::to_string(own.overlapping) : std::string("skipped")) << std::endl;
}

std::vector<std::string> DiskFiles() { return mesh_files("disk", false); }

INSTANTIATE_TEST_SUITE_P(Shared, DiskMeshes,
                         ::testing::Combine(::testing::ValuesIn(DiskFiles()), ::testing::ValuesIn(preset_names())),
                         [](const ::testing::TestParamInfo<DiskParam>& p) {
                           return sanitize_name(std::get<0>(p.param)) + "__" + sanitize_name(std::get<1>(p.param));
                         });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(DiskMeshes);

// The corpus holds what the suites need: the in-repository discs and bad files always, the 15
// discs and 14 bad files of the optional corpus when it is there; one expected outcome per disc
// and preset, and none for a disc that is in neither.
TEST(DiskMeshSet, IsPresent) {
  const bool optional = corpus::optional_present();
  EXPECT_GE(DiskFiles().size(), optional ? 15u : 6u) << "discs in tests/data/disk (+ UNFOLD_MESH_DIR/disk)";
  EXPECT_GE(mesh_files("bad", true).size(), optional ? 14u : 13u) << "files in tests/data/bad (+ UNFOLD_MESH_DIR/bad)";
  for (const std::string& file : DiskFiles())
    for (const std::string& preset : preset_names())
      EXPECT_TRUE(expected_outcomes().count({file, preset})) << "no expected outcome for " << file << " x " << preset;
  for (const auto& [key, want] : expected_outcomes()) {
    if (corpus::expected("disk/" + key.first)) {
      EXPECT_TRUE(fs::exists(corpus::path("disk/" + key.first))) << key.first;
    }
    EXPECT_TRUE(want.layout == "injective" || want.layout == "overlaps" || want.layout == "folds") << want.layout;
  }
}

// The default preset where the area term keeps a large residual (cat_head: A is most of E, and
// Gauss-Newton's model over-predicts a step): it must end at the minimum of E, not merely where
// its steps got small. The minimum is taken without the flip safeguards, to 1e-10, from two
// starts: it is injective here, so the safeguards must not change it either.
TEST(DefaultPreset, EndsAtTheMinimumOfALargeResidualDisc) {
  const auto& read = load(corpus::path("disk/cat_head.obj").string());
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  const PolygonMesh& mesh = read->mesh;
  ParameterizeOptions options;  // abf_like
  const StatusOr<Parameterization> r = parameterize(mesh, options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  double e_min[2];
  const Initialization starts[2] = {Initialization::kLscm, Initialization::kCircle};
  for (int k = 0; k < 2; ++k) {
    ParameterizeOptions exact;
    exact.solver.prevent_flips = false;
    exact.solver.tolerance = 1e-10;
    exact.solver.max_iterations = 500;
    exact.solver.initialization = starts[k];
    const StatusOr<Parameterization> m = parameterize(mesh, exact);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_EQ(m->metrics.flipped_faces, 0);
    e_min[k] = m->summary.final_energy.total;
  }
  EXPECT_NEAR(e_min[0], e_min[1], 1e-7 * e_min[0]) << "two starts, two minima";
  const double e = r->summary.final_energy.total;
  std::cout << "[default] cat_head: E " << std::setprecision(10) << e << ", minimum " << e_min[0] << " ("
            << r->summary.iterations << " iterations)" << std::endl;
  EXPECT_GE(e, e_min[0] * (1 - 1e-9));
  EXPECT_LE(e - e_min[0], 1e-5 * e_min[0]) << "the default preset stopped short of the minimum";
}

// ---------------------------------------------------------------------------------------------
// Malformed files: a message or finite UVs, never a crash.

class BadMeshFiles : public ::testing::TestWithParam<std::string> {};

TEST_P(BadMeshFiles, FailsCleanlyOrMapsFinite) {
  const std::string file = GetParam();
  const std::string path = corpus::path("bad/" + file).string();
  const auto read = io::read_mesh_file(path);
  if (!read.ok()) {
    std::cout << "[bad] " << file << ": read failed: " << read.status().ToString() << std::endl;
    EXPECT_FALSE(read.status().message().empty());
    return;
  }
  ParameterizeOptions options;  // the default preset (abf_like)
  const auto t0 = Clock::now();
  const auto r = parameterize(read->mesh, options);
  const double ms = ms_since(t0);
  if (!r.ok()) {
    std::cout << "[bad] " << file << " (" << read->mesh.num_faces() << " faces): " << r.status().ToString() << " ("
              << std::fixed << std::setprecision(1) << ms << " ms)" << std::endl;
    EXPECT_FALSE(r.status().message().empty());
    return;
  }
  std::cout << "[bad] " << file << " (" << read->mesh.num_faces() << " faces): OK in " << std::fixed
            << std::setprecision(1) << ms << " ms" << std::defaultfloat << "; " << metrics_line(r->metrics)
            << std::endl;
  EXPECT_EQ(r->uv.size(), read->mesh.num_vertices());
  EXPECT_TRUE(all_finite(r->uv));
}

std::vector<std::string> BadFiles() { return mesh_files("bad", true); }

INSTANTIATE_TEST_SUITE_P(Shared, BadMeshFiles, ::testing::ValuesIn(BadFiles()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return sanitize_name(p.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(BadMeshFiles);

// ---------------------------------------------------------------------------------------------
// Hand-built defects.

// Unit square split into two counter-clockwise triangles, plus whatever the test adds.
PolygonMesh square() {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.add_face({0, 1, 2});
  m.add_face({0, 2, 3});
  return m;
}

StatusOr<Parameterization> run_default(const PolygonMesh& mesh, const std::string& label) {
  ParameterizeOptions options;
  auto r = parameterize(mesh, options);
  std::cout << "[hand-built] " << label << ": " << (r.ok() ? std::string("OK") : r.status().ToString()) << std::endl;
  return r;
}

void ExpectError(const StatusOr<Parameterization>& r, StatusCode code, const std::vector<std::string>& words) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), code) << r.status().ToString();
  EXPECT_FALSE(r.status().message().empty());
  for (const auto& w : words) {
    EXPECT_NE(r.status().message().find(w), std::string::npos)
        << "message '" << r.status().message() << "' should mention '" << w << "'";
  }
}

TEST(BadMeshes, RepeatedIndexInFace) {
  PolygonMesh m = square();
  m.add_face({1, 1, 2});
  ExpectError(run_default(m, "repeated index"), StatusCode::kInvalidMesh, {"face 2", "repeats vertex 1"});
}

TEST(BadMeshes, ZeroAreaFace) {
  PolygonMesh m = square();
  m.positions.push_back({2, 0, 0});  // collinear with 0 and 1
  m.add_face({1, 0, 4});
  ExpectError(run_default(m, "zero-area face"), StatusCode::kInvalidMesh, {"face 2", "zero area"});
}

TEST(BadMeshes, NanCoordinate) {
  PolygonMesh m = square();
  m.positions[2][1] = std::numeric_limits<double>::quiet_NaN();
  ExpectError(run_default(m, "NaN coordinate"), StatusCode::kInvalidMesh, {"vertex 2", "non-finite"});
}

TEST(BadMeshes, InfiniteCoordinate) {
  PolygonMesh m = square();
  m.positions[3][0] = std::numeric_limits<double>::infinity();
  ExpectError(run_default(m, "inf coordinate"), StatusCode::kInvalidMesh, {"vertex 3", "non-finite"});
}

TEST(BadMeshes, NonManifoldEdge) {
  PolygonMesh m = square();  // edge (0, 2) already has two faces
  m.positions.push_back({0.5, 0.5, 1});
  m.add_face({0, 2, 4});
  ExpectError(run_default(m, "non-manifold edge"), StatusCode::kInvalidMesh, {"non-manifold", "edge"});
}

TEST(BadMeshes, InconsistentOrientation) {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.add_face({0, 1, 2});
  m.add_face({0, 3, 2});  // clockwise: edge 0 -> 2 runs the same way in both faces
  ExpectError(run_default(m, "inconsistent orientation"), StatusCode::kInvalidMesh, {"orientation"});
}

TEST(BadMeshes, ClosedTetrahedronIsNotADisc) {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.add_face({0, 2, 1});
  m.add_face({0, 1, 3});
  m.add_face({1, 2, 3});
  m.add_face({2, 0, 3});
  ExpectError(run_default(m, "tetrahedron"), StatusCode::kNotADisc,
              {"0 boundary loop", "Euler characteristic 2"});
}

TEST(BadMeshes, TwoComponentsIsNotADisc) {
  PolygonMesh m = square();
  m.positions.push_back({5, 0, 0});
  m.positions.push_back({6, 0, 0});
  m.positions.push_back({5, 1, 0});
  m.add_face({4, 5, 6});
  ExpectError(run_default(m, "two components"), StatusCode::kNotADisc, {"2 connected component"});
}

TEST(BadMeshes, AnnulusIsNotADisc) {
  // A square ring of 8 triangles: one component, two boundary loops.
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {3, 0, 0}, {3, 3, 0}, {0, 3, 0}, {1, 1, 0}, {2, 1, 0}, {2, 2, 0}, {1, 2, 0}};
  for (int k = 0; k < 4; ++k) {
    const int o = k, o1 = (k + 1) % 4, i = 4 + k, i1 = 4 + (k + 1) % 4;
    m.add_face({o, o1, i1});
    m.add_face({o, i1, i});
  }
  ExpectError(run_default(m, "annulus"), StatusCode::kNotADisc, {"2 boundary loop"});
}

TEST(BadMeshes, IsolatedVerticesAreIgnored) {
  PolygonMesh m;
  m.positions = {{9, 9, 9}, {0, 0, 0}, {1, 0, 0}, {7, 7, 7}, {1, 1, 0}, {0, 1, 0}, {-3, 4, 1}};
  m.add_face({1, 2, 4});
  m.add_face({1, 4, 5});
  const auto r = run_default(m, "isolated vertices");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->uv.size(), m.num_vertices());
  EXPECT_TRUE(all_finite(r->uv));
  for (int v : {0, 3, 6}) {
    EXPECT_EQ(r->uv[v][0], 0.0) << "isolated vertex " << v;
    EXPECT_EQ(r->uv[v][1], 0.0) << "isolated vertex " << v;
  }
  EXPECT_EQ(r->metrics.vertices, 4);
  EXPECT_EQ(r->metrics.flipped_faces, 0);
  ExpectMetricsAgree(m, *r, own_metrics(m, r->uv, true));
}

TEST(BadMeshes, PentagonAndHexagonAreFanned) {
  // A regular hexagon (0..5) and a pentagon (6, 7, 8 + the hexagon's edge 1-0) sharing edge 0-1,
  // lifted a little out of the plane at two corners.
  PolygonMesh m;
  for (int k = 0; k < 6; ++k) {
    const double a = M_PI / 3 * k;
    m.positions.push_back({std::cos(a), std::sin(a), k % 3 == 0 ? 0.2 : 0.0});
  }
  m.positions.push_back({1.8, 0.6, 0});   // 6
  m.positions.push_back({1.9, -0.3, 0});  // 7
  m.positions.push_back({1.3, -0.7, 0});  // 8
  m.add_face({0, 1, 2, 3, 4, 5});
  m.add_face({1, 0, 8, 7, 6});
  const auto r = run_default(m, "pentagon + hexagon");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->uv.size(), m.num_vertices());
  EXPECT_TRUE(all_finite(r->uv));
  EXPECT_EQ(r->metrics.faces, 2);
  EXPECT_EQ(r->metrics.flipped_faces, 0);
  EXPECT_EQ(r->metrics.overlapping_faces, 0);
  bool noted = false;
  for (const auto& n : r->summary.notes) noted = noted || n.find("fanned 2") != std::string::npos;
  EXPECT_TRUE(noted) << "summary.notes should say the two polygons were fanned";
  ExpectMetricsAgree(m, *r, own_metrics(m, r->uv, true));
}

TEST(BadMeshes, OutOfRangePin) {
  PolygonMesh m = square();
  ParameterizeOptions options;
  options.pins = {Pin{17, {0, 0}}};
  const auto r = parameterize(m, options);
  std::cout << "[hand-built] pin out of range: " << (r.ok() ? std::string("OK") : r.status().ToString()) << std::endl;
  ExpectError(r, StatusCode::kInvalidArgument, {"pins[0].vertex"});
}

TEST(BadMeshes, NegativePin) {
  PolygonMesh m = square();
  ParameterizeOptions options;
  options.pins = {Pin{-1, {0, 0}}};
  const auto r = parameterize(m, options);
  std::cout << "[hand-built] negative pin: " << (r.ok() ? std::string("OK") : r.status().ToString()) << std::endl;
  ExpectError(r, StatusCode::kInvalidArgument, {"pins[0].vertex"});
}

TEST(BadMeshes, IndexOutOfRange) {
  PolygonMesh m = square();
  m.add_face({2, 1, 9});
  ExpectError(run_default(m, "index out of range"), StatusCode::kInvalidMesh, {"face 2", "vertex 9"});
  PolygonMesh n = square();
  n.add_face({2, 1, -4});
  ExpectError(run_default(n, "negative index"), StatusCode::kInvalidMesh, {"face 2", "vertex -4"});
}

TEST(BadMeshes, FaceWithTwoCornersAndEmptyMesh) {
  PolygonMesh m = square();
  m.add_face({1, 2});
  ExpectError(run_default(m, "two-corner face"), StatusCode::kInvalidMesh, {"face 2"});
  PolygonMesh empty;
  empty.positions = {{0, 0, 0}, {1, 0, 0}};
  ExpectError(run_default(empty, "no faces"), StatusCode::kInvalidMesh, {"no faces"});
}

}  // namespace
}  // namespace unfold
