// PLY reader on malformed, truncated, unsupported and hostile input: each raises
// tec::ParseError naming the file, the place (line or byte) and what was expected.
#include <tec/cloud/ply.hpp>

#include "cloud/ply_test_util.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <cstdint>

using Catch::Matchers::Contains;
using tec::test::ply::Bytes;
using tec::test::ply::error_of;

namespace {

const std::string xyz = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";

std::string ascii(const std::string& rest) { return "ply\nformat ascii 1.0\n" + rest; }

}  // namespace

TEST_CASE("PLY malformed headers name the file, the line and what was expected", "[cloud][ply]") {
  struct Case {
    std::string text;
    std::string where;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"", "bad.ply:line 1", "empty file"},
      {"PLY\nformat ascii 1.0\n", "bad.ply:line 1", "expected the 'ply' magic line"},
      {"\x89PNG\r\n\x1a\n", "bad.ply:line 1", "not a PLY file"},
      {"ply\nformat ebcdic 1.0\n" + xyz + "end_header\n", "bad.ply:line 2", "expected ascii, binary_little_endian"},
      {"ply\nformat ascii 2.0\n" + xyz + "end_header\n", "bad.ply:line 2", "expected 1.0"},
      {"ply\nformat ascii\n", "bad.ply:line 2", "expected 'format <ascii"},
      {"ply\nformat ascii 1.0\nformat ascii 1.0\n", "bad.ply:line 3", "second 'format'"},
      {"ply\n" + xyz + "end_header\n", "bad.ply:line 6", "no 'format' line"},
      {ascii("property float x\n"), "bad.ply:line 3", "'property' before any 'element'"},
      {ascii("element vertex 1\nproperty int64 x\n"), "bad.ply:line 4", "unknown property type 'int64'; expected char"},
      {ascii("element vertex 1\nproperty float\n"), "bad.ply:line 4", "expected 'property <type> <name>'"},
      {ascii("element vertex 1\nproperty list float int x\n"), "bad.ply:line 4", "not an integer type"},
      {ascii("element vertex 1\nproperty list uchar quad x\n"), "bad.ply:line 4", "unknown list item type 'quad'"},
      {ascii("element vertex 1\nproperty list uchar int\n"), "bad.ply:line 4", "expected 'property list <count type>"},
      {ascii("element vertex 1\nproperty float x\nproperty double x\n"), "bad.ply:line 5", "duplicate property 'x'"},
      {ascii(xyz + "element vertex 2\n"), "bad.ply:line 7", "duplicate element 'vertex'"},
      {ascii("element vertex -1\n"), "bad.ply:line 3", "expected a non-negative integer"},
      {ascii("element vertex 12abc\n"), "bad.ply:line 3", "expected a non-negative integer"},
      {ascii("element vertex 99999999999999999999999\n"), "bad.ply:line 3", "expected a non-negative integer"},
      {ascii("element vertex\n"), "bad.ply:line 3", "expected 'element <name> <count>'"},
      {ascii("elemnt vertex 1\n"), "bad.ply:line 3", "unknown header keyword 'elemnt'"},
      {ascii(xyz), "bad.ply:line 7", "expected 'end_header'"},
      {ascii(xyz + "end_header extra\n"), "bad.ply:line 7", "'end_header' alone"},
      {ascii("element vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n"), "bad.ply:line 3",
       "no property 'z'"},
      {ascii("element vertex 1\nproperty float x\nproperty float y\nproperty list uchar float z\nend_header\n"
             "0 0 0 0\n"),
       "bad.ply:line 3", "is a list; expected a scalar"},
      {ascii("element face 0\nproperty list uchar int vertex_indices\nend_header\n"), "bad.ply:line 5",
       "no 'vertex' element"},
      {"ply\nformat ascii 1.0\ncomment " + std::string(70000, 'a') + "\n", "bad.ply:line 3", "header line longer"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.text.substr(0, 120));
    const auto msg = error_of(c.text);
    CHECK_THAT(msg, Contains(c.where) && Contains(c.expected));
  }
}

