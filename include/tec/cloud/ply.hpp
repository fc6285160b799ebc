#pragma once
/// \file
/// Reading and writing PLY point clouds and triangle meshes (§V-A1: the surface as a depth
/// camera or a scanning tool saves it; §V results: heat and coverage written back as
/// per-point fields).
///
/// **Reading** takes the files PCL, Open3D, RealSense, MeshLab and the Stanford scans write:
/// - all three encodings `ascii`, `binary_little_endian`, `binary_big_endian`;
/// - all PLY scalar types `char uchar short ushort int uint float double` and their aliases
///   `int8 uint8 int16 uint16 int32 uint32 float32 float64`, for any property;
/// - positions `x y z` (required, any scalar type, converted to `Scalar`);
/// - normals `nx ny nz` (or PCL's `normal_x normal_y normal_z`), used only when all three
///   are present;
/// - colours `red green blue [alpha]` (or `diffuse_red …`). Conversion to 0..255:
///   8-bit integers are taken as they are; `ushort` is scaled by 255/65535; other integers
///   are clamped to 0..255; `float`/`double` colours (some writers emit them) are taken as
///   0..1, scaled by 255, rounded and clamped (a non-finite colour becomes 0);
/// - any other scalar vertex property is skipped (named in `PlyReadReport::skipped_properties`)
///   or, with `PlyReadOptions::read_extra_fields`, becomes a `PointCloud::fields` entry of the
///   same name; vertex list properties are always skipped;
/// - any other element (faces with list properties, PCL's `camera`, anything) is read past
///   in all three encodings; each list item count has the declared count type;
/// - `comment` and `obj_info` lines (reported), blank header lines, CRLF line endings in the
///   header and the ascii body;
/// - points with a non-finite coordinate (after conversion to `Scalar`) are dropped and
///   counted in `PlyReadReport::dropped_non_finite`; normals, colours and fields of kept
///   points are kept as read (a NaN normal stays NaN).
///
/// Ascii bodies are read one element per line (blank lines between elements are allowed);
/// a line with too few or too many values is an error. Data after the last element is
/// ignored.
///
/// **Errors.** A malformed, truncated or unsupported file raises `tec::ParseError` whose
/// message names the file (or the stream's name), the place — `line N` in the header and in
/// ascii bodies, `byte N` (offset from the start of the file) in binary bodies — and what was
/// expected there. Hostile headers fail cleanly: when the size of the input is known (files,
/// string streams, any seekable stream), every element count is checked against the bytes
/// that follow the header before anything is allocated (a binary record needs the sum of its
/// fixed sizes, an ascii value at least two characters), and every list count against the
/// bytes that remain; the point storage is then allocated once and is at most a few times
/// the file size. When the size is unknown (a pipe), memory grows only with the data
/// actually read. Header lines are limited to 64 KiB, the header to 4 MiB, ascii values to
/// 512 characters.
///
/// **Writing** emits a binary (little- or big-endian) or ascii PLY 1.0 file: positions as
/// `float` for `PointCloud<float>` and `double` otherwise, normals likewise, colours as
/// `uchar red green blue` (+ `uchar alpha` when the cloud has alphas), and each named field as
/// a `float` property named after the field (so viewers such as CloudCompare show heat or
/// coverage as a scalar field). Ascii numbers are the shortest text that reads back exactly.
///
/// Complexity: one pass over the input, O(file size) time; memory O(points). The body is
/// read in 1 MiB chunks, never through iostream formatted extraction; fixed-size binary
/// vertex records are decoded in batches straight from the buffer (about 200 instructions
/// per x y z r g b point; a 1-million-point binary file reads in a few tens of ms).
/// Non-finite values are written as `nan`/`inf` in ascii (and read back as such).
///
/// Preconditions: `Scalar` converts to and from `double` with `static_cast`.
///
/// \code
/// tec::PlyReadReport report;
/// tec::PointCloudd cloud = tec::read_ply("scan.ply", &report);
/// std::cout << report.dropped_non_finite << " non-finite points dropped\n";
/// cloud.set_field("heat", heat);                  // one value per point
/// tec::write_ply("heat.ply", cloud);              // binary, with colours, normals, fields
/// tec::PlyWriteOptions ascii;  ascii.format = tec::PlyFormat::ascii;
/// tec::write_ply("heat_ascii.ply", cloud, ascii);
/// tec::TriangleMeshd mesh = tec::read_ply_mesh("bunny.ply");
/// \endcode

