// Expected<T>: a value or an error, for the failures a caller must handle (bad input files,
// invalid options, a simulation that cannot meet its tolerance). Status: the same for an
// operation without a value (LevelDB's Status), in place of Expected<bool>.
//
// An Error carries a message for people and a code for programs: a caller that must tell one
// failure from another tests the code, never the text.
//
// VIDA_RETURN_IF_ERROR(expr): when `expr` (a Status or an Expected<T>) failed, the enclosing
// function returns its Error, message and code unchanged; the enclosing function returns a
// Status or any Expected<U>. `expr` is evaluated once; its value, if any, is dropped.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "engine/common/check.h"

namespace vida {

enum class ErrorCode {
  kUnspecified,       // the message says it all; nobody branches on it
  kProtocolVersion,   // a peer speaks another version of the wire protocol
  kMalformedMessage,  // a peer's message breaks the protocol (frames, header, body)
  kBadInput,          // the user's input cannot give a result (the CLI exits 2, not 1)
};

struct Error {
  std::string message;
  ErrorCode code = ErrorCode::kUnspecified;
};

template <typename T>
class Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design
  Expected(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }

  // REQUIRES: ok().
  const T& value() const& {
    VIDA_CHECK(ok(), "value() on an error");
    return std::get<T>(v_);
  }
  T& value() & {
    VIDA_CHECK(ok(), "value() on an error");
    return std::get<T>(v_);
  }
  T&& value() && {
    VIDA_CHECK(ok(), "value() on an error");
    return std::get<T>(std::move(v_));
  }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  // REQUIRES: !ok().
  const std::string& error() const {
    VIDA_CHECK(!ok(), "error() on a value");
    return std::get<Error>(v_).message;
  }
  ErrorCode code() const {
    VIDA_CHECK(!ok(), "code() on a value");
    return std::get<Error>(v_).code;
  }

 private:
  std::variant<T, Error> v_;
};

class Status {
 public:
  Status() = default;                                // success
  Status(Error error) : error_(std::move(error)) {}  // NOLINT: implicit by design
  // The outcome of an operation whose value is not needed here (the value is dropped).
  template <typename T>
  Status(const Expected<T>& e) {  // NOLINT: implicit by design
    if (!e) error_ = Error{e.error(), e.code()};
  }
  static Status Ok() { return Status(); }

  bool ok() const { return !error_.has_value(); }
  explicit operator bool() const { return ok(); }

  // REQUIRES: !ok().
  const std::string& error() const {
    VIDA_CHECK(!ok(), "error() on success");
    return error_->message;
  }
  ErrorCode code() const {
    VIDA_CHECK(!ok(), "code() on success");
    return error_->code;
  }
  // REQUIRES: !ok(). The error, to return as an Expected<T>.
  const Error& as_error() const {
    VIDA_CHECK(!ok(), "as_error() on success");
    return *error_;
  }

 private:
  std::optional<Error> error_;
};

}  // namespace vida

#define VIDA_RETURN_IF_ERROR(expr)                                                          \
  do {                                                                                      \
    const ::vida::Status vida_return_if_error_status_ = (expr);                             \
    if (!vida_return_if_error_status_.ok()) return vida_return_if_error_status_.as_error(); \
  } while (false)
