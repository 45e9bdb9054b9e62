#include "unfold/unwrap_mesh.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace unfold {
namespace {

bool all_finite(const std::vector<Vec2d>& uv) {
  return std::all_of(uv.begin(), uv.end(),
                     [](const Vec2d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); });
}

// A chart whose 95th percentile of sigma1 / sigma2 passes this has collapsed: its thinnest
// triangles round to zero or flip once stored as 32-bit floats (a disc the flip barrier held in
// a degenerate layout). The corpus discs stay below 15 (camel_b's safeguarded layout: 12).
constexpr double kCollapsedStretch = 1000;

// Triangles whose UV area, with the layout scaled into the unit square as the writers scale it,
// is below 2^-40 (a square of 2^-20 on a side): 32-bit storage rounds them flat or flips them.
int tiny_when_stored(const PolygonMesh& mesh, const std::vector<Vec2d>& uv) {
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (const Vec2d& p : uv)
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  if (!(extent > 0)) return 0;
  const double s2 = 1.0 / (extent * extent);
  int tiny = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* c = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k) {
      const Vec2d &a = uv[c[0]], &b = uv[c[k]], &d = uv[c[k + 1]];
      const double area = 0.5 * std::fabs((b[0] - a[0]) * (d[1] - a[1]) - (b[1] - a[1]) * (d[0] - a[0])) * s2;
      if (area < 0x1p-40) ++tiny;
    }
  }
  return tiny;
}

// Only where the caller asked for an injective free-boundary layout of the whole surface: with
// prevent_flips off the folds are accepted, pins and the circle boundaries pin the one chart.
bool folds_fall_back_to_atlas(const ParameterizeOptions& options) {
  return options.solver.prevent_flips && options.pins.empty() && options.boundary == BoundaryMode::kFree;
}

}  // namespace

StatusOr<MeshUnwrap> unwrap_mesh(const PolygonMesh& mesh, const ParameterizeOptions& options,
                                 const AtlasOptions& atlas_options,
                                 const ProgressCallback& progress) {
  MeshUnwrap out;
  StatusOr<Parameterization> result = parameterize(mesh, options, progress);
  if (result.ok()) {
    if (result->uv.size() != mesh.num_vertices() || !all_finite(result->uv)) {
      return SolverFailed("the solver returned invalid texture coordinates");
    }
    const int defects = result->metrics.flipped_faces + result->metrics.overlapping_faces;
    const bool collapsed = result->metrics.qc_p95 > kCollapsedStretch ||
                           100 * tiny_when_stored(mesh, result->uv) > static_cast<int>(mesh.num_faces());
    if ((defects > 0 || collapsed) && folds_fall_back_to_atlas(options)) {
      // The injectivity safeguard could not keep this disc's one chart unfolded: the atlas cuts
      // it into charts that do not fold (each checked, split where it folds), if it does better.
      StatusOr<Atlas> atlas = parameterize_atlas(mesh, options, atlas_options, progress);
      if (!atlas.ok() && atlas.status().code() == StatusCode::kCancelled) return atlas.status();
      const int atlas_defects =
          atlas.ok() ? atlas->metrics.flipped_faces + atlas->metrics.overlapping_faces : 0;
      if (atlas.ok() && all_finite(atlas->uv) &&
          (atlas_defects < defects || (collapsed && atlas_defects == 0 &&
                                       atlas->metrics.qc_p95 <= kCollapsedStretch))) {
        atlas->summary.notes.insert(
            atlas->summary.notes.begin(),
            collapsed ? "the disc's single chart collapsed (5% of its triangles stretched more than " +
                            std::to_string(static_cast<int>(kCollapsedStretch)) +
                            ":1, or 1% too small for 32-bit texture coordinates): laid out as an "
                            "atlas instead"
                      : "the disc's single chart folded (" +
                            std::to_string(result->metrics.flipped_faces) + " flipped, " +
                            std::to_string(result->metrics.overlapping_faces) +
                            " overlapping faces): laid out as an atlas instead");
        out.atlas = std::move(atlas).value();
        return out;
      }
    }
    out.disc = std::move(result).value();
    return out;
  }
  const StatusCode code = result.status().code();
  if (code != StatusCode::kNotADisc && code != StatusCode::kInvalidMesh) return result.status();
  StatusOr<Atlas> atlas = parameterize_atlas(mesh, options, atlas_options, progress);
  if (!atlas.ok()) {
    if (code == StatusCode::kInvalidMesh && atlas.status().code() != StatusCode::kCancelled) {
      return result.status();
    }
    return atlas.status();
  }
  if (!all_finite(atlas->uv)) return SolverFailed("the atlas has invalid texture coordinates");
  out.atlas = std::move(atlas).value();
  return out;
}

}  // namespace unfold
