// PLY reader/writer: round trips, files in the style of PCL, Open3D and RealSense, every
// scalar type, byte orders, CRLF, colours, normals, fields, non-finite points, meshes.
#include <tec/cloud/ply.hpp>

#include "cloud/ply_test_util.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>

using Catch::Matchers::Contains;
using tec::test::ply::Bytes;
using tec::test::ply::read_mesh_string;
using tec::test::ply::read_string;

namespace {

template <class Scalar>
tec::PointCloud<Scalar> random_cloud(tec::Index n, unsigned seed, bool alpha) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::uniform_int_distribution<int> byte(0, 255);
  tec::PointCloud<Scalar> c;
  c.positions.resize(3, n);
  c.normals.resize(3, n);
  c.colors.resize(3, n);
  if (alpha) c.alphas.resize(1, n);
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> heat(n), coverage(n);
  for (tec::Index i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      c.positions(k, i) = static_cast<Scalar>(u(rng) * 1e-1);
      c.normals(k, i) = static_cast<Scalar>(u(rng));
      c.colors(k, i) = static_cast<std::uint8_t>(byte(rng));
    }
    if (alpha) c.alphas(i) = static_cast<std::uint8_t>(byte(rng));
    heat(i) = static_cast<Scalar>(static_cast<float>(u(rng)));  // fields are written as float
    coverage(i) = static_cast<Scalar>(static_cast<float>(u(rng) * 1e-7));
  }
  c.set_field("heat", heat);
  c.set_field("coverage", coverage);
  return c;
}

template <class Scalar>
void check_same(const tec::PointCloud<Scalar>& a, const tec::PointCloud<Scalar>& b) {
  REQUIRE(a.size() == b.size());
  CHECK(tec::test::max_abs_diff(a.positions, b.positions) == 0.0);
  CHECK(tec::test::max_abs_diff(a.normals, b.normals) == 0.0);
  CHECK(a.colors == b.colors);
  CHECK(a.alphas == b.alphas);
  REQUIRE(a.fields.size() == b.fields.size());
  for (std::size_t f = 0; f < a.fields.size(); ++f) {
    CHECK(a.fields[f].name == b.fields[f].name);
    CHECK(tec::test::max_abs_diff(a.fields[f].values, b.fields[f].values) == 0.0);
  }
}

std::string xyz_header(const std::string& format, int n, const std::string& extra = "") {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(n) +
         "\nproperty float x\nproperty float y\nproperty float z\n" + extra + "end_header\n";
}

}  // namespace

TEMPLATE_TEST_CASE("PLY round trip in every format keeps every attribute exactly", "[cloud][ply]", float, double) {
  const auto format = GENERATE(tec::PlyFormat::ascii, tec::PlyFormat::binary_little_endian,
                               tec::PlyFormat::binary_big_endian);
  const bool alpha = GENERATE(false, true);
  CAPTURE(static_cast<int>(format), alpha);
  const auto cloud = random_cloud<TestType>(257, 7, alpha);

  tec::PlyWriteOptions opt;
  opt.format = format;
  opt.comment = "line one\nline two";
  std::stringstream buf(std::ios::in | std::ios::out | std::ios::binary);
  tec::write_ply(buf, cloud, opt);
  tec::PlyReadReport report;
  const auto back = tec::read_ply<TestType>(buf, "roundtrip.ply", &report, {.read_extra_fields = true});
  check_same(cloud, back);
  CHECK(report.format == format);
  CHECK(report.vertices_in_file == 257);
  CHECK(report.dropped_non_finite == 0);
  CHECK(report.skipped_properties.empty());
  CHECK(report.skipped_elements.empty());
  REQUIRE(report.comments.size() >= 2);
  CHECK(report.comments[0] == "line one");
  CHECK(report.comments[1] == "line two");

  // Without read_extra_fields the fields are skipped and named.
  std::stringstream again(std::ios::in | std::ios::out | std::ios::binary);
  tec::write_ply(again, cloud, opt);
  tec::PlyReadReport r2;
  const auto plain = tec::read_ply<TestType>(again, "roundtrip.ply", &r2);
  CHECK(plain.fields.empty());
  CHECK(r2.skipped_properties == std::vector<std::string>{"heat", "coverage"});
  CHECK(plain.colors == cloud.colors);
}

