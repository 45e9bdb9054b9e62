// The UV layout picture (unfold/uvimage/uv_image.h): exact pixel sets of known triangles, the
// tie rule between neighbours, flips, charts, clipping, v up, the heat maps, the OBJ reader, and
// the same bytes on every run.
#include "unfold/uvimage/uv_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

namespace unfold::uvimage {
namespace {

using Rgba = std::array<std::uint8_t, 4>;

Rgba pixel(const Image& img, int col, int row) {
  const std::size_t i = 4 * (static_cast<std::size_t>(row) * img.width + col);
  return {img.rgba[i], img.rgba[i + 1], img.rgba[i + 2], img.rgba[i + 3]};
}

std::map<Rgba, int> histogram(const Image& img) {
  std::map<Rgba, int> h;
  for (int r = 0; r < img.height; ++r)
    for (int c = 0; c < img.width; ++c) ++h[pixel(img, c, r)];
  return h;
}

bool is_chart_color(const Rgba& c) {
  return c[3] == 255 && c != kSeamColor && c != kOutlineColor && c != kFlipColor;
}

// One triangle per (uv0, uv1, uv2), its own vt entries (its own chart), positions = UVs at z = 0.
UvLayout triangles(const std::vector<std::array<std::array<double, 2>, 3>>& tris) {
  UvLayout l;
  for (const auto& t : tris) {
    const int base = static_cast<int>(l.uvs.size());
    for (const auto& q : t) {
      l.uvs.push_back(q);
      l.positions.push_back({q[0], q[1], 0});
    }
    l.uv_triangles.push_back({base, base + 1, base + 2});
    l.position_triangles.push_back({base, base + 1, base + 2});
  }
  return l;
}

Image render(const UvLayout& l, int size, UvColor color = UvColor::kChart, bool overlays = true,
             bool fit = false) {
  UvImageOptions o;
  o.size = size;
  o.color = color;
  o.overlays = overlays;
  o.fit = fit;
  StatusOr<Image> img = render_uv_image(l, o);
  EXPECT_TRUE(img.ok()) << img.status().message();
  return img.ok() ? *img : Image{};
}

// Pixel (col, row) of a 20 x 20 image has its centre at u = (col + 0.5) / 20, v = 1 - (row + 0.5)
// / 20. The triangle (0.1, 0.1), (0.825, 0.1), (0.1, 0.825) holds the centres with col >= 2,
// rb >= 2 and col + rb <= 17 (rb = 19 - row, the row counted from the bottom); no centre lies on
// an edge.
bool in_test_triangle(int col, int row) {
  const int rb = 19 - row;
  return col >= 2 && rb >= 2 && col + rb <= 17;
}

TEST(UvImage, FilledTriangleHasExactPixels) {
  const UvLayout l = triangles({{{{0.1, 0.1}, {0.825, 0.1}, {0.1, 0.825}}}});
  const Image img = render(l, 20, UvColor::kChart, false);
  ASSERT_EQ(img.width, 20);
  ASSERT_EQ(img.height, 20);
  int covered = 0;
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 20; ++c) {
      const Rgba p = pixel(img, c, r);
      EXPECT_EQ(in_test_triangle(c, r), p == chart_color(0)) << c << "," << r;
      if (!in_test_triangle(c, r)) {
        EXPECT_EQ(p[3], 0) << "background is transparent";
      }
      covered += in_test_triangle(c, r);
    }
  EXPECT_EQ(covered, 105);  // 14 * 15 / 2
}

TEST(UvImage, NeighboursShareNoPixelAndLeaveNoGap) {
  // The unit square as two charts split along the diagonal, which runs through `size` pixel
  // centres (col + row-from-bottom = size - 1).
  const UvLayout l = triangles({{{{0, 0}, {1, 0}, {0, 1}}}, {{{1, 0}, {1, 1}, {0, 1}}}});
  for (int size : {16, 17, 64}) {
    const Image img = render(l, size, UvColor::kChart, false);
    const std::map<Rgba, int> h = histogram(img);
    ASSERT_EQ(h.size(), 2u) << "every pixel is one of the two charts";
    EXPECT_EQ(h.at(chart_color(0)) + h.at(chart_color(1)), size * size);
    const int strict = size * (size - 1) / 2;  // centres strictly on one side of the diagonal
    const int a = h.at(chart_color(0));
    EXPECT_TRUE(a == strict || a == strict + size) << a;  // the tie pixels all go one way
  }
}

TEST(UvImage, FlippedFacesAreHatched) {
  const UvLayout ccw = triangles({{{{0.1, 0.1}, {0.825, 0.1}, {0.1, 0.825}}}});
  const UvLayout cw = triangles({{{{0.1, 0.1}, {0.1, 0.825}, {0.825, 0.1}}}});
  const Image ok = render(ccw, 20, UvColor::kChart, false);
  const Image flipped = render(cw, 20, UvColor::kChart, false);
  int red = 0, expected = 0;
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 20; ++c) {
      EXPECT_NE(pixel(ok, c, r), kFlipColor);
      const bool hatch = in_test_triangle(c, r) && (c + r) % 4 == 0;
      expected += hatch;
      const Rgba p = pixel(flipped, c, r);
      red += p == kFlipColor;
      EXPECT_EQ(p == kFlipColor, hatch) << c << "," << r;
      if (in_test_triangle(c, r) && !hatch) {
        EXPECT_EQ(p, chart_color(0));
      }
    }
  EXPECT_EQ(red, expected);
  EXPECT_GT(red, 20);
  // With the overlays the flip is still marked.
  const std::map<Rgba, int> h = histogram(render(cw, 20));
  EXPECT_GT(h.count(kFlipColor), 0u);
}

