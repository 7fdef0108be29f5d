#pragma once
// Expected outcomes are values: a Result<T> holds a T or an Error that says
// which failure and why. Misuse and bad input throw comap::Exception instead.

#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace comap {

enum class ErrorCode {
  kInvalidArgument,     ///< the input is malformed or out of range
  kNotFound,            ///< a named thing does not exist
  kAlreadyExists,       ///< a unique name or id is taken
  kOutOfRange,          ///< a position or index lies outside the map
  kParseError,          ///< a file or message could not be parsed
  kIoError,             ///< a file could not be read or written
  kUnreachable,         ///< no path exists (a planning outcome, not a bug)
  kFailedPrecondition,  ///< the call is not valid in the current state
  kInternal,            ///< a broken invariant
};

const char* to_string(ErrorCode code);

struct Error {
  ErrorCode code{ErrorCode::kInternal};
  std::string message;

  std::string what() const { return std::string(to_string(code)) + ": " + message; }
};

/// Thrown for misuse and bad input; `what()` is a message a user can act on.
class Exception : public std::runtime_error {
 public:
  Exception(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  explicit Exception(const Error& e) : Exception(e.code, e.message) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  /// The value; throws comap::Exception carrying the error when there is none.
  T& value() & { throw_if_error(); return std::get<0>(v_); }
  const T& value() const& { throw_if_error(); return std::get<0>(v_); }
  T&& value() && { throw_if_error(); return std::get<0>(std::move(v_)); }
  T value_or(T fallback) const { return ok() ? std::get<0>(v_) : std::move(fallback); }

  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  /// The error; misuse (calling it on a success) throws std::logic_error.
  const Error& error() const {
    if (ok()) throw std::logic_error("Result::error() called on a success");
    return std::get<1>(v_);
  }

 private:
  void throw_if_error() const {
    if (!ok()) throw Exception(std::get<1>(v_));
  }
  std::variant<T, Error> v_;
};

/// Success or an Error, for operations without a value.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT: implicit by design

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  void value() const {
    if (!ok_) throw Exception(error_);
  }
  const Error& error() const {
    if (ok_) throw std::logic_error("Result::error() called on a success");
    return error_;
  }

 private:
  Error error_{};
  bool ok_{true};
};

inline Error make_error(ErrorCode code, std::string message) { return Error{code, std::move(message)}; }

}  // namespace comap
