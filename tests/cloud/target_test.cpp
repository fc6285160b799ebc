// Masks (X, block letters, PGM), colour rules, mask projections, normalisation, painting, the
// deconvolved target.
#include <tec/cloud/mask.hpp>
#include <tec/cloud/target.hpp>
#include <tec/cloud/target_deconvolution.hpp>

#include "support/allocation_counter.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <string>

namespace {

// n points of a Fibonacci lattice on the sphere of radius r around c.
tec::PointCloudd fibonacci_sphere(int n, const Eigen::Vector3d& c, double r) {
  tec::PointCloudd cloud;
  cloud.positions.resize(3, n);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double rho = std::sqrt(1.0 - z * z);
    cloud.positions.col(i) = c + r * Eigen::Vector3d(rho * std::cos(golden * i), rho * std::sin(golden * i), z);
  }
  return cloud;
}

std::string temp_path(const std::string& name) { return "/tmp/tec_target_test_" + name; }

template <class E>
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "<no exception>";
}

}  // namespace

TEST_CASE("x_mask is mirror symmetric, lit on both diagonals, dark elsewhere") {
  const tec::Index w = 64, h = 48;
  const tec::GreyImage x = tec::x_mask(w, h, 6.0);
  REQUIRE(x.width == w);
  REQUIRE(x.height == h);
  for (tec::Index yy = 0; yy < h; ++yy)
    for (tec::Index xx = 0; xx < w; ++xx) {
      REQUIRE(x(xx, yy) == x(w - 1 - xx, yy));
      REQUIRE(x(xx, yy) == x(xx, h - 1 - yy));
      REQUIRE(x(xx, yy) >= 0.0f);
      REQUIRE(x(xx, yy) <= 1.0f);
    }
  // Centre and corners are on the strokes; mid-edges are not.
  CHECK(x.sample(0.5, 0.5) == Approx(1.0));
  CHECK(x(0, 0) == Approx(1.0));
  CHECK(x(w - 1, h - 1) == Approx(1.0));
  CHECK(x(w / 2, 0) == 0.0f);
  CHECK(x(0, h / 2) == 0.0f);
  // Lit area ≈ two strokes of width 6 along the diagonals minus their overlap.
  double lit = 0;
  for (float v : x.pixels) lit += v;
  const double diagonal = std::hypot(double(w), double(h));
  const double sin_angle = 2.0 * w * h / (diagonal * diagonal);  // sine of the angle between the diagonals
  const double expected = 2 * diagonal * 6.0 - 36.0 / sin_angle;
  CHECK(lit == Approx(expected).epsilon(0.06));
}