TEST(UvImage, ChartColoursCountTheCharts) {
  UvLayout l;
  // Chart 0: a quad of two triangles sharing vt 1 and 2. Chart 1: another quad. Chart 2: a
  // triangle sharing positions with chart 0 but not its vt entries. Chart 3: a sliver of about
  // one pixel, all of it under its own seams.
  l.uvs = {{0.05, 0.05}, {0.45, 0.05}, {0.05, 0.45}, {0.45, 0.45},
           {0.55, 0.05}, {0.95, 0.05}, {0.55, 0.45}, {0.95, 0.45},
           {0.05, 0.55}, {0.45, 0.55}, {0.05, 0.95},
           {0.70, 0.70}, {0.73, 0.70}, {0.70, 0.73}};
  for (const auto& q : l.uvs) l.positions.push_back({q[0], q[1], 0});
  l.uv_triangles = {{0, 1, 2}, {1, 3, 2}, {4, 5, 6}, {5, 7, 6}, {8, 9, 10}, {11, 12, 13}};
  l.position_triangles = {{0, 1, 2}, {1, 3, 2}, {4, 5, 6}, {5, 7, 6}, {0, 1, 2}, {11, 12, 13}};
  const std::vector<int> charts = uv_charts(l);
  EXPECT_EQ(charts, (std::vector<int>{0, 0, 1, 1, 2, 3}));
  const Image img = render(l, 64);
  std::set<Rgba> colours;
  for (const auto& [c, count] : histogram(img)) {
    if (is_chart_color(c)) colours.insert(c);
  }
  EXPECT_EQ(colours, (std::set<Rgba>{chart_color(0), chart_color(1), chart_color(2), chart_color(3)}));
  const std::map<Rgba, int> h = histogram(img);
  EXPECT_GT(h.at(kSeamColor), 100);
  EXPECT_EQ(h.at(kOutlineColor), 4 * 64 - 4);
  EXPECT_EQ(pixel(img, 0, 0), kOutlineColor);
  EXPECT_EQ(pixel(img, 63, 63), kOutlineColor);
}

TEST(UvImage, ChartPaletteIsDistinctAndAvoidsTheOverlays) {
  std::set<Rgba> seen;
  for (int c = 0; c < 5000; ++c) {
    const Rgba col = chart_color(c);
    EXPECT_TRUE(is_chart_color(col));
    EXPECT_TRUE(seen.insert(col).second) << c;
  }
}

TEST(UvImage, SameBytesEveryRun) {
  StatusOr<UvLayout> l = uv_layout_from_obj(
      "v 0 0 0\nv 1 0 0\nv 1 1 0.3\nv 0 1 0\nvt 0.1 0.1\nvt 0.9 0.2\nvt 0.8 0.9\nvt 0.2 0.7\n"
      "f 1/1 2/2 3/3 4/4\n");
  ASSERT_TRUE(l.ok());
  for (UvColor color : {UvColor::kChart, UvColor::kAngle, UvColor::kArea, UvColor::kStretch}) {
    UvImageOptions o;
    o.size = 333;
    o.color = color;
    const std::string a = encode_png(*render_uv_image(*l, o));
    const std::string b = encode_png(*render_uv_image(*l, o));
    EXPECT_EQ(a, b);
    StatusOr<Image> back = decode_png(a);
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back->width, 333);
  }
}

