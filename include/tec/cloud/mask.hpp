#pragma once
/// \file
/// Grey images as target masks (§V-A1, §VI of the paper: the X, "idiap", RLI and hand-drawn
/// targets were grey images projected onto the clouds), procedural masks so a user can paint
/// a target without an image file, and PGM input/output so they can bring their own image
/// without any image library.
///
/// Conventions
/// - A `GreyImage` is `width` × `height` float pixels in [0, 1], row-major, row 0 at the
///   *top*, column 0 at the *left* (the PGM order). 1 = target, 0 = background.
/// - Texture coordinates: u ∈ [0, 1] runs left → right across the columns, v ∈ [0, 1] runs
///   top → bottom down the rows. Pixel (x, y) covers [x, x+1]/width × [y, y+1]/height; its
///   centre is at ((x + ½)/width, (y + ½)/height).
/// - `sample(u, v)` is bilinear between pixel centres, clamped to the edge pixels within the
///   outer half pixel, and 0 outside [0, 1]² (outside the image is background).
///
/// Complexity: masks are O(width · height); `sample` is O(1).
///
/// \code
/// tec::GreyImage x = tec::x_mask(256, 256, 24);            // the paper's X
/// tec::GreyImage word = tec::text_mask("IDIAP");           // block letters
/// tec::write_pgm("word.pgm", word);
/// tec::GreyImage back = tec::read_pgm("word.pgm");
/// float centre = x.sample(0.5, 0.5);                        // 1
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/file.hpp>
#include <tec/core/types.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace tec {

/// A grey image: width × height float pixels in [0, 1], row-major, row 0 at the top.
struct GreyImage {
  Index width = 0;
  Index height = 0;
  std::vector<float> pixels;  ///< pixels[y * width + x]

  GreyImage() = default;
  /// A width × height image filled with `fill`. Throws InvalidArgument unless both sizes
  /// are positive.
  GreyImage(Index image_width, Index image_height, float fill = 0.0f)
      : width(image_width), height(image_height) {
    if (image_width <= 0 || image_height <= 0)
      throw InvalidArgument("GreyImage: size " + std::to_string(image_width) + " x " +
                            std::to_string(image_height) + " is not positive");
    pixels.assign(static_cast<std::size_t>(image_width * image_height), fill);
  }

  [[nodiscard]] bool empty() const noexcept { return pixels.empty(); }

  /// The pixel in column x, row y (no bounds check).
  [[nodiscard]] float& operator()(Index x, Index y) noexcept {
    return pixels[static_cast<std::size_t>(y * width + x)];
  }
  [[nodiscard]] float operator()(Index x, Index y) const noexcept {
    return pixels[static_cast<std::size_t>(y * width + x)];
  }

  /// Bilinear lookup at texture coordinates (u, v) (see the file's conventions); 0 outside
  /// [0, 1]² or for an empty image. NaN coordinates give 0.
  template <RealScalar Scalar>
  [[nodiscard]] Scalar sample(Scalar u, Scalar v) const {
    using std::floor;
    const Scalar zero(0), one(1);
    if (empty() || !(u >= zero && u <= one && v >= zero && v <= one)) return zero;
    const Scalar px = u * Scalar(width) - Scalar(0.5);
    const Scalar py = v * Scalar(height) - Scalar(0.5);
    const Scalar fx0 = floor(px), fy0 = floor(py);
    Scalar tx = px - fx0, ty = py - fy0;
    auto x0 = static_cast<Index>(fx0), y0 = static_cast<Index>(fy0);
    Index x1 = x0 + 1, y1 = y0 + 1;
    // Clamp to the edge pixels (the outer half pixel takes the edge value).
    if (x0 < 0) { x0 = x1 = 0; tx = zero; }
    if (x1 >= width) { x0 = x1 = width - 1; tx = zero; }
    if (y0 < 0) { y0 = y1 = 0; ty = zero; }
    if (y1 >= height) { y0 = y1 = height - 1; ty = zero; }
    const Scalar a = Scalar((*this)(x0, y0)), b = Scalar((*this)(x1, y0));
    const Scalar c = Scalar((*this)(x0, y1)), d = Scalar((*this)(x1, y1));
    return (one - ty) * ((one - tx) * a + tx * b) + ty * ((one - tx) * c + tx * d);
  }
};

// ---- procedural masks -----------------------------------------------------------------------

