// Surfel extraction (the (6, 18) adjacency), normal estimation by convolution and the digital
// conformal structure (paper §2.3 / §5.2, method.md §7) on digitised balls and caps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>

#include "digital_test_util.h"
#include "unfold/atlas.h"
#include "unfold/digital.h"
#include "unfold/parameterize.h"

namespace unfold::digital {
namespace {

using testing::ball_centre;
using testing::digitised_ball;
using testing::digitised_cap;
using testing::euler_characteristic;
using testing::manifold_defect;

bool small_tests() { return std::getenv("UNFOLD_SMALL_TESTS") != nullptr; }

std::vector<double> radii() {
  if (small_tests()) return {4, 8, 16};
  return {4, 8, 16, 24, 32};
}

VoxelVolume volume_of(std::array<int, 3> size, const std::vector<std::array<int, 3>>& voxels) {
  VoxelVolume v;
  v.size = size;
  v.values.assign(static_cast<std::size_t>(size[0]) * size[1] * size[2], 0);
  for (const auto& p : voxels) v.values[v.index(p[0], p[1], p[2])] = 1;
  return v;
}

SurfelMesh surfels_of(const VoxelVolume& v) {
  auto s = extract_surfels(v);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? *s : SurfelMesh{};
}

TEST(Surfels, SingleVoxelIsAnOutwardCube) {
  const SurfelMesh s = surfels_of(volume_of({1, 1, 1}, {{0, 0, 0}}));
  EXPECT_EQ(s.mesh.num_faces(), 6u);
  EXPECT_EQ(s.mesh.num_vertices(), 8u);
  EXPECT_EQ(manifold_defect(s.mesh), "");
  EXPECT_EQ(euler_characteristic(s.mesh), 2);
  // Outward: the quad normal (diagonal cross product) points along the face direction, away from
  // the voxel centre.
  const auto n = estimate_surfel_normals(s.mesh, 0);
  for (std::size_t f = 0; f < 6; ++f) {
    const Vec3d d = direction_vector(s.face_direction[f]);
    EXPECT_NEAR(n[f][0] * d[0] + n[f][1] * d[1] + n[f][2] * d[2], 1.0, 1e-12);
    const int* c = s.mesh.face_begin(f);
    double centre_dot = 0;
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) centre_dot += (s.mesh.positions[c[k]][a] - 0.5) * d[a];
    EXPECT_GT(centre_dot, 0);
  }
}

TEST(Surfels, FaceNeighboursShareTheirFace) {
  const SurfelMesh s = surfels_of(volume_of({2, 1, 1}, {{0, 0, 0}, {1, 0, 0}}));
  EXPECT_EQ(s.mesh.num_faces(), 10u);
  EXPECT_EQ(s.mesh.num_vertices(), 12u);
  EXPECT_EQ(manifold_defect(s.mesh), "");
  EXPECT_EQ(euler_characteristic(s.mesh), 2);
}

// Two voxels sharing only an edge: 6-connected object, so two cubes; the edge's two lattice
// points get one vertex per cube.
TEST(Surfels, EdgeContactGivesTwoSpheresWithDuplicatedVertices) {
  const SurfelMesh s = surfels_of(volume_of({2, 2, 1}, {{0, 0, 0}, {1, 1, 0}}));
  EXPECT_EQ(s.mesh.num_faces(), 12u);
  EXPECT_EQ(s.mesh.num_vertices(), 16u);
  EXPECT_EQ(manifold_defect(s.mesh), "");
  EXPECT_EQ(euler_characteristic(s.mesh), 4);
  int duplicated = 0;
  for (std::size_t a = 0; a < s.vertex_lattice.size(); ++a)
    for (std::size_t b = a + 1; b < s.vertex_lattice.size(); ++b) duplicated += s.vertex_lattice[a] == s.vertex_lattice[b];
  EXPECT_EQ(duplicated, 2);
}

TEST(Surfels, VertexContactGivesTwoSpheres) {
  const SurfelMesh s = surfels_of(volume_of({2, 2, 2}, {{0, 0, 0}, {1, 1, 1}}));
  EXPECT_EQ(s.mesh.num_faces(), 12u);
  EXPECT_EQ(s.mesh.num_vertices(), 16u);
  EXPECT_EQ(manifold_defect(s.mesh), "");
  EXPECT_EQ(euler_characteristic(s.mesh), 4);
}

// A diagonal pair closed up through a third voxel (an L of three in one layer plus the diagonal
// one): one surface of genus 0 around the whole object.
TEST(Surfels, DiagonalPairJoinedByAPathIsOneSphere) {
  const SurfelMesh s = surfels_of(volume_of({2, 2, 2}, {{0, 0, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}}));
  EXPECT_EQ(manifold_defect(s.mesh), "");
  EXPECT_EQ(euler_characteristic(s.mesh), 2);
  EXPECT_EQ(s.multi_edges, 0);
}

// A diagonal pair closed up by 6-paths at BOTH ends of its common edge (an L of three voxels
// below and above): under the 6 rule alone the same two vertices would be joined by two edges;
// the extraction pairs that edge across instead, which leaves a closed manifold mesh.
TEST(Surfels, DiagonalPairClosedAtBothEndsHasNoMultiEdge) {
  const SurfelMesh s = surfels_of(volume_of(
      {2, 2, 3}, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 1}, {1, 1, 1}, {0, 0, 2}, {1, 0, 2}, {1, 1, 2}}));
  EXPECT_EQ(s.multi_edges, 0);
  EXPECT_EQ(manifold_defect(s.mesh), "");
  // 8 voxels x 6 faces - 2 x 8 face contacts; one sphere (the split edge closes the ring of
  // eight voxels off: under the 6 rule alone it would be a torus held by a double edge).
  EXPECT_EQ(s.mesh.num_faces(), 32u);
  EXPECT_EQ(euler_characteristic(s.mesh), 2);
}