TEST(UvImage, OutsideTheSquareIsClipped) {
  // A triangle around the whole square takes every pixel; one whose hypotenuse is the square's
  // diagonal takes the pixels below it (and the 32 on it, or not).
  const UvLayout big = triangles({{{{-0.5, -0.5}, {2.5, -0.5}, {-0.5, 2.5}}}});
  const Image img = render(big, 32, UvColor::kChart, false);
  const std::map<Rgba, int> h = histogram(img);
  EXPECT_EQ(h.at(chart_color(0)), 32 * 32);
  const UvLayout half = triangles({{{{-0.5, -0.5}, {1.5, -0.5}, {-0.5, 1.5}}}});
  const std::map<Rgba, int> hh = histogram(render(half, 32, UvColor::kChart, false));
  const int a = hh.at(chart_color(0));
  EXPECT_TRUE(a == 32 * 31 / 2 || a == 32 * 33 / 2) << a;
  // Entirely outside, and too far away to draw: nothing but the outline.
  const UvLayout away = triangles({{{{2, 2}, {3, 2}, {2, 3}}}, {{{1e9, 0}, {2e9, 0}, {1e9, 1}}}});
  const std::map<Rgba, int> ha = histogram(render(away, 16));
  EXPECT_EQ(ha.size(), 2u);
  EXPECT_EQ(ha.at(kOutlineColor), 60);
  EXPECT_EQ(ha.at(Rgba{0, 0, 0, 0}), 16 * 16 - 60);
}

TEST(UvImage, ALayoutOutsideTheSquareIsFitted) {
  // A disc keeps the solver's scale: [10, 14] x [2, 4] is drawn as [0, 1] x [0.25, 0.75], the
  // same as the layout moved there by hand, and one inside the square is not moved at all.
  const UvLayout far = triangles({{{{10, 2}, {14, 2}, {10, 4}}}, {{{14, 2}, {14, 4}, {10, 4}}}});
  const UvLayout there =
      triangles({{{{0, 0.25}, {1, 0.25}, {0, 0.75}}}, {{{1, 0.25}, {1, 0.75}, {0, 0.75}}}});
  EXPECT_EQ(render(far, 64, UvColor::kChart, true, true).rgba,
            render(there, 64, UvColor::kChart, true, false).rgba);
  const std::map<Rgba, int> h = histogram(render(far, 64, UvColor::kChart, false, true));
  EXPECT_EQ(h.at(chart_color(0)) + h.at(chart_color(1)), 64 * 32);  // two triangles, two charts
  const UvLayout inside = triangles({{{{0.1, 0.1}, {0.6, 0.1}, {0.1, 0.4}}}});
  EXPECT_EQ(render(inside, 32, UvColor::kChart, true, true).rgba,
            render(inside, 32, UvColor::kChart, true, false).rgba);
}

TEST(UvImage, VIsUp) {
  const UvLayout top = triangles({{{{0, 0.9}, {1, 0.9}, {0.5, 1}}}});
  const Image img = render(top, 20, UvColor::kChart, false);
  for (int c = 0; c < 20; ++c) {
    EXPECT_EQ(pixel(img, c, 19)[3], 0);
    EXPECT_EQ(pixel(img, c, 10)[3], 0);
  }
  EXPECT_EQ(pixel(img, 10, 1), chart_color(0));
}

