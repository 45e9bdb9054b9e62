// Tests of unfold::measure_layout_defects on hand-built layouts with known answers (one flipped
// triangle, two overlapping, shared edges and touching islands that must not count, a mirrored
// island, a face wound against its neighbours, zero-area UV triangles), and of the exact
// orientation predicate against 128-bit integer arithmetic.
#include "unfold/layout_defects.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "metrics/orient2d.h"

namespace unfold {
namespace {

// A split mesh: one vertex per (position, UV) and its UV.
struct Layout {
  PolygonMesh mesh;
  std::vector<Vec2d> uv;
  int vertex(const Vec3d& p, const Vec2d& t) {
    mesh.positions.push_back(p);
    uv.push_back(t);
    return static_cast<int>(uv.size()) - 1;
  }
};

// An n x n grid of unit squares on z = 0, two triangles each, UV = xy * scale (+ offset).
Layout grid(int n, double scale = 1.0, Vec2d offset = {0, 0}, double z = 0) {
  Layout l;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) l.vertex({double(i), double(j), z}, {offset[0] + scale * i, offset[1] + scale * j});
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      l.mesh.add_face({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      l.mesh.add_face({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return l;
}

TEST(LayoutDefects, CleanGridHasNone) {
  const Layout l = grid(4);
  const LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
  EXPECT_EQ(d.faces, 32);
  EXPECT_EQ(d.islands, 1);
  EXPECT_EQ(d.flipped_faces, 0);
  EXPECT_EQ(d.overlapping_faces, 0);  // 48 shared interior edges, none counted
  EXPECT_EQ(d.inconsistent_winding_faces, 0);
  EXPECT_EQ(d.mirrored_island_faces, 0);
}

TEST(LayoutDefects, OneFlippedTriangleAndTheFaceItFoldsOnto) {
  // A strip of three triangles; the last one's free vertex is pulled back over the middle one.
  Layout l;
  const int a = l.vertex({0, 0, 0}, {0, 0}), b = l.vertex({1, 0, 0}, {1, 0});
  const int c = l.vertex({0, 1, 0}, {0, 1}), d = l.vertex({1, 1, 0}, {1, 1});
  const int e = l.vertex({2, 1, 0}, {0.6, 0.5});  // in 3D right of b-d; in UV left of it
  l.mesh.add_face({a, b, c});
  l.mesh.add_face({b, d, c});
  l.mesh.add_face({b, e, d});
  const LayoutDefects x = measure_layout_defects(l.mesh, l.uv);
  EXPECT_EQ(x.flipped_faces, 1);
  EXPECT_EQ(x.overlapping_faces, 2);  // the folded face and the one it covers
  EXPECT_EQ(x.islands, 1);
  EXPECT_EQ(x.mirrored_island_faces, 0);
}

TEST(LayoutDefects, TwoOverlappingIslands) {
  Layout l;
  // Two triangles far apart in 3D, each its own island, their UVs crossing.
  l.mesh.add_face({l.vertex({0, 0, 0}, {0, 0}), l.vertex({1, 0, 0}, {1, 0}), l.vertex({0, 1, 0}, {0, 1})});
  l.mesh.add_face({l.vertex({5, 0, 0}, {0.2, 0.2}), l.vertex({6, 0, 0}, {1.2, 0.2}), l.vertex({5, 1, 0}, {0.2, 1.2})});
  const LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
  EXPECT_EQ(d.islands, 2);
  EXPECT_EQ(d.overlapping_faces, 2);
  EXPECT_EQ(d.flipped_faces, 0);
}

TEST(LayoutDefects, TouchingIslandsDoNotOverlap) {
  // Two islands side by side sharing a UV edge (different 3D positions, so not joined), and a
  // third whose corner lies on the middle of the first one's edge: touching is not overlapping.
  Layout l;
  l.mesh.add_face({l.vertex({0, 0, 0}, {0, 0}), l.vertex({1, 0, 0}, {1, 0}), l.vertex({0, 1, 0}, {0, 1})});
  l.mesh.add_face({l.vertex({5, 0, 0}, {1, 0}), l.vertex({6, 1, 0}, {1, 1}), l.vertex({5, 1, 0}, {0, 1})});
  l.mesh.add_face({l.vertex({9, 0, 0}, {0.3, -1}), l.vertex({10, 0, 0}, {0.7, -1}), l.vertex({9, 1, 0}, {0.5, 0})});
  const LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
  EXPECT_EQ(d.islands, 3);
  EXPECT_EQ(d.overlapping_faces, 0);
  EXPECT_EQ(d.flipped_faces, 0);
  // Moved by one ulp into the first triangle, the corner overlaps it.
  l.uv.back()[1] = std::nextafter(0.0, 1.0);
  EXPECT_EQ(measure_layout_defects(l.mesh, l.uv).overlapping_faces, 2);
}

TEST(LayoutDefects, MirroredIslandIsCountedAsAWholeNotAsFlips) {
  Layout l = grid(3);
  Layout m = grid(3, 1.0, {10, 0}, 5);  // a second island, mirrored in u
  for (Vec2d& t : m.uv) t[0] = 20 - t[0];
  const int base = static_cast<int>(l.uv.size());
  for (std::size_t v = 0; v < m.uv.size(); ++v) l.vertex(m.mesh.positions[v], m.uv[v]);
  for (std::size_t f = 0; f < m.mesh.num_faces(); ++f) {
    const int* c = m.mesh.face_begin(f);
    l.mesh.add_face({base + c[0], base + c[1], base + c[2]});
  }
  const LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
  EXPECT_EQ(d.islands, 2);
  EXPECT_EQ(d.flipped_faces, 0);
  EXPECT_EQ(d.mirrored_island_faces, 18);
  EXPECT_EQ(d.overlapping_faces, 0);
}

TEST(LayoutDefects, FaceWoundAgainstItsNeighboursIsNotAFlipWhenItsTexelsContinue) {
  Layout l = grid(3);
  // The file winds face 7 the other way round; its UVs are the continuous ones.
  int* c = l.mesh.face_indices.data() + l.mesh.face_offsets[7];
  std::swap(c[1], c[2]);
  LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
  EXPECT_EQ(d.inconsistent_winding_faces, 1);
  EXPECT_EQ(d.flipped_faces, 0);
  EXPECT_EQ(d.overlapping_faces, 0);
  EXPECT_EQ(count_inconsistent_winding_faces(l.mesh, l.uv), 1);  // the winding pass alone
  // Mirroring its texels instead (its UV triangle turned over the shared diagonal) is a flip.
  Layout g = grid(3);
  const int* f7 = g.mesh.face_begin(7);  // (i, j), (i+1, j+1), (i, j+1) of cell 3
  const int far = f7[2];
  g.uv[far] = {g.uv[f7[0]][0] + 1, g.uv[f7[0]][1]};  // across the diagonal, onto face 6
  d = measure_layout_defects(g.mesh, g.uv);
  EXPECT_GE(d.flipped_faces, 1);
  EXPECT_EQ(d.inconsistent_winding_faces, 0);
  EXPECT_EQ(count_inconsistent_winding_faces(g.mesh, g.uv), 0);
}

TEST(LayoutDefects, ZeroAreaUvTriangleIsFlippedAndOverlapsNothing) {
  Layout l = grid(2);
  // Quantization collapses one triangle onto a line: corner 2 of face 0 onto its edge 0-1.
  const int* f0 = l.mesh.face_begin(0);
  Layout q = l;
  q.uv[f0[1]] = {0.5, 0.5};  // (1,0) -> on the line from (0,0) to (1,1)
  const LayoutDefects d = measure_layout_defects(q.mesh, q.uv);
  EXPECT_GE(d.flipped_faces, 1);
  // The 3D-degenerate triangle is left out: no orientation to keep.
  Layout z;
  z.mesh.add_face({z.vertex({0, 0, 0}, {0, 0}), z.vertex({1, 0, 0}, {1, 0}), z.vertex({2, 0, 0}, {0, 1})});
  EXPECT_EQ(measure_layout_defects(z.mesh, z.uv).flipped_faces, 0);
}

TEST(LayoutDefects, DoubleSidedCopyWithTheSameUvsIsOneUseOfItsTexels) {
  Layout l = grid(1);
  // The back face of each triangle: the same corners, the other winding.
  for (int f = 0; f < 2; ++f) {
    const int* c = l.mesh.face_begin(f);
    const int a = c[0], b = c[1], cc = c[2];
    l.mesh.add_face({a, cc, b});
  }
  const LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
  EXPECT_EQ(d.overlapping_faces, 0);
  // Seen from its own front the back copy's texels run mirrored: that is its winding against
  // the front face's, not a flip of the layout.
  EXPECT_EQ(d.flipped_faces, 0);
  EXPECT_EQ(d.inconsistent_winding_faces, 2);
}

// A 2 x 2 sheet of quads, each written a second time starting from its next corner (the copy a
// hex grid's doubled walls leave): the copy fans along the other diagonal, so its triangles are
// not the original's, yet it is the same polygon with the same texels: one use, not an overlap;
// written the same way round (or the other way round, a back face), never a flip.
TEST(LayoutDefects, PolygonCopyFannedFromAnotherCornerIsOneUseOfItsTexels) {
  for (const bool back : {false, true}) {
    Layout l;
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 2; ++i) l.vertex({double(i), double(j), 0}, {0.25 * i, 0.25 * j});
    auto id = [](int i, int j) { return j * 3 + i; };
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        l.mesh.add_face({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    for (int f = 0; f < 4; ++f) {
      const int* c = l.mesh.face_begin(f);
      std::vector<int> copy = {c[1], c[2], c[3], c[0]};
      if (back) copy = {c[1], c[0], c[3], c[2]};
      l.mesh.add_face(copy);
    }
    const LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
    EXPECT_EQ(d.overlapping_faces, 0) << (back ? "back copies" : "front copies");
    EXPECT_EQ(d.flipped_faces, 0) << (back ? "back copies" : "front copies");
    EXPECT_EQ(d.inconsistent_winding_faces, back ? 4 : 0);
  }
  // A different quad on the same four corners (a bow tie) is not a copy: it overlaps.
  Layout l;
  const int a = l.vertex({0, 0, 0}, {0, 0}), b = l.vertex({1, 0, 0}, {1, 0});
  const int c = l.vertex({1, 1, 0}, {1, 1}), e = l.vertex({0, 1, 0}, {0, 1});
  l.mesh.add_face({a, b, c, e});
  l.mesh.add_face({a, c, b, e});
  EXPECT_GT(measure_layout_defects(l.mesh, l.uv).overlapping_faces, 0);
}

TEST(RoundToStoredGrid, NudgesASliverTheGridWouldCollapse) {
  Layout l;
  // 1e-8 high: every corner rounds onto v = 0.25 (the grid is 2^-24, 6e-8).
  l.mesh.add_face({l.vertex({0, 0, 0}, {0.25, 0.25}), l.vertex({1, 0, 0}, {0.75, 0.25}),
                   l.vertex({0.5, 1e-3, 0}, {0.5, 0.25 + 1e-8})});
  ASSERT_EQ(measure_layout_defects(l.mesh, l.uv).flipped_faces, 0);
  std::vector<Vec2d> stored = l.uv;
  EXPECT_EQ(round_to_stored_grid(l.mesh, &stored), 1);
  EXPECT_EQ(measure_layout_defects(l.mesh, stored).flipped_faces, 0);
  for (const Vec2d& p : stored)
    for (double x : p) EXPECT_EQ(x, std::ldexp(std::nearbyint(std::ldexp(x, 24)), -24)) << "off the grid";
}

TEST(RoundToStoredGrid, MovesATJunctionCornerOffTheEdgeItTouches) {
  Layout l;
  l.mesh.add_face({l.vertex({0, 0, 0}, {0, 0}), l.vertex({1, 0, 0}, {0.5, 0}), l.vertex({0, 1, 0}, {0, 0.5})});
  // Its corner 1e-9 inside the first triangle's long edge (x + y = 0.5).
  l.mesh.add_face({l.vertex({0.5, 0.5, 0}, {0.25, 0.25 - 1e-9}), l.vertex({1, 1, 0}, {0.6, 0.3}),
                   l.vertex({0.6, 1.2, 0}, {0.3, 0.6})});
  ASSERT_EQ(measure_layout_defects(l.mesh, l.uv).overlapping_faces, 2);
  std::vector<Vec2d> stored = l.uv;
  EXPECT_GE(round_to_stored_grid(l.mesh, &stored), 1);
  EXPECT_EQ(measure_layout_defects(l.mesh, stored).overlapping_faces, 0);
  EXPECT_GE((stored[3][0] + stored[3][1] - 0.5) / std::sqrt(2.0), std::ldexp(1.0, -20));
}

TEST(Orient2d, ExactOnNearlyCollinearDoubles) {
  // Shewchuk's example: points 0.5 + k ulp against (12, 12) and (24, 24). With coordinates scaled
  // by 2^53 every value is an integer and the determinant is exact in 128 bits.
  __extension__ typedef __int128 I;
  const double ulp = std::ldexp(1.0, -53);
  int disagreements_naive = 0;
  for (int x = 0; x < 64; ++x)
    for (int y = 0; y < 64; ++y) {
      const Vec2d a{0.5 + x * ulp, 0.5 + y * ulp}, b{12, 12}, c{24, 24};
      const I ax = (I(1) << 52) + x, ay = (I(1) << 52) + y, bx = I(12) << 53, cx = I(24) << 53;
      const I det = (ax - cx) * (bx - cx) - (ay - cx) * (bx - cx);
      const int want = det > 0 ? 1 : det < 0 ? -1 : 0;
      EXPECT_EQ(internal::orient2d_sign(a, b, c), want) << x << " " << y;
      const double naive = (a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0]);
      disagreements_naive += ((naive > 0) - (naive < 0)) != want;
    }
  EXPECT_GT(disagreements_naive, 0);  // the case is hard: plain doubles get some wrong
}

}  // namespace
}  // namespace unfold