TEST_CASE("PLY truncated and malformed ascii bodies name the line", "[cloud][ply]") {
  const std::string h = ascii(xyz + "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
  // header: lines 1..9, body from line 10
  // too short for the declared counts: caught by the header's size check
  CHECK_THAT(error_of(h), Contains("bad.ply:line 3") && Contains("declares 1 records of at least 6 bytes") &&
                              Contains("only 0 bytes follow the header"));
  CHECK_THAT(error_of(h + std::string(8, '\n')), Contains("bad.ply:line 18") &&
                                           Contains("unexpected end of file; expected 'vertex' element 1 of 1"));
  CHECK_THAT(error_of(h + "1 2\n\n\n\n\n"), Contains("bad.ply:line 10") &&
                                       Contains("expected a float value for property 'z' of 'vertex' element 1 of 1") &&
                                       Contains("end of the line"));
  CHECK_THAT(error_of(h + "1 2    "), Contains("bad.ply:line 10") && Contains("end of the file"));
  CHECK_THAT(error_of(h + "1 2 3 4\n"), Contains("bad.ply:line 10") && Contains("expected the end of 'vertex' element 1") &&
                                           Contains("found '4'"));
  CHECK_THAT(error_of(h + "1 two 3\n"), Contains("bad.ply:line 10") && Contains("property 'y'") && Contains("found 'two'"));
  CHECK_THAT(error_of(h + "1 2 3\n\n\n"), Contains("bad.ply:line 13") && Contains("expected 'face' element 1 of 1"));
  CHECK_THAT(error_of(h + "1 2 3\n\n3 0 0\n"), Contains("bad.ply:line 12") && Contains("'vertex_indices'"));
  CHECK_THAT(error_of(h + "1 2 3\n-1 0\n"), Contains("bad.ply:line 11") && Contains("negative"));
  CHECK_THAT(error_of(h + "1 2 3\n1.5 0\n"), Contains("bad.ply:line 11") && Contains("not an integer"));
  CHECK_THAT(error_of(h + "1 2 3\n256 0\n"), Contains("bad.ply:line 11") && Contains("fits its type uchar"));
  CHECK_THAT(error_of(h + "1 2 3\n200 0\n"), Contains("bad.ply:line 11") && Contains("list count 200") &&
                                                 Contains("remain"));
  CHECK_THAT(error_of(h + "1 2 " + std::string(600, '7') + "\n"), Contains("bad.ply:line 10") &&
                                                                     Contains("longer than 512"));
  // CRLF body: line numbers still count lines
  CHECK_THAT(error_of(h + "1 2 3\r\n3 0 0\r\n"), Contains("bad.ply:line 11"));
}

TEST_CASE("PLY truncated and malformed binary bodies name the byte offset", "[cloud][ply]") {
  const bool big = GENERATE(false, true);
  Bytes b;
  b.big = big;
  b.text(std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
         " 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 1\nproperty list char int vertex_indices\nend_header\n");
  const std::size_t header = b.s.size();
  const auto at = [&](std::size_t offset) { return "bad.ply:byte " + std::to_string(offset); };

  // Truncated inside the second vertex.
  Bytes t = b;
  t.put(1.f).put(2.f).put(3.f).put(4.f);
  // the header's size check catches it first (2 vertices of 12 bytes + 1 face of >=1 byte)
  CHECK_THAT(error_of(t.s), Contains("bad.ply:line 3") && Contains("declares 2 records of at least 12 bytes"));

  // Negative list count.
  Bytes n = b;
  n.put(1.f).put(2.f).put(3.f).put(4.f).put(5.f).put(6.f).put<std::int8_t>(-3).put<std::int32_t>(0);
  CHECK_THAT(error_of(n.s), Contains(at(header + 25)) && Contains("list count -3") && Contains("negative"));

  // A list count larger than what remains.
  Bytes l = b;
  l.put(1.f).put(2.f).put(3.f).put(4.f).put(5.f).put(6.f).put<std::int8_t>(100).put<std::int32_t>(0);
  CHECK_THAT(error_of(l.s), Contains(at(header + 25)) && Contains("list count 100") && Contains("needs at least 400"));

  // Face index out of range (mesh reading only; a cloud read skips faces).
  Bytes f = b;
  f.put(1.f).put(2.f).put(3.f).put(4.f).put(5.f).put(6.f).put<std::int8_t>(3);
  f.put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(7);
  CHECK_NOTHROW(tec::test::ply::read_string(f.s));
  const auto msg = tec::test::ply::parse_error([&] { tec::test::ply::read_mesh_string(f.s, "bad.ply"); });
  CHECK_THAT(msg, Contains(at(header + 37)) && Contains("vertex index 7 ") && Contains("2 vertices"));
}

TEST_CASE("PLY truncated binary file of unknown size fails at the byte where data ends", "[cloud][ply]") {
  struct NoSeek : std::streambuf {
    std::string data;
    explicit NoSeek(std::string s) : data(std::move(s)) { setg(data.data(), data.data(), data.data() + data.size()); }
  };
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
         "property double z\nend_header\n");
  const std::size_t header = b.s.size();
  b.put(1.f).put(2.f).put(3.0).put(4.f).put(5.f);
  NoSeek buf(b.s);
  std::istream in(&buf);
  const auto msg = tec::test::ply::parse_error([&] { tec::read_ply(in, "stream.ply"); });
  CHECK_THAT(msg, Contains("stream.ply:byte " + std::to_string(header + 24)) &&
                      Contains("expected a double value for property 'z' of 'vertex' element 2 of 2"));
}

