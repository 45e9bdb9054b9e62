// RFC 9457 problem details: every error the service returns, and the `error` of a failed job.
// A Status from the solver or the codecs becomes a Problem here; the HTTP edge only serialises.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "unfold/status.h"

namespace unfold::service {

struct Problem {
  int status = 500;
  std::string type;    // slug, written as "urn:unfold:problem:<slug>"
  std::string title;   // short, fixed per type
  std::string detail;  // this occurrence
  nlohmann::json extensions = nlohmann::json::object();  // e.g. {"key": "options.weights.area"}

  nlohmann::json ToJson(const std::string& instance = "") const;
};

Problem MakeProblem(int status, std::string slug, std::string title, std::string detail);

// A problem as stored with a job (--data-dir, Redis) and read back.
nlohmann::json ProblemRecord(const Problem& p);
Problem ProblemFromRecord(const nlohmann::json& record);

// Invalid options (422) naming the key: the key path is the message's prefix before ':'.
Problem OptionsProblem(const Status& status);
// The problem for a failed decode (415 unsupported, 422 invalid mesh) or a failed solve.
Problem StatusProblem(const Status& status);

}  // namespace unfold::service