/// The paper's X: the two diagonals of the box [margin, 1 − margin]² (in texture
/// coordinates), each a stroke `stroke_width` pixels wide (measured perpendicular to the
/// diagonal), with a one-pixel linear ramp at the edges (anti-aliased). The image is
/// symmetric under left↔right and top↔bottom mirroring.
/// Throws InvalidArgument for a non-positive size or stroke, or margin outside [0, ½).
[[nodiscard]] inline GreyImage x_mask(Index width, Index height, double stroke_width,
                                      double margin = 0.0) {
  if (!(stroke_width > 0))
    throw InvalidArgument("x_mask: stroke_width " + std::to_string(stroke_width) +
                          " is not positive");
  if (!(margin >= 0 && margin < 0.5))
    throw InvalidArgument("x_mask: margin " + std::to_string(margin) + " is not in [0, 0.5)");
  GreyImage image(width, height);
  const double w = static_cast<double>(width), h = static_cast<double>(height);
  const double x_lo = margin * w, x_hi = (1.0 - margin) * w;
  const double y_lo = margin * h, y_hi = (1.0 - margin) * h;
  // Distance from p to the segment a→b.
  auto segment_distance = [](double px, double py, double ax, double ay, double bx, double by) {
    const double dx = bx - ax, dy = by - ay;
    const double len2 = dx * dx + dy * dy;
    double t = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    const double ex = px - (ax + t * dx), ey = py - (ay + t * dy);
    return std::sqrt(ex * ex + ey * ey);
  };
  const double half = 0.5 * stroke_width;
  for (Index y = 0; y < height; ++y)
    for (Index x = 0; x < width; ++x) {
      const double px = static_cast<double>(x) + 0.5, py = static_cast<double>(y) + 0.5;
      // Evaluate in the mirrored quadrant nearest the origin so mirror images get identical
      // arithmetic (exact symmetry).
      const double qx = std::min(px, w - px), qy = std::min(py, h - py);
      const double d1 = segment_distance(qx, qy, x_lo, y_lo, x_hi, y_hi);
      const double d2 = segment_distance(qx, qy, x_lo, y_hi, x_hi, y_lo);
      const double d = std::min(d1, d2);
      image(x, y) = static_cast<float>(std::clamp(half - d + 0.5, 0.0, 1.0));
    }
  return image;
}