TEST_CASE("x_mask with a margin leaves the border dark, bad parameters are rejected") {
  const tec::GreyImage x = tec::x_mask(100, 100, 4.0, 0.25);
  for (tec::Index i = 0; i < 100; ++i) {
    CHECK(x(i, 10) == 0.0f);  // row well inside the top margin
    CHECK(x(10, i) == 0.0f);
  }
  CHECK(x(25, 25) > 0.5f);  // corner of the inner box
  CHECK(x.sample(0.5, 0.5) == Approx(1.0));
  CHECK_THROWS_AS(tec::x_mask(10, 10, 0.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::x_mask(10, 10, 2.0, 0.5), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::x_mask(0, 10, 2.0), tec::InvalidArgument);
}

TEST_CASE("text_mask renders block letters with the documented layout") {
  tec::TextMaskOptions opt;
  opt.cell_pixels = 3;
  opt.letter_spacing = 1;
  opt.margin = 2;
  const tec::GreyImage img = tec::text_mask("IT", opt);
  REQUIRE(img.width == (5 * 2 + 1 + 2 * 2) * 3);
  REQUIRE(img.height == (7 + 2 * 2) * 3);
  auto cell = [&](int col, int row) { return img((opt.margin + col) * 3 + 1, (opt.margin + row) * 3 + 1); };
  // "I": top bar .###. and a stem in column 2.
  CHECK(cell(0, 0) == 0.0f);
  CHECK(cell(1, 0) == 1.0f);
  CHECK(cell(2, 3) == 1.0f);
  CHECK(cell(0, 3) == 0.0f);
  // "T" starts after 5 + 1 cells: full top bar, stem in its column 2.
  CHECK(cell(6, 0) == 1.0f);
  CHECK(cell(10, 0) == 1.0f);
  CHECK(cell(8, 6) == 1.0f);
  CHECK(cell(6, 6) == 0.0f);
  CHECK(cell(5, 0) == 0.0f);  // the spacing column
  // Margins are empty.
  for (tec::Index x = 0; x < img.width; ++x) CHECK(img(x, 0) == 0.0f);
}

TEST_CASE("text_mask: every glyph is distinct and lit, lower case equals upper case") {
  const std::string chars = tec::text_mask_characters();
  REQUIRE(chars.find('A') != std::string::npos);
  REQUIRE(chars.find('Z') != std::string::npos);
  REQUIRE(chars.find('0') != std::string::npos);
  REQUIRE(chars.find('9') != std::string::npos);
  std::set<std::vector<float>> seen;
  for (char c : chars) {
    const tec::GreyImage g = tec::text_mask(std::string(1, c), {1, 0, 0});
    REQUIRE(g.width == 5);
    REQUIRE(g.height == 7);
    double lit = 0;
    for (float v : g.pixels) lit += v;
    if (c != ' ') CHECK(lit > 0);
    seen.insert(g.pixels);
  }
  CHECK(seen.size() == chars.size());
  CHECK(tec::text_mask("idiap").pixels == tec::text_mask("IDIAP").pixels);
  const std::string msg = message_of<tec::InvalidArgument>([] { (void)tec::text_mask("AB#C"); });
  CHECK(msg.find("'#'") != std::string::npos);
  CHECK(msg.find("position 2") != std::string::npos);
  CHECK_THROWS_AS(tec::text_mask(""), tec::InvalidArgument);
}

TEST_CASE("GreyImage::sample is bilinear between pixel centres, clamped, 0 outside") {
  tec::GreyImage img(2, 2);
  img(0, 0) = 0.0f;
  img(1, 0) = 1.0f;
  img(0, 1) = 0.0f;
  img(1, 1) = 1.0f;
  CHECK(img.sample(0.25, 0.25) == Approx(0.0).margin(1e-7));
  CHECK(img.sample(0.75, 0.25) == Approx(1.0));
  CHECK(img.sample(0.5, 0.5) == Approx(0.5));
  CHECK(img.sample(0.375, 0.9) == Approx(0.25));
  CHECK(img.sample(0.0, 0.0) == Approx(0.0).margin(1e-7));  // clamped edge
  CHECK(img.sample(1.0, 1.0) == Approx(1.0));
  CHECK(img.sample(1.01, 0.5) == 0.0);
  CHECK(img.sample(0.5, -0.01) == 0.0);
  CHECK(img.sample(std::nan(""), 0.5) == 0.0);
  CHECK(img.sample(0.75f, 0.5f) == Approx(1.0f));
}

TEST_CASE("PGM round trips in P5 and P2, 8 and 16 bit") {
  tec::GreyImage img(7, 5);
  for (std::size_t k = 0; k < img.pixels.size(); ++k) img.pixels[k] = float((k * 37) % 256) / 255.0f;
  for (auto format : {tec::PgmFormat::binary, tec::PgmFormat::ascii})
    for (int maxval : {255, 65535}) {
      const std::string path = temp_path("round.pgm");
      tec::write_pgm(path, img, format, maxval);
      const tec::GreyImage back = tec::read_pgm(path);
      REQUIRE(back.width == img.width);
      REQUIRE(back.height == img.height);
      for (std::size_t k = 0; k < img.pixels.size(); ++k) REQUIRE(back.pixels[k] == Approx(img.pixels[k]).margin(0.6 / maxval));
      std::remove(path.c_str());
    }
  // A hand-written P2 with comments and arbitrary whitespace.
  const tec::GreyImage p2 = tec::parse_pgm("P2 # grey\n# size:\n3 2\n4\n0 1 2\n 3\t4 0\n", "inline.pgm");
  REQUIRE(p2.width == 3);
  REQUIRE(p2.height == 2);
  CHECK(p2(2, 0) == Approx(0.5));
  CHECK(p2(1, 1) == Approx(1.0));
  // The mask of a word survives a round trip exactly (only 0 and 1).
  const tec::GreyImage word = tec::text_mask("TEC");
  CHECK(tec::parse_pgm(tec::format_pgm(word), "word").pixels == word.pixels);
}

TEST_CASE("PGM: bad files raise ParseError naming the file, place and problem") {
  auto parse_error = [](const std::string& data) -> std::string {
    try {
      (void)tec::parse_pgm(data, "bad.pgm");
    } catch (const tec::ParseError& e) {
      CHECK(e.file() == "bad.pgm");
      return e.where() + ": " + e.what();
    }
    return "<no exception>";
  };
  CHECK(parse_error("P6\n1 1\n255\n\0\0\0").find("magic") != std::string::npos);
  CHECK(parse_error("").find("magic") != std::string::npos);
  CHECK(parse_error("P5\n2 2\n255\nabc").find("truncated") != std::string::npos);
  CHECK(parse_error("P5\n2 2\n255\nabc").find("byte 14") != std::string::npos);
  CHECK(parse_error("P2\n2 1\n10\n3 11\n").find("exceeds maxval") != std::string::npos);
  CHECK(parse_error("P2\n2 1\n10\n3 11\n").find("line 4") != std::string::npos);
  CHECK(parse_error("P2\n2 1\n10\n3 x\n").find("pixel sample") != std::string::npos);
  CHECK(parse_error("P2\n2\n").find("height") != std::string::npos);
  CHECK(parse_error("P2\n2 2\n0\n").find("maxval") != std::string::npos);
  CHECK(parse_error("P2\n0 2\n1\n").find("empty") != std::string::npos);
  CHECK(parse_error("P2\n2 2\n1\n0 1 1\n").find("truncated") != std::string::npos);
  std::string big_sample = "P5\n1 1\n300\n";
  big_sample += char(0x02);
  big_sample += char(0x00);  // 512 > 300
  CHECK(parse_error(big_sample).find("exceeds maxval 300") != std::string::npos);
  CHECK_THROWS_AS(tec::read_pgm("/nonexistent/dir/file.pgm"), tec::FileError);
  CHECK_THROWS_WITH(tec::read_pgm("/nonexistent/dir/file.pgm"),
                    "read_pgm: cannot open '/nonexistent/dir/file.pgm' for reading: No such file or directory");
  CHECK_THROWS_WITH(tec::read_pgm("/"), "read_pgm: cannot open '/' for reading: Is a directory");
  CHECK_THROWS_AS(tec::write_pgm("/nonexistent/dir/file.pgm", tec::GreyImage(1, 1)), tec::FileError);
  CHECK_THROWS_WITH(tec::write_pgm("/nonexistent/dir/file.pgm", tec::GreyImage(1, 1)),
                    "write_pgm: cannot open '/nonexistent/dir/file.pgm' for writing: No such file or directory");
}

TEST_CASE("PGM fuzz corpus (tests/fuzz/corpus/pgm/): every file parses or raises ParseError, without a large allocation") {
  const std::filesystem::path corpus = std::filesystem::path(TEC_DATA_DIR) / ".." / "tests" / "fuzz" / "corpus" / "pgm";
  tec::Index files = 0, parsed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    INFO(entry.path().string());
    tec::test::reset_largest_allocation();
    try {
      const tec::GreyImage image = tec::read_pgm(entry.path().string());
      CHECK(static_cast<tec::Index>(image.pixels.size()) == image.width * image.height);
      ++parsed;
    } catch (const tec::ParseError& e) {
      CHECK(std::string(e.what()).find(entry.path().filename().string()) != std::string::npos);
    }
    CHECK(tec::test::largest_allocation() < (std::size_t{1} << 20));
  }
  CHECK(files >= 5);
  CHECK(parsed >= 3);
}

