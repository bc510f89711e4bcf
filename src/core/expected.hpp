#pragma once
// A value or a typed error (std::expected is C++23; we are on C++20). Result<T>
// carries a message for people; Expected<T, E> carries an enum (or a small
// struct) for callers that must tell the failures apart without matching strings.

#include <utility>
#include <variant>

namespace mecanum {

/// The error side of an Expected, so that `return Unexpected{E::kX};` reads as what it is and
/// T and E may even be the same type.
template <typename E>
struct Unexpected {
  E error;
};
template <typename E>
Unexpected(E) -> Unexpected<E>;

template <typename T, typename E>
class Expected {
 public:
  Expected(T value) : v_(std::in_place_index<0>, std::move(value)) {}            // NOLINT: implicit
  Expected(Unexpected<E> e) : v_(std::in_place_index<1>, std::move(e.error)) {}  // NOLINT

  [[nodiscard]] bool has_value() const { return v_.index() == 0; }
  explicit operator bool() const { return has_value(); }
  /// The value; throws std::bad_variant_access when there is none (a caller's bug).
  const T& value() const& { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }
  /// The error; throws std::bad_variant_access when there is a value.
  const E& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, E> v_;
};

}  // namespace mecanum