namespace detail {

/// tec's own 5 × 7 block font: 7 rows of 5 cells, '#' lit. Designed for this library.
struct Glyph {
  char c;
  const char* rows;  // 35 characters, row by row from the top
};

inline constexpr std::array<Glyph, 41> block_font{{
    {'A', ".###." "#...#" "#...#" "#####" "#...#" "#...#" "#...#"},
    {'B', "####." "#...#" "#...#" "####." "#...#" "#...#" "####."},
    {'C', ".###." "#...#" "#...." "#...." "#...." "#...#" ".###."},
    {'D', "####." "#...#" "#...#" "#...#" "#...#" "#...#" "####."},
    {'E', "#####" "#...." "#...." "####." "#...." "#...." "#####"},
    {'F', "#####" "#...." "#...." "####." "#...." "#...." "#...."},
    {'G', ".###." "#...#" "#...." "#.###" "#...#" "#...#" ".####"},
    {'H', "#...#" "#...#" "#...#" "#####" "#...#" "#...#" "#...#"},
    {'I', ".###." "..#.." "..#.." "..#.." "..#.." "..#.." ".###."},
    {'J', "..###" "...#." "...#." "...#." "...#." "#..#." ".##.."},
    {'K', "#...#" "#..#." "#.#.." "##..." "#.#.." "#..#." "#...#"},
    {'L', "#...." "#...." "#...." "#...." "#...." "#...." "#####"},
    {'M', "#...#" "##.##" "#.#.#" "#.#.#" "#...#" "#...#" "#...#"},
    {'N', "#...#" "#...#" "##..#" "#.#.#" "#..##" "#...#" "#...#"},
    {'O', ".###." "#...#" "#...#" "#...#" "#...#" "#...#" ".###."},
    {'P', "####." "#...#" "#...#" "####." "#...." "#...." "#...."},
    {'Q', ".###." "#...#" "#...#" "#...#" "#.#.#" "#..#." ".##.#"},
    {'R', "####." "#...#" "#...#" "####." "#.#.." "#..#." "#...#"},
    {'S', ".####" "#...." "#...." ".###." "....#" "....#" "####."},
    {'T', "#####" "..#.." "..#.." "..#.." "..#.." "..#.." "..#.."},
    {'U', "#...#" "#...#" "#...#" "#...#" "#...#" "#...#" ".###."},
    {'V', "#...#" "#...#" "#...#" "#...#" "#...#" ".#.#." "..#.."},
    {'W', "#...#" "#...#" "#...#" "#.#.#" "#.#.#" "#.#.#" ".#.#."},
    {'X', "#...#" "#...#" ".#.#." "..#.." ".#.#." "#...#" "#...#"},
    {'Y', "#...#" "#...#" ".#.#." "..#.." "..#.." "..#.." "..#.."},
    {'Z', "#####" "....#" "...#." "..#.." ".#..." "#...." "#####"},
    {'0', ".###." "#...#" "#..##" "#.#.#" "##..#" "#...#" ".###."},
    {'1', "..#.." ".##.." "..#.." "..#.." "..#.." "..#.." ".###."},
    {'2', ".###." "#...#" "....#" "...#." "..#.." ".#..." "#####"},
    {'3', "####." "....#" "....#" ".###." "....#" "....#" "####."},
    {'4', "...#." "..##." ".#.#." "#..#." "#####" "...#." "...#."},
    {'5', "#####" "#...." "####." "....#" "....#" "#...#" ".###."},
    {'6', "..##." ".#..." "#...." "####." "#...#" "#...#" ".###."},
    {'7', "#####" "....#" "...#." "..#.." ".#..." ".#..." ".#..."},
    {'8', ".###." "#...#" "#...#" ".###." "#...#" "#...#" ".###."},
    {'9', ".###." "#...#" "#...#" ".####" "....#" "...#." ".##.."},
    {' ', "....." "....." "....." "....." "....." "....." "....."},
    {'-', "....." "....." "....." ".###." "....." "....." "....."},
    {'.', "....." "....." "....." "....." "....." "....." "..#.."},
    {'!', "..#.." "..#.." "..#.." "..#.." "..#.." "....." "..#.."},
    {'?', ".###." "#...#" "....#" "...#." "..#.." "....." "..#.."},
}};

inline constexpr int glyph_columns = 5;
inline constexpr int glyph_rows = 7;

[[nodiscard]] inline const Glyph* find_glyph(char c) noexcept {
  const char upper = (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c;
  for (const auto& g : block_font)
    if (g.c == upper) return &g;
  return nullptr;
}

}  // namespace detail

/// Layout of `text_mask`, in font cells of `cell_pixels` × `cell_pixels` pixels.
struct TextMaskOptions {
  Index cell_pixels = 8;     ///< pixels per font cell (a glyph is 5 × 7 cells)
  Index letter_spacing = 1;  ///< empty cells between letters
  Index margin = 1;          ///< empty cells around the text
};

/// The characters `text_mask` can draw: A–Z (lower case is drawn as upper case), 0–9,
/// space and - . ! ?
[[nodiscard]] inline std::string text_mask_characters() {
  std::string s;
  for (const auto& g : detail::block_font) s += g.c;
  return s;
}

/// `text` in tec's built-in 5 × 7 block font, one line, lit cells 1, background 0.
/// Size: width = (5 n + spacing (n − 1) + 2 margin) · cell, height = (7 + 2 margin) · cell.
/// Throws InvalidArgument for an empty text, a character outside `text_mask_characters()`
/// (naming it and its position) or non-positive cell / negative spacing or margin.
[[nodiscard]] inline GreyImage text_mask(std::string_view text, const TextMaskOptions& options = {}) {
  if (text.empty()) throw InvalidArgument("text_mask: the text is empty");
  if (options.cell_pixels <= 0 || options.letter_spacing < 0 || options.margin < 0)
    throw InvalidArgument("text_mask: cell_pixels must be positive and letter_spacing, margin "
                          "non-negative (got " + std::to_string(options.cell_pixels) + ", " +
                          std::to_string(options.letter_spacing) + ", " +
                          std::to_string(options.margin) + ")");
  std::vector<const detail::Glyph*> glyphs;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const detail::Glyph* g = detail::find_glyph(text[k]);
    if (g == nullptr)
      throw InvalidArgument("text_mask: character '" + std::string(1, text[k]) + "' (code " +
                            std::to_string(static_cast<int>(static_cast<unsigned char>(text[k]))) +
                            ") at position " + std::to_string(k) + " of \"" + std::string(text) +
                            "\" is not in the font (A-Z, 0-9, space, - . ! ?)");
    glyphs.push_back(g);
  }
  const auto n = static_cast<Index>(glyphs.size());
  const Index cell = options.cell_pixels;
  const Index cols = detail::glyph_columns * n + options.letter_spacing * (n - 1) + 2 * options.margin;
  const Index rows = detail::glyph_rows + 2 * options.margin;
  GreyImage image(cols * cell, rows * cell);
  for (Index k = 0; k < n; ++k) {
    const Index x0 = options.margin + k * (detail::glyph_columns + options.letter_spacing);
    for (int r = 0; r < detail::glyph_rows; ++r)
      for (int c = 0; c < detail::glyph_columns; ++c) {
        if (glyphs[static_cast<std::size_t>(k)]->rows[r * detail::glyph_columns + c] != '#') continue;
        const Index px = (x0 + c) * cell, py = (options.margin + r) * cell;
        for (Index y = py; y < py + cell; ++y)
          for (Index x = px; x < px + cell; ++x) image(x, y) = 1.0f;
      }
  }
  return image;
}

