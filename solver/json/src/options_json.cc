#include "unfold/json/options_json.h"

#include "unfold/json/bounded_json.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <exception>
#include <initializer_list>
#include <utility>

namespace unfold {
namespace {

using Json = nlohmann::json;

// ---- enum <-> name tables (the single source of the documented spellings) ----

template <class E>
struct EnumName {
  const char* name;
  E value;
};

constexpr EnumName<Structure> kStructures[] = {{"auto", Structure::kAuto},
                                               {"dual", Structure::kDual},
                                               {"triangle", Structure::kTriangle},
                                               {"quad", Structure::kQuad},
                                               {"digital", Structure::kDigital}};
constexpr EnumName<DualPoint> kDualPoints[] = {{"centroid", DualPoint::kCentroid},
                                               {"circumcenter", DualPoint::kCircumcenter},
                                               {"incenter", DualPoint::kIncenter}};
constexpr EnumName<BoundaryMode> kBoundaryModes[] = {{"free", BoundaryMode::kFree},
                                                     {"riemann", BoundaryMode::kRiemann},
                                                     {"fixed_circle", BoundaryMode::kFixedCircle}};
constexpr EnumName<BoundaryDual> kBoundaryDuals[] = {{"free", BoundaryDual::kFree},
                                                     {"midpoint", BoundaryDual::kMidpoint}};
constexpr EnumName<Algorithm> kAlgorithms[] = {{"auto", Algorithm::kAuto},
                                               {"lbfgs", Algorithm::kLbfgs},
                                               {"gauss_newton", Algorithm::kGaussNewton}};
constexpr EnumName<Initialization> kInitializations[] = {{"auto", Initialization::kAuto},
                                                         {"lscm", Initialization::kLscm},
                                                         {"circle", Initialization::kCircle},
                                                         {"tutte", Initialization::kTutte}};

template <class E, std::size_t N>
Json enum_to_json(const EnumName<E> (&table)[N], E value) {
  for (const auto& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return nullptr;  // out-of-range enum value (e.g. a bad cast): parse_options rejects it
}

// ---- key set of each object ----

const char* const kTopKeys[] = {"preset",     "weights",  "structure",
                                "dual_point", "boundary", "boundary_dual_points",
                                "pins",       "solver",   "digital"};
const char* const kWeightKeys[] = {"conformal",   "circle", "boundary_length",
                                   "edge_length", "area",   "boundary_angle"};
const char* const kDigitalKeys[] = {"normal_steps", "min_tangent_cos"};
const char* const kSolverKeys[] = {"algorithm",    "max_iterations", "tolerance",
                                   "time_limit_s", "prevent_flips",  "initialization"};
const char* const kPinKeys[] = {"vertex", "uv"};

template <class Range>
std::string join(const Range& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

// ---- error helpers ----

const char* type_name(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    case Json::value_t::binary:
      return "binary data";
    case Json::value_t::discarded:
      return "a discarded value";
  }
  return "an unknown value";
}

// "got -3", "got \"foo\"", "got an object", ... (short: long values are cut).
std::string got(const Json& v) {
  if (v.is_binary() || v.is_discarded()) return std::string("got ") + type_name(v);
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isnan(d)) return "got nan";
    if (std::isinf(d)) return d > 0 ? "got inf" : "got -inf";
  }
  // Containers: shown when short (and free of non-finite numbers, which dump() writes as null).
  std::string text = v.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (v.is_object() || v.is_array()) {
    if (text.size() > 40 || text.find("null") != std::string::npos) {
      return std::string("got ") + type_name(v);
    }
    return "got " + text;
  }
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return "got " + text;
}

Status error(const std::string& path, const std::string& what) {
  return InvalidArgument(path + ": " + what);
}

// ---- typed readers: each either stores the value or returns an error naming `path` ----

Status check_object(const Json& v, const std::string& path) {
  if (!v.is_object()) return error(path, "must be an object, " + got(v));
  return Status::Ok();
}

template <std::size_t N>
Status check_keys(const Json& obj, const std::string& path, const char* const (&allowed)[N]) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string& key = it.key();
    const bool known = std::any_of(std::begin(allowed), std::end(allowed),
                                   [&](const char* a) { return key == a; });
    if (!known) {
      return error(path + "." + key, "unknown key (expected one of " + join(allowed) + ")");
    }
  }
  return Status::Ok();
}