TEST_CASE("PLY round trip through files, and write options leave attributes out", "[cloud][ply]") {
  tec::test::ply::TempDir dir;
  const auto cloud = random_cloud<double>(100, 3, false);
  const auto path = dir.path / "cloud.ply";
  tec::write_ply(path, cloud);
  check_same(cloud, tec::read_ply(path, nullptr, {.read_extra_fields = true}));

  tec::PlyWriteOptions opt;
  opt.colors = false;
  opt.normals = false;
  opt.fields = false;
  tec::write_ply(path, cloud, opt);
  const auto bare = tec::read_ply(path);
  CHECK(tec::test::max_abs_diff(bare.positions, cloud.positions) == 0.0);
  CHECK_FALSE(bare.has_colors());
  CHECK_FALSE(bare.has_normals());
  CHECK(bare.fields.empty());

  // A float cloud read as double and back keeps its values.
  const auto cf = random_cloud<float>(50, 4, true);
  tec::PlyWriteOptions as_ascii;
  as_ascii.format = tec::PlyFormat::ascii;
  tec::write_ply(path, cf, as_ascii);
  const auto cd = tec::read_ply<double>(path);
  CHECK(tec::test::max_abs_diff(cd.positions, cf.positions.template cast<double>()) == 0.0);
  CHECK(cd.alphas == cf.alphas);

  // An empty cloud is a valid file.
  tec::write_ply(path, tec::PointCloudd{});
  CHECK(tec::read_ply(path).empty());

  CHECK_THROWS_AS(tec::write_ply(dir.path / "missing" / "x.ply", cloud), tec::Error);
  // A missing file, a directory, an unwritable place: FileError naming the file and the reason.
  const std::string nope = (dir.path / "nope.ply").string();
  CHECK_THROWS_WITH(tec::read_ply(dir.path / "nope.ply"), "read_ply: cannot open '" + nope + "' for reading: No such file or directory");
  CHECK_THROWS_AS(tec::read_ply(dir.path / "nope.ply"), tec::FileError);
  CHECK_THROWS_WITH(tec::read_ply(dir.path), "read_ply: cannot open '" + dir.path.string() + "' for reading: Is a directory");
  CHECK_THROWS_WITH(tec::read_ply_mesh(dir.path / "nope.ply"), Contains("nope.ply' for reading: No such file or directory"));
  CHECK_THROWS_WITH(tec::write_ply(dir.path / "missing" / "x.ply", cloud),
                    "write_ply: cannot open '" + (dir.path / "missing" / "x.ply").string() + "' for writing: No such file or directory");
  try {
    (void)tec::read_ply(dir.path / "nope.ply");
  } catch (const tec::FileError& e) {
    CHECK(e.file() == nope);
    CHECK(e.code() == std::errc::no_such_file_or_directory);
  }
}

TEST_CASE("PLY writer rejects unusable field names and inconsistent clouds", "[cloud][ply]") {
  auto cloud = random_cloud<double>(5, 1, false);
  std::ostringstream out;
  cloud.fields[0].name = "has space";
  CHECK_THROWS_AS(tec::write_ply(out, cloud), tec::InvalidArgument);
  cloud.fields[0].name = "red";
  CHECK_THROWS_AS(tec::write_ply(out, cloud), tec::InvalidArgument);
  cloud.fields[0].name = "coverage";
  CHECK_THROWS_AS(tec::write_ply(out, cloud), tec::InvalidArgument);
  cloud.fields[0].name = "heat";
  cloud.normals.resize(3, 2);
  CHECK_THROWS_AS(tec::write_ply(out, cloud), tec::InvalidArgument);
}

TEST_CASE("PLY writer emits float properties named after the fields", "[cloud][ply]") {
  tec::PointCloudf cloud;
  cloud.positions = Eigen::Matrix3Xf::Zero(3, 2);
  cloud.set_field("heat", Eigen::VectorXf::Constant(2, 0.5f));
  std::ostringstream out;
  tec::PlyWriteOptions as_ascii;
  as_ascii.format = tec::PlyFormat::ascii;
  tec::write_ply(out, cloud, as_ascii);
  CHECK(out.str() ==
        "ply\nformat ascii 1.0\ncomment written by tec\nelement vertex 2\nproperty float x\n"
        "property float y\nproperty float z\nproperty float heat\nend_header\n0 0 0 0.5\n0 0 0 0.5\n");
}

