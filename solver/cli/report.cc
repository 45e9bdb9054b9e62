#include "report.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace unfold::cli {

using Json = nlohmann::json;

void complain(const std::string& message) {
  std::fprintf(stderr, "unfold: %s\n", message.c_str());
  std::fflush(stderr);
}

int usage_error(const std::string& message) {
  complain(message + " (see unfold --help)");
  return kExitUsage;
}

std::string describe(const Status& s, const std::string& path) {
  if (s.message().find(path) != std::string::npos) return s.ToString();
  return Status(s.code(), path + ": " + s.message()).ToString();
}

int exit_code_for_solver(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return kExitOk;
    case StatusCode::kInvalidArgument:
      return kExitUsage;  // e.g. a pin past the last vertex
    case StatusCode::kInvalidMesh:
    case StatusCode::kNotADisc:
    case StatusCode::kUnsupported:
      return kExitBadMesh;
    case StatusCode::kSolverFailed:
    case StatusCode::kCancelled:
      return kExitSolverFailed;
    case StatusCode::kIoError:
      return kExitWriteFailed;
  }
  return kExitSolverFailed;
}

bool write_stats(const Args& args, const Json& stats) {
  const std::string text = stats.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
  if (args.stats && *args.stats != "-") {
    std::ofstream out(*args.stats, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      complain(describe(IoError(std::string("cannot write statistics: ") + std::strerror(errno)), *args.stats));
      return false;
    }
    return true;
  }
  std::fwrite(text.data(), 1, text.size(), stdout);
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    complain("io_error: cannot write statistics to stdout");
    return false;
  }
  return true;
}

}  // namespace unfold::cli
