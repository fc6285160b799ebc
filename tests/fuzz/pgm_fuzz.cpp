// libFuzzer harness for the PGM mask reader (built by scripts/fuzz pgm with clang++ and
// -fsanitize=fuzzer,address,undefined; not part of the CMake build).
//
// Each input is parsed as a PGM (P2 or P5). Only tec::ParseError may escape; any other
// exception, a crash, a sanitizer report or an allocation above libFuzzer's -malloc_limit_mb
// (a size declared in the header but not backed by data) is a bug. An image that parses has
// pixels in [0, 1], and written back (P5 and P2) reads back with the same size and pixels
// within one quantisation step.
#include <tec/cloud/mask.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

[[noreturn]] void bug(const char* what) {
  std::fprintf(stderr, "pgm_fuzz: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  tec::GreyImage image;
  try {
    image = tec::parse_pgm(text, "fuzz.pgm");
  } catch (const tec::ParseError&) {
    return 0;
  }
  if (image.width < 1 || image.height < 1 || static_cast<std::size_t>(image.width * image.height) != image.pixels.size())
    bug("the image size does not match its pixels");
  for (const float v : image.pixels)
    if (!(v >= 0.0f && v <= 1.0f)) bug("a pixel outside [0, 1]");
  for (const auto format : {tec::PgmFormat::binary, tec::PgmFormat::ascii}) {
    const tec::GreyImage back = tec::parse_pgm(tec::format_pgm(image, format, 65535), "roundtrip.pgm");
    if (back.width != image.width || back.height != image.height) bug("round trip changed the size");
    for (std::size_t k = 0; k < image.pixels.size(); ++k)
      if (std::abs(back.pixels[k] - image.pixels[k]) > 1.0f / 65535.0f) bug("round trip changed a pixel");
  }
  return 0;
}