TEST(Surfels, HollowCubeGivesTwoSurfaces) {
  std::vector<std::array<int, 3>> shell;
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x)
        if (!(x == 1 && y == 1 && z == 1)) shell.push_back({x, y, z});
  const SurfelMesh s = surfels_of(volume_of({3, 3, 3}, shell));
  EXPECT_EQ(s.mesh.num_faces(), 54u + 6u);
  EXPECT_EQ(manifold_defect(s.mesh), "");
  EXPECT_EQ(euler_characteristic(s.mesh), 4);
}

// Random volumes: every surfel edge paired once with an opposite one, every vertex fan one cycle,
// no multi-edge, and the surfel count equal to the number of object / empty face contacts
// counted directly. The volumes must exercise what the (6, 18) rule is for: two voxels touching
// along an edge only (the other two quadrants empty), and surfaces other than one sphere.
TEST(Surfels, RandomVolumesAreClosedManifolds) {
  std::mt19937 rng(7);
  int with_edge_contacts = 0, not_one_sphere = 0;
  for (int trial = 0; trial < 200; ++trial) {
    VoxelVolume v;
    v.size = {5, 4, 4};
    v.values.resize(80);
    const double density = 0.2 + 0.6 * (trial % 5) / 4.0;
    std::bernoulli_distribution fill(density);
    for (auto& x : v.values) x = fill(rng) ? 1 : 0;
    const SurfelMesh s = surfels_of(v);
    std::size_t contacts = 0;
    for (int z = 0; z < 4; ++z)
      for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x)
          if (v.filled(x, y, z))
            contacts += !v.filled(x + 1, y, z) + !v.filled(x - 1, y, z) + !v.filled(x, y + 1, z) +
                        !v.filled(x, y - 1, z) + !v.filled(x, y, z + 1) + !v.filled(x, y, z - 1);
    ASSERT_EQ(s.mesh.num_faces(), contacts) << "trial " << trial;
    ASSERT_EQ(s.multi_edges, 0) << "trial " << trial;
    ASSERT_EQ(manifold_defect(s.mesh), "") << "trial " << trial;
    // Lattice edges along z (x, y from 0 to 5 and 4) with exactly one diagonal pair filled.
    bool edge_contact = false;
    for (int z = 0; z < 4 && !edge_contact; ++z)
      for (int y = 0; y <= 4 && !edge_contact; ++y)
        for (int x = 0; x <= 5 && !edge_contact; ++x) {
          const bool a = v.filled(x - 1, y - 1, z), b = v.filled(x, y - 1, z), c = v.filled(x - 1, y, z),
                     d = v.filled(x, y, z);
          edge_contact = (a && d && !b && !c) || (b && c && !a && !d);
        }
    with_edge_contacts += edge_contact;
    not_one_sphere += euler_characteristic(s.mesh) != 2;
  }
  std::printf("random volumes: %d of 200 with an edge-only contact along z, %d not one sphere\n",
              with_edge_contacts, not_one_sphere);
  // Measured (libstdc++: mt19937 seed 7, bernoulli_distribution): 186 and 174 of 200.
  EXPECT_GE(with_edge_contacts, 150);
  EXPECT_GE(not_one_sphere, 150);
}

