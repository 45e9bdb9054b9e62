// JSON <-> solver options, and the stats document of a Parameterization.
// Shared by the CLI and the HTTP server: pure conversions, no I/O, no threads, never throws.
//
// Options document (every key optional; nested objects, never dotted keys):
//   {
//     "preset": "abf_like",            // one of unfold::preset_names(); applied FIRST
//     "weights": {"conformal": 100, "circle": 0, "boundary_length": 0,
//                 "edge_length": 0, "area": 1, "boundary_angle": 0},   // finite, >= 0
//     "structure": "auto",             // auto | dual | triangle | quad | digital
//     "dual_point": "centroid",        // centroid | circumcenter | incenter
//     "boundary": "free",              // free | riemann | fixed_circle
//     "boundary_dual_points": "free",  // free | midpoint
//     "pins": [{"vertex": 0, "uv": [0.0, 0.0]}],   // vertex: integer >= 0; uv: 2 finite numbers
//     "digital": {"normal_steps": "auto"},  // "auto" | integer in [0, 100000] (structure digital)
//     "solver": {
//       "algorithm": "auto",           // auto | lbfgs | gauss_newton
//       "max_iterations": 200,         // integer in [1, 100000]
//       "tolerance": 1e-10,            // number in (0, 1)
//       "time_limit_s": 0,             // number >= 0 (0 = none)
//       "prevent_flips": true,
//       "initialization": "auto"       // auto | lscm | circle | tutte
//     }
//   }
// Semantics: the preset (default "abf_like") resets every option to its defaults; then each key
// that is present overrides exactly that field. Unknown keys at any level, wrong JSON types and
// out-of-range values are kInvalidArgument errors whose message starts with the key path, e.g.
//   "options.weights.aera: unknown key (expected one of conformal, circle, ...)"
//   "options.solver.max_iterations: must be an integer in [1, 100000], got -3"
// Finally ParameterizeOptions::Validate() runs on the result and its status is returned, the
// message prefixed with "options." ("options.weights.circle: boundary riemann needs ...").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "unfold/parameterize.h"
#include "unfold/status.h"

// Declared directly in namespace unfold (not unfold::json) so that a `using json = nlohmann::json;`
// inside namespace unfold does not collide with a namespace of the same name.
namespace unfold {

// Parses `doc` (a JSON object) into *out. On error *out is left unchanged.
Status parse_options(const nlohmann::json& doc, ParameterizeOptions* out);

// Same, from JSON text. Syntax errors are kInvalidArgument with line/column, e.g.
// "options: invalid JSON: parse error at line 1, column 12: syntax error ...".
// (Separate overloads for each string type so that text never converts to a JSON string value.)
Status parse_options(std::string_view text, ParameterizeOptions* out);
Status parse_options(const std::string& text, ParameterizeOptions* out);
Status parse_options(const char* text, ParameterizeOptions* out);

// Every field written explicitly (no "preset" key), so
// parse_options(options_to_json(o)) reproduces o exactly for any valid o.
// Non-finite numbers become null (and are then rejected by parse_options).
nlohmann::json options_to_json(const ParameterizeOptions& options);

// The stats document. Top-level keys, exactly:
//   faces, vertices, angle_error_mean_rad, angle_error_max_rad, area_ratio_mean,
//   length_ratio_mean, stretch_l2, stretch_linf, qc_mean, qc_p95, flipped_faces,
//   overlapping_faces  (from Parameterization::metrics)
//   iterations, termination (TerminationName), algorithm, initialization, structure, unknowns,
//   energy   {conformal, circle, boundary_length, edge_length, area, boundary_angle, total}
//            (the final energy breakdown),
//   time_ms  {one key per stage of summary.time_ms, plus "total" (the summary's own "total"
//            when it has one, else the sum of the stages)},
//   notes    (array of strings)
// Non-finite doubles are written as null. The strings (notes, names) come from the solver as
// is: serialise with dump(..., nlohmann::json::error_handler_t::replace) to be safe from invalid
// UTF-8 (dump() throws on it otherwise).
nlohmann::json stats_to_json(const Parameterization& result);

// The documented top-level keys of stats_to_json, in the order above (for tests and clients).
const std::vector<std::string>& stats_keys();

}  // namespace unfold
