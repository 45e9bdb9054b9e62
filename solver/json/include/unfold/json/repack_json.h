// JSON for the repack mode (unfold/repack.h): its top-level option keys and its stats.
// Pure conversions, no I/O, no threads, never throws.
//
//   "mode": "unwrap" | "repack",   // default unwrap (a new parameterization)
//   "source_texcoord": 0,          // repack, glTF: the TEXCOORD_n to repack, in [0, 31]
//   "keep_stacked": true,          // repack: coinciding islands stay stacked
//   "repack_scale": "common"       // repack: common | texel_density
// plus "packing" (atlas_json.h), which the repack reads too. The repack keys other than "mode"
// are refused outside mode repack ("options.keep_stacked: applies to mode repack only").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "unfold/repack.h"
#include "unfold/status.h"

namespace unfold {

struct RepackRequest {
  bool repack = false;      // "mode": "repack"
  RepackOptions options;    // keep_stacked and scale; packing is set from the atlas options
  int source_texcoord = 0;  // glTF input: TEXCOORD_n
};

// Takes the keys above out of *doc (an object; other keys are left for parse_atlas_options) into
// *out. kInvalidArgument naming the key; on error *out is unchanged.
Status take_repack_keys(nlohmann::json* doc, RepackRequest* out);

// The request's keys as take_repack_keys reads them, every one written ("mode" first).
nlohmann::json repack_request_to_json(const RepackRequest& request);

// The repack's stats:
//   mode ("repack"), faces, islands, stacks, stacked_islands, keep_stacked, repack_scale,
//   packing_efficiency_before, packing_efficiency, max_shape_error, padding, notes.
nlohmann::json repack_stats_to_json(const Repack& repack, const RepackOptions& options,
                                    std::size_t faces);

// Those keys, in that order (for tests and clients).
const std::vector<std::string>& repack_stats_keys();

}  // namespace unfold
