#pragma once
/// \file
/// See a run: one self-contained HTML file that shows a point cloud coloured by named scalar
/// fields, replayed over time with a slider, the agents' trajectories, per-tick line segments
/// (the target line of §IV-B), tool poses, per-tick series (contact force, dirt left, ε) and
/// the run's parameters and goal table. It opens offline, by double-click, with no server.
///
/// \code
///   tec::ViewScene scene;
///   scene.title = "my exploration";
///   scene.ticks = 500;
///   scene.positions = ...;                                    // x0,y0,z0, x1,y1,z1, ...
///   scene.fields.push_back({"target", "", target_values});    // one static frame
///   tec::ViewField heat{"heat u", "", {}, 10};                // a frame every 10 ticks
///   for (...) heat.values.insert(heat.values.end(), u.begin(), u.end());
///   scene.fields.push_back(std::move(heat));
///   scene.tracks.push_back({"agent 0", xyz_per_tick});
///   const tec::ViewReport r = tec::write_view("out/view.html", scene);
///   if (r.frames_dropped > 0) std::puts(r.note.c_str());
/// \endcode
///
/// **Data.** Every array goes into the page as base64 of little-endian binary: positions,
/// tracks, lines and poses as float32 (about 7 significant digits: 0.1 µm on a 1 m scene);
/// fields as uint16 quantised over the field's range [lo, hi] over all its frames (the
/// precision, (hi − lo)/65535, is stated in the page's legend) or as float32
/// (`ViewPrecision::float32`). A 500-tick run on 3000 points with four fields stored every
/// 10 ticks is about 1.9 MB (measured by tests/io/view.cpp).
///
/// **Size budget.** When the page would exceed `ViewOptions::max_bytes`, the writer keeps
/// every m-th frame of the time-varying fields (and always their last frame) with the
/// smallest m that fits, says so in the page and in `ViewReport`. If even the first and last
/// frames do not fit, the page keeps those, is written anyway and `ViewReport::over_budget`
/// is set.
///
/// **Renderer.** A small WebGL 1 renderer of tec's own (view_template.html next to this
/// header, embedded in detail/view_template.hpp): points with a size in metres, line strips,
/// orbit / pan / zoom, picking by a CPU nearest-point search in screen space. Chosen over
/// inlining three.js: ~600 lines instead of 600 kB per page, and an installed header that
/// needs no JavaScript package at run time.
///
/// Depends on the standard library and tec/core/error.hpp only. Not for the 1 kHz loop:
/// it allocates; call it once after a run.

#include <tec/core/error.hpp>
#include <tec/io/detail/view_template.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tec {

/// How a field's values are stored in the page.
enum class ViewPrecision {
  uint16,  ///< quantised over the field's range: error ≤ (hi − lo)/131070 (the default)
  float32  ///< IEEE single precision: about 7 significant digits
};

/// A named scalar per point, with one frame or a frame every `stride` ticks.
struct ViewField {
  std::string name;            ///< "target", "heat u", ...
  std::string unit;            ///< shown in the legend; "" = dimensionless
  std::vector<double> values;  ///< frames × points, frame-major; frame k is at tick k · stride
  long stride = 0;             ///< ticks between frames; 0 = one static frame
  ViewPrecision precision = ViewPrecision::uint16;
};

/// A path sampled once per tick (an agent's footprint centres, the tool point).
struct ViewTrack {
  std::string name;
  std::vector<double> positions;  ///< x,y,z per sample; sample k is at tick first_tick + k
  long first_tick = 0;
  std::string color = "#d01fb0";  ///< CSS hex colour "#rrggbb"
};

/// One segment per tick, shown at the current tick (the target line: its point and normal).
struct ViewLines {
  std::string name;
  std::vector<double> from, to;  ///< x,y,z per sample each; sample k is at tick first_tick + k
  long first_tick = 0;
  std::string color = "#202020";
};

/// A frame per tick, drawn as red/green/blue axes at the current tick (the tool pose).
struct ViewPose {
  std::string name;
  std::vector<double> positions;  ///< x,y,z per sample; sample k is at tick first_tick + k
  std::vector<double> rotations;  ///< 9 per sample: world_R_frame, column-major (x, y, z axes)
  long first_tick = 0;
  double axis_length = 0.03;  ///< metres
};