TEST_CASE("PGM: a huge declared size in a tiny file fails before the image is allocated") {
  // Before: 16384 x 16384 from a 20-byte file allocated the 1 GB image, then found the data short.
  for (const std::string& data : {std::string("P5\n16384 16384\n255\n") + "abc", std::string("P2\n16384 16384\n255\n1 2 3\n"),
                                 std::string("P5\n16384 16384\n65535\n"), std::string("P2 16384 16384 1 ")}) {
    INFO(data);
    tec::test::reset_largest_allocation();
    std::string message;
    try {
      (void)tec::parse_pgm(data, "huge.pgm");
    } catch (const tec::ParseError& e) {
      message = e.what();
    }
    CHECK(message.find("huge.pgm") != std::string::npos);
    CHECK(message.find("truncated pixel data") != std::string::npos);
    CHECK(message.find("16384 x 16384") != std::string::npos);
    CHECK(tec::test::largest_allocation() < 4096);
  }
}

TEST_CASE("colour rules: the authors' pure red, reddish, RGB boxes, hue ranges") {
  using tec::rules::pure_red;
  CHECK(pure_red()(255, 0, 0));
  CHECK(pure_red()(255, 255, 255));  // the authors' rule looks at red only
  CHECK_FALSE(pure_red()(254, 0, 0));
  const auto strict = tec::rules::reddish(255, 0);
  CHECK(strict(255, 0, 0));
  CHECK_FALSE(strict(255, 1, 0));
  const auto red = tec::rules::reddish(200, 80);
  CHECK(red(210, 80, 10));
  CHECK_FALSE(red(199, 0, 0));
  CHECK_FALSE(red(250, 81, 0));
  const auto box = tec::rules::rgb_box({10, 20, 30}, {20, 30, 40});
  CHECK(box(10, 30, 35));
  CHECK_FALSE(box(21, 25, 35));
  const tec::Hsv green = tec::rgb_to_hsv(0, 255, 0);
  CHECK(green.h == Approx(120.0f));
  CHECK(green.s == Approx(1.0f));
  CHECK(tec::rgb_to_hsv(0, 0, 255).h == Approx(240.0f));
  CHECK(tec::rgb_to_hsv(255, 0, 128).h == Approx(329.9f).epsilon(0.01));
  CHECK(tec::rgb_to_hsv(128, 128, 128).s == 0.0f);
  const auto reds = tec::rules::hue_range(340, 20);
  CHECK(reds(255, 0, 0));
  CHECK(reds(255, 0, 40));   // hue ≈ 351
  CHECK(reds(255, 60, 0));   // hue ≈ 14
  CHECK_FALSE(reds(0, 255, 0));
  CHECK_FALSE(reds(255, 200, 200));  // saturation 0.22 < 0.5
  CHECK(reds(60, 0, 0));             // value 0.235 >= 0.2
  CHECK_FALSE(reds(40, 0, 0));       // value 0.157 < 0.2
  CHECK_THROWS_AS(tec::rules::hue_range(-1, 20), tec::InvalidArgument);
}

