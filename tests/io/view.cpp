// tec/io/view.hpp: the page's data round-trips at the stated precision, the size goal (a
// 500-tick, 3000-point run with fields every 10 ticks under 10 MB), frame dropping above the
// budget, errors that name the input. The case "browser pages" writes the pages that
// tests/io/view_browser.py loads in chromium (into $TEC_VIEW_PAGES_DIR when set).
#include <tec/io/view.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::string decode_base64(const std::string& s) {
  auto digit = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : 63;
  };
  std::string out;
  for (std::size_t i = 0; i + 3 < s.size(); i += 4) {
    const int a = digit(s[i]), b = digit(s[i + 1]);
    out.push_back(char((a << 2) | (b >> 4)));
    if (s[i + 2] != '=') out.push_back(char(((b & 15) << 4) | (digit(s[i + 2]) >> 2)));
    if (s[i + 3] != '=') out.push_back(char(((digit(s[i + 2]) & 3) << 6) | digit(s[i + 3])));
  }
  return out;
}

/// The string value after the n-th occurrence of `"key":"` in the page.
std::string json_string_after(const std::string& page, const std::string& key, int n = 0) {
  std::size_t at = 0;
  for (int k = 0; k <= n; ++k) {
    at = page.find("\"" + key + "\":\"", at);
    REQUIRE(at != std::string::npos);
    at += key.size() + 4;
  }
  return page.substr(at, page.find('"', at) - at);
}

double json_number_after(const std::string& page, const std::string& key, int n = 0) {
  std::size_t at = 0;
  for (int k = 0; k <= n; ++k) {
    at = page.find("\"" + key + "\":", at);
    REQUIRE(at != std::string::npos);
    at += key.size() + 3;
  }
  return std::strtod(page.c_str() + at, nullptr);
}

/// A plane of nx × ny points, 5 mm apart, centred at the origin, z = 0.
std::vector<double> grid(int nx, int ny) {
  std::vector<double> xyz;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) xyz.insert(xyz.end(), {0.005 * (i - 0.5 * (nx - 1)), 0.005 * (j - 0.5 * (ny - 1)), 0.0});
  return xyz;
}

/// The size goal's run: 3000 points, 500 ticks, four fields every 10 ticks, the target and
/// four eigenvectors, an agent's trajectory and normal line.
tec::ViewScene exploration_like_scene() {
  tec::ViewScene s;
  s.title = "size goal: 500 ticks, 3000 points, fields every 10 ticks";
  s.positions = grid(60, 50);
  s.ticks = 500;
  const std::size_t n = 3000;
  std::vector<double> target(n);
  for (std::size_t i = 0; i < n; ++i) target[i] = s.positions[3 * i] < 0 ? 1.0 : 0.0;
  s.fields.push_back({"target", "", target});
  for (int e = 1; e <= 4; ++e) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = std::cos(e * 10.0 * s.positions[3 * i]) * std::sin(e * 7.0 * s.positions[3 * i + 1] + 0.3);
    s.fields.push_back({"eigenvector " + std::to_string(e), "", v});
  }
  for (const char* name : {"heat u", "coverage", "source", "potential"}) {
    tec::ViewField f{name, "1/m^2", {}, 10};
    for (int k = 0; k <= 50; ++k)
      for (std::size_t i = 0; i < n; ++i) f.values.push_back(std::sin(0.1 * k + 30.0 * s.positions[3 * i]) + 1e-3 * double(i));
    s.fields.push_back(std::move(f));
  }
  tec::ViewTrack track{"agent 0", {}};
  tec::ViewLines normal{"normal line", {}, {}};
  for (int t = 0; t <= 500; ++t) {
    const double a = 0.05 * t, r = 0.1 * t / 500.0;
    track.positions.insert(track.positions.end(), {r * std::cos(a), r * std::sin(a), 0.0});
    normal.from.insert(normal.from.end(), {r * std::cos(a), r * std::sin(a), 0.0});
    normal.to.insert(normal.to.end(), {r * std::cos(a), r * std::sin(a), 0.03});
  }
  s.tracks.push_back(std::move(track));
  s.lines.push_back(std::move(normal));
  s.parameters = {{"nK", "200"}, {"alpha", "10"}};
  return s;
}

}  // namespace

TEST_CASE("view: base64 of the standard's test vectors") {
  using tec::detail::view::base64;
  CHECK(base64("") == "");
  CHECK(base64("f") == "Zg==");
  CHECK(base64("fo") == "Zm8=");
  CHECK(base64("foo") == "Zm9v");
  CHECK(base64("foob") == "Zm9vYg==");
  CHECK(base64("fooba") == "Zm9vYmE=");
  CHECK(base64("foobar") == "Zm9vYmFy");
}

