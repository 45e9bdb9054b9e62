#include "unfold/unwrap_mesh.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace unfold {
namespace {

bool all_finite(const std::vector<Vec2d>& uv) {
  return std::all_of(uv.begin(), uv.end(),
                     [](const Vec2d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); });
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
