// unfold_json: options parsing (keys, errors naming the key path, preset-then-override),
// options round trip, and the stats document.
#include "unfold/json/options_json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace unfold {
namespace {

using Json = nlohmann::json;

// Empty when equal, else the name of the first differing field.
std::string first_difference(const ParameterizeOptions& a, const ParameterizeOptions& b) {
#define UNFOLD_CMP(field) \
  if (!(a.field == b.field)) return #field
  UNFOLD_CMP(weights.conformal);
  UNFOLD_CMP(weights.circle);
  UNFOLD_CMP(weights.boundary_length);
  UNFOLD_CMP(weights.edge_length);
  UNFOLD_CMP(weights.area);
  UNFOLD_CMP(weights.boundary_angle);
  UNFOLD_CMP(structure);
  UNFOLD_CMP(dual_point);
  UNFOLD_CMP(boundary);
  UNFOLD_CMP(boundary_dual);
  UNFOLD_CMP(pins.size());
  for (std::size_t i = 0; i < a.pins.size(); ++i) {
    UNFOLD_CMP(pins[i].vertex);
    UNFOLD_CMP(pins[i].uv);
  }
  UNFOLD_CMP(solver.algorithm);
  UNFOLD_CMP(solver.max_iterations);
  UNFOLD_CMP(solver.tolerance);
  UNFOLD_CMP(solver.time_limit_s);
  UNFOLD_CMP(solver.prevent_flips);
  UNFOLD_CMP(solver.initialization);
#undef UNFOLD_CMP
  return "";
}

ParameterizeOptions preset(const std::string& name) {
  ParameterizeOptions o;
  EXPECT_TRUE(apply_preset(name, &o).ok()) << name;
  return o;
}

Status parse(const std::string& text, ParameterizeOptions* out) { return parse_options(text, out); }

TEST(ParseOptions, EmptyDocumentIsTheDefaultPreset) {
  ParameterizeOptions o;
  o.solver.max_iterations = 12345;  // must be reset by the preset
  ASSERT_TRUE(parse("{}", &o).ok());
  EXPECT_EQ(first_difference(o, preset("abf_like")), "");
}

TEST(ParseOptions, PresetAloneGivesExactlyThePresetDefaults) {
  for (const std::string& name : preset_names()) {
    ParameterizeOptions o;
    o.weights.circle = 77;
    o.pins.push_back(Pin{3, {1, 2}});
    const Status s = parse_options(Json{{"preset", name}}, &o);
    ASSERT_TRUE(s.ok()) << name << ": " << s.ToString();
    EXPECT_EQ(first_difference(o, preset(name)), "") << name;
  }
}

TEST(ParseOptions, EveryDocumentedKeyIsAccepted) {
  const char* text = R"({
    "preset": "abf_like",
    "weights": {"conformal": 3, "circle": 0.5, "boundary_length": 0.25, "edge_length": 2,
                "area": 4.5, "boundary_angle": 1e-3},
    "structure": "triangle",
    "dual_point": "incenter",
    "boundary": "riemann",
    "boundary_dual_points": "midpoint",
    "pins": [{"vertex": 0, "uv": [0, 0]}, {"vertex": 17, "uv": [1.5, -2]}],
    "solver": {"algorithm": "lbfgs", "max_iterations": 77, "tolerance": 1e-6,
               "time_limit_s": 2.5, "prevent_flips": false, "initialization": "tutte"}
  })";
  ParameterizeOptions o;
  const Status s = parse(text, &o);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(o.weights.conformal, 3);
  EXPECT_EQ(o.weights.circle, 0.5);
  EXPECT_EQ(o.weights.boundary_length, 0.25);
  EXPECT_EQ(o.weights.edge_length, 2);
  EXPECT_EQ(o.weights.area, 4.5);
  EXPECT_EQ(o.weights.boundary_angle, 1e-3);
  EXPECT_EQ(o.structure, Structure::kTriangle);
  EXPECT_EQ(o.dual_point, DualPoint::kIncenter);
  EXPECT_EQ(o.boundary, BoundaryMode::kRiemann);
  EXPECT_EQ(o.boundary_dual, BoundaryDual::kMidpoint);
  ASSERT_EQ(o.pins.size(), 2u);
  EXPECT_EQ(o.pins[0].vertex, 0);
  EXPECT_EQ(o.pins[0].uv, (Vec2d{0, 0}));
  EXPECT_EQ(o.pins[1].vertex, 17);
  EXPECT_EQ(o.pins[1].uv, (Vec2d{1.5, -2}));
  EXPECT_EQ(o.solver.algorithm, Algorithm::kLbfgs);
  EXPECT_EQ(o.solver.max_iterations, 77);
  EXPECT_EQ(o.solver.tolerance, 1e-6);
  EXPECT_EQ(o.solver.time_limit_s, 2.5);
  EXPECT_FALSE(o.solver.prevent_flips);
  EXPECT_EQ(o.solver.initialization, Initialization::kTutte);
}

