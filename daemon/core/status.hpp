// Status and Result<T>: the error channel of every parser and of the live path (no exceptions there).
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace mvalign {

enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,   // a caller's value is out of range or inconsistent
  kNotFound,          // a file, key or joint that should be there is not
  kIo,                // the operating system refused a read or write
  kParse,             // input bytes do not follow their format
  kUnsupported,       // valid input we do not handle (say so, never guess)
  kFailedPrecondition // the data cannot give a trustworthy answer (too short, no overlap, ...)
};

class Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status ok() { return {}; }

  bool is_ok() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Prefixes context ("file.c3d: ") so that an error names what and where.
  Status with_context(const std::string& context) const {
    if (is_ok()) return *this;
    return {code_, context + ": " + message_};
  }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

inline Status parse_error(std::string message) { return {ErrorCode::kParse, std::move(message)}; }
inline Status invalid_argument(std::string message) {
  return {ErrorCode::kInvalidArgument, std::move(message)};
}

template <class T>
class Result {
 public:
  Result(T value) : data_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : data_(std::move(status)) { assert(!std::get<Status>(data_).is_ok()); }

  bool is_ok() const { return std::holds_alternative<T>(data_); }
  explicit operator bool() const { return is_ok(); }

  const T& value() const& { return std::get<T>(data_); }
  T& value() & { return std::get<T>(data_); }
  T&& value() && { return std::get<T>(std::move(data_)); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const T& operator*() const { return value(); }
  T& operator*() { return value(); }

  Status status() const { return is_ok() ? Status::ok() : std::get<Status>(data_); }

 private:
  std::variant<T, Status> data_;
};

}  // namespace mvalign

// Propagates a failed Status / Result from an expression.
#define MVALIGN_RETURN_IF_ERROR(expr)            \
  do {                                           \
    ::mvalign::Status mvalign_status_ = (expr);  \
    if (!mvalign_status_.is_ok()) return mvalign_status_; \
  } while (0)