Status read_finite(const Json& v, const std::string& path, double* out) {
  if (!v.is_number()) return error(path, "must be a number, " + got(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) return error(path, "must be a finite number, " + got(v));
  *out = d;
  return Status::Ok();
}

Status read_non_negative(const Json& v, const std::string& path, double* out) {
  double d = 0;
  if (!v.is_number() || !read_finite(v, path, &d).ok() || !(d >= 0)) {
    return error(path, "must be a finite number >= 0, " + got(v));
  }
  *out = d;
  return Status::Ok();
}

// Integers in [lo, hi]; integral floats (1e3, 200.0) are accepted too.
Status read_int(const Json& v, const std::string& path, std::int64_t lo, std::int64_t hi,
                const std::string& what, int* out) {
  const Status bad = error(path, "must be " + what + ", " + got(v));
  std::int64_t value = 0;
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(hi)) return bad;
    value = static_cast<std::int64_t>(u);
  } else if (v.is_number_integer()) {
    value = v.get<std::int64_t>();
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d) || d != std::floor(d) || d < static_cast<double>(lo) ||
        d > static_cast<double>(hi)) {
      return bad;
    }
    value = static_cast<std::int64_t>(d);
  } else {
    return bad;
  }
  if (value < lo || value > hi) return bad;
  *out = static_cast<int>(value);
  return Status::Ok();
}

Status read_bool(const Json& v, const std::string& path, bool* out) {
  if (!v.is_boolean()) return error(path, "must be true or false, " + got(v));
  *out = v.get<bool>();
  return Status::Ok();
}

template <class E, std::size_t N>
Status read_enum(const Json& v, const std::string& path, const EnumName<E> (&table)[N], E* out) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.emplace_back(entry.name);
  const Status bad = error(path, "must be one of " + join(names) + ", " + got(v));
  if (!v.is_string()) return bad;
  const std::string& s = v.get_ref<const std::string&>();
  for (const auto& entry : table) {
    if (s == entry.name) {
      *out = entry.value;
      return Status::Ok();
    }
  }
  return bad;
}

#define UNFOLD_RETURN_IF_ERROR(expr)   \
  do {                                 \
    Status _status = (expr);           \
    if (!_status.ok()) return _status; \
  } while (false)

Status read_weights(const Json& v, const std::string& path, EnergyWeights* w) {
  UNFOLD_RETURN_IF_ERROR(check_object(v, path));
  UNFOLD_RETURN_IF_ERROR(check_keys(v, path, kWeightKeys));
  const std::pair<const char*, double*> fields[] = {{"conformal", &w->conformal},
                                                    {"circle", &w->circle},
                                                    {"boundary_length", &w->boundary_length},
                                                    {"edge_length", &w->edge_length},
                                                    {"area", &w->area},
                                                    {"boundary_angle", &w->boundary_angle}};
  for (const auto& [key, field] : fields) {
    auto it = v.find(key);
    if (it != v.end()) UNFOLD_RETURN_IF_ERROR(read_non_negative(*it, path + "." + key, field));
  }
  return Status::Ok();
}