TEST(ParseOptions, EveryEnumSpellingIsAccepted) {
  struct Case {
    Json doc;
    std::function<bool(const ParameterizeOptions&)> check;
  };
  const std::vector<Case> cases = {
      {{{"structure", "auto"}}, [](auto& o) { return o.structure == Structure::kAuto; }},
      {{{"structure", "dual"}}, [](auto& o) { return o.structure == Structure::kDual; }},
      {{{"structure", "triangle"}}, [](auto& o) { return o.structure == Structure::kTriangle; }},
      {{{"structure", "quad"}}, [](auto& o) { return o.structure == Structure::kQuad; }},
      {{{"dual_point", "centroid"}}, [](auto& o) { return o.dual_point == DualPoint::kCentroid; }},
      {{{"dual_point", "circumcenter"}},
       [](auto& o) { return o.dual_point == DualPoint::kCircumcenter; }},
      {{{"dual_point", "incenter"}}, [](auto& o) { return o.dual_point == DualPoint::kIncenter; }},
      {{{"boundary", "free"}}, [](auto& o) { return o.boundary == BoundaryMode::kFree; }},
      {{{"boundary", "riemann"}}, [](auto& o) { return o.boundary == BoundaryMode::kRiemann; }},
      {{{"boundary", "fixed_circle"}},
       [](auto& o) { return o.boundary == BoundaryMode::kFixedCircle; }},
      {{{"boundary_dual_points", "free"}},
       [](auto& o) { return o.boundary_dual == BoundaryDual::kFree; }},
      {{{"boundary_dual_points", "midpoint"}},
       [](auto& o) { return o.boundary_dual == BoundaryDual::kMidpoint; }},
      {{{"solver", {{"algorithm", "auto"}}}},
       [](auto& o) { return o.solver.algorithm == Algorithm::kAuto; }},
      {{{"solver", {{"algorithm", "lbfgs"}}}},
       [](auto& o) { return o.solver.algorithm == Algorithm::kLbfgs; }},
      {{{"solver", {{"algorithm", "gauss_newton"}}}},
       [](auto& o) { return o.solver.algorithm == Algorithm::kGaussNewton; }},
      {{{"solver", {{"initialization", "auto"}}}},
       [](auto& o) { return o.solver.initialization == Initialization::kAuto; }},
      {{{"solver", {{"initialization", "lscm"}}}},
       [](auto& o) { return o.solver.initialization == Initialization::kLscm; }},
      {{{"solver", {{"initialization", "circle"}}}},
       [](auto& o) { return o.solver.initialization == Initialization::kCircle; }},
      {{{"solver", {{"initialization", "tutte"}}}},
       [](auto& o) { return o.solver.initialization == Initialization::kTutte; }},
      {{{"solver", {{"prevent_flips", true}}}}, [](auto& o) { return o.solver.prevent_flips; }},
  };
  for (const Case& c : cases) {
    ParameterizeOptions o;
    const Status s = parse_options(c.doc, &o);
    // Some combinations may be refused by Validate() (e.g. a boundary mode needing a structure);
    // that must then be exactly Validate()'s verdict on the same options.
    if (!s.ok()) {
      EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.doc.dump();
      EXPECT_EQ(s.message().rfind("options.", 0), 0u) << s.message();
      continue;
    }
    EXPECT_TRUE(c.check(o)) << c.doc.dump();
  }
}