TEST(UvImage, HeatMaps) {
  // An isometric layout: no angle error, no stretch, the mean area ratio.
  StatusOr<UvLayout> iso = uv_layout_from_obj(
      "v 0 0 5\nv 0.8 0 5\nv 0 0.8 5\nvt 0.1 0.1\nvt 0.9 0.1\nvt 0.1 0.9\nf 1/1 2/2 3/3\n");
  ASSERT_TRUE(iso.ok());
  const Rgba low = pixel(render(*iso, 32, UvColor::kAngle, false), 5, 26);
  EXPECT_EQ(low, (Rgba{68, 1, 84, 255}));
  EXPECT_EQ(pixel(render(*iso, 32, UvColor::kStretch, false), 5, 26), low);
  EXPECT_EQ(pixel(render(*iso, 32, UvColor::kArea, false), 5, 26), (Rgba{221, 221, 221, 255}));
  // Stretched 4x along u in 3D's terms (the 3D triangle 4x narrower): stretch 4, the ramp's top;
  // angle error large.
  StatusOr<UvLayout> stretched = uv_layout_from_obj(
      "v 0 0 0\nv 0.2 0 0\nv 0 0.8 0\nvt 0.1 0.1\nvt 0.9 0.1\nvt 0.1 0.9\nf 1/1 2/2 3/3\n");
  ASSERT_TRUE(stretched.ok());
  EXPECT_EQ(pixel(render(*stretched, 32, UvColor::kStretch, false), 5, 26), (Rgba{253, 231, 37, 255}));
  EXPECT_NE(pixel(render(*stretched, 32, UvColor::kAngle, false), 5, 26), low);
  // Two faces, one with 4x the other's UV area per 3D area: log2 ratios -1.2 and +0.8 around the
  // mean, on the blue and the red side.
  StatusOr<UvLayout> two = uv_layout_from_obj(
      "v 0 0 0\nv 0.4 0 0\nv 0 0.4 0\nv 0.5 0 0\nv 0.7 0 0\nv 0.5 0.2 0\n"
      "vt 0.05 0.05\nvt 0.45 0.05\nvt 0.05 0.45\nvt 0.5 0.05\nvt 0.9 0.05\nvt 0.5 0.45\n"
      "f 1/1 2/2 3/3\nf 4/4 5/5 6/6\n");
  ASSERT_TRUE(two.ok());
  const Image area = render(*two, 40, UvColor::kArea, false);
  const Rgba shrunk = pixel(area, 4, 34), grown = pixel(area, 22, 34);
  EXPECT_GT(shrunk[2], shrunk[0]);
  EXPECT_GT(grown[0], grown[2]);
}

TEST(UvImage, ObjReader) {
  StatusOr<UvLayout> l = uv_layout_from_obj(
      "# comment\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 0.5 0.5 0.5\nvn 0 0 1\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1 0\nusemtl x\ns 1\r\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf -4/-4 -2/-2 -1/-1\n");
  ASSERT_TRUE(l.ok()) << l.status().message();
  EXPECT_EQ(l->positions.size(), 4u);
  EXPECT_EQ(l->uvs.size(), 4u);
  EXPECT_EQ(l->uv_triangles,
            (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {0, 2, 3}}));
  EXPECT_EQ(l->position_triangles, l->uv_triangles);

  const StatusOr<UvLayout> no_vt = uv_layout_from_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  ASSERT_FALSE(no_vt.ok());
  EXPECT_EQ(no_vt.status().code(), StatusCode::kInvalidMesh);
  EXPECT_NE(no_vt.status().message().find("line 4"), std::string::npos) << no_vt.status().message();
  EXPECT_FALSE(uv_layout_from_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 4/1\n").ok());
  EXPECT_FALSE(uv_layout_from_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1//1 2//1 3//1\n").ok());
  EXPECT_FALSE(uv_layout_from_obj("v 0 x 0\n").ok());
  EXPECT_FALSE(uv_layout_from_obj("v 0 0 0\nvt 0 0\nf 1/1 1/1\n").ok());
  EXPECT_TRUE(uv_layout_from_obj("").ok());
}

TEST(UvImage, Options) {
  EXPECT_EQ(UvColorFromName("stretch"), UvColor::kStretch);
  EXPECT_FALSE(UvColorFromName("Chart").has_value());
  for (UvColor c : {UvColor::kChart, UvColor::kAngle, UvColor::kArea, UvColor::kStretch}) {
    EXPECT_EQ(UvColorFromName(UvColorName(c)), c);
  }
  const UvLayout l = triangles({{{{0, 0}, {1, 0}, {0, 1}}}});
  for (int size : {15, 4097, 0, -3}) {
    UvImageOptions o;
    o.size = size;
    StatusOr<Image> img = render_uv_image(l, o);
    ASSERT_FALSE(img.ok());
    EXPECT_EQ(img.status().code(), StatusCode::kInvalidArgument);
  }
  UvLayout bad = l;
  bad.uv_triangles[0][2] = 7;
  EXPECT_FALSE(render_uv_image(bad, {}).ok());
  UvImageOptions small;
  small.size = 16;
  StatusOr<std::string> png = render_uv_png("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", small);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->substr(1, 3), "PNG");
  EXPECT_FALSE(render_uv_png("f 1/1 2/2 3/3\n", small).ok());
}

}  // namespace
}  // namespace unfold::uvimage
