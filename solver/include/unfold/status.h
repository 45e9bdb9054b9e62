// Status / StatusOr: how errors cross module boundaries (after Draco / LevelDB).
// Messages come from a switch over StatusCode so a missing case is a compiler warning.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace unfold {

enum class StatusCode {
  kOk,
  kInvalidArgument,  // bad options (names the key)
  kInvalidMesh,      // unreadable or invalid mesh (names the defect)
  kNotADisc,         // valid surface, but not a topological disc
  kSolverFailed,     // numerical failure (e.g. singular system)
  kCancelled,        // the progress callback asked to stop
  kIoError,          // file could not be opened / written
  kUnsupported,      // valid input using a feature we do not handle
};

// Short, stable name of a code ("invalid_mesh", ...).
const char* StatusCodeName(StatusCode code);

class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "invalid_mesh: face 12 repeats vertex 3".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
inline Status InvalidMesh(std::string m) { return {StatusCode::kInvalidMesh, std::move(m)}; }
inline Status NotADisc(std::string m) { return {StatusCode::kNotADisc, std::move(m)}; }
inline Status SolverFailed(std::string m) { return {StatusCode::kSolverFailed, std::move(m)}; }
inline Status Cancelled(std::string m) { return {StatusCode::kCancelled, std::move(m)}; }
inline Status IoError(std::string m) { return {StatusCode::kIoError, std::move(m)}; }
inline Status Unsupported(std::string m) { return {StatusCode::kUnsupported, std::move(m)}; }

template <class T>
class StatusOr {
 public:
  StatusOr(Status status) : value_(std::move(status)) {}  // NOLINT: implicit by design
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT
  bool ok() const { return std::holds_alternative<T>(value_); }
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(value_); }
  const T& value() const& { return std::get<T>(value_); }
  T& value() & { return std::get<T>(value_); }
  T&& value() && { return std::get<T>(std::move(value_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::variant<Status, T> value_;
};

}  // namespace unfold
