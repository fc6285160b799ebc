#pragma once
// Helpers shared by the PLY tests: byte builders for hand-written files, in-memory reads,
// catching a ParseError's message.

#include <tec/cloud/ply.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace tec::test::ply {

/// A PLY file under construction: header text, then values in a chosen byte order.
struct Bytes {
  std::string s;
  bool big = false;

  Bytes& text(const std::string& t) {
    s += t;
    return *this;
  }
  template <class T>
  Bytes& put(T v) {
    auto b = std::bit_cast<std::array<char, sizeof(T)>>(v);
    if (big != (std::endian::native == std::endian::big)) std::reverse(b.begin(), b.end());
    s.append(b.data(), b.size());
    return *this;
  }
};

template <class Scalar = double>
tec::PointCloud<Scalar> read_string(const std::string& s, tec::PlyReadReport* report = nullptr,
                                    const tec::PlyReadOptions& opt = {}, const std::string& name = "mem.ply") {
  std::istringstream in(s, std::ios::binary);
  return tec::read_ply<Scalar>(in, name, report, opt);
}

template <class Scalar = double>
tec::TriangleMesh<Scalar> read_mesh_string(const std::string& s, const std::string& name = "mem.ply") {
  std::istringstream in(s, std::ios::binary);
  return tec::read_ply_mesh<Scalar>(in, name);
}

/// The what() of the ParseError that `f` throws ("" and a failed check if none).
template <class F>
std::string parse_error(F&& f) {
  try {
    f();
  } catch (const tec::ParseError& e) {
    return e.what();
  }
  FAIL_CHECK("expected a tec::ParseError");
  return {};
}

inline std::string error_of(const std::string& file_text, const std::string& name = "bad.ply") {
  return parse_error([&] { read_string(file_text, nullptr, {}, name); });
}

/// A fresh empty directory under the system temp dir (removed by the destructor).
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() / ("tec_ply_test_" + std::to_string(rd()) + "_" +
                                                     std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

inline void write_file(const std::filesystem::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}

}  // namespace tec::test::ply
