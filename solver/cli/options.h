// The solver's options from --preset, --options and --threads.
#pragma once

#include <string>

#include "args.h"
#include "unfold/atlas.h"
#include "unfold/parameterize.h"

namespace unfold::cli {

// Builds the effective options from --preset and --options. Returns -1 or an exit code.
// With `overwrite` (glTF), the top-level key "overwrite" is taken out of the document first;
// `preset` gets the effective preset name; `resolution_given` (voxel input) whether the
// document sets packing.resolution.
int build_options(const Args& args, ParameterizeOptions* options, AtlasOptions* atlas,
                  bool* overwrite = nullptr, std::string* preset = nullptr,
                  bool* resolution_given = nullptr);

}  // namespace unfold::cli
