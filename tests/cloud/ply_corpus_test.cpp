// The fuzzer's corpus (tests/fuzz/corpus/ply/: seeds and every input that once crashed)
// as a regression suite under the normal build: each file reads or raises tec::Error,
// nothing else.
#include <tec/cloud/ply.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

const std::filesystem::path corpus = std::filesystem::path(TEC_DATA_DIR) / ".." / "tests" / "fuzz" / "corpus" / "ply";

std::vector<std::filesystem::path> corpus_files() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(corpus))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

/// "ok", "tec::Error: …" or "OTHER: …" (the last one is a bug).
template <class F>
std::string outcome(F&& f) {
  try {
    f();
    return "ok";
  } catch (const tec::Error& e) {
    return std::string("tec::Error: ") + e.what();
  } catch (const std::exception& e) {
    return std::string("OTHER: ") + e.what();
  } catch (...) {
    return "OTHER: non-standard exception";
  }
}

}  // namespace

TEST_CASE("PLY fuzz corpus: every file reads or raises tec::Error", "[cloud][ply]") {
  const auto files = corpus_files();
  REQUIRE(files.size() >= 10);
  for (const auto& file : files) {
    CAPTURE(file.filename().string());
    std::ifstream in(file, std::ios::binary);
    std::stringstream buf;
    buf << in.rdbuf();
    const std::string text = buf.str();
    const auto cloud = outcome([&] {
      std::istringstream s(text, std::ios::binary);
      tec::PlyReadReport report;
      const auto c = tec::read_ply<double>(s, file.string(), &report);
      c.validate();
      CHECK(report.vertices_in_file == c.size() + report.dropped_non_finite);
    });
    CHECK_THAT(cloud, !Catch::Matchers::StartsWith("OTHER"));
    const auto fields = outcome([&] {
      std::istringstream s(text, std::ios::binary);
      tec::read_ply<float>(s, file.string(), nullptr, {.read_extra_fields = true}).validate();
    });
    CHECK_THAT(fields, !Catch::Matchers::StartsWith("OTHER"));
    const auto mesh = outcome([&] { tec::read_ply_mesh<double>(file).validate(); });
    CHECK_THAT(mesh, !Catch::Matchers::StartsWith("OTHER"));
  }
}

TEST_CASE("PLY fuzz corpus: the hand-written seeds give the expected outcome", "[cloud][ply]") {
  auto read = [](const char* name) { return tec::read_ply<double>(corpus / name); };
  CHECK(read("ascii_xyz_rgb.ply").size() == 2);  // one NaN point dropped
  CHECK(read("pcl_binary_le_camera.ply").has_normals());
  CHECK(read("open3d_double.ply").has_colors());
  CHECK(tec::read_ply_mesh<double>(corpus / "realsense_faces.ply").face_count() == 3);
  CHECK(tec::read_ply_mesh<double>(corpus / "ascii_mesh_polygons.ply").face_count() == 4);
  CHECK(read("big_endian_all_types.ply").size() == 2);
  CHECK(read("ascii_vertex_list.ply").size() == 2);
  CHECK(read("ascii_crlf_faces.ply").size() == 4);
  CHECK(read("ascii_float_colors_alpha.ply").alphas(0) == 255);
  CHECK_THROWS_AS(read("truncated_binary.ply"), tec::ParseError);
  CHECK_THROWS_AS(read("huge_count.ply"), tec::ParseError);
}