/// A scalar per tick, drawn as a small chart with the current tick marked (force, dirt, ε).
struct ViewSeries {
  std::string name;
  std::string unit;
  std::vector<double> values;  ///< sample k is at tick first_tick + k; NaN = no value
  long first_tick = 0;
};

/// One row of the goal table.
struct ViewGoal {
  std::string goal, wanted, measured;
  bool met = false;
};

/// Everything a page shows. Plain value; the writer checks it (`check_view_scene`).
struct ViewScene {
  std::string title = "tec run";
  std::vector<double> positions;  ///< the cloud: x,y,z per point, metres
  double point_size = 0;          ///< point diameter in metres; 0 = from the cloud's extent
  long ticks = 0;                 ///< the slider runs over ticks 0..ticks
  double seconds_per_tick = 0;    ///< > 0: the page shows time in seconds too
  std::string initial_field;      ///< the field shown first; "" = the first field
  double camera_yaw_deg = -60, camera_pitch_deg = 30;  ///< initial view direction, z up
  std::vector<ViewField> fields;
  std::vector<ViewTrack> tracks;
  std::vector<ViewLines> lines;
  std::vector<ViewPose> poses;
  std::vector<ViewSeries> series;
  std::vector<std::pair<std::string, std::string>> parameters;  ///< name, value
  std::vector<ViewGoal> goals;
  std::vector<std::string> notes;  ///< shown under the title
};

struct ViewOptions {
  std::size_t max_bytes = 10'000'000;  ///< size budget of the page (10 MB)
};

/// What `render_view` / `write_view` did.
struct ViewReport {
  std::size_t bytes = 0;     ///< size of the page
  long frames_given = 0;     ///< frames of the time-varying fields in the scene (summed over fields)
  long frames_stored = 0;    ///< frames in the page
  long frames_dropped = 0;   ///< frames_given − frames_stored
  long keep_every = 1;       ///< m: every m-th frame is kept (and the last)
  bool over_budget = false;  ///< the page exceeds max_bytes even with the fewest frames
  std::string note;          ///< what was dropped, in words ("" when nothing was)
};

namespace detail::view {

inline void append_le(std::string& out, std::uint32_t v, int bytes) {
  for (int b = 0; b < bytes; ++b) out.push_back(static_cast<char>((v >> (8 * b)) & 0xffu));
}

inline std::string base64(const std::string& bytes) {
  static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t(std::uint8_t(bytes[i])) << 16) | (std::uint32_t(std::uint8_t(bytes[i + 1])) << 8) |
                            std::uint32_t(std::uint8_t(bytes[i + 2]));
    out += {digits[(v >> 18) & 63], digits[(v >> 12) & 63], digits[(v >> 6) & 63], digits[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16;
    out += {digits[(v >> 18) & 63], digits[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const std::uint32_t v = (std::uint32_t(std::uint8_t(bytes[i])) << 16) | (std::uint32_t(std::uint8_t(bytes[i + 1])) << 8);
    out += {digits[(v >> 18) & 63], digits[(v >> 12) & 63], digits[(v >> 6) & 63], '='};
  }
  return out;
}

/// float32, little-endian, base64.
inline std::string float32_base64(const double* v, std::size_t n) {
  std::string bytes;
  bytes.reserve(4 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const float f = static_cast<float>(v[i]);
    std::uint32_t u = 0;
    std::memcpy(&u, &f, 4);
    append_le(bytes, u, 4);
  }
  return base64(bytes);
}

/// A JSON string literal; '<' is escaped so that no "</script>" can end the page's script.
inline std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"') out += "\\\"";
    else if (c == '\\') out += "\\\\";
    else if (c == '<') out += "\\u003c";
    else if (c == '\n') out += "\\n";
    else if (u < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", u);
      out += b;
    } else out += c;
  }
  return out + "\"";
}

/// A JSON number (finite; non-finite values are written as null).
inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

inline bool is_color(const std::string& c) {
  if (c.size() != 7 || c[0] != '#') return false;
  return std::all_of(c.begin() + 1, c.end(), [](char x) {
    return (x >= '0' && x <= '9') || (x >= 'a' && x <= 'f') || (x >= 'A' && x <= 'F');
  });
}

inline void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument("tec::write_view: " + message);
}