TEST(ParseOptions, ExplicitKeysOverrideThePresetDefaults) {
  for (const std::string& name : preset_names()) {
    const Json doc = {{"preset", name},
                      {"weights", {{"area", 5}, {"edge_length", 0.5}}},
                      {"dual_point", "circumcenter"},
                      {"solver", {{"max_iterations", 7}, {"tolerance", 0.001}}}};
    ParameterizeOptions expected = preset(name);
    expected.weights.area = 5;
    expected.weights.edge_length = 0.5;
    expected.dual_point = DualPoint::kCircumcenter;
    expected.solver.max_iterations = 7;
    expected.solver.tolerance = 0.001;
    const Status want = expected.Validate();

    ParameterizeOptions o;
    const Status s = parse_options(doc, &o);
    ASSERT_EQ(s.ok(), want.ok()) << name << ": " << s.ToString() << " vs " << want.ToString();
    if (!want.ok()) {
      EXPECT_EQ(s.code(), want.code());
      EXPECT_EQ(s.message(), "options." + want.message());
      continue;
    }
    EXPECT_EQ(first_difference(o, expected), "") << name;
  }
}

TEST(ParseOptions, ValidateVerdictIsReturned) {
  // Whatever Validate() says about the parsed options is what parse_options returns.
  const Json docs[] = {
      {{"weights", {{"conformal", 0}, {"area", 0}}}},
      Json::parse(R"({"boundary": "fixed_circle", "pins": [{"vertex": 0, "uv": [0, 0]}]})"),
      {{"structure", "quad"}},
  };
  for (const Json& doc : docs) {
    ParameterizeOptions expected = preset("abf_like");
    if (doc.contains("weights")) {
      expected.weights.conformal = 0;
      expected.weights.area = 0;
    }
    if (doc.contains("boundary")) {
      expected.boundary = BoundaryMode::kFixedCircle;
      expected.pins = {Pin{0, {0, 0}}};
    }
    if (doc.contains("structure")) expected.structure = Structure::kQuad;
    const Status want = expected.Validate();
    ParameterizeOptions o;
    const Status got = parse_options(doc, &o);
    EXPECT_EQ(got.code(), want.code()) << doc.dump();
    EXPECT_EQ(got.message(), want.ok() ? "" : "options." + want.message()) << doc.dump();
  }
}

TEST(ParseOptions, ValidateFailuresAreKeyPathsToo) {
  ParameterizeOptions o;
  Status s = parse(R"({"weights": {"conformal": 0, "circle": 0, "boundary_length": 0,
                                   "edge_length": 0, "area": 0, "boundary_angle": 0}})",
                   &o);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("options.weights", 0), 0u) << s.message();
  s = parse(R"({"pins": [{"vertex": 4, "uv": [0, 0]}, {"vertex": 4, "uv": [1, 0]}]})", &o);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("options.pins", 0), 0u) << s.message();
}

TEST(ParseOptions, IntegralNumbersInFloatSpellingAreIntegers) {
  ParameterizeOptions o;
  ASSERT_TRUE(parse(R"({"solver": {"max_iterations": 1e3}})", &o).ok());
  EXPECT_EQ(o.solver.max_iterations, 1000);
  ASSERT_TRUE(parse(R"({"solver": {"max_iterations": 100000}})", &o).ok());
  EXPECT_EQ(o.solver.max_iterations, 100000);
  ASSERT_TRUE(parse(R"({"solver": {"max_iterations": 1}})", &o).ok());
  EXPECT_EQ(o.solver.max_iterations, 1);
}

TEST(ParseOptions, ZeroIsAValidWeightAndTimeLimit) {
  ParameterizeOptions o;
  const Status s = parse(R"({"weights": {"circle": 0}, "solver": {"time_limit_s": 0}})", &o);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(o.weights.circle, 0);
  EXPECT_EQ(o.solver.time_limit_s, 0);
}

TEST(ParseOptions, ExactMessagesForTheDocumentedExamples) {
  ParameterizeOptions o;
  Status s = parse(R"({"weights": {"aera": 1}})", &o);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "options.weights.aera: unknown key (expected one of conformal, circle, "
            "boundary_length, edge_length, area, boundary_angle)");
  s = parse(R"({"solver": {"max_iterations": -3}})", &o);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "options.solver.max_iterations: must be an integer in [1, 100000], got -3");
}