TEST_CASE("PLY in the style of PCL: camera element, obj_info, normal_x, curvature", "[cloud][ply]") {
  const bool big = GENERATE(false, true);
  Bytes b;
  b.big = big;
  b.text(std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") + " 1.0\n")
      .text("comment PCL generated\nobj_info is_cloud 0\nobj_info num_cols 3\nobj_info num_rows 1\n")
      .text("element vertex 3\nproperty float x\nproperty float y\nproperty float z\n")
      .text("property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n")
      .text("property float normal_x\nproperty float normal_y\nproperty float normal_z\nproperty float curvature\n")
      .text("element camera 1\n");
  for (const char* p : {"view_px", "view_py", "view_pz", "x_axisx", "x_axisy", "x_axisz", "y_axisx", "y_axisy",
                        "y_axisz", "z_axisx", "z_axisy", "z_axisz", "focal", "scalex", "scaley", "centerx", "centery"})
    b.text(std::string("property float ") + p + "\n");
  b.text("property int viewportx\nproperty int viewporty\nproperty float k1\nproperty float k2\nend_header\n");
  for (int i = 0; i < 3; ++i) {
    b.put<float>(0.5f * i).put<float>(-1.0f * i).put<float>(0.25f);
    b.put<std::uint8_t>(std::uint8_t(10 + i)).put<std::uint8_t>(20).put<std::uint8_t>(30).put<std::uint8_t>(255);
    b.put<float>(0).put<float>(0).put<float>(1).put<float>(0.01f * i);
  }
  for (int k = 0; k < 17; ++k) b.put<float>(1.0f);
  b.put<std::int32_t>(640).put<std::int32_t>(480).put<float>(0).put<float>(0);

  tec::PlyReadReport report;
  const auto c = read_string<float>(b.s, &report);
  REQUIRE(c.size() == 3);
  CHECK(c.positions(0, 2) == 1.0f);
  CHECK(c.positions(1, 2) == -2.0f);
  CHECK(c.colors(0, 1) == 11);
  CHECK(c.alphas(2) == 255);
  CHECK(c.normals(2, 0) == 1.0f);
  CHECK(report.skipped_properties == std::vector<std::string>{"curvature"});
  CHECK(report.skipped_elements == std::vector<std::string>{"camera"});
  CHECK(report.comments ==
        std::vector<std::string>{"PCL generated", "obj_info is_cloud 0", "obj_info num_cols 3", "obj_info num_rows 1"});

  const auto with = read_string<float>(b.s, nullptr, {.read_extra_fields = true});
  REQUIRE(with.field("curvature") != nullptr);
  CHECK(with.field("curvature")->values(2) == 0.02f);
}

TEST_CASE("PLY in the style of Open3D: double positions and normals, uchar colours", "[cloud][ply]") {
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\ncomment Created by Open3D\nelement vertex 2\n")
      .text("property double x\nproperty double y\nproperty double z\n")
      .text("property double nx\nproperty double ny\nproperty double nz\n")
      .text("property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n");
  b.put(0.1).put(0.2).put(0.3).put(0.0).put(1.0).put(0.0);
  b.put<std::uint8_t>(255).put<std::uint8_t>(0).put<std::uint8_t>(0);
  b.put(1e-9).put(-7.5).put(123456.789).put(1.0).put(0.0).put(0.0);
  b.put<std::uint8_t>(1).put<std::uint8_t>(2).put<std::uint8_t>(3);
  tec::PlyReadReport report;
  const auto c = read_string<double>(b.s, &report);
  REQUIRE(c.size() == 2);
  CHECK(c.positions(0, 0) == 0.1);
  CHECK(c.positions(2, 1) == 123456.789);
  CHECK(c.positions(0, 1) == 1e-9);
  CHECK(c.normals(1, 0) == 1.0);
  CHECK(c.colors(0, 0) == 255);
  CHECK(c.colors(2, 1) == 3);
  CHECK_FALSE(c.has_alphas());
  CHECK(report.comments == std::vector<std::string>{"Created by Open3D"});
}

TEST_CASE("PLY in the style of RealSense: float32 positions, colours and a face list", "[cloud][ply]") {
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\ncomment pointcloud saved from Realsense Viewer\n")
      .text("element vertex 4\nproperty float32 x\nproperty float32 y\nproperty float32 z\n")
      .text("property uchar red\nproperty uchar green\nproperty uchar blue\n")
      .text("element face 2\nproperty list uchar int vertex_indices\nend_header\n");
  const float xyz[4][3] = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (int i = 0; i < 4; ++i)
    b.put(xyz[i][0]).put(xyz[i][1]).put(xyz[i][2]).put<std::uint8_t>(std::uint8_t(i)).put<std::uint8_t>(0).put<std::uint8_t>(9);
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2);
  b.put<std::uint8_t>(4).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2).put<std::int32_t>(3);

  tec::PlyReadReport report;
  const auto c = read_string<float>(b.s, &report);
  REQUIRE(c.size() == 4);
  CHECK(c.colors(0, 3) == 3);
  CHECK(report.skipped_elements == std::vector<std::string>{"face"});

  const auto mesh = read_mesh_string<float>(b.s);
  REQUIRE(mesh.vertex_count() == 4);
  REQUIRE(mesh.face_count() == 3);  // a triangle and a quad fanned into two
  Eigen::Matrix<std::int32_t, 3, 3> expected;
  expected << 0, 0, 0, 1, 1, 2, 2, 2, 3;
  CHECK(mesh.faces == expected);
  REQUIRE_NOTHROW(mesh.validate());
}

