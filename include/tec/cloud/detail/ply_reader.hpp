#pragma once
/// \file
/// Private part of <tec/cloud/ply.hpp>: reading a PLY body (all three encodings) into a
/// point cloud and, optionally, triangulated faces. Not a public interface.

#include <tec/cloud/detail/ply_header.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace tec::detail::ply {

/// The shortest text of `v` ("-3", "1.5", "nan").
inline std::string number_text(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

/// Reads values one at a time from the body; knows the encoding and the current place
/// (line for ascii, byte offset for binary) for error messages.
class BodyReader {
 public:
  BodyReader(ByteSource& src, const Header& h, const std::string& file, std::optional<std::uint64_t> total)
      : src_(src),
        file_(file),
        ascii_(h.format == PlyFormat::ascii),
        swap_((h.format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big)),
        line_(h.lines + 1),
        total_(total) {}

  /// What is being read, for messages: "property 'y' of 'vertex' element 18 of 100".
  struct Where {
    const Element* element;
    std::uint64_t record;
    const Property* property;
  };

  [[nodiscard]] bool ascii() const noexcept { return ascii_; }
  [[nodiscard]] bool swap() const noexcept { return swap_; }
  [[nodiscard]] ByteSource& source() noexcept { return src_; }

  [[noreturn]] void fail(const std::string& msg) const {
    throw ParseError(file_, ascii_ ? "line " + std::to_string(line_) : "byte " + std::to_string(src_.offset()),
                     msg);
  }

  static std::string describe(const Where& w) {
    std::string s;
    if (w.property) s = "property " + quote(w.property->name) + " of ";
    return s + quote(w.element->name) + " element " + std::to_string(w.record + 1) + " of " +
           std::to_string(w.element->count);
  }

  /// Before a record: ascii skips blank lines.
  void begin_record(const Where& w) {
    if (!ascii_) return;
    for (;;) {
      if (src_.available() == 0 && !src_.ensure(1))
        fail("unexpected end of file; expected " + describe(Where{w.element, w.record, nullptr}));
      const char c = *src_.data();
      if (c == '\n') {
        ++line_;
      } else if (!is_blank(c)) {
        return;
      }
      src_.advance(1);
    }
  }

  /// After a record: ascii requires the end of the line.
  void end_record(const Where& w) {
    if (!ascii_) return;
    for (;;) {
      if (src_.available() == 0 && !src_.ensure(1)) return;
      const char c = *src_.data();
      if (c == '\n') {
        src_.advance(1);
        ++line_;
        return;
      }
      if (!is_blank(c)) {
        std::string_view tok;
        next_token(tok);
        fail("expected the end of " + describe(Where{w.element, w.record, nullptr}) + " (" +
             std::to_string(w.element->properties.size()) + " properties), found " + quote(tok));
      }
      src_.advance(1);
    }
  }

  /// One scalar of type `t`, as a double.
  double read_value(Type t, const Where& w) {
    if (!ascii_) {
      const std::size_t n = type_size(t);
      if (src_.available() < n && !src_.ensure(n))
        fail("unexpected end of file; expected a " + std::string(type_name(t)) + " value for " + describe(w));
      const double v = decode(t, src_.data(), swap_);
      src_.advance(n);
      return v;
    }
    std::string_view tok;
    if (!next_token(tok))
      fail("expected a " + std::string(type_name(t)) + " value for " + describe(w) + ", found the end of " +
           (src_.available() == 0 ? "the file" : "the line"));
    const char* b = tok.data();
    const char* e = b + tok.size();
    if (b != e && *b == '+') ++b;
    // A float property holds the float nearest to its text (parsing as double and then
    // rounding to float could differ in the last bit).
    double v = 0;
    std::from_chars_result res{};
    if (t == Type::float32) {
      float f = 0;
      res = std::from_chars(b, e, f);
      v = static_cast<double>(f);
    } else {
      res = std::from_chars(b, e, v);
    }
    const auto [ptr, ec] = res;
    if (ec == std::errc::result_out_of_range) {
      // A literal beyond the type's range: infinity or zero with its sign.
      v = overflows(b, e) ? std::numeric_limits<double>::infinity() : 0.0;
      if (*b == '-') v = -v;
    } else if (ec != std::errc() || ptr != e || b == e) {
      fail("expected a " + std::string(type_name(t)) + " value for " + describe(w) + ", found " + quote(tok));
    }
    return v;
  }

  /// For a numeric literal that from_chars found out of range: true if it is too large
  /// (rather than too small), judged from its decimal exponent.
  static bool overflows(const char* b, const char* e) noexcept {
    if (b != e && (*b == '-' || *b == '+')) ++b;
    long long exponent = 0;  // decimal exponent of the leading significant digit
    bool seen_point = false, seen_digit = false;
    long long before = 0, zeros_after = 0;
    const char* p = b;
    for (; p != e && ((*p >= '0' && *p <= '9') || *p == '.'); ++p) {
      if (*p == '.') {
        seen_point = true;
      } else if (*p != '0' || seen_digit) {
        if (!seen_digit && seen_point) exponent = -zeros_after - 1;
        seen_digit = true;
        if (!seen_point) ++before;
      } else if (seen_point) {
        ++zeros_after;
      }
    }
    if (before > 0) exponent = before - 1;
    long long ex = 0;
    if (p != e && (*p == 'e' || *p == 'E')) {
      ++p;
      bool neg = false;
      if (p != e && (*p == '-' || *p == '+')) neg = *p++ == '-';
      for (; p != e && *p >= '0' && *p <= '9'; ++p)
        if (ex < 100000) ex = ex * 10 + (*p - '0');
      if (neg) ex = -ex;
    }
    return exponent + ex > 0;
  }

  /// The item count of a list property.
  std::uint64_t read_count(Type t, const Where& w) {
    const double v = read_value(t, w);
    if (!(v >= 0))
      fail("list count " + number_text(v) + " of " +
           describe(w) + " is negative or not a number; expected a count >= 0");
    if (v != std::floor(v) || v > type_max(t))
      fail("list count of " + describe(w) + " is not an integer that fits its type " + type_name(t));
    const auto n = static_cast<std::uint64_t>(v);
    // An absurd count in a file of known size fails here, before any work.
    if (total_) {
      const std::uint64_t min_bytes = ascii_ ? n : n * type_size(w.property->type);
      const std::uint64_t left = *total_ > src_.offset() ? *total_ - src_.offset() : 0;
      if (min_bytes > left)
        fail("list count " + std::to_string(n) + " of " + describe(w) + " needs at least " +
             std::to_string(min_bytes) + " bytes but only " + std::to_string(left) + " remain");
    }
    return n;
  }

  /// Reads past `n` list items of type `t`.
  void skip_items(Type t, std::uint64_t n, const Where& w) {
    if (!ascii_) {
      if (n > std::numeric_limits<std::uint64_t>::max() / type_size(t))
        fail("the " + std::to_string(n) + " list items of " + describe(w) + " would be more than 2^64 bytes");
      if (!src_.skip(n * type_size(t)))
        fail("unexpected end of file inside the " + std::to_string(n) + " list items of " + describe(w));
      return;
    }
    for (std::uint64_t i = 0; i < n; ++i) read_value(t, w);
  }

  /// Binary only: reads past `count` records of fixed size `bytes` in one go.
  void skip_records(std::uint64_t count, std::uint64_t bytes, const Element& e) {
    // count × bytes must not wrap (a pipe has no size to check the count against first:
    // 2^62 records of 4 bytes would wrap to a skip of 0 bytes and be accepted).
    if (bytes != 0 && count > std::numeric_limits<std::uint64_t>::max() / bytes)
      fail("element " + quote(e.name) + " declares " + std::to_string(count) + " records of " + std::to_string(bytes) +
           " bytes: more than 2^64 bytes, no file holds that (wrong count?)");
    if (!src_.skip(count * bytes))
      fail("unexpected end of file inside element " + quote(e.name) + "; expected " + std::to_string(count) +
           " records of " + std::to_string(bytes) + " bytes");
  }

 private:
  /// Next token on the current line; false at the end of the line or file.
  bool next_token(std::string_view& tok) {
    constexpr std::size_t max_token = 512;
    for (;;) {
      if (src_.available() == 0 && !src_.ensure(1)) return false;
      const char c = *src_.data();
      if (c == '\n') return false;
      if (!is_blank(c)) break;
      src_.advance(1);
    }
    std::size_t len = 0;
    for (;;) {
      if (len > max_token) fail("a value longer than " + std::to_string(max_token) + " characters");
      if (len == src_.available() && !src_.ensure(len + 1)) break;
      const char c = src_.data()[len];
      if (c == '\n' || is_blank(c)) break;
      ++len;
    }
    tok = std::string_view(src_.data(), len);
    src_.advance(len);  // the view stays valid until the next ensure()
    return true;
  }

  ByteSource& src_;
  const std::string& file_;
  bool ascii_;
  bool swap_;
  std::size_t line_;
  std::optional<std::uint64_t> total_;
};

/// What a vertex property becomes.
enum class Role : std::uint8_t { skip, x, y, z, nx, ny, nz, red, green, blue, alpha, field };

/// A colour value of PLY type `t` in 0..255: 8-bit integers as they are, 16-bit unsigned
/// scaled by 255/65535, other integers clamped, floating-point values taken as 0..1. Ascii
/// text may hold any number for an integer property: it is rounded and clamped too.
inline std::uint8_t color_value(Type t, double v) noexcept {
  if (!is_integer(t)) v = std::isfinite(v) ? v * 255.0 : 0.0;
  else if (t == Type::uint16) v = v * (255.0 / 65535.0);
  if (!(v > 0)) return 0;  // also NaN
  if (v >= 255) return 255;
  return static_cast<std::uint8_t>(v + 0.5);  // round half up (v > 0)
}

/// Everything the body yields. The attributes live in `cloud`, whose matrices have
/// `capacity` columns of which the first `kept` are filled (see grow/finish).
template <class Scalar>
struct Body {
  PointCloud<Scalar> cloud;
  Index kept = 0;
  bool has_normals = false, has_colors = false, has_alpha = false;
  std::uint64_t vertices_in_file = 0;
  std::uint64_t dropped = 0;
  std::uint64_t trailing_bytes = 0;   // after the last element (ascii: blanks and newlines not counted)
  std::uint64_t vertex_record_bytes = 0;  // binary, vertex the last element, fixed-size records; else 0
  std::vector<std::string> skipped_properties, skipped_elements;
  // mesh only
  std::vector<std::int32_t> new_index;  // per vertex in the file: index in the cloud, or -1
  std::vector<std::int64_t> triangles;  // 3 per triangle, indices into the file's vertices

  /// Makes room for `need` points (geometric growth).
  void grow(Index need) {
    const Index cap = cloud.positions.cols();
    if (need <= cap) return;
    resize(std::max(need, 2 * cap));
  }
  /// Trims the storage to the points kept.
  void finish() {
    if (cloud.positions.cols() != kept) resize(kept);
  }

 private:
  void resize(Index cols) {
    cloud.positions.conservativeResize(3, cols);
    if (has_normals) cloud.normals.conservativeResize(3, cols);
    if (has_colors) cloud.colors.conservativeResize(3, cols);
    if (has_alpha) cloud.alphas.conservativeResize(1, cols);
    for (auto& f : cloud.fields) f.values.conservativeResize(cols);
  }
};

struct BodyOptions {
  bool read_extra_fields = false;
  bool faces = false;
};

/// Reads the whole body described by `h` (src at its first byte).
template <class Scalar>
Body<Scalar> read_body(ByteSource& src, const Header& h, const std::string& file,
                       std::optional<std::uint64_t> total, const BodyOptions& opt) {
  Body<Scalar> out;
  BodyReader in(src, h, file, total);
  const bool ascii = in.ascii();

  const Element* vertex = nullptr;
  for (const auto& e : h.elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) fail_line(file, h.lines, "no 'vertex' element in the header; expected one with x, y and z");

  // ---- roles of the vertex properties --------------------------------------------------
  std::vector<Role> roles(vertex->properties.size(), Role::skip);
  std::vector<std::size_t> field_slot(vertex->properties.size(), 0);
  auto find = [&](std::initializer_list<const char*> names) -> int {
    for (const char* n : names)
      for (std::size_t i = 0; i < vertex->properties.size(); ++i)
        if (vertex->properties[i].name == n && roles[i] == Role::skip) return static_cast<int>(i);
    return -1;
  };
  for (const char* axis : {"x", "y", "z"}) {
    const Property* p = vertex->find(axis);
    if (!p)
      fail_line(file, vertex->header_line,
                std::string("element 'vertex' has no property '") + axis + "'; expected x, y and z");
    if (p->is_list)
      fail_line(file, vertex->header_line,
                std::string("property '") + axis + "' of element 'vertex' is a list; expected a scalar");
  }
  auto assign = [&](std::initializer_list<std::initializer_list<const char*>> names,
                    std::initializer_list<Role> rs) -> bool {
    std::vector<int> idx;
    for (const auto& n : names) {
      const int i = find(n);
      if (i < 0 || vertex->properties[static_cast<std::size_t>(i)].is_list) return false;
      idx.push_back(i);
    }
    auto r = rs.begin();
    for (const int i : idx) roles[static_cast<std::size_t>(i)] = *r++;
    return true;
  };
  assign({{"x"}, {"y"}, {"z"}}, {Role::x, Role::y, Role::z});
  out.has_normals = assign({{"nx", "normal_x"}, {"ny", "normal_y"}, {"nz", "normal_z"}}, {Role::nx, Role::ny, Role::nz});
  out.has_colors = assign({{"red", "diffuse_red"}, {"green", "diffuse_green"}, {"blue", "diffuse_blue"}},
                          {Role::red, Role::green, Role::blue});
  if (out.has_colors) out.has_alpha = assign({{"alpha", "diffuse_alpha"}}, {Role::alpha});
  for (std::size_t i = 0; i < roles.size(); ++i) {
    if (roles[i] != Role::skip) continue;
    const Property& p = vertex->properties[i];
    if (opt.read_extra_fields && !p.is_list) {
      roles[i] = Role::field;
      field_slot[i] = out.cloud.fields.size();
      out.cloud.fields.push_back(typename PointCloud<Scalar>::Field{p.name, {}});
    } else {
      out.skipped_properties.push_back(p.name);
    }
  }
  out.vertices_in_file = vertex->count;
  if (opt.faces && vertex->count > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))
    fail_line(file, vertex->header_line, "more vertices than a 32-bit face index can address");

  // With a known input size the count was checked against the bytes that follow the header
  // (memory is then a small multiple of the file size); otherwise memory grows with what is
  // actually read, never with a claimed count alone.
  const std::uint64_t initial = total ? vertex->count : std::min<std::uint64_t>(vertex->count, std::uint64_t{1} << 20);
  out.grow(static_cast<Index>(initial));
  if (opt.faces) out.new_index.reserve(static_cast<std::size_t>(initial));

  for (const Element& e : h.elements) {
    if (&e == vertex) {
      double v[11] = {};
      std::vector<double> fv(out.cloud.fields.size());
      auto& cl = out.cloud;
      std::uint64_t r = 0;
      if (!ascii && !e.has_lists()) {
        // Fast path: fixed-size binary records, decoded straight from the buffer in batches
        // of about 1 MiB. A short last batch falls through to the per-value loop below,
        // which names the byte and the property where the data ends.
        struct Op {
          std::size_t offset;
          Type type;
          Role role;
          std::size_t slot;
        };
        std::vector<Op> ops;
        std::size_t rec = 0;
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
          if (roles[i] != Role::skip) ops.push_back(Op{rec, e.properties[i].type, roles[i], field_slot[i]});
          rec += type_size(e.properties[i].type);
        }
        const bool swap = in.swap();
        ByteSource& bytes = in.source();
        const std::uint64_t per_batch = std::max<std::uint64_t>(1, (std::uint64_t{1} << 20) / rec);
        while (r < e.count) {
          auto batch = static_cast<std::size_t>(std::min(e.count - r, per_batch));
          if (!bytes.ensure(batch * rec)) {
            batch = bytes.available() / rec;
            if (batch == 0) break;
          }
          const char* base = bytes.data();
          const Index k0 = out.kept;
          out.grow(k0 + static_cast<Index>(batch));
          Scalar* pos = cl.positions.data() + 3 * k0;
          Scalar* nrm = out.has_normals ? cl.normals.data() + 3 * k0 : nullptr;
          std::uint8_t* col = out.has_colors ? cl.colors.data() + 3 * k0 : nullptr;
          std::uint8_t* alp = out.has_alpha ? cl.alphas.data() + k0 : nullptr;
          std::size_t m = 0;
          for (std::size_t b = 0; b < batch; ++b) {
            const char* q = base + b * rec;
            for (const Op& o : ops) {
              const double value = decode(o.type, q + o.offset, swap);
              if (o.role == Role::field) fv[o.slot] = value;
              else if (o.role >= Role::red) v[static_cast<int>(o.role)] = color_value(o.type, value);
              else v[static_cast<int>(o.role)] = value;
            }
            const Scalar x = static_cast<Scalar>(v[1]), y = static_cast<Scalar>(v[2]), z = static_cast<Scalar>(v[3]);
            if (!(Eigen::numext::isfinite(x) && Eigen::numext::isfinite(y) && Eigen::numext::isfinite(z))) {
              ++out.dropped;
              if (opt.faces) out.new_index.push_back(-1);
              continue;
            }
            if (opt.faces) out.new_index.push_back(static_cast<std::int32_t>(k0) + static_cast<std::int32_t>(m));
            pos[3 * m] = x;
            pos[3 * m + 1] = y;
            pos[3 * m + 2] = z;
            if (nrm)
              for (int k = 0; k < 3; ++k) nrm[3 * m + static_cast<std::size_t>(k)] = static_cast<Scalar>(v[4 + k]);
            if (col)
              for (int k = 0; k < 3; ++k) col[3 * m + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(v[7 + k]);
            if (alp) alp[m] = static_cast<std::uint8_t>(v[10]);
            for (std::size_t f = 0; f < fv.size(); ++f)
              cl.fields[f].values(k0 + static_cast<Index>(m)) = static_cast<Scalar>(fv[f]);
            ++m;
          }
          out.kept = k0 + static_cast<Index>(m);
          bytes.advance(batch * rec);
          r += batch;
        }
      }
      for (; r < e.count; ++r) {
        BodyReader::Where w{&e, r, nullptr};
        in.begin_record(w);
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
          const Property& p = e.properties[i];
          w.property = &p;
          if (p.is_list) {
            in.skip_items(p.type, in.read_count(p.count_type, w), w);
            continue;
          }
          const double value = in.read_value(p.type, w);
          const Role role = roles[i];
          if (role == Role::field) {
            fv[field_slot[i]] = value;
          } else if (role >= Role::red && role <= Role::alpha) {
            v[static_cast<int>(role)] = color_value(p.type, value);
          } else {
            v[static_cast<int>(role)] = value;
          }
        }
        in.end_record(w);
        const Scalar x = static_cast<Scalar>(v[1]), y = static_cast<Scalar>(v[2]), z = static_cast<Scalar>(v[3]);
        if (!(Eigen::numext::isfinite(x) && Eigen::numext::isfinite(y) && Eigen::numext::isfinite(z))) {
          ++out.dropped;
          if (opt.faces) out.new_index.push_back(-1);
          continue;
        }
        const Index k = out.kept;
        if (opt.faces) out.new_index.push_back(static_cast<std::int32_t>(k));
        out.grow(k + 1);
        cl.positions.col(k) << x, y, z;
        if (out.has_normals)
          cl.normals.col(k) << static_cast<Scalar>(v[4]), static_cast<Scalar>(v[5]), static_cast<Scalar>(v[6]);
        if (out.has_colors)
          cl.colors.col(k) << static_cast<std::uint8_t>(v[7]), static_cast<std::uint8_t>(v[8]), static_cast<std::uint8_t>(v[9]);
        if (out.has_alpha) cl.alphas(k) = static_cast<std::uint8_t>(v[10]);
        for (std::size_t f = 0; f < fv.size(); ++f) cl.fields[f].values(k) = static_cast<Scalar>(fv[f]);
        ++out.kept;
      }
      continue;
    }

    const Property* indices = nullptr;
    if (opt.faces && e.name == "face") {
      indices = e.find("vertex_indices");
      if (!indices) indices = e.find("vertex_index");
      if (!indices || !indices->is_list)
        fail_line(file, e.header_line, "element 'face' has no list property 'vertex_indices' (or 'vertex_index')");
    } else {
      out.skipped_elements.push_back(e.name);
    }
    if (e.count == 0 || e.properties.empty()) continue;
    if (!indices && !ascii && !e.has_lists()) {
      in.skip_records(e.count, e.min_record_bytes(false), e);
      continue;
    }
    for (std::uint64_t r = 0; r < e.count; ++r) {
      BodyReader::Where w{&e, r, nullptr};
      in.begin_record(w);
      for (const Property& p : e.properties) {
        w.property = &p;
        if (!p.is_list) {
          in.read_value(p.type, w);
          continue;
        }
        const std::uint64_t n = in.read_count(p.count_type, w);
        if (&p != indices) {
          in.skip_items(p.type, n, w);
          continue;
        }
        // A polygon, fanned into triangles (v0, v[k-1], v[k]); fewer than 3 corners: none.
        std::int64_t first = 0, prev = 0;
        for (std::uint64_t k = 0; k < n; ++k) {
          const double value = in.read_value(p.type, w);
          if (!(value >= 0 && value < static_cast<double>(vertex->count) && value == std::floor(value)))
            in.fail("vertex index " + number_text(value) + " of " + BodyReader::describe(w) +
                    " is not one of the " + std::to_string(vertex->count) + " vertices");
          const auto idx = static_cast<std::int64_t>(value);
          if (k == 0) first = idx;
          if (k >= 2) {
            out.triangles.push_back(first);
            out.triangles.push_back(prev);
            out.triangles.push_back(idx);
          }
          prev = idx;
        }
      }
      in.end_record(w);
    }
  }
  // What follows the last element is ignored (the documented rule), but measured: a header
  // that declares fewer vertices than the body holds shows up here.
  for (;;) {
    if (src.available() == 0 && !src.ensure(1)) break;
    const char* d = src.data();
    const std::size_t n = src.available();
    if (ascii) {
      for (std::size_t i = 0; i < n; ++i)
        if (d[i] != '\n' && !is_blank(d[i])) ++out.trailing_bytes;
    } else {
      out.trailing_bytes += n;
    }
    src.advance(n);
  }
  if (!ascii && &h.elements.back() == vertex && !vertex->has_lists())
    out.vertex_record_bytes = vertex->min_record_bytes(false);
  out.finish();
  return out;
}

}  // namespace tec::detail::ply