struct ErrorCase {
  const char* text;
  const char* path;  // the message must start with "<path>: "
};

class ParseOptionsError : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(ParseOptionsError, NamesTheKey) {
  const ErrorCase& c = GetParam();
  ParameterizeOptions o;
  o.solver.max_iterations = 4242;  // sentinel: untouched on error
  const Status s = parse(c.text, &o);
  ASSERT_FALSE(s.ok()) << c.text;
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.text;
  EXPECT_EQ(s.message().rfind(std::string(c.path) + ": ", 0), 0u)
      << c.text << "\n  message: " << s.message() << "\n  expected prefix: " << c.path;
  EXPECT_EQ(o.solver.max_iterations, 4242) << "output modified on error: " << c.text;
}

const ErrorCase kErrorCases[] = {
    // Document shape.
    {R"([])", "options"},
    {R"("abf_like")", "options"},
    {R"(null)", "options"},
    {R"({"wieghts": {}})", "options.wieghts"},
    {R"({"weights.area": 1})", "options.weights.area"},  // dotted keys are not a thing
    // preset
    {R"({"preset": "fast"})", "options.preset"},
    {R"({"preset": 3})", "options.preset"},
    {R"({"preset": null})", "options.preset"},
    // weights
    {R"({"weights": []})", "options.weights"},
    {R"({"weights": 1})", "options.weights"},
    {R"({"weights": {"aera": 1}})", "options.weights.aera"},
    {R"({"weights": {"conformal": -1}})", "options.weights.conformal"},
    {R"({"weights": {"circle": "1"}})", "options.weights.circle"},
    {R"({"weights": {"boundary_length": true}})", "options.weights.boundary_length"},
    {R"({"weights": {"edge_length": null}})", "options.weights.edge_length"},
    {R"({"weights": {"area": 1e400}})", "options.weights.area"},  // parses as inf
    {R"({"weights": {"boundary_angle": -1e-300}})", "options.weights.boundary_angle"},
    // enums
    {R"({"structure": "hex"})", "options.structure"},
    {R"({"structure": 1})", "options.structure"},
    {R"({"structure": "Dual"})", "options.structure"},
    {R"({"dual_point": "barycenter"})", "options.dual_point"},
    {R"({"boundary": "fixed"})", "options.boundary"},
    {R"({"boundary_dual_points": "mid"})", "options.boundary_dual_points"},
    {R"({"boundary_dual_points": false})", "options.boundary_dual_points"},
    // pins
    {R"({"pins": {}})", "options.pins"},
    {R"({"pins": [1]})", "options.pins[0]"},
    {R"({"pins": [{"vertex": 0, "uv": [0, 0]}, {"vertex": -1, "uv": [0, 0]}]})",
     "options.pins[1].vertex"},
    {R"({"pins": [{"vertex": 1.5, "uv": [0, 0]}]})", "options.pins[0].vertex"},
    {R"({"pins": [{"vertex": "0", "uv": [0, 0]}]})", "options.pins[0].vertex"},
    {R"({"pins": [{"vertex": 3000000000, "uv": [0, 0]}]})", "options.pins[0].vertex"},
    {R"({"pins": [{"uv": [0, 0]}]})", "options.pins[0].vertex"},
    {R"({"pins": [{"vertex": 0}]})", "options.pins[0].uv"},
    {R"({"pins": [{"vertex": 0, "uv": [0]}]})", "options.pins[0].uv"},
    {R"({"pins": [{"vertex": 0, "uv": [0, 1, 2]}]})", "options.pins[0].uv"},
    {R"({"pins": [{"vertex": 0, "uv": {"u": 0, "v": 0}}]})", "options.pins[0].uv"},
    {R"({"pins": [{"vertex": 0, "uv": [0, "a"]}]})", "options.pins[0].uv[1]"},
    {R"({"pins": [{"vertex": 0, "uv": [-1e999, 0]}]})", "options.pins[0].uv[0]"},
    {R"({"pins": [{"vertex": 0, "uv": [0, 0], "weight": 1}]})", "options.pins[0].weight"},
    // solver
    {R"({"solver": 3})", "options.solver"},
    {R"({"solver": {"foo": 1}})", "options.solver.foo"},
    {R"({"solver": {"algorithm": "newton"}})", "options.solver.algorithm"},
    {R"({"solver": {"max_iterations": -3}})", "options.solver.max_iterations"},
    {R"({"solver": {"max_iterations": 0}})", "options.solver.max_iterations"},
    {R"({"solver": {"max_iterations": 100001}})", "options.solver.max_iterations"},
    {R"({"solver": {"max_iterations": 18446744073709551615}})", "options.solver.max_iterations"},
    {R"({"solver": {"max_iterations": 1.5}})", "options.solver.max_iterations"},
    {R"({"solver": {"max_iterations": "10"}})", "options.solver.max_iterations"},
    {R"({"solver": {"max_iterations": true}})", "options.solver.max_iterations"},
    {R"({"solver": {"tolerance": 0}})", "options.solver.tolerance"},
    {R"({"solver": {"tolerance": 1}})", "options.solver.tolerance"},
    {R"({"solver": {"tolerance": -1e-9}})", "options.solver.tolerance"},
    {R"({"solver": {"tolerance": "1e-9"}})", "options.solver.tolerance"},
    {R"({"solver": {"time_limit_s": -1}})", "options.solver.time_limit_s"},
    {R"({"solver": {"time_limit_s": 1e999}})", "options.solver.time_limit_s"},
    {R"({"solver": {"prevent_flips": 1}})", "options.solver.prevent_flips"},
    {R"({"solver": {"prevent_flips": "true"}})", "options.solver.prevent_flips"},
    {R"({"solver": {"initialization": "random"}})", "options.solver.initialization"},
    // digital
    {R"({"digital": 1})", "options.digital"},
    {R"({"digital": {"steps": 3}})", "options.digital.steps"},
    {R"({"digital": {"normal_steps": -1}})", "options.digital.normal_steps"},
    {R"({"digital": {"normal_steps": "many"}})", "options.digital.normal_steps"},
    {R"({"digital": {"min_tangent_cos": 0}})", "options.digital.min_tangent_cos"},
    {R"({"digital": {"min_tangent_cos": 0.95}})", "options.digital.min_tangent_cos"},
    {R"({"digital": {"min_tangent_cos": "0.2"}})", "options.digital.min_tangent_cos"},
    {R"({"digital": {"min_tangent_cos": null}})", "options.digital.min_tangent_cos"},
    // Syntax errors.
    {R"({"weights": {)", "options"},
    {"", "options"},
    {R"({"a": 1} trailing)", "options"},
};

