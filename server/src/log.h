// Structured logs: one JSON object per line on stdout ({"ts", "level", "msg", ...fields}).
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>

namespace unfold::service {

// RFC 3339 UTC with milliseconds: "2026-12-13T13:47:06.123Z".
std::string format_time(std::chrono::system_clock::time_point t);

// Writes {"ts": now, "level": level, "msg": msg, ...fields} as one line (thread-safe).
void log_line(const std::string& level, const std::string& msg,
              nlohmann::json fields = nlohmann::json::object());

// Off: log_line writes nothing (the request fuzzer, which would otherwise flood its output).
void set_logging(bool on);

}  // namespace unfold::service