inline void require_finite(const std::vector<double>& v, const std::string& what) {
  for (std::size_t i = 0; i < v.size(); ++i)
    require(std::isfinite(v[i]), what + " value " + std::to_string(i) + " is not finite");
}

/// The frames of field `f` kept when every m-th frame (and the last) is kept.
inline std::vector<long> kept_frames(long frames, long m) {
  std::vector<long> keep;
  for (long k = 0; k < frames; k += m) keep.push_back(k);
  if (keep.back() != frames - 1) keep.push_back(frames - 1);
  return keep;
}

inline std::string field_json(const ViewField& f, std::size_t n_points, const std::vector<long>& frames) {
  double lo = 0, hi = 0;
  if (!f.values.empty()) {
    const auto [a, b] = std::minmax_element(f.values.begin(), f.values.end());
    lo = *a;
    hi = *b;
  }
  std::string bytes;
  const bool quantised = f.precision == ViewPrecision::uint16;
  bytes.reserve(frames.size() * n_points * (quantised ? 2 : 4));
  std::string ticks = "[";
  for (std::size_t j = 0; j < frames.size(); ++j) {
    const long k = frames[j];
    if (j) ticks += ',';
    ticks += std::to_string(k * f.stride);
    const double* v = f.values.data() + std::size_t(k) * n_points;
    for (std::size_t i = 0; i < n_points; ++i) {
      if (quantised) {
        const double q = hi > lo ? std::round((v[i] - lo) / (hi - lo) * 65535.0) : 0.0;
        append_le(bytes, static_cast<std::uint32_t>(std::clamp(q, 0.0, 65535.0)), 2);
      } else {
        const float x = static_cast<float>(v[i]);
        std::uint32_t u = 0;
        std::memcpy(&u, &x, 4);
        append_le(bytes, u, 4);
      }
    }
  }
  ticks += "]";
  return "{\"name\":" + json_string(f.name) + ",\"unit\":" + json_string(f.unit) + ",\"lo\":" + json_number(lo) +
         ",\"hi\":" + json_number(hi) + ",\"type\":\"" + (quantised ? "uint16" : "float32") + "\",\"ticks\":" + ticks +
         ",\"data\":\"" + base64(bytes) + "\"}";
}