TEST_CASE("PLY reads every scalar type and alias in all three formats", "[cloud][ply]") {
  const char* names[2][8] = {{"char", "uchar", "short", "ushort", "int", "uint", "float", "double"},
                             {"int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"}};
  const double values[8] = {-5, 200, -300, 60000, -70000, 4000000000.0, 1.5, 2.25};
  const int alias = GENERATE(0, 1);
  const auto format = GENERATE(tec::PlyFormat::ascii, tec::PlyFormat::binary_little_endian,
                               tec::PlyFormat::binary_big_endian);
  CAPTURE(alias, static_cast<int>(format));
  Bytes b;
  b.big = format == tec::PlyFormat::binary_big_endian;
  b.text(std::string("ply\nformat ") + tec::detail::ply::format_name(format) + " 1.0\nelement vertex 2\n");
  // positions in three different types, then one property per type
  b.text(std::string("property ") + names[alias][2] + " x\nproperty " + names[alias][6] + " y\nproperty " +
         names[alias][7] + " z\n");
  for (int t = 0; t < 8; ++t) b.text(std::string("property ") + names[alias][t] + " p_" + names[0][t] + "\n");
  b.text("end_header\n");
  for (int r = 0; r < 2; ++r) {
    if (format == tec::PlyFormat::ascii) {
      b.text("-3 0.5 1e-3");
      for (double v : values) b.text(" " + (std::floor(v) == v ? std::to_string(static_cast<long long>(v)) : std::to_string(v)));
      b.text("\n");
    } else {
      b.put<std::int16_t>(-3).put<float>(0.5f).put<double>(1e-3);
      b.put<std::int8_t>(-5).put<std::uint8_t>(200).put<std::int16_t>(-300).put<std::uint16_t>(60000);
      b.put<std::int32_t>(-70000).put<std::uint32_t>(4000000000u).put<float>(1.5f).put<double>(2.25);
    }
  }
  const auto c = read_string<double>(b.s, nullptr, {.read_extra_fields = true});
  REQUIRE(c.size() == 2);
  CHECK(c.positions(0, 1) == -3.0);
  CHECK(c.positions(1, 1) == 0.5);
  CHECK(c.positions(2, 1) == 1e-3);
  REQUIRE(c.fields.size() == 8);
  for (int t = 0; t < 8; ++t) {
    CAPTURE(t);
    CHECK(c.fields[static_cast<std::size_t>(t)].name == std::string("p_") + names[0][t]);
    CHECK(c.fields[static_cast<std::size_t>(t)].values(1) == values[t]);
  }
}

