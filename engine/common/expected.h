// Expected<T>: a value or an error message, for the failures a caller must handle
// (bad input files, invalid options, a simulation that cannot meet its tolerance).
#pragma once

#include <string>
#include <utility>
#include <variant>

#include "engine/common/check.h"

namespace vida {

struct Error {
  std::string message;
};

template <typename T>
class Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}         // NOLINT: implicit by design
  Expected(Error error) : v_(std::move(error)) {}     // NOLINT: implicit by design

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

 private:
  std::variant<T, Error> v_;
};

}  // namespace vida