TEST_CASE("target_from_colors applies the rule per point and needs colours") {
  tec::PointCloudd cloud;
  cloud.positions.setZero(3, 3);
  CHECK_THROWS_AS(tec::target_from_colors(cloud, tec::rules::pure_red()), tec::InvalidArgument);
  cloud.colors.resize(3, 3);
  cloud.colors << 255, 10, 255, 0, 0, 255, 0, 0, 255;
  const Eigen::VectorXd p = tec::target_from_colors(cloud, tec::rules::pure_red());
  CHECK(p == Eigen::Vector3d(1, 0, 1));
  const auto weight = [](std::uint8_t r, std::uint8_t, std::uint8_t) { return r / 255.0; };
  const Eigen::VectorXd q = tec::target_from_colors(cloud, weight);
  CHECK(q(1) == Approx(10 / 255.0));
  const auto negative = [](std::uint8_t, std::uint8_t, std::uint8_t) { return -1.0; };
  CHECK_THROWS_AS(tec::target_from_colors(cloud, negative), tec::InvalidArgument);
}

TEST_CASE("spherical_uv follows the documented conventions") {
  tec::PointCloudd cloud;
  cloud.positions.resize(3, 6);
  cloud.positions << 1, -1, 0, 0, 0, 0,  //
      0, 0, 1, -1, 0, 0,                 //
      0, 0, 0, 0, 1, -1;
  const tec::TextureCoords<double> uv = tec::spherical_uv(cloud.positions, {Eigen::Vector3d::Zero()});
  CHECK(uv(1, 0) == Approx(0.0).margin(1e-12));  // +x: θ = 0
  CHECK(uv(1, 1) == Approx(1.0));                 // -x: θ = 1
  CHECK(uv(0, 2) == Approx(0.75));                // +y
  CHECK(uv(1, 2) == Approx(0.5));
  CHECK(uv(0, 3) == Approx(0.25));                // -y
  CHECK(uv(0, 4) == Approx(0.5));                 // +z: the image centre
  CHECK(uv(1, 4) == Approx(0.5));
  CHECK((uv(0, 5) == Approx(0.0).margin(1e-12) || uv(0, 5) == Approx(1.0)));  // -z: the seam
  // The centroid of these six points is the origin, the default centre.
  CHECK(tec::test::max_abs_diff(tec::spherical_uv(cloud.positions), uv) < 1e-12);
  // A point at the centre gets no target.
  tec::PointCloudd one;
  one.positions = Eigen::Vector3d(1, 2, 3);
  CHECK(tec::spherical_target(one, tec::GreyImage(4, 4, 1.0f))(0) == 0.0);
}