Status read_pin(const Json& v, const std::string& path, Pin* pin) {
  if (!v.is_object()) {
    return error(path, "must be an object {\"vertex\": int, \"uv\": [u, v]}, " + got(v));
  }
  UNFOLD_RETURN_IF_ERROR(check_keys(v, path, kPinKeys));
  auto vertex = v.find("vertex");
  if (vertex == v.end()) return error(path + ".vertex", "missing (required)");
  UNFOLD_RETURN_IF_ERROR(
      read_int(*vertex, path + ".vertex", 0, INT_MAX, "an integer >= 0", &pin->vertex));
  auto uv = v.find("uv");
  if (uv == v.end()) return error(path + ".uv", "missing (required)");
  if (!uv->is_array() || uv->size() != 2) {
    return error(path + ".uv", "must be an array of 2 numbers [u, v], " + got(*uv));
  }
  for (std::size_t i = 0; i < 2; ++i) {
    UNFOLD_RETURN_IF_ERROR(
        read_finite((*uv)[i], path + ".uv[" + std::to_string(i) + "]", &pin->uv[i]));
  }
  return Status::Ok();
}

Status read_pins(const Json& v, const std::string& path, std::vector<Pin>* pins) {
  if (!v.is_array()) return error(path, "must be an array of pins, " + got(v));
  std::vector<Pin> result;
  result.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    Pin pin;
    UNFOLD_RETURN_IF_ERROR(read_pin(v[i], path + "[" + std::to_string(i) + "]", &pin));
    result.push_back(pin);
  }
  *pins = std::move(result);
  return Status::Ok();
}

Status read_solver(const Json& v, const std::string& path, SolverOptions* s) {
  UNFOLD_RETURN_IF_ERROR(check_object(v, path));
  UNFOLD_RETURN_IF_ERROR(check_keys(v, path, kSolverKeys));
  if (auto it = v.find("algorithm"); it != v.end()) {
    UNFOLD_RETURN_IF_ERROR(read_enum(*it, path + ".algorithm", kAlgorithms, &s->algorithm));
  }
  if (auto it = v.find("max_iterations"); it != v.end()) {
    UNFOLD_RETURN_IF_ERROR(read_int(*it, path + ".max_iterations", 1, 100000,
                                    "an integer in [1, 100000]", &s->max_iterations));
  }
  if (auto it = v.find("tolerance"); it != v.end()) {
    double d = 0;
    if (!it->is_number() || !read_finite(*it, path, &d).ok() || !(d > 0 && d < 1)) {
      return error(path + ".tolerance", "must be a number in (0, 1), " + got(*it));
    }
    s->tolerance = d;
  }
  if (auto it = v.find("time_limit_s"); it != v.end()) {
    UNFOLD_RETURN_IF_ERROR(read_non_negative(*it, path + ".time_limit_s", &s->time_limit_s));
  }
  if (auto it = v.find("prevent_flips"); it != v.end()) {
    UNFOLD_RETURN_IF_ERROR(read_bool(*it, path + ".prevent_flips", &s->prevent_flips));
  }
  if (auto it = v.find("initialization"); it != v.end()) {
    UNFOLD_RETURN_IF_ERROR(
        read_enum(*it, path + ".initialization", kInitializations, &s->initialization));
  }
  return Status::Ok();
}

// "digital": {"normal_steps": "auto" | integer in [0, 100000],
//             "min_tangent_cos": "auto" | number in [0.001, 0.9]}.
Status read_digital(const Json& v, const std::string& path, DigitalOptions* d) {
  UNFOLD_RETURN_IF_ERROR(check_object(v, path));
  UNFOLD_RETURN_IF_ERROR(check_keys(v, path, kDigitalKeys));
  if (auto it = v.find("normal_steps"); it != v.end()) {
    if (it->is_string() && it->get_ref<const std::string&>() == "auto") {
      d->normal_steps = DigitalOptions::kAutoSteps;
    } else {
      UNFOLD_RETURN_IF_ERROR(read_int(*it, path + ".normal_steps", 0, 100000,
                                      "\"auto\" or an integer in [0, 100000]", &d->normal_steps));
    }
  }
  if (auto it = v.find("min_tangent_cos"); it != v.end()) {
    if (it->is_string() && it->get_ref<const std::string&>() == "auto") {
      d->min_tangent_cos = DigitalOptions::kAutoTangentCos;
    } else {
      double c = 0;
      if (!it->is_number() || !read_finite(*it, path, &c).ok() || !(c >= 0.001 && c <= 0.9))
        return error(path + ".min_tangent_cos", "must be \"auto\" or a number in [0.001, 0.9], " + got(*it));
      d->min_tangent_cos = c;
    }
  }
  return Status::Ok();
}

