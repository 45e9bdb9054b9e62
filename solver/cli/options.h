// The solver's options from --preset, --options and --threads.
#pragma once

#include <string>

#include "args.h"
#include "unfold/atlas.h"
#include "unfold/json/repack_json.h"
#include "unfold/parameterize.h"

namespace unfold::cli {

// Builds the effective options from --preset and --options. Returns -1 or an exit code.
// With `overwrite` (glTF), the top-level key "overwrite" is taken out of the document first;
// `preset` gets the effective preset name; `resolution_given` (voxel input) whether the
// document sets packing.resolution. The repack keys (repack_json.h, --repack) are taken out
// into `repack` (its packing from the document's), or refused for input kinds without it.
// With `bake` (glTF unwrap), "bake" is taken out too (or --bake), and needs overwrite; without
// it, --bake or "bake" is refused.
int build_options(const Args& args, ParameterizeOptions* options, AtlasOptions* atlas,
                  bool* overwrite = nullptr, std::string* preset = nullptr,
                  bool* resolution_given = nullptr, RepackRequest* repack = nullptr,
                  bool* bake = nullptr);

// Whether --repack or the options' "mode": "repack" asks for a repack (main.cc picks the input
// kind by it). Options that cannot be read say no here: build_options reports them.
bool repack_requested(const Args& args);

}  // namespace unfold::cli