TEST_CASE("a mask projected spherically onto a sphere paints the expected hemispheres") {
  const Eigen::Vector3d c(0.1, -0.2, 0.3);
  const tec::PointCloudd sphere = fibonacci_sphere(20000, c, 0.05);
  // Left half of the image lit: u < 1/2 ⇔ atan2(v_y, v_z) < 0 ⇔ v_y < 0.
  tec::GreyImage left(64, 64);
  for (tec::Index y = 0; y < 64; ++y)
    for (tec::Index x = 0; x < 32; ++x) left(x, y) = 1.0f;
  const Eigen::VectorXd p = tec::spherical_target(sphere, left);
  // Top half lit: v < 1/2 ⇔ θ < π/2 ⇔ v_x > 0.
  tec::GreyImage top(64, 64);
  for (tec::Index y = 0; y < 32; ++y)
    for (tec::Index x = 0; x < 64; ++x) top(x, y) = 1.0f;
  const Eigen::VectorXd q = tec::spherical_target(sphere, top);
  int checked = 0;
  for (tec::Index i = 0; i < sphere.size(); ++i) {
    const Eigen::Vector3d v = (sphere.point(i) - c) / 0.05;
    if (std::abs(v.y()) > 0.06) {  // away from the boundary and the seam's half-pixel ramps
      const double phi = (std::atan2(v.y(), v.z()) / M_PI + 1) / 2;
      if (phi > 1.0 / 64 && phi < 1 - 1.0 / 64) {
        REQUIRE(p(i) == Approx(v.y() < 0 ? 1.0 : 0.0).margin(1e-9));
        ++checked;
      }
    }
    if (std::abs(v.x()) > 0.06) REQUIRE(q(i) == Approx(v.x() > 0 ? 1.0 : 0.0).margin(1e-9));
  }
  CHECK(checked > 15000);
  // Half of the sphere's area is lit in both cases.
  CHECK(p.mean() == Approx(0.5).margin(0.01));
  CHECK(q.mean() == Approx(0.5).margin(0.01));
}