TEST(Surfels, DigitisedBallIsOneSphereAndCapIsADisc) {
  for (double r : {4.0, 8.0}) {
    const SurfelMesh ball = surfels_of(digitised_ball(r, ball_centre(r)));
    EXPECT_EQ(manifold_defect(ball.mesh), "") << r;
    EXPECT_EQ(euler_characteristic(ball.mesh), 2) << r;
    EXPECT_TRUE(is_digital_surface(ball.mesh));
    const SurfelMesh cap = digitised_cap(r);
    EXPECT_EQ(manifold_defect(cap.mesh, true), "") << r;
    EXPECT_EQ(euler_characteristic(cap.mesh), 1) << r;
  }
}

TEST(Surfels, DetectionNeedsUnitAxisAlignedLatticeQuads) {
  SurfelMesh s = digitised_cap(4);
  EXPECT_TRUE(is_digital_surface(s.mesh));
  PolygonMesh scaled = s.mesh;  // any common edge length and offset is still a lattice
  for (auto& p : scaled.positions)
    for (int a = 0; a < 3; ++a) p[a] = 0.25 * p[a] + 3.1;
  EXPECT_TRUE(is_digital_surface(scaled));
  PolygonMesh moved = s.mesh;
  moved.positions[0][0] += 0.3;
  EXPECT_FALSE(is_digital_surface(moved));
  PolygonMesh tri;
  tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.add_face({0, 1, 2});
  EXPECT_FALSE(is_digital_surface(tri));
}

TEST(Surfels, BadVolumesAreRefused) {
  VoxelVolume v;
  v.size = {2, 2, 2};
  v.values.assign(7, 1);
  EXPECT_FALSE(extract_surfels(v).ok());
  v.size = {-1, 2, 2};
  EXPECT_FALSE(extract_surfels(v).ok());
  VoxelVolume empty;
  auto s = extract_surfels(empty);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->mesh.num_faces(), 0u);
}

// ---- normals ----

// Mean angle between the estimated normals and the sphere's normal at each surfel centre.
double mean_normal_error(const SurfelMesh& s, const Vec3d& centre, int steps) {
  const auto n = estimate_surfel_normals(s.mesh, steps);
  double sum = 0;
  for (std::size_t f = 0; f < s.mesh.num_faces(); ++f) {
    const int* c = s.mesh.face_begin(f);
    Vec3d t{0, 0, 0};
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) t[a] += 0.25 * s.mesh.positions[c[k]][a] - 0.25 * centre[a];
    const double len = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    const double dot = (n[f][0] * t[0] + n[f][1] * t[1] + n[f][2] * t[2]) / len;
    sum += std::acos(std::clamp(dot, -1.0, 1.0));
  }
  return sum / s.mesh.num_faces();
}

