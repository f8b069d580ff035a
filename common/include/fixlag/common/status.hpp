// The one error convention of fixlag: a fallible function returns a Status
// (nothing to return) or a Result<T> (a value or the reason there is none).
// Nothing on the path from an epoch to its estimate throws; what fails says
// what went wrong and, where it can, what to change ("lag must be > 0; got -1").
// Reports that carry more than success (UpdateResult, RunSummary, ...) hold
// their outcome as a Status too.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>

namespace fixlag {

enum class StatusCode {
  kOk,
  kInvalidArgument,  ///< an argument or option a caller can fix
  kNotFound,         ///< a file, key, kernel or plug-in that does not exist
  kParseError,       ///< input that is not in the expected format (file, line, field in the message)
  kIoError,          ///< a file that exists but cannot be read or written
  kNumerical,        ///< non-finite values, a singular system
  kInternal,         ///< a failure that is a bug of fixlag's (reported, never thrown)
};

/// Name of a code ("invalid argument").
const char* toString(StatusCode code);

class [[nodiscard]] Status {
 public:
  /// Success.
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status success() { return {}; }
  static Status invalidArgument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
  static Status notFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
  static Status parseError(std::string m) { return {StatusCode::kParseError, std::move(m)}; }
  static Status ioError(std::string m) { return {StatusCode::kIoError, std::move(m)}; }
  static Status numerical(std::string m) { return {StatusCode::kNumerical, std::move(m)}; }
  static Status internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return ok(); }
  StatusCode code() const { return code_; }
  /// Empty on success.
  const std::string& message() const { return message_; }
  /// The same failure with `context` in front of the message ("file.txt: ...").
  Status withContext(const std::string& context) const {
    return ok() ? *this : Status(code_, context + ": " + message_);
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

/// A T, or the failed Status saying why there is none. A Result made from a
/// Status that is ok is a bug; it becomes an internal error, never a value.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit, so `return value;` works
  Result(Status error) : status_(std::move(error)) {  // NOLINT: implicit, so `return Status::...;` works
    assert(!status_.ok() && "a Result holds a value or a failed Status");
    if (status_.ok()) status_ = Status::internal("Result made from a successful Status without a value");
  }

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  /// Success, or why there is no value.
  const Status& status() const { return status_; }

  /// The value; only when ok().
  T& value() & { assert(ok()); return *value_; }
  const T& value() const& { assert(ok()); return *value_; }
  T&& value() && { assert(ok()); return std::move(*value_); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T valueOr(T fallback) const& { return ok() ? *value_ : std::move(fallback); }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace fixlag