TEST_CASE("planar projection maps the image onto the xy bounding box upright, or any plane") {
  tec::PointCloudd grid;
  grid.positions.resize(3, 201 * 101);
  for (int j = 0; j <= 100; ++j)
    for (int i = 0; i <= 200; ++i) grid.positions.col(j * 201 + i) = Eigen::Vector3d(i * 0.01, j * 0.01, 0.5);
  // Top-left quadrant of the image lit -> x < 1 and y > 0.5 (top row = y max).
  tec::GreyImage quad(40, 40);
  for (tec::Index y = 0; y < 20; ++y)
    for (tec::Index x = 0; x < 20; ++x) quad(x, y) = 1.0f;
  const Eigen::VectorXd p = tec::planar_target(grid, quad);
  for (tec::Index k = 0; k < grid.size(); ++k) {
    const double x = grid.positions(0, k), y = grid.positions(1, k);
    if (std::abs(x - 1.0) > 0.05 && std::abs(y - 0.5) > 0.025)
      REQUIRE(p(k) == Approx(x < 1.0 && y > 0.5 ? 1.0 : 0.0).margin(1e-12));
  }
  const auto m = tec::planar_mapping_xy(grid.positions);
  CHECK(tec::test::max_abs_diff(m.origin, Eigen::Vector3d(0, 1, 0.5)) < 1e-12);
  // A tilted plane: origin o, axes along (1,1,0) and z; outside points get 0.
  tec::PlanarMapping<double> tilted;
  tilted.origin = Eigen::Vector3d(1, 1, 1);
  tilted.u_axis = Eigen::Vector3d(2, 2, 0);
  tilted.v_axis = Eigen::Vector3d(0, 0, -4);
  tec::PointCloudd pts;
  pts.positions.resize(3, 3);
  pts.positions.col(0) = tilted.origin + 0.25 * tilted.u_axis + 0.75 * tilted.v_axis + Eigen::Vector3d(1, -1, 0);
  pts.positions.col(1) = tilted.origin + 0.9 * tilted.u_axis + 0.1 * tilted.v_axis;
  pts.positions.col(2) = tilted.origin + 1.5 * tilted.u_axis;
  const auto uv = tec::planar_uv(pts.positions, tilted);
  CHECK(uv(0, 0) == Approx(0.25));  // the offset (1,-1,0) is normal to both axes
  CHECK(uv(1, 0) == Approx(0.75));
  tec::GreyImage right_half(10, 10);
  for (tec::Index y = 0; y < 10; ++y)
    for (tec::Index x = 5; x < 10; ++x) right_half(x, y) = 1.0f;
  const Eigen::VectorXd r = tec::planar_target(pts, right_half, tilted);
  CHECK(r(0) == 0.0);
  CHECK(r(1) == Approx(1.0));
  CHECK(r(2) == 0.0);  // u = 1.5 is outside the image
  tec::PlanarMapping<double> bad = tilted;
  bad.v_axis.setZero();
  CHECK_THROWS_AS(tec::planar_uv(pts.positions, bad), tec::InvalidArgument);
}

TEST_CASE("normalize_target sums to one and names an empty target") {
  const Eigen::Vector4d p(0, 1, 3, 0);
  const Eigen::VectorXd q = tec::normalize_target(p);
  CHECK(q.sum() == Approx(1.0));
  CHECK(q(2) == Approx(0.75));
  const Eigen::VectorXf pf = Eigen::Vector3f(2, 2, 0);
  CHECK(tec::normalize_target(pf)(0) == Approx(0.5f));
  const std::string msg = message_of<tec::Error>([] { (void)tec::normalize_target(Eigen::VectorXd::Zero(5)); });
  CHECK(msg.find("empty target") != std::string::npos);
  CHECK_THROWS_AS(tec::normalize_target(Eigen::Vector2d(1, -1)), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::normalize_target(Eigen::Vector2d(1, NAN)), tec::InvalidArgument);
  CHECK(tec::target_fraction(p, 0.5) == Approx(0.5));
}