// Bounds on the mean normal error per radius, about 15% above the errors measured with the
// default steps (balls: 0.0705, 0.0215, 0.0093, 0.0075, 0.0069 rad at r = 4, 8, 16, 24, 32;
// hemispheres: 0.1430, 0.0565, 0.0368, 0.0324, 0.0317). The trivial normals' error is about
// 0.785 rad (pi / 4) at every radius; a tenth of the steps gives 0.047 on the ball at r = 16.
double max_ball_normal_error(double r) {
  return r <= 4 ? 0.081 : r <= 8 ? 0.025 : r <= 16 ? 0.0107 : r <= 24 ? 0.0086 : 0.0080;
}
double max_hemisphere_normal_error(double r) {
  return r <= 4 ? 0.165 : r <= 8 ? 0.065 : r <= 16 ? 0.0425 : r <= 24 ? 0.0373 : 0.0365;
}

TEST(Normals, ConvolutionErrorOnBallsDecreasesWithRadius) {
  double previous = M_PI;
  for (double r : radii()) {
    const Vec3d c = ball_centre(r);
    const SurfelMesh ball = surfels_of(digitised_ball(r, c));
    const int steps = default_normal_steps(ball.mesh.num_faces());
    const double trivial = mean_normal_error(ball, c, 0);
    const double smooth = mean_normal_error(ball, c, steps);
    std::printf("ball r=%g: %zu surfels, %d steps, normal error trivial %.4f rad, convolution %.4f rad\n", r,
                ball.mesh.num_faces(), steps, trivial, smooth);
    EXPECT_LT(smooth, previous) << "r = " << r;
    EXPECT_NEAR(trivial, M_PI / 4, 0.01) << "r = " << r;
    EXPECT_LE(smooth, max_ball_normal_error(r)) << "r = " << r;
    previous = smooth;
  }
}

// The same on hemispheres (the caps of the layout tests: open surfaces, whose boundary surfels
// average over one side only).
TEST(Normals, ConvolutionErrorOnHemispheresDecreasesWithRadius) {
  double previous = M_PI;
  for (double r : radii()) {
    const SurfelMesh cap = digitised_cap(r);
    const int steps = default_normal_steps(cap.mesh.num_faces());
    const double trivial = mean_normal_error(cap, ball_centre(r), 0);
    const double smooth = mean_normal_error(cap, ball_centre(r), steps);
    std::printf("hemisphere r=%g: %zu surfels, %d steps, normal error trivial %.4f rad, convolution %.4f rad\n", r,
                cap.mesh.num_faces(), steps, trivial, smooth);
    EXPECT_LT(smooth, previous) << "r = " << r;
    EXPECT_NEAR(trivial, M_PI / 4, 0.01) << "r = " << r;
    EXPECT_LE(smooth, max_hemisphere_normal_error(r)) << "r = " << r;
    previous = smooth;
  }
}

// ---- layouts of caps (discs) ----

// The cap's surfel vertices moved radially onto the smooth sphere: the surface the layout's
// angles are measured against.
PolygonMesh on_sphere(const PolygonMesh& m, const Vec3d& c, double r) {
  PolygonMesh out = m;
  for (auto& p : out.positions) {
    const double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
    const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
    p = {c[0] + r * dx / len, c[1] + r * dy / len, c[2] + r * dz / len};
  }
  return out;
}

struct CapLayout {
  Metrics staircase, sphere;
  std::string structure;
};

CapLayout layout_cap(double r, Structure structure) {
  const SurfelMesh cap = digitised_cap(r);
  ParameterizeOptions o;  // abf_like: E = 100 H + A
  o.structure = structure;
  auto p = parameterize(cap.mesh, o);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  if (!p.ok()) return {};
  return {p->metrics, compute_metrics(on_sphere(cap.mesh, ball_centre(r), r), p->uv), p->summary.structure};
}

// Stereographic projection of the (on-sphere) cap from the sphere's south pole: the exact
// conformal map, whose own angle error at the surfel sampling is the reference the layouts
// are compared with (it falls as 1/r: triangles of the projected surfels are flat chords).
std::vector<Vec2d> stereographic(const PolygonMesh& on_sphere_mesh, const Vec3d& c, double r) {
  std::vector<Vec2d> uv(on_sphere_mesh.positions.size());
  for (std::size_t v = 0; v < uv.size(); ++v) {
    const auto& q = on_sphere_mesh.positions[v];
    const double d = r + q[2] - c[2];
    uv[v] = {(q[0] - c[0]) / d, (q[1] - c[1]) / d};
  }
  return uv;
}

