#include "unfold/json/repack_json.h"

#include <cmath>

namespace unfold {
namespace {

using Json = nlohmann::json;

Json number(double d) {
  if (!std::isfinite(d)) return nullptr;
  return d;
}

}  // namespace

Status take_repack_keys(Json* doc, RepackRequest* out) {
  if (!doc->is_object()) return InvalidArgument("options: must be an object");
  RepackRequest r = *out;
  if (auto it = doc->find("mode"); it != doc->end()) {
    if (!it->is_string() || (*it != "unwrap" && *it != "repack")) {
      return InvalidArgument("options.mode: must be one of unwrap, repack");
    }
    r.repack = *it == "repack";
  }
  for (const char* key : {"source_texcoord", "keep_stacked", "repack_scale"}) {
    if (doc->contains(key) && !r.repack) {
      return InvalidArgument(std::string("options.") + key + ": applies to mode repack only");
    }
  }
  if (auto it = doc->find("source_texcoord"); it != doc->end()) {
    // glTF allows any n; 32 sets is far more than any asset carries.
    if (!it->is_number_integer() || *it < 0 || *it > 31) {
      return InvalidArgument("options.source_texcoord: must be an integer in [0, 31]");
    }
    r.source_texcoord = it->get<int>();
  }
  if (auto it = doc->find("keep_stacked"); it != doc->end()) {
    if (!it->is_boolean()) return InvalidArgument("options.keep_stacked: must be true or false");
    r.options.keep_stacked = it->get<bool>();
  }
  if (auto it = doc->find("repack_scale"); it != doc->end()) {
    if (*it == "common") {
      r.options.scale = RepackOptions::Scale::kCommon;
    } else if (*it == "texel_density") {
      r.options.scale = RepackOptions::Scale::kTexelDensity;
    } else {
      return InvalidArgument("options.repack_scale: must be one of common, texel_density");
    }
  }
  for (const char* key : {"mode", "source_texcoord", "keep_stacked", "repack_scale"})
    doc->erase(key);
  *out = r;
  return Status::Ok();
}

Json repack_request_to_json(const RepackRequest& request) {
  Json doc;
  doc["mode"] = request.repack ? "repack" : "unwrap";
  doc["source_texcoord"] = request.source_texcoord;
  doc["keep_stacked"] = request.options.keep_stacked;
  doc["repack_scale"] = RepackScaleName(request.options.scale);
  return doc;
}

Json repack_stats_to_json(const Repack& repack, const RepackOptions& options, std::size_t faces) {
  Json doc;
  doc["mode"] = "repack";
  doc["faces"] = faces;
  doc["islands"] = repack.islands;
  doc["stacks"] = repack.stacks;
  doc["stacked_islands"] = repack.stacked_islands;
  doc["keep_stacked"] = options.keep_stacked;
  doc["repack_scale"] = RepackScaleName(options.scale);
  doc["packing_efficiency_before"] = number(repack.packing_efficiency_before);
  doc["packing_efficiency"] = number(repack.packing_efficiency);
  doc["max_shape_error"] = number(repack.max_shape_error);
  doc["padding"] = repack.padding;
  doc["notes"] = repack.notes;
  return doc;
}

const std::vector<std::string>& repack_stats_keys() {
  static const std::vector<std::string> keys = {"mode",
                                                "faces",
                                                "islands",
                                                "stacks",
                                                "stacked_islands",
                                                "keep_stacked",
                                                "repack_scale",
                                                "packing_efficiency_before",
                                                "packing_efficiency",
                                                "max_shape_error",
                                                "padding",
                                                "notes"};
  return keys;
}

}  // namespace unfold