TEST_CASE("paint_target colours red over grey and pure_red reads it back") {
  tec::PointCloudf cloud;
  cloud.positions.setZero(3, 4);
  const Eigen::Vector4f p(0.9f, 0.1f, 0.5f, 0.51f);
  tec::paint_target(cloud, p);
  REQUIRE(cloud.has_colors());
  const Eigen::VectorXf back = tec::target_from_colors(cloud, tec::rules::pure_red());
  CHECK(back == Eigen::Vector4f(1, 0, 0, 1));
  CHECK(cloud.colors(0, 1) == 170);
  // Keeping the cloud's own colours off the target.
  cloud.colors.setConstant(7);
  tec::PaintOptions<float> keep;
  keep.keep_background_colors = true;
  tec::paint_target(cloud, p, keep);
  CHECK(cloud.colors(1, 1) == 7);
  CHECK(cloud.colors(0, 0) == 255);
  CHECK_THROWS_AS(tec::paint_target(cloud, Eigen::Vector2f(1, 1)), tec::InvalidArgument);
}

TEST_CASE("mask projections in float") {
  tec::PointCloudf cloud;
  cloud.positions.resize(3, 2);
  cloud.positions << 0, 0, 0, 0, 1, -1;  // +z and -z from the centroid (the origin)
  const Eigen::VectorXf p = tec::spherical_target(cloud, tec::x_mask(64, 64, 8.0));
  CHECK(p(0) == Approx(1.0f));  // the X's centre on +z
  CHECK(p(1) == 0.0f);           // -z: the seam, the middle of the X's right edge, dark
  const Eigen::VectorXf q = tec::planar_target(cloud, tec::GreyImage(2, 2, 1.0f), tec::PlanarMapping<float>{});
  CHECK(q(0) == Approx(1.0f));  // (0, 0, 1) projects to u = v = 0 of the default plane
}

namespace {

// ε = ‖max(p̂ − ĉ, 0)‖ / ‖p̂‖ of the coverage that disks of radius r with time shares w leave
// (brute force over all pairs, independent of deconvolve_target's sparse matrix).
double disk_eps(const Eigen::Matrix3Xd& x, const Eigen::VectorXd& p_hat, const Eigen::VectorXd& w, double r) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(x.cols());
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    if (w[j] > 0)
      for (Eigen::Index i = 0; i < x.cols(); ++i)
        if ((x.col(i) - x.col(j)).squaredNorm() <= r * r) c[i] += w[j];
  return (p_hat - c / c.sum()).cwiseMax(0.0).norm() / p_hat.norm();
}

}  // namespace