// Per radius, bounds about 15% above what the cap layouts measure (abf_like, default normal
// steps), r = 4, 8, 16, 24, 32: the digital layout's angle error against the sphere (0.1051,
// 0.0430, 0.0254, 0.0209, 0.0194 rad), its ratio to the plain surfels' (0.388, 0.156, 0.101,
// 0.082, 0.100) and to the exact conformal map's own error at the same sampling (0.0420, 0.0209,
// 0.0103, 0.0068, 0.0051 rad: 2.50, 2.06, 2.47, 3.07, 3.80 times). A tenth of the normal steps
// doubles the error at r = 8.
struct CapBound {
  double max_error, max_ratio_to_plain, max_ratio_to_exact;
};
CapBound cap_bound(double r) {
  if (r <= 4) return {0.121, 0.45, 2.9};
  if (r <= 8) return {0.050, 0.18, 2.4};
  if (r <= 16) return {0.029, 0.117, 2.85};
  if (r <= 24) return {0.024, 0.095, 3.55};
  return {0.0223, 0.115, 4.4};
}

TEST(Layout, DigitalStructureBeatsPlainSurfelsOnCaps) {
  double previous = M_PI;
  for (double r : radii()) {
    const CapLayout digital = layout_cap(r, Structure::kAuto);  // detected as digital
    const CapLayout plain = layout_cap(r, Structure::kQuad);    // rho = 1
    EXPECT_EQ(digital.structure, "digital");
    EXPECT_EQ(plain.structure, "quad");
    const PolygonMesh sphere = on_sphere(digitised_cap(r).mesh, ball_centre(r), r);
    const double exact = compute_metrics(sphere, stereographic(sphere, ball_centre(r), r)).angle_error_mean_rad;
    std::printf("cap r=%g: %d surfels, angle error vs sphere: digital %.4f rad, plain surfels %.4f rad (ratio %.3f), "
                "exact conformal map %.4f rad; flips %d / %d\n",
                r, digital.sphere.faces, digital.sphere.angle_error_mean_rad, plain.sphere.angle_error_mean_rad,
                digital.sphere.angle_error_mean_rad / plain.sphere.angle_error_mean_rad, exact,
                digital.staircase.flipped_faces, plain.staircase.flipped_faces);
    EXPECT_EQ(digital.staircase.flipped_faces, 0);
    EXPECT_EQ(digital.staircase.overlapping_faces, 0);
    const CapBound bound = cap_bound(r);
    EXPECT_LE(digital.sphere.angle_error_mean_rad, bound.max_error) << "r = " << r;
    EXPECT_LE(digital.sphere.angle_error_mean_rad, bound.max_ratio_to_plain * plain.sphere.angle_error_mean_rad)
        << "r = " << r;
    EXPECT_LE(digital.sphere.angle_error_mean_rad, bound.max_ratio_to_exact * exact) << "r = " << r;
    // The reference itself: the chords' error falls as 1/r (r x error 0.168 ... 0.163 measured).
    EXPECT_NEAR(exact * r, 0.166, 0.006) << "r = " << r;
    EXPECT_LT(digital.sphere.angle_error_mean_rad, previous) << "r = " << r;
    previous = digital.sphere.angle_error_mean_rad;
  }
}

// normal_steps 0: trivial normals, every rho = 1: the same structure as "quad".
TEST(Layout, ZeroNormalStepsIsThePlainQuadStructure) {
  const SurfelMesh cap = digitised_cap(6);
  ParameterizeOptions o;
  o.structure = Structure::kDigital;
  o.digital.normal_steps = 0;
  o.solver.initialization = Initialization::kCircle;  // digital's automatic start, for both
  auto a = parameterize(cap.mesh, o);
  o.structure = Structure::kQuad;
  auto b = parameterize(cap.mesh, o);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->uv.size(), b->uv.size());
  double diff = 0;
  for (std::size_t v = 0; v < a->uv.size(); ++v)
    diff = std::max(diff, std::hypot(a->uv[v][0] - b->uv[v][0], a->uv[v][1] - b->uv[v][1]));
  EXPECT_LT(diff, 1e-6);
  o.digital.normal_steps = -2;
  EXPECT_FALSE(o.Validate().ok());
}

