#pragma once
/// \file
/// The library's version, as the CMake project declares it.

namespace tec {

inline constexpr int version_major = 0;
inline constexpr int version_minor = 1;
inline constexpr int version_patch = 0;
inline constexpr const char* version_string = "0.1.0";

}  // namespace tec