#include <tec/cloud/detail/ply_header.hpp>
#include <tec/cloud/detail/ply_reader.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/triangle_mesh.hpp>
#include <tec/core/error.hpp>
#include <tec/core/file.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <istream>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

namespace tec {

/// What the reader saw, for users who want to know.
struct PlyReadReport {
  PlyFormat format = PlyFormat::ascii;
  Index vertices_in_file = 0;    ///< the vertex count the header declares
  Index dropped_non_finite = 0;  ///< points dropped for a non-finite coordinate
  /// Bytes after the last declared element, which the reader ignores (ascii: not counting
  /// blanks and line ends). Non-zero when the header declares fewer records than the body
  /// holds (or the file has trailing junk).
  std::uint64_t trailing_bytes = 0;
  /// When the vertex element is the last one and binary with fixed-size records: how many
  /// whole vertex records the trailing bytes would hold (trailing_bytes / record size), else 0.
  std::uint64_t trailing_vertex_records = 0;
  std::vector<std::string> skipped_properties;  ///< vertex properties not mapped to an attribute
  std::vector<std::string> skipped_elements;    ///< e.g. "face", "camera"
  std::vector<std::string> comments;  ///< comment lines' text; obj_info lines as "obj_info <text>"
};

/// The report's findings a user should hear about, one sentence each (empty: nothing to say):
/// dropped non-finite points, and data after the last element (a vertex count in the header
/// smaller than the body). `name` names the file in the sentences.
[[nodiscard]] inline std::vector<std::string> ply_read_warnings(const PlyReadReport& r, const std::string& name) {
  std::vector<std::string> out;
  if (r.dropped_non_finite > 0)
    out.push_back(name + ": " + std::to_string(r.dropped_non_finite) + " of " + std::to_string(r.vertices_in_file) +
                  " points dropped for a non-finite coordinate (NaN or inf)");
  if (r.trailing_bytes > 0) {
    std::string s = name + ": " + std::to_string(r.trailing_bytes) + " bytes after the last element were ignored";
    if (r.trailing_vertex_records > 0)
      s += " (room for " + std::to_string(r.trailing_vertex_records) + " more vertex records: the header declares " +
           std::to_string(r.vertices_in_file) + " vertices, is that count too small?)";
    else
      s += " (does the header declare fewer records than the file holds?)";
    out.push_back(std::move(s));
  }
  return out;
}

struct PlyReadOptions {
  /// Other scalar vertex properties become PointCloud::fields (by their PLY name).
  bool read_extra_fields = false;
};

struct PlyWriteOptions {
  PlyFormat format = PlyFormat::binary_little_endian;
  bool colors = true;   ///< write colours (and alphas) when the cloud has them
  bool normals = true;  ///< write normals when the cloud has them
  bool fields = true;   ///< write every named field as a float property
  std::string comment;  ///< extra comment (one `comment` line per text line)
};

namespace detail::ply {

inline void fill_report(PlyReadReport* report, const Header& h, auto& body) {
  if (!report) return;
  report->format = h.format;
  report->vertices_in_file = static_cast<Index>(body.vertices_in_file);
  report->dropped_non_finite = static_cast<Index>(body.dropped);
  report->trailing_bytes = body.trailing_bytes;
  report->trailing_vertex_records = body.vertex_record_bytes ? body.trailing_bytes / body.vertex_record_bytes : 0;
  report->skipped_properties = std::move(body.skipped_properties);
  report->skipped_elements = std::move(body.skipped_elements);
  report->comments = h.comments;
}

inline std::ifstream open_input(const std::filesystem::path& file) { return open_for_reading(file, "read_ply"); }

/// Appends one value to a binary record, in the byte order of `swap`.
template <class T>
inline void put(std::vector<char>& buf, T value, bool swap) {
  auto bytes = std::bit_cast<std::array<char, sizeof(T)>>(value);
  if (swap) std::reverse(bytes.begin(), bytes.end());
  buf.insert(buf.end(), bytes.begin(), bytes.end());
}

/// Appends the shortest exact text of `value` and a separator.
template <class T>
inline void put_text(std::string& s, T value, char sep) {
  char tmp[64];
  const auto res = std::to_chars(tmp, tmp + sizeof(tmp), value);
  s.append(tmp, res.ptr);
  s += sep;
}

/// Writes values of positions/normals as float for float clouds, double otherwise.
template <class Scalar>
using StoredReal = std::conditional_t<std::is_same_v<Scalar, float>, float, double>;

/// Field names must be PLY tokens and must not collide with the written attributes.
inline void check_property_name(const std::string& name, const std::vector<std::string>& taken) {
  bool ok = !name.empty();
  for (const char c : name)
    if (static_cast<unsigned char>(c) <= 0x20 || static_cast<unsigned char>(c) >= 0x7f) ok = false;
  if (!ok)
    throw InvalidArgument("write_ply: field name " + quote(name) +
                          " is not a PLY property name (non-empty, printable, no spaces)");
  if (std::find(taken.begin(), taken.end(), name) != taken.end())
    throw InvalidArgument("write_ply: field name " + quote(name) + " is used twice or clashes with a standard property");
}

inline void write_comment(std::string& header, const std::string& comment) {
  std::size_t start = 0;
  while (start <= comment.size()) {
    auto end = comment.find('\n', start);
    if (end == std::string::npos) end = comment.size();
    std::string line = comment.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    header += "comment " + line + "\n";
    start = end + 1;
  }
}

inline void check_stream(std::ostream& out) {
  if (!out) throw RuntimeError("write_ply: writing the PLY data failed (stream error)");
}

}  // namespace detail::ply

/// Reads a point cloud from a PLY stream; `name` names it in error messages.
template <RealScalar Scalar = double>
PointCloud<Scalar> read_ply(std::istream& in, const std::string& name, PlyReadReport* report = nullptr,
                            const PlyReadOptions& options = {}) {
  namespace d = detail::ply;
  const auto total = d::stream_size(in);
  d::ByteSource src(in, total);
  const d::Header h = d::read_header(src, name, total);
  auto body = d::read_body<Scalar>(src, h, name, total, d::BodyOptions{options.read_extra_fields, false});
  d::fill_report(report, h, body);
  return std::move(body.cloud);
}

/// Reads a point cloud from a PLY file.
template <RealScalar Scalar = double>
PointCloud<Scalar> read_ply(const std::filesystem::path& file, PlyReadReport* report = nullptr,
                            const PlyReadOptions& options = {}) {
  auto in = detail::ply::open_input(file);
  return read_ply<Scalar>(in, file.string(), report, options);
}

/// Reads the vertices and the faces (element `face`, list property `vertex_indices` or
/// `vertex_index`) of a PLY stream. Polygons are fanned into triangles (v0, v[k-1], v[k]);
/// faces with fewer than 3 corners yield none. Vertices with a non-finite coordinate are
/// dropped together with the triangles that use them, and the others renumbered. A file
/// without a face element gives a mesh without faces. Face indices outside the declared
/// vertex count raise ParseError.
template <RealScalar Scalar = double>
TriangleMesh<Scalar> read_ply_mesh(std::istream& in, const std::string& name) {
  namespace d = detail::ply;
  const auto total = d::stream_size(in);
  d::ByteSource src(in, total);
  const d::Header h = d::read_header(src, name, total);
  auto body = d::read_body<Scalar>(src, h, name, total, d::BodyOptions{false, true});
  TriangleMesh<Scalar> mesh;
  mesh.vertices = std::move(body.cloud.positions);
  std::vector<std::int32_t> faces;
  faces.reserve(body.triangles.size());
  for (std::size_t t = 0; t + 2 < body.triangles.size(); t += 3) {
    const auto a = body.new_index[static_cast<std::size_t>(body.triangles[t])];
    const auto b = body.new_index[static_cast<std::size_t>(body.triangles[t + 1])];
    const auto c = body.new_index[static_cast<std::size_t>(body.triangles[t + 2])];
    if (a < 0 || b < 0 || c < 0) continue;
    faces.insert(faces.end(), {a, b, c});
  }
  mesh.faces = Eigen::Map<const typename TriangleMesh<Scalar>::Faces>(faces.data(), 3,
                                                                      static_cast<Index>(faces.size() / 3));
  return mesh;
}

/// Reads the vertices and triangulated faces of a PLY file (see the stream overload).
template <RealScalar Scalar = double>
TriangleMesh<Scalar> read_ply_mesh(const std::filesystem::path& file) {
  auto in = detail::ply::open_input(file);
  return read_ply_mesh<Scalar>(in, file.string());
}

/// Writes a point cloud as PLY to a stream (open it in binary mode for binary formats).
/// Throws InvalidArgument for an inconsistent cloud or an unusable field name, tec::Error
/// if the stream fails.
template <RealScalar Scalar>
void write_ply(std::ostream& out, const PointCloud<Scalar>& cloud, const PlyWriteOptions& options = {}) {
  namespace d = detail::ply;
  using Real = d::StoredReal<Scalar>;
  cloud.validate();
  const bool colors = options.colors && cloud.has_colors();
  const bool alphas = colors && cloud.has_alphas();
  const bool normals = options.normals && cloud.has_normals();
  const bool fields = options.fields && !cloud.fields.empty();
  const char* real = std::is_same_v<Real, float> ? "float" : "double";

  std::string header = "ply\nformat " + std::string(d::format_name(options.format)) + " 1.0\n";
  if (!options.comment.empty()) d::write_comment(header, options.comment);
  header += "comment written by tec\n";
  header += "element vertex " + std::to_string(cloud.size()) + "\n";
  std::vector<std::string> names = {"x", "y", "z"};
  for (const char* a : {"x", "y", "z"}) header += std::string("property ") + real + " " + a + "\n";
  if (normals) {
    for (const char* a : {"nx", "ny", "nz"}) header += std::string("property ") + real + " " + a + "\n";
    names.insert(names.end(), {"nx", "ny", "nz"});
  }
  if (colors) {
    header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    names.insert(names.end(), {"red", "green", "blue"});
    if (alphas) {
      header += "property uchar alpha\n";
      names.push_back("alpha");
    }
  }
  if (fields)
    for (const auto& f : cloud.fields) {
      d::check_property_name(f.name, names);
      names.push_back(f.name);
      header += "property float " + f.name + "\n";
    }
  header += "end_header\n";
  out.write(header.data(), static_cast<std::streamsize>(header.size()));

  const Index n = cloud.size();
  constexpr Index chunk = 16384;
  if (options.format == PlyFormat::ascii) {
    std::string text;
    for (Index i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) d::put_text(text, static_cast<Real>(cloud.positions(k, i)), ' ');
      if (normals)
        for (int k = 0; k < 3; ++k) d::put_text(text, static_cast<Real>(cloud.normals(k, i)), ' ');
      if (colors)
        for (int k = 0; k < 3; ++k) d::put_text(text, static_cast<unsigned>(cloud.colors(k, i)), ' ');
      if (alphas) d::put_text(text, static_cast<unsigned>(cloud.alphas(i)), ' ');
      if (fields)
        for (const auto& f : cloud.fields) d::put_text(text, static_cast<float>(f.values(i)), ' ');
      text.back() = '\n';
      if ((i + 1) % chunk == 0 || i + 1 == n) {
        out.write(text.data(), static_cast<std::streamsize>(text.size()));
        text.clear();
      }
    }
  } else {
    const bool swap = (options.format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big);
    std::vector<char> buf;
    for (Index i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) d::put(buf, static_cast<Real>(cloud.positions(k, i)), swap);
      if (normals)
        for (int k = 0; k < 3; ++k) d::put(buf, static_cast<Real>(cloud.normals(k, i)), swap);
      if (colors)
        for (int k = 0; k < 3; ++k) buf.push_back(static_cast<char>(cloud.colors(k, i)));
      if (alphas) buf.push_back(static_cast<char>(cloud.alphas(i)));
      if (fields)
        for (const auto& f : cloud.fields) d::put(buf, static_cast<float>(f.values(i)), swap);
      if ((i + 1) % chunk == 0 || i + 1 == n) {
        out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        buf.clear();
      }
    }
  }
  d::check_stream(out);
}