// Normals given by the caller (the atlas path: estimated once on the whole object) are used as
// is: the estimator's own normals give the same layout, trivial ones a different one, and a
// wrong count is refused.
TEST(Layout, GivenNormalsAreUsed) {
  const SurfelMesh cap = digitised_cap(6);
  ParameterizeOptions o;
  o.structure = Structure::kDigital;
  o.digital.face_normals = estimate_surfel_normals(cap.mesh, default_normal_steps(cap.mesh.num_faces()));
  auto given = parameterize(cap.mesh, o);
  o.digital.face_normals.clear();
  auto estimated = parameterize(cap.mesh, o);
  ASSERT_TRUE(given.ok() && estimated.ok());
  double diff = 0;
  for (std::size_t v = 0; v < given->uv.size(); ++v)
    diff = std::max(diff, std::hypot(given->uv[v][0] - estimated->uv[v][0], given->uv[v][1] - estimated->uv[v][1]));
  EXPECT_LT(diff, 1e-9);
  o.digital.face_normals = estimate_surfel_normals(cap.mesh, 0);  // trivial: the plain quad layout
  auto trivial = parameterize(cap.mesh, o);
  ASSERT_TRUE(trivial.ok());
  EXPECT_GT(std::abs(trivial->metrics.angle_error_mean_rad - given->metrics.angle_error_mean_rad), 1e-4);
  o.digital.face_normals.pop_back();
  EXPECT_EQ(parameterize(cap.mesh, o).status().code(), StatusCode::kInvalidArgument);
}

// Normals of a whole object found again for a piece of it whose faces and vertices are renumbered
// and whose corners start elsewhere (what parameterize_atlas does to a chart): each face gets
// its own surfel's normal; faces of another object are not found; a chart solve through
// object_normals equals one with the same normals given per face.
TEST(Layout, ObjectNormalsFollowRenumberedFaces) {
  const double r = 7;
  const SurfelMesh ball = surfels_of(digitised_ball(r, ball_centre(r)));
  const auto normals = estimate_surfel_normals(ball.mesh, default_normal_steps(ball.mesh.num_faces()));
  auto table = std::make_shared<const SurfelNormalTable>(ball.mesh, normals);
  EXPECT_EQ(table->size(), ball.mesh.num_faces());  // no two surfels share a key
  // The piece: the surfels above the centre, in reverse order, vertices renumbered, corners rotated.
  const Vec3d c = ball_centre(r);
  PolygonMesh piece;
  std::vector<int> local(ball.mesh.num_vertices(), -1), source;
  for (std::size_t f = ball.mesh.num_faces(); f-- > 0;) {
    const int* q = ball.mesh.face_begin(f);
    double z = 0;
    for (int k = 0; k < 4; ++k) z += 0.25 * ball.mesh.positions[q[k]][2];
    if (z < c[2] + 1) continue;
    std::vector<int> face;
    for (int k = 0; k < 4; ++k) {
      const int v = q[(k + 1 + static_cast<int>(f)) % 4];
      if (local[v] < 0) {
        local[v] = static_cast<int>(piece.positions.size());
        piece.positions.push_back(ball.mesh.positions[v]);
      }
      face.push_back(local[v]);
    }
    piece.add_face(face);
    source.push_back(static_cast<int>(f));
  }
  ASSERT_GT(piece.num_faces(), 50u);
  std::vector<Vec3d> per_face(piece.num_faces());
  for (std::size_t f = 0; f < piece.num_faces(); ++f) {
    Vec3d n;
    ASSERT_TRUE(table->find(piece, f, &n)) << f;
    EXPECT_EQ(n, normals[source[f]]) << f;
    per_face[f] = n;
  }
  PolygonMesh shifted = piece;
  for (auto& p : shifted.positions) p[0] += 0.5;  // off the object's lattice
  Vec3d unused;
  EXPECT_FALSE(table->find(shifted, 0, &unused));

  ParameterizeOptions o;
  o.structure = Structure::kDigital;
  o.digital.object_normals = table;
  auto from_table = parameterize(piece, o);
  o.digital.object_normals.reset();
  o.digital.face_normals = per_face;
  auto given = parameterize(piece, o);
  ASSERT_TRUE(from_table.ok() && given.ok()) << from_table.status().ToString() << given.status().ToString();
  double diff = 0;
  for (std::size_t v = 0; v < given->uv.size(); ++v)
    diff = std::max(diff, std::hypot(given->uv[v][0] - from_table->uv[v][0], given->uv[v][1] - from_table->uv[v][1]));
  EXPECT_LT(diff, 1e-12);
  // The piece's own estimate differs (its boundary biases it): the table was used.
  o.digital.face_normals.clear();
  auto own = parameterize(piece, o);
  ASSERT_TRUE(own.ok());
  double own_diff = 0;
  for (std::size_t v = 0; v < own->uv.size(); ++v)
    own_diff = std::max(own_diff, std::hypot(own->uv[v][0] - from_table->uv[v][0], own->uv[v][1] - from_table->uv[v][1]));
  EXPECT_GT(own_diff, 1e-6);
  o.digital.object_normals = table;
  EXPECT_EQ(parameterize(shifted, o).status().code(), StatusCode::kInvalidArgument);
}

