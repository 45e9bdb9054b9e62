// The UV layout picture (uv_image.h): per-face colours, a fixed-point rasteriser with exact
// integer edge functions, then the overlays (flips, seams, the unit square).
#include "unfold/uvimage/uv_image.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

namespace unfold::uvimage {
namespace {

using Rgba = std::array<std::uint8_t, 4>;

// Coordinates are rounded to 1/kSubpixel pixel. With |u|, |v| <= kMaxUvMagnitude and a side of at
// most kMaxUvImageSize, a coordinate stays below 2^27 and an edge function below 2^55.
constexpr std::int64_t kSubpixel = 256;
constexpr double kMaxUvMagnitude = 65;

struct Point {
  std::int64_t x, y;
};

// floor(a / b) for b > 0.
std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// Image space: x to the right, y down (row 0 is v = 1), in 1/kSubpixel pixels.
Point to_image(const std::array<double, 2>& uv, int size) {
  const double scale = static_cast<double>(size) * static_cast<double>(kSubpixel);
  return {static_cast<std::int64_t>(std::floor(uv[0] * scale + 0.5)),
          static_cast<std::int64_t>(std::floor((1.0 - uv[1]) * scale + 0.5))};
}

std::int64_t edge(const Point& p, const Point& q, std::int64_t x, std::int64_t y) {
  return (q.x - p.x) * (y - p.y) - (q.y - p.y) * (x - p.x);
}

// Whether a pixel centre exactly on edge p -> q belongs to the triangle: of the two triangles on
// either side of an edge (which run it in opposite directions) exactly one takes it.
bool takes_ties(const Point& p, const Point& q) {
  const std::int64_t dx = q.x - p.x, dy = q.y - p.y;
  return dy > 0 || (dy == 0 && dx < 0);
}

// Calls paint(column, row) for every pixel whose centre lies in triangle abc (either
// orientation; nothing for a degenerate one), clipped to the image.
template <class Paint>
void fill_triangle(Point a, Point b, Point c, int size, Paint paint) {
  std::int64_t area = edge(a, b, c.x, c.y);
  if (area == 0) return;
  if (area < 0) std::swap(b, c);
  const Point p[3] = {a, b, c};
  const bool ties[3] = {takes_ties(a, b), takes_ties(b, c), takes_ties(c, a)};
  const std::int64_t half = kSubpixel / 2;
  const std::int64_t lo_x = std::min({a.x, b.x, c.x}), hi_x = std::max({a.x, b.x, c.x});
  const std::int64_t lo_y = std::min({a.y, b.y, c.y}), hi_y = std::max({a.y, b.y, c.y});
  // Pixels whose centre (i * kSubpixel + half) lies in [lo, hi].
  const std::int64_t c0 = std::max<std::int64_t>(0, floor_div(lo_x - half + kSubpixel - 1, kSubpixel));
  const std::int64_t c1 = std::min<std::int64_t>(size - 1, floor_div(hi_x - half, kSubpixel));
  const std::int64_t r0 = std::max<std::int64_t>(0, floor_div(lo_y - half + kSubpixel - 1, kSubpixel));
  const std::int64_t r1 = std::min<std::int64_t>(size - 1, floor_div(hi_y - half, kSubpixel));
  for (std::int64_t r = r0; r <= r1; ++r) {
    const std::int64_t y = r * kSubpixel + half;
    for (std::int64_t col = c0; col <= c1; ++col) {
      const std::int64_t x = col * kSubpixel + half;
      bool inside = true;
      for (int e = 0; e < 3 && inside; ++e) {
        const std::int64_t w = edge(p[e], p[(e + 1) % 3], x, y);
        inside = w > 0 || (w == 0 && ties[e]);
      }
      if (inside) paint(static_cast<int>(col), static_cast<int>(r));
    }
  }
}

// Calls paint(column, row) for the pixels of the line from the pixel holding p to the pixel
// holding q (Bresenham), clipped to the image.
template <class Paint>
void draw_line(const Point& p, const Point& q, int size, Paint paint) {
  std::int64_t x0 = floor_div(p.x, kSubpixel), y0 = floor_div(p.y, kSubpixel);
  const std::int64_t x1 = floor_div(q.x, kSubpixel), y1 = floor_div(q.y, kSubpixel);
  const std::int64_t dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const std::int64_t sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  std::int64_t err = dx + dy;
  for (;;) {
    if (x0 >= 0 && y0 >= 0 && x0 < size && y0 < size) paint(static_cast<int>(x0), static_cast<int>(y0));
    if (x0 == x1 && y0 == y1) return;
    const std::int64_t e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

// A colour ramp through evenly spaced stops, as a table of kRampSteps + 1 entries (4 segments of
// 64 steps, so that every stop is an entry).
constexpr int kRampSteps = 256;
using Ramp = std::array<Rgba, kRampSteps + 1>;

Ramp ramp(const std::vector<std::array<int, 3>>& stops) {
  Ramp table{};
  const int segments = static_cast<int>(stops.size()) - 1;
  for (int i = 0; i <= kRampSteps; ++i) {
    // Position i / kRampSteps along the ramp, in units of 1 / kRampSteps of a segment.
    const int pos = i * segments;
    const int s = std::min(pos / kRampSteps, segments - 1);
    const int f = pos - kRampSteps * s;  // 0 .. kRampSteps
    for (int k = 0; k < 3; ++k) {
      const int a = stops[s][k], b = stops[s + 1][k];
      table[i][k] = static_cast<std::uint8_t>((a * (kRampSteps - f) + b * f + kRampSteps / 2) / kRampSteps);
    }
    table[i][3] = 255;
  }
  return table;
}

// Sequential (viridis stops): low distortion dark blue, high yellow.
const Ramp& sequential_ramp() {
  static const Ramp table =
      ramp({{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}});
  return table;
}
// Diverging (cool-warm stops): shrunk blue, exact light grey, grown red-brown.
const Ramp& diverging_ramp() {
  static const Ramp table =
      ramp({{59, 76, 192}, {141, 176, 254}, {221, 221, 221}, {244, 154, 123}, {180, 4, 38}});
  return table;
}

// `value` in [lo, hi] onto the table; NaN (an undefined ratio: a zero-area 3D face) at the top.
Rgba ramp_color(const Ramp& table, double value, double lo, double hi) {
  double t = (value - lo) / (hi - lo);
  if (std::isnan(t)) t = 1;
  t = std::min(1.0, std::max(0.0, t));
  return table[static_cast<int>(std::floor(t * kRampSteps + 0.5))];
}

using Vec3 = std::array<double, 3>;
using Vec2 = std::array<double, 2>;

Vec3 sub3(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec2 sub2(const Vec2& a, const Vec2& b) { return {a[0] - b[0], a[1] - b[1]}; }
double dot3(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm3(const Vec3& a) { return std::sqrt(dot3(a, a)); }
Vec3 cross3(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double cross2(const Vec2& a, const Vec2& b) { return a[0] * b[1] - a[1] * b[0]; }

double angle3(const Vec3& a, const Vec3& b) { return std::atan2(norm3(cross3(a, b)), dot3(a, b)); }
double angle2(const Vec2& a, const Vec2& b) {
  return std::atan2(std::abs(cross2(a, b)), a[0] * b[0] + a[1] * b[1]);
}

struct Face {
  Vec3 p[3];
  Vec2 q[3];
  double area3() const { return 0.5 * norm3(cross3(sub3(p[1], p[0]), sub3(p[2], p[0]))); }
  double signed_area_uv() const { return 0.5 * cross2(sub2(q[1], q[0]), sub2(q[2], q[0])); }
};

Face face_of(const UvLayout& layout, std::size_t t) {
  Face f;
  for (int k = 0; k < 3; ++k) {
    f.p[k] = layout.positions[layout.position_triangles[t][k]];
    f.q[k] = layout.uvs[layout.uv_triangles[t][k]];
  }
  return f;
}

// Mean |3D angle - UV angle| over the three corners, radians.
double angle_error(const Face& f) {
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    sum += std::abs(angle3(sub3(f.p[i], f.p[k]), sub3(f.p[j], f.p[k])) -
                    angle2(sub2(f.q[i], f.q[k]), sub2(f.q[j], f.q[k])));
  }
  return sum / 3;
}

// sigma_max / sigma_min of the linear map taking the 3D triangle (in its own plane) to the UV one.
double stretch(const Face& f) {
  const Vec3 e1 = sub3(f.p[1], f.p[0]), e2 = sub3(f.p[2], f.p[0]);
  const double l1 = norm3(e1);
  if (!(l1 > 0)) return std::nan("");
  const double x2 = dot3(e2, e1) / l1;
  const double y2 = norm3(cross3(e1, e2)) / l1;
  if (!(y2 > 0)) return std::nan("");
  // Plane frame: corner 1 at (l1, 0), corner 2 at (x2, y2). J = [d1 d2] [[l1, x2], [0, y2]]^-1.
  const Vec2 d1 = sub2(f.q[1], f.q[0]), d2 = sub2(f.q[2], f.q[0]);
  const double a = d1[0] / l1, c = d1[1] / l1;
  const double b = (d2[0] - a * x2) / y2, d = (d2[1] - c * x2) / y2;
  // Singular values of [[a, b], [c, d]].
  const double e = (a + d) / 2, g = (a - d) / 2, h = (c + b) / 2, k = (c - b) / 2;
  const double q = std::hypot(e, k), r = std::hypot(g, h);
  const double smax = q + r, smin = std::abs(q - r);
  return smax / smin;  // inf when smin is 0
}

// One colour per triangle.
std::vector<Rgba> face_colors(const UvLayout& layout, UvColor mode, const std::vector<int>& chart) {
  const std::size_t n = layout.uv_triangles.size();
  std::vector<Rgba> colors(n);
  if (mode == UvColor::kChart) {
    for (std::size_t t = 0; t < n; ++t) colors[t] = chart_color(chart[t]);
    return colors;
  }
  double total3 = 0, total_uv = 0;
  if (mode == UvColor::kArea) {
    for (std::size_t t = 0; t < n; ++t) {
      const Face f = face_of(layout, t);
      total3 += f.area3();
      total_uv += std::abs(f.signed_area_uv());
    }
  }
  for (std::size_t t = 0; t < n; ++t) {
    const Face f = face_of(layout, t);
    switch (mode) {
      case UvColor::kChart:
        break;
      case UvColor::kAngle:
        colors[t] = ramp_color(sequential_ramp(), angle_error(f), 0, 0.5);
        break;
      case UvColor::kArea: {
        const double ratio = (std::abs(f.signed_area_uv()) / f.area3()) / (total_uv / total3);
        colors[t] = ramp_color(diverging_ramp(), std::log2(ratio), -2, 2);
        break;
      }
      case UvColor::kStretch:
        colors[t] = ramp_color(sequential_ramp(), stretch(f), 1, 4);
        break;
    }
  }
  return colors;
}

Status check_layout(const UvLayout& layout) {
  if (layout.position_triangles.size() != layout.uv_triangles.size()) {
    return InvalidArgument("uv image: position_triangles and uv_triangles differ in size");
  }
  for (std::size_t t = 0; t < layout.uv_triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int p = layout.position_triangles[t][k], q = layout.uv_triangles[t][k];
      if (p < 0 || static_cast<std::size_t>(p) >= layout.positions.size() || q < 0 ||
          static_cast<std::size_t>(q) >= layout.uvs.size()) {
        return InvalidArgument("uv image: triangle " + std::to_string(t) + " has an index out of range");
      }
    }
  }
  return Status::Ok();
}

bool drawable(const std::array<double, 2>& uv) {
  return std::isfinite(uv[0]) && std::isfinite(uv[1]) && std::abs(uv[0]) <= kMaxUvMagnitude &&
         std::abs(uv[1]) <= kMaxUvMagnitude;
}

}  // namespace

const char* UvColorName(UvColor color) {
  switch (color) {
    case UvColor::kChart:
      return "chart";
    case UvColor::kAngle:
      return "angle";
    case UvColor::kArea:
      return "area";
    case UvColor::kStretch:
      return "stretch";
  }
  return "chart";
}

std::optional<UvColor> UvColorFromName(std::string_view name) {
  for (UvColor c : {UvColor::kChart, UvColor::kAngle, UvColor::kArea, UvColor::kStretch}) {
    if (name == UvColorName(c)) return c;
  }
  return std::nullopt;
}

std::string UvColorNames() { return "chart, angle, area, stretch"; }

std::vector<int> uv_charts(const UvLayout& layout) {
  std::vector<int> parent(layout.uvs.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&parent](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const auto& t : layout.uv_triangles) {
    for (int k = 1; k < 3; ++k) {
      const int a = find(t[0]), b = find(t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<int> number(layout.uvs.size(), -1);
  std::vector<int> chart(layout.uv_triangles.size());
  int next = 0;
  for (std::size_t t = 0; t < layout.uv_triangles.size(); ++t) {
    int& n = number[find(layout.uv_triangles[t][0])];
    if (n < 0) n = next++;
    chart[t] = n;
  }
  return chart;
}

std::array<std::uint8_t, 4> chart_color(int chart) {
  // A bijection on 21 bits (odd multipliers and xor-shifts each are one), so that neighbouring
  // chart numbers get unrelated colours; then 7 bits a channel, each lifted into 128..255.
  constexpr std::uint32_t kMask = 0x1FFFFFu;
  std::uint32_t j = static_cast<std::uint32_t>(chart) & kMask;
  j = (j * 0x9E3779u + 0x0DA3F6u) & kMask;
  j ^= j >> 11;
  j = (j * 0x1B873u) & kMask;
  j ^= j >> 9;
  return {static_cast<std::uint8_t>(128 + (j & 127)), static_cast<std::uint8_t>(128 + ((j >> 7) & 127)),
          static_cast<std::uint8_t>(128 + ((j >> 14) & 127)), 255};
}

namespace {

UvLayout fitted_layout(const UvLayout& layout) {
  // The used UVs' bounds; the layout as it is when they lie in the unit square.
  double lo[2] = {HUGE_VAL, HUGE_VAL}, hi[2] = {-HUGE_VAL, -HUGE_VAL};
  for (const auto& tri : layout.uv_triangles) {
    for (int k = 0; k < 3; ++k) {
      const auto& q = layout.uvs[tri[k]];
      if (!std::isfinite(q[0]) || !std::isfinite(q[1])) continue;
      for (int d = 0; d < 2; ++d) {
        lo[d] = std::min(lo[d], q[d]);
        hi[d] = std::max(hi[d], q[d]);
      }
    }
  }
  const double eps = 1e-9;
  const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  if (!(extent > 0) || (lo[0] >= -eps && lo[1] >= -eps && hi[0] <= 1 + eps && hi[1] <= 1 + eps)) {
    return layout;
  }
  // One scale for both axes (angles and area ratios stay as they are), the layout centred.
  UvLayout out = layout;
  const double scale = 1.0 / extent;
  const double shift[2] = {0.5 * (1.0 - (hi[0] - lo[0]) * scale),
                           0.5 * (1.0 - (hi[1] - lo[1]) * scale)};
  for (auto& q : out.uvs) {
    for (int d = 0; d < 2; ++d) q[d] = (q[d] - lo[d]) * scale + shift[d];
  }
  return out;
}

}  // namespace

StatusOr<Image> render_uv_image(const UvLayout& input, const UvImageOptions& options) {
  const int size = options.size;
  if (size < kMinUvImageSize || size > kMaxUvImageSize) {
    return InvalidArgument("uv image: size must be " + std::to_string(kMinUvImageSize) + ".." +
                           std::to_string(kMaxUvImageSize) + ", got " + std::to_string(size));
  }
  if (Status s = check_layout(input); !s.ok()) return s;
  const UvLayout fitted = options.fit ? fitted_layout(input) : UvLayout();
  const UvLayout& layout = options.fit ? fitted : input;
  const std::size_t n = layout.uv_triangles.size();
  const std::vector<int> chart = uv_charts(layout);
  const std::vector<Rgba> colors = face_colors(layout, options.color, chart);

  Image img;
  img.width = img.height = size;
  const std::size_t pixels = static_cast<std::size_t>(size) * static_cast<std::size_t>(size);
  img.rgba.assign(4 * pixels, 0);
  std::vector<std::int32_t> owner(pixels, -1);  // the triangle each pixel was last filled by
  auto put = [&img, size](int col, int row, const Rgba& c) {
    std::memcpy(&img.rgba[4 * (static_cast<std::size_t>(row) * size + col)], c.data(), 4);
  };

  // 1. Fill.
  std::vector<char> drawn(n, 0);
  std::vector<Point> corner(3 * n);
  for (std::size_t t = 0; t < n; ++t) {
    const auto& uv = layout.uv_triangles[t];
    if (!drawable(layout.uvs[uv[0]]) || !drawable(layout.uvs[uv[1]]) || !drawable(layout.uvs[uv[2]])) {
      continue;
    }
    drawn[t] = 1;
    for (int k = 0; k < 3; ++k) corner[3 * t + k] = to_image(layout.uvs[uv[k]], size);
    fill_triangle(corner[3 * t], corner[3 * t + 1], corner[3 * t + 2], size, [&](int col, int row) {
      put(col, row, colors[t]);
      owner[static_cast<std::size_t>(row) * size + col] = static_cast<std::int32_t>(t);
    });
  }

  // 2. Flipped triangles, hatched.
  std::vector<char> flipped(n, 0);
  for (std::size_t t = 0; t < n; ++t) flipped[t] = drawn[t] && face_of(layout, t).signed_area_uv() < 0;
  for (int row = 0; row < size; ++row) {
    for (int col = 0; col < size; ++col) {
      const std::int32_t t = owner[static_cast<std::size_t>(row) * size + col];
      if (t >= 0 && flipped[t] && (col + row) % 4 == 0) put(col, row, kFlipColor);
    }
  }

  // 3. Seams: UV edges that are not shared by exactly two drawn triangles.
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * n);
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
  };
  for (std::size_t t = 0; t < n; ++t) {
    if (!drawn[t]) continue;
    const auto& uv = layout.uv_triangles[t];
    for (int k = 0; k < 3; ++k) edges.push_back(key(uv[k], uv[(k + 1) % 3]));
  }
  std::sort(edges.begin(), edges.end());
  auto uses = [&edges](std::uint64_t k) {
    const auto range = std::equal_range(edges.begin(), edges.end(), k);
    return range.second - range.first;
  };
  for (std::size_t t = 0; t < n && options.overlays; ++t) {
    if (!drawn[t]) continue;
    const auto& uv = layout.uv_triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (uses(key(uv[k], uv[(k + 1) % 3])) == 2) continue;
      draw_line(corner[3 * t + k], corner[3 * t + (k + 1) % 3], size,
                [&](int col, int row) { put(col, row, kSeamColor); });
    }
  }

  // 4. The unit square: the image's border.
  for (int i = 0; i < size && options.overlays; ++i) {
    put(i, 0, kOutlineColor);
    put(i, size - 1, kOutlineColor);
    put(0, i, kOutlineColor);
    put(size - 1, i, kOutlineColor);
  }

  // 5. Every chart that covers a pixel shows its colour somewhere.
  if (options.color == UvColor::kChart && n > 0) {
    const int charts = *std::max_element(chart.begin(), chart.end()) + 1;
    std::vector<char> visible(charts, 0);
    std::vector<std::int64_t> first(charts, -1);
    for (std::size_t i = 0; i < pixels; ++i) {
      if (owner[i] < 0) continue;
      const int c = chart[owner[i]];
      if (first[c] < 0) first[c] = static_cast<std::int64_t>(i);
      if (std::memcmp(&img.rgba[4 * i], colors[owner[i]].data(), 4) == 0) visible[c] = 1;
    }
    for (int c = 0; c < charts; ++c) {
      if (first[c] >= 0 && !visible[c]) {
        std::memcpy(&img.rgba[4 * static_cast<std::size_t>(first[c])], chart_color(c).data(), 4);
      }
    }
  }
  return img;
}

StatusOr<std::string> render_uv_png(std::string_view obj, const UvImageOptions& options) {
  StatusOr<UvLayout> layout = uv_layout_from_obj(obj);
  if (!layout.ok()) return layout.status();
  StatusOr<Image> img = render_uv_image(*layout, options);
  if (!img.ok()) return img.status();
  return encode_png(*img);
}

}  // namespace unfold::uvimage
