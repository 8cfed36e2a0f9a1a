// A value or a readable error message. The math never returns NaN to mean "failed".
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace helmtune {

struct Error {
  std::string message;
};

// An Error whose message is the arguments streamed one after the other.
template <class... Args>
Error make_error(Args&&... args) {
  std::ostringstream msg;
  (msg << ... << args);
  return Error{msg.str()};
}

template <class T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }

  const T& value() const {
    if (!ok()) throw std::logic_error("Result::value() on an error: " + error());
    return std::get<T>(v_);
  }
  const T& operator*() const { return value(); }
  const T* operator->() const { return &value(); }
  const std::string& error() const {
    static const std::string kNone;
    return ok() ? kNone : std::get<Error>(v_).message;
  }

 private:
  std::variant<T, Error> v_;
};

}  // namespace helmtune