TEST_CASE("view: positions round-trip as float32, fields within the stated uint16 step") {
  tec::ViewScene s;
  s.positions = {0.1, -0.2, 0.3, 1.0 / 3.0, 2.0, -7.25};
  s.ticks = 10;
  s.fields.push_back({"heat u", "J", {0.0, 1.0, 0.25, 0.75 + 1e-7}, 10});  // 2 frames of 2 points
  tec::ViewField exact{"exact", "", {1.0 / 3.0, -2.5}};
  exact.precision = tec::ViewPrecision::float32;
  s.fields.push_back(exact);
  const std::string page = tec::render_view(s);
  const std::string pos = decode_base64(json_string_after(page, "positions"));
  REQUIRE(pos.size() == 6 * 4);
  for (std::size_t i = 0; i < 6; ++i) {
    float f = 0;
    std::memcpy(&f, pos.data() + 4 * i, 4);
    CHECK(f == static_cast<float>(s.positions[i]));
  }
  const double lo = json_number_after(page, "lo"), hi = json_number_after(page, "hi");
  CHECK(lo == 0.0);
  CHECK(hi == 1.0);
  const std::string q = decode_base64(json_string_after(page, "data"));
  REQUIRE(q.size() == 4 * 2);
  for (std::size_t i = 0; i < 4; ++i) {
    const unsigned v = unsigned(std::uint8_t(q[2 * i])) | unsigned(std::uint8_t(q[2 * i + 1])) << 8;
    CHECK(std::abs(lo + (hi - lo) * v / 65535.0 - s.fields[0].values[i]) <= (hi - lo) / 131070.0 + 1e-12);
  }
  CHECK(page.find("\"ticks\":[0,10]") != std::string::npos);
  const std::string e = decode_base64(json_string_after(page, "data", 1));
  REQUIRE(e.size() == 2 * 4);
  float f = 0;
  std::memcpy(&f, e.data(), 4);
  CHECK(f == static_cast<float>(1.0 / 3.0));
  CHECK(page.find("/*TEC_VIEW_DATA*/") == std::string::npos);
}

TEST_CASE("view: text cannot end the page's script") {
  tec::ViewScene s;
  s.positions = {0, 0, 0};
  s.title = "a </script><script>alert(1)</script> \"quoted\"\n";
  s.parameters = {{"k</script>", "v"}};
  const std::string page = tec::render_view(s);
  CHECK(page.find("</script><script>alert") == std::string::npos);
  CHECK(page.find("\\u003c/script>\\u003cscript>alert(1)\\u003c/script> \\\"quoted\\\"\\n") != std::string::npos);
}

TEST_CASE("view: the size goal, 500 ticks x 3000 points with fields every 10 ticks, stays under 10 MB") {
  const tec::ViewScene s = exploration_like_scene();
  tec::ViewReport r;
  const std::string page = tec::render_view(s, {}, r);
  WARN("page of the size goal's run: " << page.size() << " bytes");
  CHECK(r.bytes == page.size());
  CHECK(r.bytes < 10'000'000);
  CHECK(r.frames_given == 4 * 51);
  CHECK(r.frames_dropped == 0);
  CHECK_FALSE(r.over_budget);
  CHECK(r.note.empty());
}

TEST_CASE("view: above the budget frames are dropped, the last kept, and the page says so") {
  const tec::ViewScene s = exploration_like_scene();
  tec::ViewOptions o;
  o.max_bytes = 1'000'000;
  tec::ViewReport r;
  const std::string page = tec::render_view(s, o, r);
  CHECK(r.bytes <= o.max_bytes);
  CHECK_FALSE(r.over_budget);
  CHECK(r.keep_every > 1);
  CHECK(r.frames_dropped > 0);
  CHECK(r.frames_stored + r.frames_dropped == r.frames_given);
  CHECK(page.find(r.note) != std::string::npos);
  CHECK(r.note.find("frames dropped") != std::string::npos);
  CHECK(page.find(",500]") != std::string::npos);  // the last frame (tick 500) is kept
  // with more room fewer frames go
  o.max_bytes = 3'000'000;
  tec::ViewReport r2;
  (void)tec::render_view(s, o, r2);
  CHECK(r2.frames_dropped < r.frames_dropped);
  CHECK(r2.bytes <= o.max_bytes);
  // a budget below the fewest frames: written anyway, and said so
  o.max_bytes = 100'000;
  tec::ViewReport r3;
  (void)tec::render_view(s, o, r3);
  CHECK(r3.over_budget);
  CHECK(r3.frames_stored == 4 * 2);
}