Status parse_document(const Json& doc, ParameterizeOptions* out) {
  const std::string root = "options";
  UNFOLD_RETURN_IF_ERROR(check_object(doc, root));
  UNFOLD_RETURN_IF_ERROR(check_keys(doc, root, kTopKeys));

  // 1. The preset resets everything to its defaults.
  std::string preset = "abf_like";
  if (auto it = doc.find("preset"); it != doc.end()) {
    const auto& names = preset_names();
    const bool known =
        it->is_string() &&
        std::find(names.begin(), names.end(), it->get_ref<const std::string&>()) != names.end();
    if (!known) return error(root + ".preset", "must be one of " + join(names) + ", " + got(*it));
    preset = it->get<std::string>();
  }
  ParameterizeOptions options;
  if (Status s = apply_preset(preset, &options); !s.ok()) {
    return error(root + ".preset", s.message());
  }

  // 2. Explicit keys override single fields.
  if (auto it = doc.find("weights"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(read_weights(*it, root + ".weights", &options.weights));
  }
  if (auto it = doc.find("structure"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(read_enum(*it, root + ".structure", kStructures, &options.structure));
  }
  if (auto it = doc.find("dual_point"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(read_enum(*it, root + ".dual_point", kDualPoints, &options.dual_point));
  }
  if (auto it = doc.find("boundary"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(read_enum(*it, root + ".boundary", kBoundaryModes, &options.boundary));
  }
  if (auto it = doc.find("boundary_dual_points"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(
        read_enum(*it, root + ".boundary_dual_points", kBoundaryDuals, &options.boundary_dual));
  }
  if (auto it = doc.find("pins"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(read_pins(*it, root + ".pins", &options.pins));
  }
  if (auto it = doc.find("solver"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(read_solver(*it, root + ".solver", &options.solver));
  }
  if (auto it = doc.find("digital"); it != doc.end()) {
    UNFOLD_RETURN_IF_ERROR(read_digital(*it, root + ".digital", &options.digital));
  }

  // 3. Cross-field checks belong to the solver. Its messages name fields relative to the options
  //    ("weights.circle: ..."); prefix them so that every message starts with the key path.
  if (Status s = options.Validate(); !s.ok()) return Status(s.code(), root + "." + s.message());
  *out = std::move(options);
  return Status::Ok();
}

#undef UNFOLD_RETURN_IF_ERROR

// Where the text parser stopped, as a key path: nlohmann refuses numbers that overflow a double
// ("1e999") while parsing, before any key is known; this SAX pass finds the key for the message.
class PathTracker {
 public:
  using string_t = Json::string_t;

  bool null() { return value(); }
  bool boolean(bool) { return value(); }
  bool number_integer(Json::number_integer_t) { return value(); }
  bool number_unsigned(Json::number_unsigned_t) { return value(); }
  bool number_float(Json::number_float_t, const string_t&) { return value(); }
  bool string(string_t&) { return value(); }
  bool binary(Json::binary_t&) { return value(); }
  bool start_object(std::size_t) {
    value();
    frames_.push_back(Frame{false, "", 0, false});
    return true;
  }
  bool key(string_t& k) {
    frames_.back().key = k;
    return true;
  }
  bool end_object() {
    frames_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    value();
    frames_.push_back(Frame{true, "", 0, false});
    return true;
  }
  bool end_array() {
    frames_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) {
    failed_ = true;
    position_ = position;
    last_token_ = last_token;
    exception_id_ = ex.id;
    // The failing value has not been counted yet: in an array it is the next element.
    path_ = "options";
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      const bool innermost = i + 1 == frames_.size();
      if (f.array) {
        const std::size_t index = innermost ? (f.seen ? f.index + 1 : 0) : f.index;
        path_ += "[" + std::to_string(index) + "]";
      } else {
        path_ += "." + f.key;
      }
    }
    return false;
  }

  bool failed() const { return failed_; }
  int exception_id() const { return exception_id_; }
  const std::string& path() const { return path_; }
  const std::string& last_token() const { return last_token_; }
  std::size_t position() const { return position_; }

 private:
  struct Frame {
    bool array;
    std::string key;    // objects: the current key
    std::size_t index;  // arrays: the current element
    bool seen;          // arrays: some element started
  };
  bool value() {
    if (!frames_.empty() && frames_.back().array) {
      Frame& f = frames_.back();
      if (f.seen) ++f.index;
      f.seen = true;
    }
    return true;
  }

  std::vector<Frame> frames_;
  bool failed_ = false;
  int exception_id_ = 0;
  std::size_t position_ = 0;
  std::string last_token_;
  std::string path_;
};

// "line 3, column 7" (1-based) of the character at 0-based byte offset `offset`.
std::string line_column(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

Json number(double d) {
  if (!std::isfinite(d)) return nullptr;
  return d;
}

}  // namespace

Status parse_options(const nlohmann::json& doc, ParameterizeOptions* out) {
  try {
    return parse_document(doc, out);
  } catch (const std::exception& e) {  // not expected: every access is type-checked first
    return InvalidArgument(std::string("options: ") + e.what());
  }
}

Status parse_options(std::string_view text, ParameterizeOptions* out) {
  if (Status s = check_json_depth(text, kMaxOptionsDepth, "options"); !s.ok()) return s;
  Json doc;
  try {
    doc = Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    if (e.id == 406) {  // out_of_range.406: a number too large for a double; name its key
      PathTracker tracker;
      try {
        Json::sax_parse(text.begin(), text.end(), &tracker);
      } catch (const std::exception&) {
        tracker = PathTracker();
      }
      if (tracker.failed() && tracker.exception_id() == 406) {
        // position() is just past the offending token.
        const std::size_t token_start = tracker.position() >= tracker.last_token().size()
                                            ? tracker.position() - tracker.last_token().size()
                                            : 0;
        return InvalidArgument(tracker.path() + ": number too large for a double, got " +
                               tracker.last_token() + " (at " + line_column(text, token_start) +
                               ")");
      }
    }
    // e.what(): "[json.exception.parse_error.101] parse error at line 1, column 12: ..."
    std::string what = e.what();
    if (!what.empty() && what[0] == '[') {
      const std::size_t end = what.find("] ");
      if (end != std::string::npos) what.erase(0, end + 2);
    }
    return InvalidArgument("options: invalid JSON: " + what);
  }
  return parse_options(doc, out);
}

Status parse_options(const std::string& text, ParameterizeOptions* out) {
  return parse_options(std::string_view(text), out);
}

Status parse_options(const char* text, ParameterizeOptions* out) {
  return parse_options(std::string_view(text ? text : ""), out);
}

nlohmann::json options_to_json(const ParameterizeOptions& o) {
  Json doc = Json::object();
  doc["weights"] = {{"conformal", number(o.weights.conformal)},
                    {"circle", number(o.weights.circle)},
                    {"boundary_length", number(o.weights.boundary_length)},
                    {"edge_length", number(o.weights.edge_length)},
                    {"area", number(o.weights.area)},
                    {"boundary_angle", number(o.weights.boundary_angle)}};
  doc["structure"] = enum_to_json(kStructures, o.structure);
  doc["dual_point"] = enum_to_json(kDualPoints, o.dual_point);
  doc["boundary"] = enum_to_json(kBoundaryModes, o.boundary);
  doc["boundary_dual_points"] = enum_to_json(kBoundaryDuals, o.boundary_dual);
  Json pins = Json::array();
  for (const Pin& p : o.pins) {
    pins.push_back({{"vertex", p.vertex}, {"uv", Json::array({number(p.uv[0]), number(p.uv[1])})}});
  }
  doc["pins"] = std::move(pins);
  doc["solver"] = {{"algorithm", enum_to_json(kAlgorithms, o.solver.algorithm)},
                   {"max_iterations", o.solver.max_iterations},
                   {"tolerance", number(o.solver.tolerance)},
                   {"time_limit_s", number(o.solver.time_limit_s)},
                   {"prevent_flips", o.solver.prevent_flips},
                   {"initialization", enum_to_json(kInitializations, o.solver.initialization)}};
  // Written only when not automatic, so documents of non-digital options stay as they were.
  if (o.digital.normal_steps != DigitalOptions::kAutoSteps) doc["digital"]["normal_steps"] = o.digital.normal_steps;
  if (o.digital.min_tangent_cos != DigitalOptions::kAutoTangentCos)
    doc["digital"]["min_tangent_cos"] = number(o.digital.min_tangent_cos);
  return doc;
}

const std::vector<std::string>& stats_keys() {
  static const std::vector<std::string> keys = {"faces",
                                                "vertices",
                                                "angle_error_mean_rad",
                                                "angle_error_max_rad",
                                                "area_ratio_mean",
                                                "length_ratio_mean",
                                                "stretch_l2",
                                                "stretch_linf",
                                                "qc_mean",
                                                "qc_p95",
                                                "flipped_faces",
                                                "overlapping_faces",
                                                "iterations",
                                                "termination",
                                                "energy",
                                                "time_ms",
                                                "algorithm",
                                                "initialization",
                                                "structure",
                                                "unknowns",
                                                "notes"};
  return keys;
}

nlohmann::json stats_to_json(const Parameterization& result) {
  const Metrics& m = result.metrics;
  const Summary& s = result.summary;
  Json doc = Json::object();
  doc["faces"] = m.faces;
  doc["vertices"] = m.vertices;
  doc["angle_error_mean_rad"] = number(m.angle_error_mean_rad);
  doc["angle_error_max_rad"] = number(m.angle_error_max_rad);
  doc["area_ratio_mean"] = number(m.area_ratio_mean);
  doc["length_ratio_mean"] = number(m.length_ratio_mean);
  doc["stretch_l2"] = number(m.stretch_l2);
  doc["stretch_linf"] = number(m.stretch_linf);
  doc["qc_mean"] = number(m.qc_mean);
  doc["qc_p95"] = number(m.qc_p95);
  doc["flipped_faces"] = m.flipped_faces;
  doc["overlapping_faces"] = m.overlapping_faces;
  doc["iterations"] = s.iterations;
  doc["termination"] = TerminationName(s.termination);
  const EnergyBreakdown& e = s.final_energy;
  doc["energy"] = {{"conformal", number(e.conformal)},
                   {"circle", number(e.circle)},
                   {"boundary_length", number(e.boundary_length)},
                   {"edge_length", number(e.edge_length)},
                   {"area", number(e.area)},
                   {"boundary_angle", number(e.boundary_angle)},
                   {"total", number(e.total)}};
  Json time = Json::object();
  double total = 0;
  for (const auto& [stage, ms] : s.time_ms) {
    time[stage] = number(ms);
    if (stage != "total" && std::isfinite(ms)) total += ms;
  }
  if (s.time_ms.count("total") == 0) time["total"] = total;
  doc["time_ms"] = std::move(time);
  doc["algorithm"] = s.algorithm;
  doc["initialization"] = s.initialization;
  doc["structure"] = s.structure;
  doc["unknowns"] = s.unknowns;
  doc["notes"] = s.notes;
  return doc;
}

}  // namespace unfold
