#pragma once
// A value or the reason there is none. Parsers and validators return this
// instead of throwing, so callers decide how to report (exit code, error:N ...).

#include <optional>
#include <string>
#include <utility>

namespace mecanum {

template <typename T>
class Result {
 public:
  static Result ok(T value) { return Result(std::move(value), {}); }
  static Result fail(std::string error) { return Result(std::nullopt, std::move(error)); }

  [[nodiscard]] bool has_value() const { return value_.has_value(); }
  explicit operator bool() const { return has_value(); }
  const T& value() const& { return value_.value(); }
  const T& operator*() const& { return value_.value(); }
  const T* operator->() const { return &value_.value(); }
  /// Moves the value out (for move-only values).
  T take() && { return std::move(value_.value()); }
  /// Why there is no value (empty when there is one).
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  Result(std::optional<T> v, std::string e) : value_(std::move(v)), error_(std::move(e)) {}
  std::optional<T> value_;
  std::string error_;
};

}  // namespace mecanum