inline std::string page(const ViewScene& s, long keep_every, const std::string& drop_note) {
  const std::size_t n = s.positions.size() / 3;
  std::string j = "{\"title\":" + json_string(s.title) + ",\"points\":" + std::to_string(n);
  j += ",\"positions\":\"" + float32_base64(s.positions.data(), s.positions.size()) + "\"";
  j += ",\"pointSize\":" + json_number(s.point_size) + ",\"ticks\":" + std::to_string(s.ticks);
  j += ",\"secondsPerTick\":" + json_number(s.seconds_per_tick) + ",\"initialField\":" + json_string(s.initial_field);
  j += ",\"camera\":{\"yaw\":" + json_number(s.camera_yaw_deg) + ",\"pitch\":" + json_number(s.camera_pitch_deg) + "}";
  j += ",\"fields\":[";
  for (std::size_t k = 0; k < s.fields.size(); ++k) {
    const ViewField& f = s.fields[k];
    const long frames = n ? long(f.values.size() / n) : 0;
    if (k) j += ',';
    j += field_json(f, n, kept_frames(frames, frames > 1 ? keep_every : 1));
  }
  j += "],\"tracks\":[";
  for (std::size_t k = 0; k < s.tracks.size(); ++k) {
    const ViewTrack& t = s.tracks[k];
    if (k) j += ',';
    j += "{\"name\":" + json_string(t.name) + ",\"firstTick\":" + std::to_string(t.first_tick) +
         ",\"color\":" + json_string(t.color) + ",\"positions\":\"" + float32_base64(t.positions.data(), t.positions.size()) +
         "\"}";
  }
  j += "],\"lines\":[";
  for (std::size_t k = 0; k < s.lines.size(); ++k) {
    const ViewLines& l = s.lines[k];
    if (k) j += ',';
    j += "{\"name\":" + json_string(l.name) + ",\"firstTick\":" + std::to_string(l.first_tick) +
         ",\"color\":" + json_string(l.color) + ",\"from\":\"" + float32_base64(l.from.data(), l.from.size()) +
         "\",\"to\":\"" + float32_base64(l.to.data(), l.to.size()) + "\"}";
  }
  j += "],\"poses\":[";
  for (std::size_t k = 0; k < s.poses.size(); ++k) {
    const ViewPose& p = s.poses[k];
    if (k) j += ',';
    j += "{\"name\":" + json_string(p.name) + ",\"firstTick\":" + std::to_string(p.first_tick) +
         ",\"axisLength\":" + json_number(p.axis_length) + ",\"positions\":\"" +
         float32_base64(p.positions.data(), p.positions.size()) + "\",\"rotations\":\"" +
         float32_base64(p.rotations.data(), p.rotations.size()) + "\"}";
  }
  j += "],\"series\":[";
  for (std::size_t k = 0; k < s.series.size(); ++k) {
    const ViewSeries& c = s.series[k];
    if (k) j += ',';
    j += "{\"name\":" + json_string(c.name) + ",\"unit\":" + json_string(c.unit) +
         ",\"firstTick\":" + std::to_string(c.first_tick) + ",\"values\":\"" + float32_base64(c.values.data(), c.values.size()) + "\"}";  // NaN stays NaN
  }
  j += "],\"parameters\":[";
  for (std::size_t k = 0; k < s.parameters.size(); ++k) {
    if (k) j += ',';
    j += "[" + json_string(s.parameters[k].first) + "," + json_string(s.parameters[k].second) + "]";
  }
  j += "],\"goals\":[";
  for (std::size_t k = 0; k < s.goals.size(); ++k) {
    const ViewGoal& g = s.goals[k];
    if (k) j += ',';
    j += "[" + json_string(g.goal) + "," + json_string(g.wanted) + "," + json_string(g.measured) +
         "," + (g.met ? "true" : "false") + "]";
  }
  j += "],\"notes\":[";
  std::vector<std::string> notes = s.notes;
  if (!drop_note.empty()) notes.push_back(drop_note);
  for (std::size_t k = 0; k < notes.size(); ++k) {
    if (k) j += ',';
    j += json_string(notes[k]);
  }
  j += "]}";

  constexpr std::string_view marker = "/*TEC_VIEW_DATA*/null";
  const std::string_view t = tec::detail::view_template;
  const std::size_t at = t.find(marker);
  std::string out;
  out.reserve(t.size() + j.size());
  out.append(t.substr(0, at));
  out.append(j);
  out.append(t.substr(at + marker.size()));
  return out;
}

}  // namespace detail::view

/// Throws `InvalidArgument` naming the part of `scene` that is inconsistent: array sizes that
/// are not whole multiples of the points or of 3 (9 for rotations), frames beyond `ticks`,
/// non-finite coordinates or field values, a bad colour, an unknown `initial_field`.
inline void check_view_scene(const ViewScene& s) {
  using detail::view::require;
  using detail::view::require_finite;
  require(s.positions.size() % 3 == 0, "positions hold " + std::to_string(s.positions.size()) + " numbers, not x,y,z triples");
  require(!s.positions.empty(), "the scene has no points");
  require_finite(s.positions, "positions");
  require(s.ticks >= 0, "ticks = " + std::to_string(s.ticks) + " is negative");
  require(std::isfinite(s.point_size) && s.point_size >= 0, "point_size must be finite and >= 0");
  require(std::isfinite(s.seconds_per_tick) && s.seconds_per_tick >= 0, "seconds_per_tick must be finite and >= 0");
  const std::size_t n = s.positions.size() / 3;
  bool found = s.initial_field.empty();
  for (const ViewField& f : s.fields) {
    const std::string what = "field '" + f.name + "'";
    found = found || f.name == s.initial_field;
    require(!f.values.empty() && f.values.size() % n == 0,
            what + " holds " + std::to_string(f.values.size()) + " values, not a whole number of frames of " +
                std::to_string(n) + " points");
    const long frames = long(f.values.size() / n);
    require(f.stride >= 0, what + ": stride " + std::to_string(f.stride) + " is negative");
    require(frames == 1 || f.stride > 0, what + " has " + std::to_string(frames) + " frames and stride 0");
    require((frames - 1) * f.stride <= s.ticks, what + ": its last frame, tick " + std::to_string((frames - 1) * f.stride) +
                                                     ", is beyond ticks = " + std::to_string(s.ticks));
    require_finite(f.values, what);
  }
  require(found, "initial_field '" + s.initial_field + "' is none of the fields");
  for (const ViewTrack& t : s.tracks) {
    require(t.positions.size() % 3 == 0, "track '" + t.name + "' positions are not x,y,z triples");
    require_finite(t.positions, "track '" + t.name + "'");
    require(detail::view::is_color(t.color), "track '" + t.name + "': colour '" + t.color + "' is not #rrggbb");
  }
  for (const ViewLines& l : s.lines) {
    require(l.from.size() % 3 == 0 && l.from.size() == l.to.size(),
            "lines '" + l.name + "': from and to must hold the same number of x,y,z triples");
    require_finite(l.from, "lines '" + l.name + "' from");
    require_finite(l.to, "lines '" + l.name + "' to");
    require(detail::view::is_color(l.color), "lines '" + l.name + "': colour '" + l.color + "' is not #rrggbb");
  }
  for (const ViewPose& p : s.poses) {
    require(p.positions.size() % 3 == 0 && p.rotations.size() == 3 * p.positions.size(),
            "pose '" + p.name + "': 3 position and 9 rotation numbers per sample are needed");
    require_finite(p.positions, "pose '" + p.name + "' positions");
    require_finite(p.rotations, "pose '" + p.name + "' rotations");
  }
}