TEST_CASE("deconvolve_target: on a stroke narrower than the disk the centre weights beat the target itself") {
  // A flat 61 x 41 mm sheet at 1 mm spacing with a 3 mm wide stroke (|y| <= 1 mm, |x| <= 20 mm)
  // and a disk of r_a = 5 mm: a disk holds at most 33 of its ~81 points on the stroke.
  tec::PointCloudd cloud;
  cloud.positions.resize(3, 61 * 41);
  Eigen::VectorXd p(61 * 41);
  Eigen::Index k = 0;
  for (int ix = -30; ix <= 30; ++ix)
    for (int iy = -20; iy <= 20; ++iy, ++k) {
      cloud.positions.col(k) = Eigen::Vector3d(1e-3 * ix, 1e-3 * iy, 0);
      p[k] = (std::abs(iy) <= 1 && std::abs(ix) <= 20) ? 1.0 : 0.0;
    }
  const tec::KdTree<double> tree(cloud);
  const double r = 5e-3;
  const auto dec = tec::deconvolve_target(tree, p, {.radius = r, .spread_radius = 2.5e-3, .mix = 0.2});
  const Eigen::VectorXd p_hat = p / p.sum();

  CHECK(dec.weights.minCoeff() >= 0.0);
  CHECK(dec.weights.sum() == Approx(1.0).epsilon(1e-12));
  CHECK(dec.target.minCoeff() >= 0.0);
  CHECK(dec.target.sum() == Approx(1.0).epsilon(1e-12));
  CHECK((dec.target.array() >= 0.2 * p_hat.array() - 1e-15).all());  // every target point keeps its mixed-in share
  CHECK(dec.centres > 0);
  CHECK(dec.centres < tree.size());  // disks without target are no candidates
  for (Eigen::Index j = 0; j < p.size(); ++j)
    if (std::abs(cloud.positions(1, j)) > 1e-3 + r + 1e-9) CHECK(dec.weights[j] == 0.0);

  // The reported figures are the evaluator's, recomputed here by brute force.
  const double eps_w = disk_eps(cloud.positions, p_hat, dec.weights, r);
  const double eps_p = disk_eps(cloud.positions, p_hat, p_hat, r);
  CHECK(dec.epsilon == Approx(eps_w).epsilon(1e-9));
  CHECK(dec.epsilon_plain == Approx(eps_p).epsilon(1e-9));
  // Disks placed in proportion to p spill onto the background on both sides and undercover the
  // stroke's ends; the deconvolved weights do clearly better ...
  CHECK(eps_w < eps_p - 0.02);  // measured: 0.633 against 0.663
  // ... and at least as well as an obvious feasible plan, even time on the centre line
  // (the solve is a convex minimisation over all time shares, which include this one).
  Eigen::VectorXd line = Eigen::VectorXd::Zero(p.size());
  for (Eigen::Index j = 0; j < p.size(); ++j)
    if (cloud.positions(1, j) == 0.0 && p[j] > 0) line[j] = 1.0;
  line /= line.sum();
  CHECK(eps_w <= disk_eps(cloud.positions, p_hat, line, r) + 1e-4);

  // The iterations do the work: the start (disks in proportion to the target they hold) is worse.
  const auto first = tec::deconvolve_target(tree, p, {.radius = r, .iterations = 1});
  INFO("eps after 1 iteration " << first.epsilon << ", after " << dec.iterations << ": " << dec.epsilon);
  CHECK(first.epsilon > dec.epsilon + 0.01);

  // Without spreading or mixing, q is the weights themselves.
  const auto raw = tec::deconvolve_target(tree, p, {.radius = r, .spread_radius = 0, .mix = 0});
  CHECK((raw.target - raw.weights).cwiseAbs().maxCoeff() < 1e-15);

  // Bad input names the problem.
  using Catch::Contains;
  CHECK_THROWS_AS(tec::deconvolve_target(tree, Eigen::VectorXd(Eigen::VectorXd::Ones(3)), {.radius = r}),
                  tec::InvalidArgument);
  CHECK_THROWS_WITH(tec::deconvolve_target(tree, Eigen::VectorXd(Eigen::VectorXd::Ones(3)), {.radius = r}),
                    Contains("3 target weights for 2501 points"));
  CHECK_THROWS_WITH(tec::deconvolve_target(tree, p, {.radius = 0}), Contains("deconvolve_target: radius"));
  CHECK_THROWS_WITH(tec::deconvolve_target(tree, p, {.radius = r, .mix = 1.5}), Contains("mix"));
  CHECK_THROWS_WITH(tec::deconvolve_target(tree, p, {.radius = r, .spread_radius = -1}), Contains("spread_radius"));
  CHECK_THROWS_WITH(tec::deconvolve_target(tree, p, {.radius = r, .iterations = 0}), Contains("iterations"));
  CHECK_THROWS_AS(tec::deconvolve_target(tree, Eigen::VectorXd(Eigen::VectorXd::Zero(p.size())), {.radius = r}), tec::Error);
}