// ---- PGM (netpbm grey map) ------------------------------------------------------------------

enum class PgmFormat {
  ascii,   ///< P2
  binary,  ///< P5
};

/// Parses PGM data (P2 or P5, maxval 1..65535; 16-bit P5 samples are big-endian, as netpbm
/// specifies; '#' comments in the header). Pixels are divided by maxval. `name` is used in
/// error messages. Throws ParseError(name, "line N" or "byte N", what was expected) on a bad
/// magic number, a missing or out-of-range header value, a sample above maxval, a non-number
/// in P2 data, or truncated data.
[[nodiscard]] inline GreyImage parse_pgm(std::string_view data, const std::string& name) {
  std::size_t pos = 0;
  auto line_of = [&](std::size_t at) {
    return "line " + std::to_string(1 + std::count(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(std::min(at, data.size())), '\n'));
  };
  auto fail = [&](std::size_t at, const std::string& what) -> ParseError {
    return ParseError(name, line_of(at), what);
  };
  auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; };
  auto skip_space_and_comments = [&] {
    while (pos < data.size()) {
      if (is_space(data[pos])) {
        ++pos;
      } else if (data[pos] == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
      } else {
        break;
      }
    }
  };
  // A non-negative decimal integer token; `what` names it in errors.
  auto read_number = [&](const char* what, long long max_value) -> long long {
    skip_space_and_comments();
    if (pos >= data.size()) throw fail(pos, std::string("expected ") + what + ", found the end of the file");
    if (data[pos] < '0' || data[pos] > '9')
      throw fail(pos, std::string("expected ") + what + " (a non-negative integer), found '" +
                          std::string(1, data[pos]) + "'");
    long long value = 0;
    const std::size_t start = pos;
    while (pos < data.size() && data[pos] >= '0' && data[pos] <= '9') {
      value = value * 10 + (data[pos] - '0');
      if (value > max_value) throw fail(start, std::string(what) + " exceeds " + std::to_string(max_value));
      ++pos;
    }
    if (pos < data.size() && !is_space(data[pos]) && data[pos] != '#')
      throw fail(pos, std::string("expected whitespace after ") + what + ", found '" +
                          std::string(1, data[pos]) + "'");
    return value;
  };

  if (data.size() < 2 || data[0] != 'P' || (data[1] != '2' && data[1] != '5'))
    throw ParseError(name, "byte 0", "expected the PGM magic number 'P2' or 'P5'");
  const bool binary = data[1] == '5';
  pos = 2;
  if (pos < data.size() && !is_space(data[pos]) && data[pos] != '#')
    throw fail(pos, "expected whitespace after the magic number");
  constexpr long long max_side = 1 << 20;
  const long long w = read_number("the width", max_side);
  const long long h = read_number("the height", max_side);
  const long long maxval = read_number("maxval", 65535);
  if (w == 0 || h == 0) throw fail(pos, "the image size " + std::to_string(w) + " x " + std::to_string(h) + " is empty");
  if (maxval == 0) throw fail(pos, "maxval must be in 1..65535, got 0");
  if (w * h > (1LL << 28)) throw fail(pos, "the image " + std::to_string(w) + " x " + std::to_string(h) + " is too large");

  const auto count = static_cast<std::size_t>(w * h);
  const auto scale = 1.0f / static_cast<float>(maxval);
  const std::size_t bytes_per_sample = maxval > 255 ? 2 : 1;
  // The size is checked against the bytes that are there before the image is allocated
  // (a 20-byte file declaring 16384 x 16384 must not cost 1 GB first).
  if (binary) {
    // Exactly one whitespace character separates maxval from the raster.
    if (pos >= data.size()) throw ParseError(name, "byte " + std::to_string(pos), "expected the pixel data, found the end of the file");
    const std::size_t needed = count * bytes_per_sample;
    if (data.size() - pos - 1 < needed)
      throw ParseError(name, "byte " + std::to_string(data.size()),
                       "truncated pixel data: expected " + std::to_string(needed) + " bytes (" +
                           std::to_string(w) + " x " + std::to_string(h) + " samples of " +
                           std::to_string(bytes_per_sample) + " byte) from byte " + std::to_string(pos + 1) +
                           ", the file ends after " + std::to_string(data.size() - pos - 1));
  } else if ((data.size() - pos + 1) / 2 < count) {
    // Each ascii sample needs a digit and a separator (the last one no separator).
    throw fail(data.size(), "truncated pixel data: " + std::to_string(w) + " x " + std::to_string(h) + " = " +
                                std::to_string(count) + " samples need at least " + std::to_string(2 * count - 1) +
                                " bytes, " + std::to_string(data.size() - pos) + " remain");
  }
  GreyImage image(static_cast<Index>(w), static_cast<Index>(h));
  if (binary) {
    ++pos;
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t at = pos + k * bytes_per_sample;
      unsigned value = static_cast<unsigned char>(data[at]);
      if (bytes_per_sample == 2) value = (value << 8) | static_cast<unsigned char>(data[at + 1]);
      if (value > static_cast<unsigned>(maxval))
        throw ParseError(name, "byte " + std::to_string(at),
                         "sample " + std::to_string(value) + " exceeds maxval " + std::to_string(maxval));
      image.pixels[k] = static_cast<float>(value) * scale;
    }
  } else {
    for (std::size_t k = 0; k < count; ++k) {
      skip_space_and_comments();
      if (pos >= data.size())
        throw fail(pos, "truncated pixel data: expected " + std::to_string(count) + " samples, found " + std::to_string(k));
      const std::size_t at = pos;
      const long long value = read_number("a pixel sample", 1LL << 40);
      if (value > maxval)
        throw fail(at, "sample " + std::to_string(value) + " exceeds maxval " + std::to_string(maxval));
      image.pixels[k] = static_cast<float>(value) * scale;
    }
  }
  return image;
}

