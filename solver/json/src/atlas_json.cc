#include "unfold/json/atlas_json.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "unfold/json/options_json.h"

namespace unfold {
namespace {

using Json = nlohmann::json;

const char* const kChartKeys[] = {"max_angle_error", "max_area_distortion", "max_charts"};
const char* const kPackingKeys[] = {"resolution", "padding"};

template <std::size_t N>
Status check_keys(const Json& obj, const std::string& path, const char* const (&allowed)[N]) {
  if (!obj.is_object()) return InvalidArgument(path + ": must be an object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (std::none_of(std::begin(allowed), std::end(allowed), [&](const char* a) { return it.key() == a; })) {
      std::string all;
      for (const char* a : allowed) all += (all.empty() ? "" : ", ") + std::string(a);
      return InvalidArgument(path + "." + it.key() + ": unknown key (expected one of " + all + ")");
    }
  }
  return Status::Ok();
}

Status read_number(const Json& v, const std::string& path, double* out) {
  if (!v.is_number()) return InvalidArgument(path + ": must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) return InvalidArgument(path + ": must be finite");
  *out = d;
  return Status::Ok();
}

Status read_int(const Json& v, const std::string& path, int lo, int hi, int* out) {
  const bool integral = v.is_number_integer() || v.is_number_unsigned() ||
                        (v.is_number_float() && std::isfinite(v.get<double>()) &&
                         v.get<double>() == std::floor(v.get<double>()));
  if (!integral) return InvalidArgument(path + ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  const double d = v.get<double>();
  if (d < lo || d > hi)
    return InvalidArgument(path + ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  *out = static_cast<int>(d);
  return Status::Ok();
}

Json number(double d) {
  if (!std::isfinite(d)) return nullptr;
  return d;
}

}  // namespace

Status parse_atlas_keys(const Json& doc, AtlasOptions* atlas) {
  if (!doc.is_object()) return InvalidArgument("options: must be an object");
  AtlasOptions a = *atlas;
  if (auto it = doc.find("charts"); it != doc.end()) {
    if (Status s = check_keys(*it, "options.charts", kChartKeys); !s.ok()) return s;
    if (auto k = it->find("max_angle_error"); k != it->end())
      if (Status s = read_number(*k, "options.charts.max_angle_error", &a.charts.max_angle_error); !s.ok()) return s;
    if (auto k = it->find("max_area_distortion"); k != it->end())
      if (Status s = read_number(*k, "options.charts.max_area_distortion", &a.charts.max_area_distortion); !s.ok()) return s;
    if (auto k = it->find("max_charts"); k != it->end())
      if (Status s = read_int(*k, "options.charts.max_charts", 0, 1 << 30, &a.charts.max_charts); !s.ok()) return s;
  }
  if (auto it = doc.find("packing"); it != doc.end()) {
    if (Status s = check_keys(*it, "options.packing", kPackingKeys); !s.ok()) return s;
    if (auto k = it->find("resolution"); k != it->end())
      if (Status s = read_int(*k, "options.packing.resolution", 16, 16384, &a.packing.resolution); !s.ok()) return s;
    if (auto k = it->find("padding"); k != it->end())
      if (Status s = read_int(*k, "options.packing.padding", 0, 64, &a.packing.padding); !s.ok()) return s;
  }
  if (Status s = a.Validate(); !s.ok()) return InvalidArgument("options." + s.message());
  *atlas = a;
  return Status::Ok();
}

Status parse_atlas_options(const Json& doc, ParameterizeOptions* options, AtlasOptions* atlas) {
  if (!doc.is_object()) return parse_options(doc, options);  // its message for a non-object
  AtlasOptions a = *atlas;
  if (Status s = parse_atlas_keys(doc, &a); !s.ok()) return s;
  Json rest = doc;
  rest.erase("charts");
  rest.erase("packing");
  if (Status s = parse_options(rest, options); !s.ok()) return s;
  *atlas = a;
  return Status::Ok();
}

Json atlas_options_to_json(const AtlasOptions& a) {
  return {{"charts",
           {{"max_angle_error", number(a.charts.max_angle_error)},
            {"max_area_distortion", number(a.charts.max_area_distortion)},
            {"max_charts", a.charts.max_charts}}},
          {"packing", {{"resolution", a.packing.resolution}, {"padding", a.packing.padding}}}};
}

const std::vector<std::string>& atlas_stats_keys() {
  static const std::vector<std::string> keys = {"charts", "seam_length_ratio", "packing_efficiency",
                                                "texel_density_spread", "repairs", "chart_stats",
                                                "input_inconsistent_winding_faces",
                                                "quantization_fixes"};
  return keys;
}

Json atlas_stats_to_json(const Atlas& atlas) {
  Parameterization whole;
  whole.summary = atlas.summary;
  whole.metrics = atlas.metrics;
  Json doc = stats_to_json(whole);
  doc["charts"] = atlas.charts;
  doc["seam_length_ratio"] = number(atlas.seam_length_ratio);
  doc["packing_efficiency"] = number(atlas.packing_efficiency);
  doc["texel_density_spread"] = number(atlas.texel_density_spread);
  doc["repairs"] = atlas.repairs;
  doc["input_inconsistent_winding_faces"] = atlas.input_inconsistent_winding_faces;
  doc["quantization_fixes"] = atlas.quantization_fixes;
  Json charts = Json::array();
  for (std::size_t i = 0; i < atlas.chart_stats.size(); ++i) {
    const ChartStats& c = atlas.chart_stats[i];
    Parameterization p;
    p.summary = c.summary;
    p.metrics = c.metrics;
    Json j = stats_to_json(p);
    j.erase("notes");
    j.erase("energy");
    j["chart"] = static_cast<int>(i);
    j["area_3d"] = number(c.area_3d);
    charts.push_back(std::move(j));
  }
  doc["chart_stats"] = std::move(charts);
  return doc;
}

}  // namespace unfold