/// Writes a point cloud as a PLY file (see the stream overload).
template <RealScalar Scalar>
void write_ply(const std::filesystem::path& file, const PointCloud<Scalar>& cloud, const PlyWriteOptions& options = {}) {
  std::ofstream out = detail::open_for_writing(file, "write_ply");
  write_ply(out, cloud, options);
  out.close();
  if (!out) throw RuntimeError("write_ply: writing '" + file.string() + "' failed");
}

/// Writes a triangle mesh as PLY to a stream: vertices (float for float meshes, double
/// otherwise) and `element face` with `property list uchar int vertex_indices`.
template <RealScalar Scalar>
void write_ply(std::ostream& out, const TriangleMesh<Scalar>& mesh, PlyFormat format = PlyFormat::binary_little_endian) {
  namespace d = detail::ply;
  using Real = d::StoredReal<Scalar>;
  mesh.validate();
  const char* real = std::is_same_v<Real, float> ? "float" : "double";
  std::string header = "ply\nformat " + std::string(d::format_name(format)) + " 1.0\ncomment written by tec\n";
  header += "element vertex " + std::to_string(mesh.vertex_count()) + "\n";
  for (const char* a : {"x", "y", "z"}) header += std::string("property ") + real + " " + a + "\n";
  header += "element face " + std::to_string(mesh.face_count()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (format == PlyFormat::ascii) {
    std::string text;
    for (Index i = 0; i < mesh.vertex_count(); ++i) {
      for (int k = 0; k < 3; ++k) d::put_text(text, static_cast<Real>(mesh.vertices(k, i)), k == 2 ? '\n' : ' ');
    }
    for (Index f = 0; f < mesh.face_count(); ++f) {
      text += "3 ";
      for (int k = 0; k < 3; ++k) d::put_text(text, mesh.faces(k, f), k == 2 ? '\n' : ' ');
    }
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  } else {
    const bool swap = (format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big);
    std::vector<char> buf;
    buf.reserve(static_cast<std::size_t>(mesh.vertex_count() * 3 * Index(sizeof(Real)) + mesh.face_count() * 13));
    for (Index i = 0; i < mesh.vertex_count(); ++i)
      for (int k = 0; k < 3; ++k) d::put(buf, static_cast<Real>(mesh.vertices(k, i)), swap);
    for (Index f = 0; f < mesh.face_count(); ++f) {
      buf.push_back(3);
      for (int k = 0; k < 3; ++k) d::put(buf, static_cast<std::int32_t>(mesh.faces(k, f)), swap);
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  }
  d::check_stream(out);
}

/// Writes a triangle mesh as a PLY file (see the stream overload).
template <RealScalar Scalar>
void write_ply(const std::filesystem::path& file, const TriangleMesh<Scalar>& mesh,
               PlyFormat format = PlyFormat::binary_little_endian) {
  std::ofstream out = detail::open_for_writing(file, "write_ply");
  write_ply(out, mesh, format);
  out.close();
  if (!out) throw RuntimeError("write_ply: writing '" + file.string() + "' failed");
}

}  // namespace tec
