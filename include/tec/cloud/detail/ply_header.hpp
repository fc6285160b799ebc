#pragma once
/// \file
/// Private part of <tec/cloud/ply.hpp>: PLY scalar types, byte decoding, a buffered byte
/// source over a std::istream and the header parser. Not a public interface.

#include <tec/core/error.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <istream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace tec {

/// The three encodings of a PLY body.
enum class PlyFormat { ascii, binary_little_endian, binary_big_endian };

namespace detail::ply {

/// The eight PLY scalar types.
enum class Type : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

inline std::size_t type_size(Type t) noexcept {
  switch (t) {
    case Type::int8:
    case Type::uint8: return 1;
    case Type::int16:
    case Type::uint16: return 2;
    case Type::int32:
    case Type::uint32:
    case Type::float32: return 4;
    case Type::float64: return 8;
  }
  return 1;
}

/// The PLY 1.0 spelling of a type (what the writer emits).
inline const char* type_name(Type t) noexcept {
  switch (t) {
    case Type::int8: return "char";
    case Type::uint8: return "uchar";
    case Type::int16: return "short";
    case Type::uint16: return "ushort";
    case Type::int32: return "int";
    case Type::uint32: return "uint";
    case Type::float32: return "float";
    case Type::float64: return "double";
  }
  return "?";
}

inline bool is_integer(Type t) noexcept { return t != Type::float32 && t != Type::float64; }

inline double type_max(Type t) noexcept {
  switch (t) {
    case Type::int8: return 127;
    case Type::uint8: return 255;
    case Type::int16: return 32767;
    case Type::uint16: return 65535;
    case Type::int32: return 2147483647.0;
    case Type::uint32: return 4294967295.0;
    case Type::float32: return static_cast<double>(std::numeric_limits<float>::max());
    case Type::float64: return std::numeric_limits<double>::max();
  }
  return 0;
}

inline std::optional<Type> parse_type(std::string_view s) noexcept {
  if (s == "char" || s == "int8") return Type::int8;
  if (s == "uchar" || s == "uint8") return Type::uint8;
  if (s == "short" || s == "int16") return Type::int16;
  if (s == "ushort" || s == "uint16") return Type::uint16;
  if (s == "int" || s == "int32") return Type::int32;
  if (s == "uint" || s == "uint32") return Type::uint32;
  if (s == "float" || s == "float32") return Type::float32;
  if (s == "double" || s == "float64") return Type::float64;
  return std::nullopt;
}

/// `s` made printable and short, for error messages about hostile input.
inline std::string quote(std::string_view s, std::size_t max_len = 40) {
  std::string out = "'";
  static constexpr char hex[] = "0123456789abcdef";
  for (std::size_t i = 0; i < s.size() && i < max_len; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\'') {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  if (s.size() > max_len) out += "...";
  return out + "'";
}

/// One value of type `T` stored at `p`, byte-swapped when `swap`.
template <class T>
inline T load(const char* p, bool swap) noexcept {
  std::array<char, sizeof(T)> bytes;
  std::memcpy(bytes.data(), p, sizeof(T));
  if (swap) std::reverse(bytes.begin(), bytes.end());
  return std::bit_cast<T>(bytes);
}

/// The value of type `t` stored at `p`, as a double (exact for every PLY type).
#if defined(__GNUC__)
[[gnu::always_inline]]
#endif
inline double decode(Type t, const char* p, bool swap) noexcept {
  switch (t) {
    case Type::int8: return load<std::int8_t>(p, false);
    case Type::uint8: return load<std::uint8_t>(p, false);
    case Type::int16: return load<std::int16_t>(p, swap);
    case Type::uint16: return load<std::uint16_t>(p, swap);
    case Type::int32: return load<std::int32_t>(p, swap);
    case Type::uint32: return load<std::uint32_t>(p, swap);
    case Type::float32: return static_cast<double>(load<float>(p, swap));
    case Type::float64: return load<double>(p, swap);
  }
  return 0;
}

/// Buffered reads from a std::istream in large chunks, with the absolute byte offset.
class ByteSource {
 public:
  /// `size_hint`: the stream's size when known, so small inputs get a small buffer.
  explicit ByteSource(std::istream& in, std::optional<std::uint64_t> size_hint = std::nullopt,
                      std::size_t chunk = std::size_t{1} << 20)
      : in_(in),
        chunk_(size_hint ? static_cast<std::size_t>(std::clamp<std::uint64_t>(*size_hint + 1, 64, chunk)) : chunk),
        buf_(chunk_) {}

  [[nodiscard]] std::size_t available() const noexcept { return end_ - pos_; }
  [[nodiscard]] const char* data() const noexcept { return buf_.data() + pos_; }
  /// Bytes consumed since the start of the stream (the offset of data()).
  [[nodiscard]] std::uint64_t offset() const noexcept { return consumed_; }

  void advance(std::size_t n) noexcept {
    pos_ += n;
    consumed_ += n;
  }

  /// Makes at least `n` bytes available at data(); false if the stream ends first.
  /// Invalidates pointers previously obtained from data().
  bool ensure(std::size_t n) {
    if (end_ - pos_ >= n) return true;
    if (eof_) return false;
    if (pos_ != 0) {
      std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
      end_ -= pos_;
      pos_ = 0;
    }
    if (buf_.size() < n) buf_.resize(std::max(n, chunk_));
    while (end_ < n && !eof_) {
      in_.read(buf_.data() + end_, static_cast<std::streamsize>(buf_.size() - end_));
      const auto got = in_.gcount();
      if (got <= 0) {
        eof_ = true;
        break;
      }
      end_ += static_cast<std::size_t>(got);
    }
    return end_ - pos_ >= n;
  }

  /// Skips `n` bytes; false if the stream ends first.
  bool skip(std::uint64_t n) {
    while (n > 0) {
      if (available() == 0 && !ensure(1)) return false;
      const auto take = static_cast<std::size_t>(std::min<std::uint64_t>(n, available()));
      advance(take);
      n -= take;
    }
    return true;
  }

 private:
  std::istream& in_;
  std::size_t chunk_;
  std::vector<char> buf_;
  std::size_t pos_ = 0;
  std::size_t end_ = 0;
  std::uint64_t consumed_ = 0;
  bool eof_ = false;
};

struct Property {
  std::string name;
  Type type = Type::float32;  ///< the value type (item type for a list)
  bool is_list = false;
  Type count_type = Type::uint8;  ///< lists only
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  std::size_t header_line = 0;  ///< where it was declared

  [[nodiscard]] bool has_lists() const noexcept {
    return std::any_of(properties.begin(), properties.end(), [](const Property& p) { return p.is_list; });
  }
  /// Smallest size of one record in bytes (binary: fixed sizes + list counts; ascii: one
  /// character and one separator per property).
  [[nodiscard]] std::uint64_t min_record_bytes(bool ascii) const noexcept {
    if (ascii) return 2 * properties.size();  // a character and a separator per value
    std::uint64_t bytes = 0;
    for (const auto& p : properties) bytes += type_size(p.is_list ? p.count_type : p.type);
    return bytes;
  }
  [[nodiscard]] const Property* find(std::string_view n) const noexcept {
    for (const auto& p : properties)
      if (p.name == n) return &p;
    return nullptr;
  }
};

struct Header {
  PlyFormat format = PlyFormat::ascii;
  std::vector<Element> elements;
  std::vector<std::string> comments;  ///< comment text; obj_info lines as "obj_info <text>"
  std::uint64_t bytes = 0;            ///< header size including the end_header line break
  std::size_t lines = 0;              ///< header lines including end_header
};

/// Limits that keep a hostile header from exhausting memory.
inline constexpr std::size_t max_header_line = 64 * 1024;
inline constexpr std::uint64_t max_header_bytes = 4 * 1024 * 1024;

[[noreturn]] inline void fail_line(const std::string& file, std::size_t line, const std::string& msg) {
  throw ParseError(file, "line " + std::to_string(line), msg);
}

inline bool is_blank(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// Reads one line (without its '\n'); false at end of stream with nothing read.
inline bool read_line(ByteSource& src, std::string& line, const std::string& file, std::size_t lineno) {
  line.clear();
  bool any = false;
  for (;;) {
    if (src.available() == 0 && !src.ensure(1)) return any;
    any = true;
    const char* begin = src.data();
    const auto* nl = static_cast<const char*>(std::memchr(begin, '\n', src.available()));
    const std::size_t take = nl ? static_cast<std::size_t>(nl - begin) : src.available();
    if (line.size() + take > max_header_line)
      fail_line(file, lineno, "header line longer than " + std::to_string(max_header_line) +
                                  " bytes; expected a PLY header line (is this a PLY file?)");
    line.append(begin, take);
    if (nl) {
      src.advance(take + 1);
      return true;
    }
    src.advance(take);
  }
}

inline std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_blank(s[i])) ++i;
    std::size_t j = i;
    while (j < s.size() && !is_blank(s[j])) ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

inline const char* format_name(PlyFormat f) noexcept {
  switch (f) {
    case PlyFormat::ascii: return "ascii";
    case PlyFormat::binary_little_endian: return "binary_little_endian";
    case PlyFormat::binary_big_endian: return "binary_big_endian";
  }
  return "?";
}

inline const char* type_list_text() noexcept {
  return "char, uchar, short, ushort, int, uint, float, double, int8, uint8, int16, uint16, int32, "
         "uint32, float32 or float64";
}

/// Parses the header from the start of `src`, leaving `src` at the first body byte.
/// `remaining` is the byte count from the stream start to its end, when known: element
/// counts that cannot fit are rejected here, before anything is allocated.
inline Header read_header(ByteSource& src, const std::string& file, std::optional<std::uint64_t> total_bytes) {
  Header h;
  bool have_format = false;
  bool done = false;
  std::string line;
  std::size_t lineno = 0;
  while (!done) {
    ++lineno;
    if (!read_line(src, line, file, lineno)) {
      if (lineno == 1) fail_line(file, 1, "empty file; expected the 'ply' magic line");
      fail_line(file, lineno, "unexpected end of file in the header; expected 'end_header'");
    }
    if (src.offset() > max_header_bytes)
      fail_line(file, lineno, "header longer than " + std::to_string(max_header_bytes) + " bytes");
    while (!line.empty() && is_blank(line.back())) line.pop_back();
    if (lineno == 1) {
      if (line != "ply")
        fail_line(file, 1, "expected the 'ply' magic line, found " + quote(line) + " (not a PLY file)");
      continue;
    }
    const auto tok = split(line);
    if (tok.empty()) continue;  // tolerate blank header lines
    const std::string_view key = tok[0];
    if (key == "comment" || key == "obj_info") {
      std::string_view rest = std::string_view(line).substr(key.size());
      if (!rest.empty() && is_blank(rest.front())) rest.remove_prefix(1);
      h.comments.push_back(key == "comment" ? std::string(rest) : "obj_info " + std::string(rest));
    } else if (key == "format") {
      if (have_format) fail_line(file, lineno, "second 'format' line; expected one per header");
      if (tok.size() != 3)
        fail_line(file, lineno, "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (tok[1] == "ascii") h.format = PlyFormat::ascii;
      else if (tok[1] == "binary_little_endian") h.format = PlyFormat::binary_little_endian;
      else if (tok[1] == "binary_big_endian") h.format = PlyFormat::binary_big_endian;
      else
        fail_line(file, lineno, "unknown format " + quote(tok[1]) +
                                    "; expected ascii, binary_little_endian or binary_big_endian");
      if (tok[2] != "1.0" && tok[2] != "1")
        fail_line(file, lineno, "unsupported PLY version " + quote(tok[2]) + "; expected 1.0");
      have_format = true;
    } else if (key == "element") {
      if (tok.size() != 3) fail_line(file, lineno, "expected 'element <name> <count>'");
      for (const auto& e : h.elements)
        if (e.name == tok[1]) fail_line(file, lineno, "duplicate element " + quote(tok[1]));
      std::uint64_t count = 0;
      const char* b = tok[2].data();
      const char* en = b + tok[2].size();
      const auto [ptr, ec] = std::from_chars(b, en, count);
      if (ec != std::errc() || ptr != en || count > (std::uint64_t{1} << 62))
        fail_line(file, lineno, "element " + quote(tok[1]) + " has count " + quote(tok[2]) +
                                    "; expected a non-negative integer");
      h.elements.push_back(Element{std::string(tok[1]), count, {}, lineno});
    } else if (key == "property") {
      if (h.elements.empty()) fail_line(file, lineno, "'property' before any 'element' line");
      Element& e = h.elements.back();
      Property p;
      if (tok.size() >= 2 && tok[1] == "list") {
        if (tok.size() != 5)
          fail_line(file, lineno, "expected 'property list <count type> <item type> <name>'");
        const auto ct = parse_type(tok[2]);
        const auto it = parse_type(tok[3]);
        if (!ct) fail_line(file, lineno, "unknown list count type " + quote(tok[2]) + "; expected " + type_list_text());
        if (!is_integer(*ct))
          fail_line(file, lineno, "list count type " + quote(tok[2]) + " is not an integer type");
        if (!it) fail_line(file, lineno, "unknown list item type " + quote(tok[3]) + "; expected " + type_list_text());
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
        p.name = std::string(tok[4]);
      } else {
        if (tok.size() != 3) fail_line(file, lineno, "expected 'property <type> <name>'");
        const auto t = parse_type(tok[1]);
        if (!t) fail_line(file, lineno, "unknown property type " + quote(tok[1]) + "; expected " + type_list_text());
        p.type = *t;
        p.name = std::string(tok[2]);
      }
      if (e.find(p.name))
        fail_line(file, lineno, "duplicate property " + quote(p.name) + " in element " + quote(e.name));
      e.properties.push_back(std::move(p));
    } else if (key == "end_header") {
      if (tok.size() != 1) fail_line(file, lineno, "expected 'end_header' alone on its line");
      if (!have_format) fail_line(file, lineno, "no 'format' line before 'end_header'");
      done = true;
    } else {
      fail_line(file, lineno, "unknown header keyword " + quote(key) +
                                  "; expected format, comment, obj_info, element, property or end_header");
    }
  }
  h.bytes = src.offset();
  h.lines = lineno;

  // Counts against the bytes that are really there (each record has a minimum size).
  if (total_bytes) {
    const bool ascii = h.format == PlyFormat::ascii;
    const std::uint64_t remaining = *total_bytes > h.bytes ? *total_bytes - h.bytes : 0;
    std::uint64_t needed = 0;
    for (const auto& e : h.elements) {
      const std::uint64_t min_bytes = e.min_record_bytes(ascii);
      if (min_bytes == 0 || e.count == 0) continue;
      const bool overflow = e.count > (std::numeric_limits<std::uint64_t>::max() - needed) / min_bytes;
      // (+1: the last ascii value of the file needs no separator)
      if (overflow || needed + e.count * min_bytes > remaining + (ascii ? 1 : 0))
        fail_line(file, e.header_line,
                  "element " + quote(e.name) + " declares " + std::to_string(e.count) +
                      " records of at least " + std::to_string(min_bytes) + " bytes each, but only " +
                      std::to_string(remaining) + " bytes follow the header (truncated file or wrong count)");
      needed += e.count * min_bytes;
    }
  }
  return h;
}

/// Total size of the stream from its current position to its end, if it can seek.
inline std::optional<std::uint64_t> stream_size(std::istream& in) {
  const auto here = in.tellg();
  if (here == std::streampos(-1)) {
    in.clear();
    return std::nullopt;
  }
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  in.clear();
  in.seekg(here);
  if (end == std::streampos(-1) || !in) {
    in.clear();
    return std::nullopt;
  }
  return static_cast<std::uint64_t>(end - here);
}

}  // namespace detail::ply
}  // namespace tec