INSTANTIATE_TEST_SUITE_P(Cases, ParseOptionsError, ::testing::ValuesIn(kErrorCases));

TEST(ParseOptions, ErrorMessagesQuoteTheOffendingValue) {
  ParameterizeOptions o;
  Status s = parse(R"({"structure": "hex"})", &o);
  EXPECT_NE(s.message().find("auto, dual, triangle, quad"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("\"hex\""), std::string::npos) << s.message();
  s = parse(R"({"preset": "fast"})", &o);
  for (const std::string& name : preset_names()) {
    EXPECT_NE(s.message().find(name), std::string::npos) << s.message();
  }
  // Numbers too large for a double are refused by name too (not as a bare syntax error).
  s = parse(R"({"weights": {"area": 1e400}})", &o);
  EXPECT_EQ(s.message().rfind("options.weights.area: ", 0), 0u) << s.message();
  EXPECT_NE(s.message().find("1e400"), std::string::npos) << s.message();
  s = parse(R"({"pins": [{"vertex": 0, "uv": [0, 0]}, {"vertex": 1, "uv": [2, -1e999]}]})", &o);
  EXPECT_EQ(s.message().rfind("options.pins[1].uv[1]: ", 0), 0u) << s.message();
}

TEST(ParseOptions, SyntaxErrorsReportLineAndColumn) {
  ParameterizeOptions o;
  const Status s = parse("{\n  \"weights\": {\"area\": 1,}\n}", &o);
  ASSERT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("options: invalid JSON: ", 0), 0u) << s.message();
  EXPECT_NE(s.message().find("line 2"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("column"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find("[json.exception"), std::string::npos) << s.message();
}

TEST(ParseOptions, StringOverloadsAgree) {
  const std::string text = R"({"solver": {"max_iterations": 9}})";
  ParameterizeOptions a, b, c;
  ASSERT_TRUE(parse_options(text, &a).ok());
  ASSERT_TRUE(parse_options(std::string_view(text), &b).ok());
  ASSERT_TRUE(parse_options(text.c_str(), &c).ok());
  EXPECT_EQ(a.solver.max_iterations, 9);
  EXPECT_EQ(b.solver.max_iterations, 9);
  EXPECT_EQ(c.solver.max_iterations, 9);
  // A literal goes to the text overload, not to nlohmann::json's string-value constructor.
  EXPECT_TRUE(parse_options("{}", &a).ok());
}

TEST(ParseOptions, NonFiniteNumbersInAJsonValueAreRejected) {
  Json doc = {{"weights", {{"area", std::numeric_limits<double>::quiet_NaN()}}}};
  ParameterizeOptions o;
  Status s = parse_options(doc, &o);
  EXPECT_EQ(s.message().rfind("options.weights.area: ", 0), 0u) << s.message();
  doc = Json::object();
  doc["pins"] = Json::array();
  doc["pins"].push_back(
      Json{{"vertex", 0}, {"uv", Json::array({0.0, std::numeric_limits<double>::infinity()})}});
  s = parse_options(doc, &o);
  EXPECT_EQ(s.message().rfind("options.pins[0].uv[1]: ", 0), 0u) << s.message();
}

// ---- options_to_json ----

ParameterizeOptions unusual_options() {
  ParameterizeOptions o = preset("abf_like");
  o.weights = EnergyWeights{0.1, 0.2, 0.30000000000000004, 1.0 / 3.0, 12345.678, 1e-12};
  o.structure = Structure::kDual;
  o.dual_point = DualPoint::kCircumcenter;
  o.boundary = BoundaryMode::kRiemann;
  o.boundary_dual = BoundaryDual::kMidpoint;
  o.pins = {Pin{0, {0.0, 0.0}}, Pin{5, {1.0 / 7.0, -2.5e-7}}};
  o.solver.algorithm = Algorithm::kGaussNewton;
  o.solver.max_iterations = 31;
  o.solver.tolerance = 3.14159e-9;
  o.solver.time_limit_s = 0.75;
  o.solver.prevent_flips = false;
  o.solver.initialization = Initialization::kCircle;
  return o;
}

TEST(ParseOptions, DigitalKeysAndTheirAutomaticValues) {
  ParameterizeOptions o;
  ASSERT_TRUE(parse(R"({"digital": {"normal_steps": 7, "min_tangent_cos": 0.2}})", &o).ok());
  EXPECT_EQ(o.digital.normal_steps, 7);
  EXPECT_EQ(o.digital.min_tangent_cos, 0.2);
  const Json j = options_to_json(o);
  EXPECT_EQ(j["digital"]["normal_steps"], 7);
  EXPECT_EQ(j["digital"]["min_tangent_cos"], 0.2);
  ParameterizeOptions back;
  ASSERT_TRUE(parse_options(j.dump(), &back).ok());
  EXPECT_EQ(back.digital.normal_steps, 7);
  EXPECT_EQ(back.digital.min_tangent_cos, 0.2);
  ASSERT_TRUE(parse(R"({"digital": {"normal_steps": "auto", "min_tangent_cos": "auto"}})", &o).ok());
  EXPECT_EQ(o.digital.normal_steps, DigitalOptions::kAutoSteps);
  EXPECT_EQ(o.digital.min_tangent_cos, DigitalOptions::kAutoTangentCos);
  EXPECT_FALSE(options_to_json(o).contains("digital"));
}

TEST(OptionsToJson, RoundTripsThroughText) {
  std::vector<ParameterizeOptions> all = {unusual_options()};
  for (const std::string& name : preset_names()) all.push_back(preset(name));
  for (const ParameterizeOptions& original : all) {
    if (!original.Validate().ok()) continue;
    const std::string text = options_to_json(original).dump();
    ParameterizeOptions back;
    back.solver.max_iterations = 999;
    const Status s = parse_options(text, &back);
    ASSERT_TRUE(s.ok()) << s.ToString() << "\n" << text;
    EXPECT_EQ(first_difference(back, original), "") << text;
    // And the JSON itself is a fixed point.
    EXPECT_EQ(options_to_json(back).dump(), text);
  }
}

TEST(OptionsToJson, WritesEveryKeyAndNoPreset) {
  const Json j = options_to_json(unusual_options());
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  EXPECT_EQ(keys, (std::set<std::string>{"weights", "structure", "dual_point", "boundary",
                                         "boundary_dual_points", "pins", "solver"}));
  EXPECT_EQ(j["weights"].size(), 6u);
  EXPECT_EQ(j["solver"].size(), 6u);
  EXPECT_EQ(j["structure"], "dual");
  EXPECT_EQ(j["boundary"], "riemann");
  EXPECT_EQ(j["boundary_dual_points"], "midpoint");
  EXPECT_EQ(j["solver"]["algorithm"], "gauss_newton");
  EXPECT_EQ(j["solver"]["initialization"], "circle");
  EXPECT_EQ(j["pins"][1]["vertex"], 5);
  EXPECT_TRUE(j["pins"][1]["uv"].is_array());
}

TEST(OptionsToJson, NonFiniteBecomesNull) {
  ParameterizeOptions o;
  o.weights.area = std::numeric_limits<double>::infinity();
  const Json j = options_to_json(o);
  EXPECT_TRUE(j["weights"]["area"].is_null());
  ParameterizeOptions back;
  EXPECT_EQ(parse_options(j, &back).message().rfind("options.weights.area: ", 0), 0u);
}

// ---- stats_to_json ----

Parameterization sample_result() {
  Parameterization r;
  r.uv = {{0, 0}, {1, 0}, {0, 1}};
  r.metrics.faces = 1;
  r.metrics.vertices = 3;
  r.metrics.angle_error_mean_rad = 0.01;
  r.metrics.angle_error_max_rad = 0.05;
  r.metrics.area_ratio_mean = 0.9;
  r.metrics.length_ratio_mean = 0.95;
  r.metrics.stretch_l2 = 1.01;
  r.metrics.stretch_linf = 1.2;
  r.metrics.qc_mean = 1.001;
  r.metrics.qc_p95 = 1.01;
  r.metrics.flipped_faces = 2;
  r.metrics.overlapping_faces = 3;
  r.summary.termination = Termination::kMaxIterations;
  r.summary.algorithm = "gauss_newton";
  r.summary.initialization = "lscm";
  r.summary.structure = "dual";
  r.summary.iterations = 17;
  r.summary.unknowns = 42;
  r.summary.final_energy = EnergyBreakdown{1, 2, 3, 4, 5, 6, 21};
  r.summary.initial_energy = EnergyBreakdown{9, 9, 9, 9, 9, 9, 54};
  r.summary.time_ms = {
      {"validate", 1.5}, {"structure", 2}, {"initialize", 3}, {"solve", 10}, {"metrics", 0.5}};
  r.summary.notes = {"fanned 3 polygons with >4 sides into triangles", "second note"};
  return r;
}

std::set<std::string> keys_of(const Json& j) {
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  return keys;
}

TEST(StatsToJson, HasExactlyTheDocumentedKeys) {
  const Json j = stats_to_json(sample_result());
  const std::set<std::string> documented = {"faces",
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
  EXPECT_EQ(keys_of(j), documented);
  EXPECT_EQ(std::set<std::string>(stats_keys().begin(), stats_keys().end()), documented);
  EXPECT_EQ(stats_keys().size(), documented.size());
  EXPECT_EQ(keys_of(j["energy"]),
            (std::set<std::string>{"conformal", "circle", "boundary_length", "edge_length", "area",
                                   "boundary_angle", "total"}));
  EXPECT_EQ(keys_of(j["time_ms"]), (std::set<std::string>{"validate", "structure", "initialize",
                                                          "solve", "metrics", "total"}));
}

TEST(StatsToJson, Values) {
  const Json j = stats_to_json(sample_result());
  EXPECT_EQ(j["faces"], 1);
  EXPECT_EQ(j["vertices"], 3);
  EXPECT_EQ(j["angle_error_mean_rad"], 0.01);
  EXPECT_EQ(j["angle_error_max_rad"], 0.05);
  EXPECT_EQ(j["area_ratio_mean"], 0.9);
  EXPECT_EQ(j["length_ratio_mean"], 0.95);
  EXPECT_EQ(j["stretch_l2"], 1.01);
  EXPECT_EQ(j["stretch_linf"], 1.2);
  EXPECT_EQ(j["qc_mean"], 1.001);
  EXPECT_EQ(j["qc_p95"], 1.01);
  EXPECT_EQ(j["flipped_faces"], 2);
  EXPECT_EQ(j["overlapping_faces"], 3);
  EXPECT_EQ(j["iterations"], 17);
  EXPECT_EQ(j["unknowns"], 42);
  EXPECT_EQ(j["termination"], TerminationName(Termination::kMaxIterations));
  EXPECT_EQ(j["algorithm"], "gauss_newton");
  EXPECT_EQ(j["initialization"], "lscm");
  EXPECT_EQ(j["structure"], "dual");
  // The final energies, not the initial ones.
  EXPECT_EQ(j["energy"]["conformal"], 1);
  EXPECT_EQ(j["energy"]["boundary_angle"], 6);
  EXPECT_EQ(j["energy"]["total"], 21);
  EXPECT_EQ(j["time_ms"]["solve"], 10);
  EXPECT_DOUBLE_EQ(j["time_ms"]["total"].get<double>(), 17.0);
  ASSERT_TRUE(j["notes"].is_array());
  EXPECT_EQ(j["notes"].size(), 2u);
  EXPECT_EQ(j["notes"][0], "fanned 3 polygons with >4 sides into triangles");
}

TEST(StatsToJson, KeepsASummaryTotal) {
  Parameterization r = sample_result();
  r.summary.time_ms["total"] = 100;
  const Json j = stats_to_json(r);
  EXPECT_EQ(j["time_ms"]["total"], 100);
}

TEST(StatsToJson, EmptyResultStillHasAllKeys) {
  const Json j = stats_to_json(Parameterization{});
  EXPECT_EQ(j.size(), stats_keys().size());
  EXPECT_EQ(j["time_ms"], (Json{{"total", 0.0}}));
  EXPECT_TRUE(j["notes"].is_array());
  EXPECT_TRUE(j["notes"].empty());
}

TEST(StatsToJson, NonFiniteBecomesNull) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Parameterization r = sample_result();
  r.metrics.angle_error_mean_rad = nan;
  r.metrics.stretch_linf = inf;
  r.metrics.qc_p95 = -inf;
  r.summary.final_energy.total = nan;
  r.summary.final_energy.area = inf;
  r.summary.time_ms["solve"] = nan;
  const Json j = stats_to_json(r);
  EXPECT_TRUE(j["angle_error_mean_rad"].is_null());
  EXPECT_TRUE(j["stretch_linf"].is_null());
  EXPECT_TRUE(j["qc_p95"].is_null());
  EXPECT_TRUE(j["energy"]["total"].is_null());
  EXPECT_TRUE(j["energy"]["area"].is_null());
  EXPECT_TRUE(j["time_ms"]["solve"].is_null());
  EXPECT_TRUE(j["time_ms"]["total"].is_number());  // sum of the finite stages
  EXPECT_EQ(j["angle_error_max_rad"], 0.05);       // untouched neighbours
  // Serialises to valid JSON that parses back with the same nulls.
  const std::string text = j.dump();
  const Json back = Json::parse(text);
  EXPECT_TRUE(back["angle_error_mean_rad"].is_null());
  EXPECT_TRUE(back["energy"]["total"].is_null());
  for (const char* bad : {":nan", ":-nan", ":inf", ":-inf", "NaN", "Infinity"}) {
    EXPECT_EQ(text.find(bad), std::string::npos) << bad << " in " << text;
  }
}

}  // namespace
}  // namespace unfold