/// The page for `scene` as a string (see the file docs for the format and the size budget).
[[nodiscard]] inline std::string render_view(const ViewScene& scene, const ViewOptions& options, ViewReport& report) {
  check_view_scene(scene);
  const std::size_t n = scene.positions.size() / 3;
  long given = 0, most = 1;
  for (const ViewField& f : scene.fields) {
    const long frames = long(f.values.size() / n);
    if (frames > 1) given += frames;
    most = std::max(most, frames);
  }
  auto stored = [&](long m) {
    long k = 0;
    for (const ViewField& f : scene.fields) {
      const long frames = long(f.values.size() / n);
      if (frames > 1) k += long(detail::view::kept_frames(frames, m).size());
    }
    return k;
  };
  report = {};
  report.frames_given = given;
  std::string out = detail::view::page(scene, 1, "");
  long m = 1;
  if (out.size() > options.max_bytes && given > 0) {
    // Bytes per stored frame, from the full page and one with the fewest frames.
    const std::string smallest = detail::view::page(scene, most, "");
    const double per_frame = double(out.size() - smallest.size()) / double(std::max(1L, given - stored(most)));
    m = 2;
    while (m < most && double(smallest.size()) + per_frame * double(stored(m) - stored(most)) > 0.98 * double(options.max_bytes))
      ++m;
    char note[256];
    for (;; ++m) {  // the estimate is checked: one more frame dropped until the page fits
      m = std::min(m, most);
      std::snprintf(note, sizeof note,
                    "frames dropped to stay under %.1f MB: one frame in %ld of the time-varying fields is kept "
                    "(and the last), %ld of %ld",
                    double(options.max_bytes) / 1e6, m, stored(m), given);
      out = detail::view::page(scene, m, note);
      if (out.size() <= options.max_bytes || m >= most) break;
    }
    report.note = note;
  }
  report.keep_every = m;
  report.frames_stored = m == 1 ? given : stored(m);
  report.frames_dropped = report.frames_given - report.frames_stored;
  report.bytes = out.size();
  report.over_budget = out.size() > options.max_bytes;
  return out;
}

[[nodiscard]] inline std::string render_view(const ViewScene& scene, const ViewOptions& options = {}) {
  ViewReport ignored;
  return render_view(scene, options, ignored);
}

/// Writes the page for `scene` to `path` (creating its folder). Throws `RuntimeError` naming
/// the file when it cannot be written.
inline ViewReport write_view(const std::filesystem::path& path, const ViewScene& scene, const ViewOptions& options = {}) {
  ViewReport report;
  const std::string page = render_view(scene, options, report);
  if (path.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
  }
  std::ofstream f(path, std::ios::binary);
  f.write(page.data(), std::streamsize(page.size()));
  if (!f) throw RuntimeError("tec::write_view: cannot write '" + path.string() + "'");
  return report;
}

}  // namespace tec
