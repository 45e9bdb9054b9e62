// unfold_voxel: voxel volumes in (MagicaVoxel .vox, DGtal / simplevol .vol) and the textured
// glTF of their surfel mesh out. No Eigen, no threads; every failure is a Status.
//
// The readers never read out of bounds: every chunk and header size is checked against the bytes
// left before it is used, and the volume they would allocate is bounded (ReadLimits). Malformed
// content is kInvalidMesh naming the defect and its byte offset; valid features not handled are
// kUnsupported; unreadable files kIoError.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "unfold/digital.h"
#include "unfold/status.h"

namespace unfold::voxel {

using Rgba = std::array<std::uint8_t, 4>;

struct VoxelModel {
  // Object voxels hold their palette index (1..255); 0 is empty.
  digital::VoxelVolume volume;
  // palette[i] is the colour of index i (palette[0] unused). The file's RGBA chunk, else
  // MagicaVoxel's default palette; for .vol input a grey ramp (index = voxel value).
  std::array<Rgba, 256> palette{};
  bool has_colors = false;  // .vox: true (voxel colours are meaningful for the texture)
  int models = 0;           // .vox: models merged into the volume through the scene graph
  std::vector<std::string> notes;
};

struct ReadLimits {
  std::size_t max_file_bytes = std::size_t{1} << 30;
  std::size_t max_voxels = std::size_t{1} << 27;  // cells of the merged grid
};

// True for ".vox" / ".vol" (any case).
bool is_voxel_path(const std::string& path);

// MagicaVoxel .vox: "VOX " + version, a MAIN chunk whose children are SIZE / XYZI pairs (one per
// model; PACK gives their count in old files), RGBA (palette), the scene graph (nTRN with
// translation _t and rotation _r frames, nGRP, nSHP) that places the models, and chunks that are
// skipped (MATL, MATT, LAYR, rOBJ, rCAM, NOTE, IMAP and any unknown id). All models reachable
// from the scene graph (or, without one, every model at the origin) are merged into one grid.
StatusOr<VoxelModel> read_vox(const std::string& bytes, const ReadLimits& limits = {});

// DGtal / simplevol .vol: text header lines "Key: value" (X, Y, Z required; Voxel-Size,
// Center-X/Y/Z, Alpha-Color, Voxel-Endian, Int-Endian, Version optional, unknown keys ignored),
// a line "." ending the header, then X*Y*Z bytes, x fastest. The object is every voxel whose
// value is not Alpha-Color (default 0). Version 2 (1-byte voxels) only.
StatusOr<VoxelModel> read_vol(const std::string& bytes, const ReadLimits& limits = {});

// By extension (.vox / .vol), messages prefixed with the path.
StatusOr<VoxelModel> read_voxel_file(const std::string& path, const ReadLimits& limits = {});

// MagicaVoxel's default palette (0xAABBGGRR entries as RGBA bytes).
const std::array<Rgba, 256>& default_vox_palette();

}  // namespace unfold::voxel
