#pragma once
/// \file
/// Errors raised at set-up time. Nothing throws inside the 1 kHz loop: numerical outcomes
/// there are status values.
///
/// **One catch for everything tec throws**: `catch (const tec::Error& e)` (e.what() is the
/// message). Every concrete error also derives from exactly one standard exception, so the
/// standard catches keep working and `catch (const std::exception&)` is never ambiguous:
///
/// | thrown               | is a                                   | for                               |
/// |----------------------|----------------------------------------|-----------------------------------|
/// | `InvalidArgument`    | `tec::Error`, `std::invalid_argument`  | a parameter outside its domain    |
/// | `RuntimeError`       | `tec::Error`, `std::runtime_error`     | data, files, environment          |
/// | `ParseError`         | `RuntimeError`                         | a file that does not parse        |
/// | `FileError`          | `RuntimeError`                         | a file that cannot be opened      |
/// | `NumericalError`     | `RuntimeError`                         | a solver or factorisation failure |
///
/// `tec::Error` itself is an abstract mix-in (it is not a `std::exception`: a class deriving
/// from both it and a standard exception would otherwise hold two `std::exception` bases,
/// and `catch (const std::exception&)` would miss it). Throw one of the concrete types.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

namespace tec {

/// The common base of every error tec raises (see the file docs).
class Error {
 public:
  virtual ~Error() = default;
  [[nodiscard]] virtual const char* what() const noexcept = 0;

 protected:
  Error() = default;
  Error(const Error&) = default;
  Error& operator=(const Error&) = default;
};

/// Data or environment errors at set-up (a missing file, an unusable model, ...).
class RuntimeError : public std::runtime_error, public Error {
 public:
  explicit RuntimeError(const std::string& message) : std::runtime_error(message) {}
  explicit RuntimeError(const char* message) : std::runtime_error(message) {}
  [[nodiscard]] const char* what() const noexcept override { return std::runtime_error::what(); }
};

/// A parameter outside its documented domain (the message names it and its value).
class InvalidArgument : public std::invalid_argument, public Error {
 public:
  explicit InvalidArgument(const std::string& message) : std::invalid_argument(message) {}
  explicit InvalidArgument(const char* message) : std::invalid_argument(message) {}
  [[nodiscard]] const char* what() const noexcept override { return std::invalid_argument::what(); }
};

/// A file that cannot be read as what it claims to be. `what()` names the file, the place
/// (line or byte offset) and what was expected there.
class ParseError : public RuntimeError {
 public:
  ParseError(std::string file, std::string where, const std::string& message)
      : RuntimeError(file + ":" + where + ": " + message), file_(std::move(file)), where_(std::move(where)) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  /// "line 12" or "byte 4711".
  [[nodiscard]] const std::string& where() const noexcept { return where_; }

 private:
  std::string file_;
  std::string where_;
};

/// A file that cannot be opened, read or written. `what()` names the file and the reason
/// (the system's text for errno): "read_ply: cannot open 'scan.ply' for reading: No such
/// file or directory". `code()` is the reason as a std::error_code (generic category).
class FileError : public RuntimeError {
 public:
  /// `purpose`: "for reading", "for writing" (may be empty).
  FileError(const std::string& who, std::string file, const std::string& purpose, std::error_code code)
      : RuntimeError(who + ": cannot open '" + file + "'" + (purpose.empty() ? "" : " " + purpose) + ": " + code.message()),
        file_(std::move(file)),
        code_(code) {}
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::error_code code() const noexcept { return code_; }

 private:
  std::string file_;
  std::error_code code_;
};

/// An iterative method that did not reach its tolerance, or a factorisation that failed.
class NumericalError : public RuntimeError {
 public:
  using RuntimeError::RuntimeError;
};

}  // namespace tec
