// A picture of a UV layout: the triangles drawn in UV space, without antialiasing, as an RGBA
// image (and its PNG), for pipelines to look at (issue 19: GET /v1/jobs/{id}/uv.png and
// `unfold --uv-png`). The input is a triangulated layout with separate position and UV indices
// (an atlas with seams), most simply read from the OBJ text that the service and the CLI write
// for every result (`v`, `vt`, `f v/vt`), so that both draw from the same bytes.
//
// What is drawn, in this order, on a transparent background, v up (row 0 is v = 1), the image
// covering [0,1]^2 exactly (UVs outside it are clipped). A layout whose UVs do not all lie in
// [0,1]^2 (a disc keeps the solver's own scale) is first fitted into it, one scale for both axes
// and centred, as the glTF output of a disc is (UvImageOptions::fit; atlases and voxel models
// are packed in the unit square and drawn as they are):
//  1. every triangle filled flat (a pixel belongs to the triangle its centre lies in, decided
//     with exact integer edge functions on coordinates rounded to 1/256 pixel and a fixed
//     tie rule, so that triangles sharing an edge never both take a pixel and the bytes are the
//     same on every run); later triangles over earlier ones. Colour by UvColor;
//  2. flipped triangles (negative signed UV area) hatched in red (every pixel with
//     (column + row) % 4 == 0);
//  3. seams: every UV edge used by one triangle only (or by more than two), 1-pixel lines in a
//     near-black colour;
//  4. the unit square's outline: the image's border pixels, in grey;
//  5. chart colours only: a chart that covers pixels but lost all of them to 2-4 gets its first
//     pixel (row-major) back, so that every chart covering a pixel shows its colour.
// No Eigen and no JSON: the HTTP edge includes this header.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "unfold/status.h"
#include "unfold/uvimage/png.h"

namespace unfold::uvimage {

// A triangulated UV layout: triangle t has corners positions[position[t][k]] in 3D and
// uvs[uv[t][k]] in UV space, k = 0, 1, 2.
struct UvLayout {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<double, 2>> uvs;
  std::vector<std::array<int, 3>> position_triangles;  // into positions
  std::vector<std::array<int, 3>> uv_triangles;        // into uvs, parallel to position_triangles
};

// The layout of an OBJ text: `v x y z`, `vt u v`, `f v/vt ...` (also `f v/vt/vn`; 1-based or
// negative relative indices), every polygon fan-triangulated from its first corner; every other
// statement is ignored. kInvalidMesh, naming the line, for a malformed `v`, `vt` or `f`, an
// index that names no `v` / `vt` read before the face, or a face corner without a texture
// coordinate.
StatusOr<UvLayout> uv_layout_from_obj(std::string_view obj);

enum class UvColor {
  kChart,    // islands: one flat colour per chart, from a fixed palette, in order of first triangle
  kAngle,    // mean |3D angle - UV angle| over the corners, ramp 0 .. 0.5 rad
  kArea,     // log2((UV area / 3D area) / (total UV area / total 3D area)), ramp -2 .. 2
  kStretch,  // sigma_max / sigma_min of the 3D -> UV Jacobian, ramp 1 .. 4
};
// "chart", "angle", "area", "stretch".
const char* UvColorName(UvColor color);
std::optional<UvColor> UvColorFromName(std::string_view name);
// "chart, angle, area, stretch".
std::string UvColorNames();

constexpr int kMinUvImageSize = 16;
constexpr int kMaxUvImageSize = 4096;

struct UvImageOptions {
  int size = 1024;                 // the image is size x size pixels, kMinUvImageSize .. kMaxUvImageSize
  UvColor color = UvColor::kChart;
  bool overlays = true;  // the seams and the unit square (false: the fill and the flips alone)
  bool fit = true;       // a layout not inside [0,1]^2 is fitted into it (false: clipped)
};

// Charts: connected components of triangles that share a UV index (a corner), numbered in order
// of their first triangle. One entry per triangle.
std::vector<int> uv_charts(const UvLayout& layout);

// The colour of chart `chart` in the kChart picture: pairwise distinct for the first 2^21
// charts, every channel at least 128, opaque, and none of the overlay colours below.
std::array<std::uint8_t, 4> chart_color(int chart);

// Colours of the overlays (opaque RGBA).
constexpr std::array<std::uint8_t, 4> kSeamColor = {24, 24, 28, 255};
constexpr std::array<std::uint8_t, 4> kOutlineColor = {96, 96, 96, 255};
constexpr std::array<std::uint8_t, 4> kFlipColor = {230, 25, 25, 255};

// The picture. kInvalidArgument for a size out of range or indices out of range. Triangles with
// a non-finite UV, or a UV farther than 64 from the unit square, are not drawn.
StatusOr<Image> render_uv_image(const UvLayout& layout, const UvImageOptions& options);

// uv_layout_from_obj, render_uv_image and encode_png in one call.
StatusOr<std::string> render_uv_png(std::string_view obj, const UvImageOptions& options);

}  // namespace unfold::uvimage
