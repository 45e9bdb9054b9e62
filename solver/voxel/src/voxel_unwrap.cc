// The voxel path (voxel_unwrap.h): surfels -> one layout or the atlas -> GLB.
#include "unfold/voxel/voxel_unwrap.h"

#include <cmath>
#include <memory>
#include <utility>

#include "unfold/voxel/surfel_gltf.h"

namespace unfold::voxel {

int voxel_atlas_resolution(std::size_t surfels) {
  const double want = 6.0 * std::sqrt(static_cast<double>(surfels) / 0.5);
  int size = 256;
  while (size < want && size < 4096) size *= 2;
  return size;
}

StatusOr<VoxelUnwrap> unwrap_voxels(const VoxelModel& model, const VoxelUnwrapOptions& options,
                                    const ProgressCallback& progress) {
  digital::ExtractOptions extract;
  if (options.open_floor) {
    extract.clip_axis = 2;
    extract.clip_below = 0.25;  // grid units: the floor surfels have their centre at z = 0
  }
  StatusOr<digital::SurfelMesh> surfels = digital::extract_surfels(model.volume, extract);
  if (!surfels.ok()) return surfels.status();
  VoxelUnwrap out;
  out.surfels = std::move(surfels).value();
  const PolygonMesh& mesh = out.surfels.mesh;
  if (mesh.num_faces() == 0) return InvalidMesh("no surfels (empty object)");

  // Voxel input is a digital surface: say so (an explicit structure, e.g. "quad", still wins;
  // the lscm preset's midpoint constraints need the dual structure, which auto then picks).
  ParameterizeOptions po = options.parameterize;
  if (po.structure == Structure::kAuto && po.boundary_dual != BoundaryDual::kMidpoint)
    po.structure = Structure::kDigital;

  StatusOr<Parameterization> disc = parameterize(mesh, po, progress);
  if (disc.ok()) {
    out.disc = std::move(disc).value();
    return out;
  }
  if (disc.status().code() != StatusCode::kNotADisc) return disc.status();

  if (po.structure == Structure::kDigital && po.digital.face_normals.empty()) {
    const int steps = po.digital.normal_steps == DigitalOptions::kAutoSteps
                          ? digital::default_normal_steps(mesh.num_faces())
                          : po.digital.normal_steps;
    po.digital.object_normals =
        std::make_shared<const digital::SurfelNormalTable>(mesh, digital::estimate_surfel_normals(mesh, steps));
  }
  AtlasOptions ao = options.atlas;
  if (!options.atlas_resolution_given) ao.packing.resolution = voxel_atlas_resolution(mesh.num_faces());
  StatusOr<Atlas> atlas = parameterize_atlas(mesh, po, ao, progress);
  if (!atlas.ok()) return atlas.status();
  out.atlas = std::move(atlas).value();
  out.atlas_resolution = ao.packing.resolution;
  out.atlas_padding = ao.packing.padding;
  return out;
}

StatusOr<std::string> voxel_glb(const VoxelModel& model, const VoxelUnwrap& unwrap,
                                const ProgressCallback& progress) {
  const PolygonMesh& mesh = unwrap.surfels.mesh;
  const Atlas* atlas = unwrap.atlas ? &*unwrap.atlas : nullptr;
  if (!atlas && !unwrap.disc) return InvalidArgument("glb: nothing unwrapped");
  // The atlas: the surfel mesh split along the seams (one vertex per UV), faces in input order.
  PolygonMesh out_mesh = atlas ? split_mesh(mesh, *atlas) : mesh;
  std::vector<Rgba> colors;
  if (model.has_colors) {
    // MagicaVoxel is z-up, glTF y-up: (x, y, z) -> (x, z, -y), a rotation.
    for (auto& p : out_mesh.positions) p = {p[0], p[2], -p[1]};
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      if (atlas && atlas->face_chart[f] < 0) continue;  // dropped by the repair (split_mesh too)
      const auto& v = unwrap.surfels.face_voxel[f];
      colors.push_back(model.palette[model.volume.at(v[0], v[1], v[2])]);
    }
  }
  SurfelGlbOptions glb_options;
  glb_options.progress = progress;
  if (atlas) {
    glb_options.normalize_uv = false;
    glb_options.texture_size = unwrap.atlas_resolution;
    glb_options.gutter_texels = unwrap.atlas_padding;
  }
  return encode_surfel_glb(out_mesh, atlas ? atlas->uv : unwrap.disc->uv, colors, glb_options);
}

}  // namespace unfold::voxel