TEST_CASE("PLY hostile counts fail fast without allocating", "[cloud][ply]") {
  const auto start = std::chrono::steady_clock::now();
  // Absurd element counts with a short body, binary and ascii, also for skipped elements.
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000000000\nproperty float x\n"
         "property float y\nproperty float z\nend_header\n");
  b.put(1.f).put(2.f).put(3.f);
  CHECK_THAT(error_of(b.s), Contains("bad.ply:line 3") && Contains("declares 4000000000000000000 records"));
  CHECK_THAT(error_of(ascii(xyz + "element junk 999999999999\nproperty uchar a\nend_header\n1 2 3\n")),
             Contains("bad.ply:line 7") && Contains("element 'junk' declares 999999999999 records"));
  CHECK_THAT(error_of(ascii("element vertex 4611686018427387904\nproperty float x\nproperty float y\nproperty float z\n"
                            "element f 4611686018427387904\nproperty double a\nend_header\n")),
             Contains("bad.ply:line 3"));
  // A huge list count (uint) in a short binary file.
  Bytes l;
  l.text("ply\nformat binary_little_endian 1.0\n" + xyz +
         "element face 1\nproperty list uint int vertex_indices\nend_header\n");
  l.put(1.f).put(2.f).put(3.f).put<std::uint32_t>(4000000000u).put<std::int32_t>(1);
  CHECK_THAT(error_of(l.s), Contains("list count 4000000000") && Contains("byte"));
  // A zero-property element with a huge count has nothing to read and is harmless.
  CHECK(tec::test::ply::read_string(ascii(xyz + "element nothing 4000000000000000000\nend_header\n1 2 3\n")).size() == 1);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(seconds < 5.0);
}

TEST_CASE("PLY of unknown size: a record count whose byte size wraps 2^64 is refused", "[cloud][ply]") {
  // Before: 2^62 records of 4 bytes skipped 2^64 mod 2^64 = 0 bytes from a pipe, and the
  // file was accepted.
  struct NoSeek : std::streambuf {
    std::string data;
    explicit NoSeek(std::string s) : data(std::move(s)) { setg(data.data(), data.data(), data.data() + data.size()); }
  };
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement junk 4611686018427387904\nproperty float a\n" + xyz + "end_header\n");
  b.put(1.f).put(2.f).put(3.f);
  NoSeek buf(b.s);
  std::istream in(&buf);
  const auto msg = tec::test::ply::parse_error([&] { tec::read_ply(in, "pipe.ply"); });
  CHECK_THAT(msg, Contains("pipe.ply:byte") && Contains("element 'junk' declares 4611686018427387904 records of 4 bytes") &&
                      Contains("more than 2^64 bytes"));
}

TEST_CASE("PLY read report: data after the last element and dropped points are reported, with sentences", "[cloud][ply]") {
  // A header that declares 2 vertices over a body of 3: the third is ignored (the rule), and said.
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
         "end_header\n");
  for (int i = 0; i < 9; ++i) b.put(float(i));
  tec::PlyReadReport report;
  CHECK(tec::test::ply::read_string(b.s, &report).size() == 2);
  CHECK(report.trailing_bytes == 12);
  CHECK(report.trailing_vertex_records == 1);
  auto warnings = tec::ply_read_warnings(report, "short.ply");
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0] == "short.ply: 12 bytes after the last element were ignored (room for 1 more vertex records: the header "
                       "declares 2 vertices, is that count too small?)");
  // Ascii: the extra line counts, blank lines and line ends do not.
  CHECK(tec::test::ply::read_string(ascii(xyz + "end_header\n1 2 3\n4 5 6\n\n"), &report).size() == 1);
  CHECK(report.trailing_bytes == 3);
  CHECK(report.trailing_vertex_records == 0);
  CHECK_THAT(tec::ply_read_warnings(report, "a.ply").at(0), Contains("3 bytes after the last element were ignored (does the header"));
  CHECK(tec::test::ply::read_string(ascii(xyz + "end_header\n1 2 3\n\n \n"), &report).size() == 1);
  CHECK(report.trailing_bytes == 0);
  CHECK(tec::ply_read_warnings(report, "a.ply").empty());
  // Dropped non-finite points.
  const std::string three = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  CHECK(tec::test::ply::read_string(ascii(three + "1 2 3\nnan 0 0\n0 inf 0\n"), &report).size() == 1);
  CHECK(report.dropped_non_finite == 2);
  warnings = tec::ply_read_warnings(report, "holes.ply");
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0] == "holes.ply: 2 of 3 points dropped for a non-finite coordinate (NaN or inf)");
}