TEST_CASE("PLY other elements with list properties are read past in every format", "[cloud][ply]") {
  const auto format = GENERATE(tec::PlyFormat::ascii, tec::PlyFormat::binary_little_endian,
                               tec::PlyFormat::binary_big_endian);
  CAPTURE(static_cast<int>(format));
  const bool ascii = format == tec::PlyFormat::ascii;
  Bytes b;
  b.big = format == tec::PlyFormat::binary_big_endian;
  // A face element BEFORE the vertices, a list with ushort counts and double items, an
  // element without lists after, and a list property inside the vertex element.
  b.text(std::string("ply\nformat ") + tec::detail::ply::format_name(format) + " 1.0\n")
      .text("element face 2\nproperty list ushort double weird\nproperty uchar flag\n")
      .text("element vertex 2\nproperty float x\nproperty list int8 uint16 tags\nproperty float y\nproperty float z\n")
      .text("element tail 3\nproperty short a\nproperty double b\nend_header\n");
  if (ascii) {
    b.text("3 1.5 2.5 3.5 7\n0 8\n");
    b.text("1 2 5 6 3 5\n4 0 5 6\n");
    b.text("1 2\n3 4\n5 6\n");
  } else {
    b.put<std::uint16_t>(3).put(1.5).put(2.5).put(3.5).put<std::uint8_t>(7);
    b.put<std::uint16_t>(0).put<std::uint8_t>(8);
    b.put<float>(1).put<std::int8_t>(2).put<std::uint16_t>(5).put<std::uint16_t>(6).put<float>(3).put<float>(5);
    b.put<float>(4).put<std::int8_t>(0).put<float>(5).put<float>(6);
    for (int i = 0; i < 3; ++i) b.put<std::int16_t>(1).put(2.0);
  }
  tec::PlyReadReport report;
  const auto c = read_string<float>(b.s, &report);
  REQUIRE(c.size() == 2);
  Eigen::Matrix<float, 3, 2> expected;
  expected << 1, 4, 3, 5, 5, 6;
  CHECK(c.positions == expected);
  CHECK(report.skipped_elements == std::vector<std::string>{"face", "tail"});
  CHECK(report.skipped_properties == std::vector<std::string>{"tags"});
}

TEST_CASE("PLY CRLF line endings in the header and the ascii body", "[cloud][ply]") {
  const std::string ascii =
      "ply\r\nformat ascii 1.0\r\ncomment made on Windows\r\nelement vertex 2\r\nproperty float x\r\n"
      "property float y\r\nproperty float z\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
      "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
      "1 2 3 4 5 6\r\n\r\n-1 -2 -3 7 8 9\r\n3 0 1 1\r\n";
  tec::PlyReadReport report;
  const auto c = read_string(ascii, &report);
  REQUIRE(c.size() == 2);
  CHECK(c.positions(2, 1) == -3.0);
  CHECK(c.colors(2, 1) == 9);
  CHECK(report.comments == std::vector<std::string>{"made on Windows"});
  CHECK(read_mesh_string(ascii).face_count() == 1);

  Bytes b;
  b.text("ply\r\nformat binary_little_endian 1.0\r\nelement vertex 1\r\nproperty double x\r\n"
         "property double y\r\nproperty double z\r\nend_header\r\n");
  b.put(1.0).put(2.0).put(3.0);
  const auto cb = read_string(b.s);
  REQUIRE(cb.size() == 1);
  CHECK(cb.positions(1, 0) == 2.0);
}

