#pragma once
/// \file
/// Errors raised at set-up time. Everything tec throws derives from `tec::Error`, which
/// derives from `std::runtime_error`, except bad parameters, which are
/// `tec::InvalidArgument` (a `std::invalid_argument`). Nothing throws inside the 1 kHz
/// loop: numerical outcomes there are status values.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

namespace tec {

/// Base of the errors tec raises about data or numerical outcomes at set-up.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A parameter outside its documented domain (the message names it and its value).
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A file that cannot be read as what it claims to be. `what()` names the file, the place
/// (line or byte offset) and what was expected there.
class ParseError : public Error {
 public:
  ParseError(std::string file, std::string where, const std::string& message)
      : Error(file + ":" + where + ": " + message), file_(std::move(file)), where_(std::move(where)) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  /// "line 12" or "byte 4711".
  [[nodiscard]] const std::string& where() const noexcept { return where_; }

 private:
  std::string file_;
  std::string where_;
};

/// An iterative method that did not reach its tolerance, or a factorisation that failed.
class NumericalError : public Error {
 public:
  using Error::Error;
};

}  // namespace tec