TEST_CASE("view: inconsistent scenes are refused with a message naming the part") {
  tec::ViewScene s;
  s.positions = {0, 0, 0, 1, 0, 0};
  s.ticks = 10;
  auto message = [&] {
    try {
      (void)tec::render_view(s);
    } catch (const tec::InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  s.fields = {{"heat u", "", {1, 2, 3}, 5}};
  CHECK_THAT(message(), Catch::Contains("field 'heat u' holds 3 values"));
  s.fields = {{"heat u", "", {1, 2, 3, 4, 5, 6}, 10}};
  CHECK_THAT(message(), Catch::Contains("field 'heat u': its last frame, tick 20, is beyond ticks = 10"));
  s.fields = {{"heat u", "", {1, std::nan("")}}};
  CHECK_THAT(message(), Catch::Contains("field 'heat u' value 1 is not finite"));
  s.fields = {{"heat u", "", {1, 2}}};
  s.initial_field = "dirt";
  CHECK_THAT(message(), Catch::Contains("initial_field 'dirt' is none of the fields"));
  s.initial_field = "";
  s.tracks = {{"agent", {0, 0, 0}, 0, "red"}};
  CHECK_THAT(message(), Catch::Contains("colour 'red' is not #rrggbb"));
  s.tracks.clear();
  s.positions.push_back(1);
  CHECK_THAT(message(), Catch::Contains("positions hold 7 numbers"));
  s.positions.clear();
  CHECK_THAT(message(), Catch::Contains("no points"));
}

TEST_CASE("view: write_view names a file it cannot write") {
  tec::ViewScene s;
  s.positions = {0, 0, 0};
  const auto dir = std::filesystem::temp_directory_path() / "tec_view_test_dir_not_file";
  std::filesystem::create_directories(dir);
  CHECK_THROWS_WITH(tec::write_view(dir, s), Catch::Contains("cannot write '" + dir.string() + "'"));
}

// The pages chromium loads (tests/io/view_browser.py). pattern.html: a plane seen from above,
// the target 1 on its left half (x < 0); "coverage" sweeps from nothing at tick 0 to all of
// it at tick 500. size_goal.html: the size goal's run.
TEST_CASE("view: browser pages") {
  const char* env = std::getenv("TEC_VIEW_PAGES_DIR");
  const std::filesystem::path dir = env ? env : std::filesystem::temp_directory_path() / "tec_view_pages";
  tec::ViewScene s;
  s.title = "test pattern";
  s.positions = grid(60, 50);
  s.point_size = 0.007;
  s.ticks = 500;
  s.seconds_per_tick = 0.001;
  s.camera_pitch_deg = 89.9;  // from above, +x to the right, +y up
  s.camera_yaw_deg = -90;
  s.initial_field = "target";
  const std::size_t n = 3000;
  std::vector<double> target(n);
  for (std::size_t i = 0; i < n; ++i) target[i] = s.positions[3 * i] < 0 ? 1.0 : 0.0;
  tec::ViewField coverage{"coverage", "", {}, 10};
  for (int k = 0; k <= 50; ++k)
    for (std::size_t i = 0; i < n; ++i) coverage.values.push_back(s.positions[3 * i] < -0.15 + 0.3 * k / 50.0 + 1e-9 ? 1.0 : 0.0);
  s.fields.push_back(coverage);
  s.fields.push_back({"target", "", target});
  tec::ViewTrack tool{"tool", {}, 1, "#ff00ff"};
  tec::ViewLines line{"target line", {}, {}, 1};
  tec::ViewPose pose{"tool pose", {}, {}, 1, 0.03};
  tec::ViewSeries force{"contact force", "N", {}, 1};
  for (int t = 1; t <= 500; ++t) {
    const double a = 2 * std::numbers::pi * t / 500.0, x = 0.1 * std::cos(a), y = 0.08 * std::sin(a);
    tool.positions.insert(tool.positions.end(), {x, y, 0.001});
    line.from.insert(line.from.end(), {x, y, 0.0});
    line.to.insert(line.to.end(), {x, y, 0.05});
    pose.positions.insert(pose.positions.end(), {x, y, 0.01});
    pose.rotations.insert(pose.rotations.end(), {std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1});
    force.values.push_back(t < 20 ? std::nan("") : 5.0 + std::sin(0.1 * t));
  }
  s.tracks.push_back(tool);
  s.lines.push_back(line);
  s.poses.push_back(pose);
  s.series.push_back(force);
  s.parameters = {{"desired force", "5 N"}};
  s.goals = {{"dirt left", "< 5 %", "3.1 %", true}, {"force error", "< 1 N", "1.4 N", false}};
  s.notes = {"a test page: the target is the left half"};
  const tec::ViewReport a = tec::write_view(dir / "pattern.html", s);
  CHECK(a.frames_dropped == 0);
  const tec::ViewReport b = tec::write_view(dir / "size_goal.html", exploration_like_scene());
  CHECK(b.bytes < 10'000'000);
  CHECK(std::filesystem::file_size(dir / "size_goal.html") == b.bytes);
}