TEST_CASE("PLY colours: float 0..1, ushort and clamping", "[cloud][ply]") {
  const std::string f =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float red\nproperty float green\nproperty float blue\nproperty float alpha\nend_header\n"
      "0 0 0 1 0.5 0 1\n0 0 0 -0.2 1.7 nan 0.2\n0 0 0 0.002 0.998 0.25 0\n";
  const auto c = read_string(f);
  REQUIRE(c.size() == 3);
  CHECK(c.colors.col(0) == Eigen::Matrix<std::uint8_t, 3, 1>(255, 128, 0));
  CHECK(c.colors.col(1) == Eigen::Matrix<std::uint8_t, 3, 1>(0, 255, 0));
  CHECK(c.colors.col(2) == Eigen::Matrix<std::uint8_t, 3, 1>(1, 254, 64));
  CHECK(c.alphas(1) == 51);

  const std::string u =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "property ushort diffuse_red\nproperty ushort diffuse_green\nproperty int diffuse_blue\nend_header\n"
      "0 0 0 65535 257 300\n";
  const auto cu = read_string(u);
  CHECK(cu.colors.col(0) == Eigen::Matrix<std::uint8_t, 3, 1>(255, 1, 255));

  // Ascii text for a uchar colour may be out of range (found by the fuzzer): clamped.
  const auto oor = read_string(xyz_header("ascii", 1, "property uchar red\nproperty uchar green\nproperty uchar blue\n") +
                               "0 0 0 2500 -7 1.6\n");
  CHECK(oor.colors.col(0) == Eigen::Matrix<std::uint8_t, 3, 1>(255, 0, 2));

  // Incomplete colour or normal triples are not used (and reported as skipped).
  tec::PlyReadReport report;
  const auto part = read_string(xyz_header("ascii", 1, "property uchar red\nproperty float nx\n") + "1 2 3 4 5\n",
                                &report);
  CHECK_FALSE(part.has_colors());
  CHECK_FALSE(part.has_normals());
  CHECK(report.skipped_properties == std::vector<std::string>{"red", "nx"});
}

TEMPLATE_TEST_CASE("PLY drops and counts non-finite points, keeping attributes aligned", "[cloud][ply]", float, double) {
  const std::string a =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty double x\nproperty double y\nproperty double z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float q\nend_header\n"
      "1 1 1 1 1 1 1\nnan 0 0 2 2 2 2\n3 inf 3 3 3 3 3\n4 4 -inf 4 4 4 4\n5 5 5 5 5 5 5\n";
  tec::PlyReadReport report;
  const auto c = read_string<TestType>(a, &report, {.read_extra_fields = true});
  REQUIRE(c.size() == 2);
  CHECK(report.vertices_in_file == 5);
  CHECK(report.dropped_non_finite == 3);
  CHECK(c.positions(0, 1) == TestType(5));
  CHECK(c.colors(0, 1) == 5);
  CHECK(c.field("q")->values(1) == TestType(5));

  // binary: a NaN float, and a double that overflows float (dropped only for float clouds)
  Bytes b;
  b.text("ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
         "property double z\nend_header\n");
  b.big = true;
  b.put(1.0).put(std::numeric_limits<double>::quiet_NaN()).put(1.0);
  b.put(1e300).put(0.0).put(0.0);
  b.put(2.0).put(2.0).put(2.0);
  tec::PlyReadReport rb;
  const auto cb = read_string<TestType>(b.s, &rb);
  const bool is_float = std::is_same_v<TestType, float>;
  CHECK(rb.dropped_non_finite == (is_float ? 2 : 1));
  REQUIRE(cb.size() == (is_float ? 1 : 2));
  CHECK(cb.positions(2, cb.size() - 1) == TestType(2));
}

