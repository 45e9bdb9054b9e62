#include "routes/submission.h"

#include <algorithm>
#include <cctype>
#include <functional>
#include <nlohmann/json.hpp>
#include <utility>

#include "alloc_counter.h"
#include "routes/respond.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/bounded_json.h"
#include "unfold/json/options_json.h"

namespace unfold::service {
namespace {

using Json = nlohmann::json;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// "multipart/form-data; boundary=x" -> "multipart/form-data".
std::string media_type(const std::string& header) {
  std::string t = header.substr(0, header.find(';'));
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.erase(0, 1);
  return lower(t);
}

// A 413 naming the estimate when a job would take more than the memory budget.
std::optional<Problem> over_budget(const ServerConfig& config, std::size_t estimate) {
  const std::size_t budget = config.max_job_memory_bytes();
  if (estimate <= budget) return std::nullopt;
  Problem p = MakeProblem(413, "over-memory-budget", "Job over the memory budget",
                          "the job is estimated to need " + std::to_string(estimate >> 20) +
                              " MiB; this server gives a job at most " +
                              std::to_string(budget >> 20) + " MiB (--max-job-memory-mb)");
  p.extensions["estimate_bytes"] = estimate;
  p.extensions["limit_bytes"] = budget;
  return p;
}

}  // namespace

std::optional<Problem> parse_submission(const ServerConfig& config, DecodeSlots& decode_slots,
                                        httplib::Request& req, JobInput* input,
                                        std::string* requested_format, MeshUpload* upload_out) {
  MeshUpload& upload = *upload_out;
  std::string options_text;
  bool has_options = false;
  const std::string type = media_type(req.get_header_value("Content-Type"));
  if (req.is_multipart_form_data()) {
    auto mesh = req.files.find("mesh");
    if (mesh == req.files.end()) {
      return MakeProblem(400, "missing-mesh", "Missing mesh",
                         "the multipart request has no part named 'mesh'");
    }
    upload.bytes = std::move(mesh->second.content);
    upload.filename = mesh->second.filename;
    upload.content_type = media_type(mesh->second.content_type);
    for (auto& [name, part] : req.files) {
      if (name == "mesh") continue;
      if (name == "options") {
        options_text = part.content;
        has_options = true;
      } else {
        upload.resources[part.filename.empty() ? name : part.filename] = std::move(part.content);
      }
    }
    if (req.has_param("options") && !has_options) {
      options_text = req.get_param_value("options");
      has_options = true;
    }
  } else {
    if (type == "multipart/form-data") {
      return MakeProblem(400, "bad-multipart", "Malformed multipart body",
                         "multipart/form-data needs a boundary parameter");
    }
    if (type == "application/json" || type == "application/x-www-form-urlencoded") {
      return MakeProblem(415, "unsupported-media-type", "Unsupported media type",
                         "send the mesh as multipart/form-data (parts 'mesh', 'options') or as a "
                         "raw body with the mesh's media type; got " +
                             type);
    }
    if (req.body.empty()) {
      return MakeProblem(400, "missing-mesh", "Missing mesh", "the request body is empty");
    }
    upload.bytes = std::move(req.body);
    upload.content_type = type;
    if (req.has_param("filename")) upload.filename = req.get_param_value("filename");
    if (req.has_param("options")) {
      options_text = req.get_param_value("options");
      has_options = true;
    }
  }
  if (req.has_param("format")) *requested_format = req.get_param_value("format");

  // Options first: cheap, and a typo should not cost a decode.
  SolveOptions solve;
  if (has_options && !options_text.empty()) {
    if (const Status s = check_json_depth(options_text, kMaxOptionsDepth, "options"); !s.ok()) {
      Problem p = OptionsProblem(s);
      p.extensions["limit_depth"] = kMaxOptionsDepth;
      return p;
    }
    Json doc = Json::parse(options_text, nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) {
      ParameterizeOptions unused;
      const Status s = parse_options(options_text, &unused);
      Problem p = MakeProblem(400, "options-not-json", "Options are not valid JSON",
                              s.ok() ? std::string("options: invalid JSON") : s.message());
      p.extensions["key"] = "options";
      return p;
    }
    if (const Status s = parse_solve_options(doc, &solve); !s.ok()) return OptionsProblem(s);
  } else if (const Status s = parse_solve_options(Json::object(), &solve); !s.ok()) {
    return OptionsProblem(s);
  }
  const ParameterizeOptions& options = solve.parameterize;
  if (const std::size_t texture = estimate_texture_memory(solve);
      texture > config.max_job_memory_bytes()) {
    Problem p = OptionsProblem(InvalidArgument(
        "packing.resolution: a " + std::to_string(solve.atlas.packing.resolution) + "^2 atlas "
        "needs about " + std::to_string(texture >> 20) + " MiB on its own; this server gives a "
        "job at most " + std::to_string(config.max_job_memory_bytes() >> 20) + " MiB"));
    p.extensions["estimate_bytes"] = texture;
    p.extensions["limit_bytes"] = config.max_job_memory_bytes();
    return p;
  }

  // The cheap pass first: what the file's headers and counts say it will cost.
  StatusOr<MeshCost> cost = probe_request_mesh(upload);
  if (!cost.ok()) return StatusProblem(cost.status());
  if (cost->faces > static_cast<std::size_t>(config.max_faces)) {
    Problem p = MakeProblem(413, "too-many-faces", "Mesh too large",
                            "the mesh has " + std::to_string(cost->faces) +
                                " faces; this server accepts at most " +
                                std::to_string(config.max_faces));
    p.extensions["limit_faces"] = config.max_faces;
    return p;
  }
  if (std::optional<Problem> p = over_budget(config, estimate_job_memory(*cost, solve))) return p;

  decode_slots.acquire();
  const MemoryScope decode_memory;
  StatusOr<DecodedMesh> decoded = decode_request_mesh(upload);
  input->decode_peak_bytes = decode_memory.peak();
  decode_slots.release();
  if (!decoded.ok()) return StatusProblem(decoded.status());
  const std::size_t faces = decoded->faces;
  if (faces > static_cast<std::size_t>(config.max_faces)) {
    Problem p = MakeProblem(413, "too-many-faces", "Mesh too large",
                            "the mesh has " + std::to_string(faces) +
                                " faces; this server accepts "
                                "at most " +
                                std::to_string(config.max_faces));
    p.extensions["limit_faces"] = config.max_faces;
    return p;
  }
  // glTF pins index the vertices of each welded glTF mesh: not checked here.
  for (std::size_t i = 0; i < options.pins.size() && !decoded->is_gltf(); ++i) {
    if (static_cast<std::size_t>(options.pins[i].vertex) >= decoded->vertices) {
      Problem p = OptionsProblem(InvalidArgument(
          "options.pins[" + std::to_string(i) + "].vertex: vertex " +
          std::to_string(options.pins[i].vertex) + " does not exist (the mesh has " +
          std::to_string(decoded->vertices) + " vertices)"));
      return p;
    }
  }
  if (std::optional<Problem> p = over_budget(config, estimate_job_memory(MeshCost::Of(*decoded, upload), solve))) {
    return p;
  }
  if (solve.open_floor && !decoded->is_voxel()) {
    return OptionsProblem(InvalidArgument(
        "options.open_floor: applies to voxel input (vox, vol) only, not " + decoded->format));
  }
  if (solve.overwrite && !decoded->is_gltf()) {
    return OptionsProblem(InvalidArgument(
        "options.overwrite: applies to glTF input (glb, gltf) only, not " + decoded->format));
  }
  if (solve.bake && (!decoded->is_gltf() || solve.repack.repack)) {
    return OptionsProblem(InvalidArgument(
        "options.bake: applies to glTF input (glb, gltf) unwrapped, not " +
        (solve.repack.repack ? std::string("repacked") : decoded->format)));
  }
  if (const Status s = check_repack_input(*decoded, solve); !s.ok()) {
    return s.code() == StatusCode::kInvalidArgument ? OptionsProblem(s) : StatusProblem(s);
  }
  if (StatusOr<std::string> f = result_format(*decoded, *requested_format); !f.ok()) {
    Problem p = MakeProblem(400, "invalid-parameter", "Invalid parameter", f.status().message());
    p.extensions["key"] = "format";
    return p;
  }

  std::size_t files_hash = 0;
  for (const auto& [name, data] : upload.resources) {
    files_hash = files_hash * 1000003u ^ std::hash<std::string>()(name) ^
                 (std::hash<std::string>()(data) * 7u);
  }
  input->payload_hash = std::hash<std::string>()(upload.bytes) ^ (files_hash * 131u) ^
                        (std::hash<std::string>()(dump(options_to_json(options)) +
                                                  dump(atlas_options_to_json(solve.atlas)) +
                                                  (solve.open_floor ? "f" : "") +
                                                  (solve.overwrite ? "o" : "") + (solve.bake ? "b" : "") +
                                                  (solve.atlas_resolution_given ? "r" : "") +
                                                  (solve.repack.repack
                                                       ? dump(repack_request_to_json(solve.repack))
                                                       : std::string())) *
                         31u);
  input->upload_bytes = upload.bytes.size();
  input->memory_estimate_bytes = estimate_job_memory(MeshCost::Of(*decoded, upload), solve);
  input->mesh = std::move(decoded).value();
  input->options = std::move(solve);
  input->options_text = has_options ? options_text : "";
  input->idempotency_key = req.get_header_value("Idempotency-Key");
  return std::nullopt;
}

}  // namespace unfold::service
