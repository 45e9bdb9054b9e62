// What the tool tells its caller: the exit codes, the "unfold: " messages on stderr and the
// statistics JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "args.h"
#include "unfold/status.h"

namespace unfold::cli {

// 0 success, 1 output not written, 2 bad usage or options, 3 unreadable / invalid mesh,
// 4 solver failure (or an unexpected internal error).
enum ExitCode {
  kExitOk = 0,
  kExitWriteFailed = 1,
  kExitUsage = 2,
  kExitBadMesh = 3,
  kExitSolverFailed = 4,
};

// "unfold: <message>" on stderr.
void complain(const std::string& message);
// complain(message + " (see unfold --help)"); returns kExitUsage.
int usage_error(const std::string& message);
// "invalid_mesh: in.obj: face 3 repeats vertex 0": the status, naming `path` once.
std::string describe(const Status& s, const std::string& path);
// The exit code of a failed solve (a pin past the last vertex is bad usage, a mesh the solver
// cannot take a bad mesh, ...).
int exit_code_for_solver(StatusCode code);
// The stats JSON to --stats FILE, or to stdout; false (with the message) when it cannot be written.
bool write_stats(const Args& args, const nlohmann::json& stats);

}  // namespace unfold::cli