TEMPLATE_TEST_CASE("PLY triangle meshes: round trip, fanning, non-finite vertices", "[cloud][ply]", float, double) {
  tec::TriangleMesh<TestType> mesh;
  mesh.vertices.resize(3, 5);
  mesh.vertices << 0, 1, 1, 0, 0.5, 0, 0, 1, 1, 0.5, 0, 0, 0, 0, 1;
  mesh.faces.resize(3, 4);
  mesh.faces << 0, 1, 2, 3, 1, 2, 3, 0, 4, 4, 4, 4;
  tec::test::ply::TempDir dir;
  for (const auto format : {tec::PlyFormat::ascii, tec::PlyFormat::binary_little_endian, tec::PlyFormat::binary_big_endian}) {
    const auto path = dir.path / "mesh.ply";
    tec::write_ply(path, mesh, format);
    const auto back = tec::read_ply_mesh<TestType>(path);
    CHECK(back.vertices == mesh.vertices);
    CHECK(back.faces == mesh.faces);
    // read as a cloud, the faces are an element read past
    tec::PlyReadReport report;
    CHECK(tec::read_ply<TestType>(path, &report).size() == 5);
    CHECK(report.skipped_elements == std::vector<std::string>{"face"});
  }

  // A pentagon, a degenerate 2-gon, and a triangle on a NaN vertex (dropped, others renumbered).
  const std::string a =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 3\nproperty list uchar uint vertex_index\nend_header\n"
      "nan 0 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 1.5 0\n5 1 2 3 4 5\n2 1 2\n3 0 1 2\n";
  const auto m = read_mesh_string<TestType>(a);
  REQUIRE(m.vertex_count() == 5);
  REQUIRE(m.face_count() == 3);
  Eigen::Matrix<std::int32_t, 3, 3> expected;
  expected << 0, 0, 0, 1, 2, 3, 2, 3, 4;
  CHECK(m.faces == expected);

  // A point-cloud file is a mesh without faces.
  CHECK(read_mesh_string<TestType>(xyz_header("ascii", 1) + "1 2 3\n").face_count() == 0);
}

TEST_CASE("PLY ascii accepts signs, exponents, tabs and blank lines", "[cloud][ply]") {
  const auto c = read_string(xyz_header("ascii", 3) + "+1.5e2\t-0.25   .5\n\n\n  1E-3 -0 4\n7 8 9");
  REQUIRE(c.size() == 3);
  CHECK(c.positions(0, 0) == 150.0);
  CHECK(c.positions(2, 0) == 0.5);
  CHECK(c.positions(0, 1) == static_cast<double>(1e-3f));  // a float property holds the nearest float
  CHECK(c.positions(2, 2) == 9.0);  // last line without a line break
}

TEST_CASE("PLY reads from a stream that cannot seek (size unknown)", "[cloud][ply]") {
  // A streambuf without seek support: sizes are unknown, memory grows with the data read.
  struct NoSeek : std::streambuf {
    std::string data;
    explicit NoSeek(std::string s) : data(std::move(s)) { setg(data.data(), data.data(), data.data() + data.size()); }
  };
  NoSeek ok(xyz_header("ascii", 2) + "1 2 3\n4 5 6\n");
  std::istream in_ok(&ok);
  CHECK(tec::read_ply(in_ok, "pipe").size() == 2);

  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
         "property float y\nproperty float z\nend_header\n");
  const std::size_t header = b.s.size();
  b.put(1.f).put(2.f).put(3.f);
  NoSeek huge(b.s);
  std::istream in(&huge);
  const auto msg = tec::test::ply::parse_error([&] { tec::read_ply(in, "pipe"); });
  CHECK_THAT(msg, Contains("pipe:byte " + std::to_string(header + 12)) && Contains("unexpected end of file") && Contains("vertex"));
}

TEST_CASE("PLY ascii literals beyond the type's range become infinity or zero", "[cloud][ply]") {
  tec::PlyReadReport report;
  const auto c = read_string(xyz_header("ascii", 3, "property float q\nproperty double r\n") +
                                 "1e-60 -1e-50 0.0000000000000000000000000000000000000000000000001 1e40 1e-400\n"
                                 "1e39 0 0 -1e39 -1e400\n"
                                 "0 0 0 " + std::string(50, '9') + " " + std::string(400, '9') + "\n",
                             &report, {.read_extra_fields = true});
  REQUIRE(c.size() == 2);  // the second point overflows float in x
  CHECK(report.dropped_non_finite == 1);
  CHECK(c.positions(0, 0) == 0.0);
  CHECK(c.positions(1, 0) == 0.0);
  CHECK(std::signbit(c.positions(1, 0)));
  CHECK(c.positions(2, 0) == 0.0);
  CHECK(c.field("q")->values(0) == std::numeric_limits<double>::infinity());
  CHECK(c.field("r")->values(0) == 0.0);
  CHECK(c.field("q")->values(1) == std::numeric_limits<double>::infinity());
  CHECK(c.field("r")->values(1) == std::numeric_limits<double>::infinity());
}