// The lscm preset ties boundary dual points to edge midpoints, which only the dual structure has:
// on an all-quad disc (here a surfel cap) auto takes the dual structure and the linear solve
// succeeds; the quad structure, asked for explicitly, leaves H rank-deficient (F residuals for
// F + B/2 - 1 free vertices) and fails. This is what the atlas's lscm screening of quad charts
// runs into.
TEST(Layout, LscmPresetOnQuadsTakesTheDualStructure) {
  const SurfelMesh cap = digitised_cap(5);
  ParameterizeOptions o;
  ASSERT_TRUE(apply_preset("lscm", &o).ok());
  auto dual = parameterize(cap.mesh, o);
  ASSERT_TRUE(dual.ok()) << dual.status().ToString();
  EXPECT_EQ(dual->summary.structure, "dual");
  EXPECT_EQ(dual->metrics.flipped_faces, 0);
  o.structure = Structure::kQuad;
  EXPECT_FALSE(parameterize(cap.mesh, o).ok());
}

// ---- atlases of closed digital surfaces ----

// A digitised ball through the atlas: the charts grow by the smoothed surfel normals and are
// judged on the projected surfels, so they follow the sphere, not the six staircase directions
// (with the raw normals and the staircase as reference, most charts were single surfels).
TEST(DigitalAtlas, BallChartsFollowTheSmoothShape) {
  for (double r : {6.0, 10.0}) {
    const SurfelMesh ball = surfels_of(digitised_ball(r, ball_centre(r)));
    ParameterizeOptions o;
    auto atlas = parameterize_atlas(ball.mesh, o, AtlasOptions{});
    ASSERT_TRUE(atlas.ok()) << atlas.status().ToString();
    int single = 0, largest = 0;
    for (const ChartStats& c : atlas->chart_stats) {
      single += c.faces == 1;
      largest = std::max(largest, c.faces);
    }
    std::printf("ball r=%g: %zu surfels, %d charts (%d single surfels, largest %d), packing efficiency %.3f\n", r,
                ball.mesh.num_faces(), atlas->charts, single, largest, atlas->packing_efficiency);
    EXPECT_EQ(atlas->summary.structure, "digital");
    EXPECT_EQ(atlas->metrics.flipped_faces, 0);
    EXPECT_EQ(atlas->metrics.overlapping_faces, 0);
    EXPECT_LT(atlas->charts * 10, static_cast<int>(ball.mesh.num_faces())) << r;
    EXPECT_GT(largest * 10, static_cast<int>(ball.mesh.num_faces())) << r;
  }
}

}  // namespace
}  // namespace unfold::digital
