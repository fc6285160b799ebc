#pragma once
/// \file
/// Opening files with an error that says why: every reader and writer of tec opens its files
/// here, so a missing file, a directory or a permission problem is reported as
/// `tec::FileError` naming the file and the system's reason (errno through
/// std::generic_category), never as a parse error at "byte 0".
#include <tec/core/error.hpp>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace tec::detail {

/// The reason a file cannot be read, before opening it: a directory is not an error of
/// open(2) on Linux (reading it fails later, with an "empty file" look), so it is named here.
[[nodiscard]] inline std::error_code reading_obstacle(const std::filesystem::path& file) noexcept {
  std::error_code ec;
  const auto st = std::filesystem::status(file, ec);
  if (ec) return ec;  // e.g. no such file or directory, permission denied on a parent
  if (std::filesystem::is_directory(st)) return std::make_error_code(std::errc::is_a_directory);
  return {};
}

/// Opens `file` for binary reading. `who` prefixes the message ("read_ply").
/// \throws FileError naming the file and the reason.
[[nodiscard]] inline std::ifstream open_for_reading(const std::filesystem::path& file, const std::string& who) {
  if (const auto why = reading_obstacle(file)) throw FileError(who, file.string(), "for reading", why);
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    const int e = errno;
    throw FileError(who, file.string(), "for reading",
                    e != 0 ? std::error_code(e, std::generic_category()) : std::make_error_code(std::errc::io_error));
  }
  return in;
}

/// Opens `file` for binary writing (truncated). \throws FileError naming the file and the reason.
[[nodiscard]] inline std::ofstream open_for_writing(const std::filesystem::path& file, const std::string& who) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw FileError(who, file.string(), "for writing", std::make_error_code(std::errc::is_a_directory));
  errno = 0;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) {
    const int e = errno;
    throw FileError(who, file.string(), "for writing",
                    e != 0 ? std::error_code(e, std::generic_category()) : std::make_error_code(std::errc::io_error));
  }
  return out;
}

}  // namespace tec::detail
