#include "problem.h"

namespace unfold::service {

nlohmann::json Problem::ToJson(const std::string& instance) const {
  nlohmann::json doc = extensions.is_object() ? extensions : nlohmann::json::object();
  doc["type"] = "urn:unfold:problem:" + type;
  doc["title"] = title;
  doc["status"] = status;
  if (!detail.empty()) doc["detail"] = detail;
  if (!instance.empty()) doc["instance"] = instance;
  return doc;
}

Problem MakeProblem(int status, std::string slug, std::string title, std::string detail) {
  Problem p;
  p.status = status;
  p.type = std::move(slug);
  p.title = std::move(title);
  p.detail = std::move(detail);
  return p;
}

Problem OptionsProblem(const Status& status) {
  Problem p = MakeProblem(422, "invalid-options", "Invalid options", status.message());
  const std::size_t colon = status.message().find(':');
  if (colon != std::string::npos && colon > 0)
    p.extensions["key"] = status.message().substr(0, colon);
  return p;
}

Problem StatusProblem(const Status& status) {
  const std::string& m = status.message();
  switch (status.code()) {
    case StatusCode::kOk:
      return MakeProblem(500, "internal", "Internal error", "no error");
    case StatusCode::kInvalidArgument:
      return OptionsProblem(status);
    case StatusCode::kInvalidMesh:
      return MakeProblem(422, "invalid-mesh", "Invalid mesh", m);
    case StatusCode::kNotADisc:
      return MakeProblem(422, "not-a-disc", "Mesh is not a topological disc", m);
    case StatusCode::kUnsupported:
      return MakeProblem(415, "unsupported-format", "Unsupported mesh format or feature", m);
    case StatusCode::kSolverFailed:
      return MakeProblem(500, "solver-failed", "The solver failed", m);
    case StatusCode::kCancelled:
      return MakeProblem(409, "canceled", "Job canceled", m);
    case StatusCode::kIoError:
      return MakeProblem(500, "io-error", "I/O error", m);
  }
  return MakeProblem(500, "internal", "Internal error", m);
}

nlohmann::json ProblemRecord(const Problem& p) {
  return {{"status", p.status},
          {"type", p.type},
          {"title", p.title},
          {"detail", p.detail},
          {"extensions", p.extensions}};
}

Problem ProblemFromRecord(const nlohmann::json& j) {
  Problem p = MakeProblem(j.value("status", 500), j.value("type", "internal"),
                          j.value("title", "Internal error"), j.value("detail", ""));
  if (j.contains("extensions") && j["extensions"].is_object()) p.extensions = j["extensions"];
  return p;
}

}  // namespace unfold::service