/// Reads a PGM file (P2 or P5), see `parse_pgm`. Throws tec::Error if the file cannot be
/// opened, ParseError if it is not a valid PGM.
[[nodiscard]] inline GreyImage read_pgm(const std::string& path) {
  std::ifstream in = detail::open_for_reading(path, "read_pgm");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_pgm(data, path);
}

/// The image as PGM bytes: values clamped to [0, 1], scaled by maxval and rounded.
/// Throws InvalidArgument for an empty image or maxval outside 1..65535.
[[nodiscard]] inline std::string format_pgm(const GreyImage& image, PgmFormat format = PgmFormat::binary,
                                            int maxval = 255) {
  if (image.empty() || static_cast<Index>(image.pixels.size()) != image.width * image.height)
    throw InvalidArgument("write_pgm: the image is empty or its pixel count does not match its size");
  if (maxval < 1 || maxval > 65535)
    throw InvalidArgument("write_pgm: maxval " + std::to_string(maxval) + " is not in 1..65535");
  std::string out = std::string(format == PgmFormat::binary ? "P5" : "P2") + "\n" +
                    std::to_string(image.width) + " " + std::to_string(image.height) + "\n" +
                    std::to_string(maxval) + "\n";
  auto quantise = [&](float v) {
    const float c = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
    return static_cast<unsigned>(std::lround(static_cast<double>(c) * maxval));
  };
  if (format == PgmFormat::binary) {
    out.reserve(out.size() + image.pixels.size() * (maxval > 255 ? 2 : 1));
    for (float v : image.pixels) {
      const unsigned q = quantise(v);
      if (maxval > 255) out += static_cast<char>((q >> 8) & 0xffu);
      out += static_cast<char>(q & 0xffu);
    }
  } else {
    for (Index y = 0; y < image.height; ++y) {
      std::size_t line = 0;
      for (Index x = 0; x < image.width; ++x) {
        const std::string token = std::to_string(quantise(image(x, y)));
        if (line + token.size() + 1 > 70) {  // netpbm: lines of at most 70 characters
          out += '\n';
          line = 0;
        } else if (line > 0) {
          out += ' ';
          ++line;
        }
        out += token;
        line += token.size();
      }
      out += '\n';
    }
  }
  return out;
}

/// Writes the image as a PGM file (P5 by default). Throws tec::Error if the file cannot be
/// written, InvalidArgument as `format_pgm`.
inline void write_pgm(const std::string& path, const GreyImage& image,
                      PgmFormat format = PgmFormat::binary, int maxval = 255) {
  const std::string bytes = format_pgm(image, format, maxval);
  std::ofstream out = detail::open_for_writing(path, "write_pgm");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw RuntimeError("write_pgm: writing '" + path + "' failed");
}

}  // namespace tec
