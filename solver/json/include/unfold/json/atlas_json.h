// JSON for the atlas path (unfold/atlas.h): the nested "charts" and "packing" option objects
// and the atlas stats document. Pure conversions, no I/O, no threads, never throws.
//
//   "charts":  {"max_angle_error": 0.12,      // radians, > 0
//               "max_area_distortion": 0.2,   // (0, 1]: 1 - area_ratio_mean allowed per chart
//               "max_charts": 0}              // integer >= 0, 0 = no limit
//   "packing": {"resolution": 1024,           // integer in [16, 16384] texels
//               "padding": 4}                 // integer in [0, 64] texels
// Unknown keys and bad values are kInvalidArgument naming the key path
// ("options.charts.max_angel: unknown key (expected one of ...)").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "unfold/atlas.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold {

// Takes "charts" and "packing" out of `doc` (an object) into *atlas and parses the remaining
// keys with parse_options() into *options. On error the outputs are left unchanged.
Status parse_atlas_options(const nlohmann::json& doc, ParameterizeOptions* options, AtlasOptions* atlas);

// Same for the atlas keys only; `doc` may hold other keys, which are ignored.
Status parse_atlas_keys(const nlohmann::json& doc, AtlasOptions* atlas);

nlohmann::json atlas_options_to_json(const AtlasOptions& atlas);

// stats_to_json() of the whole result (summary + metrics of all charts together), plus
//   charts (count), seam_length_ratio, packing_efficiency, texel_density_spread, repairs (array of strings),
//   chart_stats: [{chart, faces, area_3d, stats_to_json() keys of the chart's own layout}].
nlohmann::json atlas_stats_to_json(const Atlas& atlas);

// The keys atlas_stats_to_json adds to stats_keys().
const std::vector<std::string>& atlas_stats_keys();

}  // namespace unfold
