// libFuzzer harness for the PLY reader (built by scripts/fuzz with clang++ and
// -fsanitize=fuzzer,address,undefined; not part of the CMake build).
//
// Each input is read from an in-memory stream as a double cloud, as a float cloud with
// extra fields, and as a mesh. Only tec::Error (ParseError derives from it) may escape the
// reader; any other exception, a crash, a sanitizer report, a leak or a huge allocation is
// a bug. A cloud that reads is written back (ascii and binary) and must read back with the
// same points.
#include <tec/cloud/ply.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace {

[[noreturn]] void bug(const char* what) {
  std::fprintf(stderr, "ply_fuzz: %s\n", what);
  std::abort();
}

template <class Scalar>
void round_trip(const tec::PointCloud<Scalar>& cloud, tec::PlyFormat format) {
  std::stringstream buf(std::ios::in | std::ios::out | std::ios::binary);
  tec::PlyWriteOptions opt;
  opt.format = format;
  try {
    tec::write_ply(buf, cloud, opt);
  } catch (const tec::InvalidArgument&) {
    return;  // a field name from the file that PLY cannot write back (documented)
  }
  tec::PlyReadReport report;
  const auto back = tec::read_ply<Scalar>(buf, "roundtrip", &report, {.read_extra_fields = true});
  if (back.size() != cloud.size()) bug("round trip changed the point count");
  if (back.positions != cloud.positions) bug("round trip changed positions");
  if (back.colors != cloud.colors || back.alphas != cloud.alphas) bug("round trip changed colours");
  if (back.fields.size() != cloud.fields.size()) bug("round trip changed the fields");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    std::istringstream in(text, std::ios::binary);
    tec::PlyReadReport report;
    const auto cloud = tec::read_ply<double>(in, "fuzz.ply", &report);
    cloud.validate();
    if (report.vertices_in_file != cloud.size() + report.dropped_non_finite) bug("report does not add up");
    round_trip(cloud, tec::PlyFormat::binary_little_endian);
    round_trip(cloud, tec::PlyFormat::ascii);
  } catch (const tec::Error&) {
  }
  try {
    std::istringstream in(text, std::ios::binary);
    const auto cloud = tec::read_ply<float>(in, "fuzz.ply", nullptr, {.read_extra_fields = true});
    cloud.validate();
    round_trip(cloud, tec::PlyFormat::binary_big_endian);
  } catch (const tec::Error&) {
  }
  try {
    std::istringstream in(text, std::ios::binary);
    const auto mesh = tec::read_ply_mesh<double>(in, "fuzz.ply");
    mesh.validate();
  } catch (const tec::Error&) {
  }
  return 0;
}
