// Procedural kitchenware: documented geometry, spacing, dirt, partial views and noise.
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/shapes.hpp>
#include <tec/cloud/target.hpp>

#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

namespace {

double radial(const Eigen::Vector3d& x) { return std::hypot(x.x(), x.y()); }

// Distance from (r, z) to the segment (r0, z0)-(r1, z1) in the profile half-plane.
double profile_distance(double r, double z, double r0, double z0, double r1, double z1) {
  const Eigen::Vector2d a(r0, z0), b(r1, z1), p(r, z);
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (p - (a + t * (b - a))).norm();
}

void check_unit_normals(const tec::PointCloudd& c) {
  REQUIRE(c.has_normals());
  for (tec::Index i = 0; i < c.size(); ++i) REQUIRE(c.normals.col(i).norm() == Approx(1.0).epsilon(1e-9));
}

// Spacing checks shared by the shapes: mean distance to the 3 nearest within [0.6, 1.1] s
// and about one point per s^2 of area.
void check_spacing(const tec::PointCloudd& c, double s, double area) {
  const tec::KdTree<double> tree(c.positions);
  const double h = tec::point_spacing(tree, 3);
  INFO("spacing h = " << h << " for s = " << s << ", " << c.size() << " points, area/s^2 = " << area / (s * s));
  CHECK(h > 0.6 * s);
  CHECK(h < 1.1 * s);
  CHECK(double(c.size()) == Approx(area / (s * s)).epsilon(0.12));
}

// A flat square grid of points at height z facing +z.
tec::PointCloudd square(double half, double z, double step) {
  tec::PointCloudd c;
  const int k = static_cast<int>(std::round(2 * half / step)) + 1;
  c.positions.resize(3, k * k);
  c.normals.resize(3, k * k);
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      c.positions.col(j * k + i) = Eigen::Vector3d(-half + i * step, -half + j * step, z);
      c.normals.col(j * k + i) = Eigen::Vector3d::UnitZ();
    }
  return c;
}

tec::PointCloudd concat(const tec::PointCloudd& a, const tec::PointCloudd& b) {
  tec::PointCloudd c;
  c.positions.resize(3, a.size() + b.size());
  c.positions << a.positions, b.positions;
  c.normals.resize(3, a.size() + b.size());
  c.normals << a.normals, b.normals;
  return c;
}

}  // namespace

TEST_CASE("plate: the documented top surface, sizes and spacing") {
  const tec::PlateParams<double> p;
  const double s = 0.003;
  const tec::PointCloudd plate = tec::plate_cloud(p, s);
  check_unit_normals(plate);
  const double R = p.diameter / 2, rb = p.base_diameter / 2;
  double max_r = 0, max_z = 0;
  for (tec::Index i = 0; i < plate.size(); ++i) {
    const Eigen::Vector3d x = plate.point(i);
    const double r = radial(x);
    const double d = std::min(profile_distance(r, x.z(), 0, p.thickness, rb, p.thickness),
                              profile_distance(r, x.z(), rb, p.thickness, R, p.rim_height));
    REQUIRE(d < 1e-12);
    REQUIRE(plate.normals(2, i) > 0.0);  // top surface: normals up
    max_r = std::max(max_r, r);
    max_z = std::max(max_z, x.z());
  }
  CHECK(max_r > R - s);
  CHECK(max_r <= R);
  CHECK(max_z > p.rim_height - s);
  const double slant = std::hypot(R - rb, p.rim_height - p.thickness);
  const double area = M_PI * rb * rb + M_PI * (R + rb) * slant;
  check_spacing(plate, s, area);
  // Coarser spacing: fewer points in proportion.
  CHECK(double(tec::plate_cloud(p, 0.006).size()) == Approx(plate.size() / 4.0).epsilon(0.12));
}

TEST_CASE("bowl: inner cap on the documented sphere, optional outside, derived geometry") {
  const tec::BowlParams<double> p;
  const auto g = tec::bowl_geometry(p);
  CHECK(g.inner_radius == Approx((0.08 * 0.08 + 0.065 * 0.065) / 0.13));
  CHECK(g.inner_radius == Approx(0.081731).epsilon(1e-5));
  CHECK(g.center_z == Approx(0.084731).epsilon(1e-5));
  CHECK(g.rim_z == Approx(0.068));
  CHECK(g.foot_radius == Approx(0.0185).epsilon(0.01));
  CHECK(g.outer_rim_radius == Approx(0.0851).epsilon(0.01));
  const double s = 0.003;
  const tec::PointCloudd bowl = tec::bowl_cloud(p, s);
  check_unit_normals(bowl);
  const Eigen::Vector3d c(0, 0, g.center_z);
  double min_z = 1, max_z = 0, max_r = 0;
  for (tec::Index i = 0; i < bowl.size(); ++i) {
    const Eigen::Vector3d x = bowl.point(i);
    REQUIRE((x - c).norm() == Approx(g.inner_radius).epsilon(1e-12));
    REQUIRE(bowl.normals.col(i).dot(c - x) > 0);  // facing the inside
    min_z = std::min(min_z, x.z());
    max_z = std::max(max_z, x.z());
    max_r = std::max(max_r, radial(x));
  }
  CHECK(min_z >= p.bottom_thickness);
  CHECK(min_z < p.bottom_thickness + 1e-4);
  CHECK(max_z <= g.rim_z + 1e-12);
  CHECK(max_z > g.rim_z - s);
  CHECK(max_r > g.rim_radius - s);
  check_spacing(bowl, s, 2 * M_PI * g.inner_radius * p.depth);  // cap area 2πRd

  tec::BowlParams<double> full = p;
  full.outer_surface = true;
  const tec::PointCloudd whole = tec::bowl_cloud(full, s);
  CHECK(whole.size() > bowl.size());
  int outer = 0, lip = 0;
  for (tec::Index i = 0; i < whole.size(); ++i) {
    const Eigen::Vector3d x = whole.point(i);
    const double d = (x - c).norm();
    REQUIRE(x.z() >= 0.0);
    REQUIRE(x.z() <= g.rim_z + 1e-12);
    if (std::abs(d - g.outer_radius) < 1e-12) {
      ++outer;
      REQUIRE(whole.normals.col(i).dot(x - c) > 0);  // facing out
      REQUIRE(whole.field("target")->values(i) == 0.0);  // the outside is never dirty
    } else if (std::abs(x.z() - g.rim_z) < 1e-12 && radial(x) >= g.rim_radius - 1e-12) {
      ++lip;
      REQUIRE(radial(x) <= g.outer_rim_radius + 1e-12);
    } else {
      REQUIRE(d == Approx(g.inner_radius).epsilon(1e-12));
    }
  }
  CHECK(outer > 1000);
  CHECK(lip > 100);
  tec::BowlParams<double> bad = p;
  bad.depth = 0.09;
  CHECK_THROWS_AS(tec::bowl_cloud(bad), tec::InvalidArgument);
  bad = p;
  bad.bottom_thickness = 0.006;
  CHECK_THROWS_AS(tec::bowl_geometry(bad), tec::InvalidArgument);
}

TEST_CASE("cup: inner bottom and wall, optional outside and handle") {
  tec::CupParams<double> p;
  const double s = 0.003;
  const tec::PointCloudd cup = tec::cup_cloud(p, s);
  check_unit_normals(cup);
  const double R = p.diameter / 2, ri = R - p.wall_thickness;
  double max_z = 0;
  for (tec::Index i = 0; i < cup.size(); ++i) {
    const Eigen::Vector3d x = cup.point(i);
    const bool bottom = std::abs(x.z() - p.bottom_thickness) < 1e-12 && radial(x) <= ri + 1e-12;
    const bool wall = std::abs(radial(x) - ri) < 1e-12 && x.z() >= p.bottom_thickness && x.z() <= p.height;
    REQUIRE((bottom || wall));
    if (wall && !bottom) REQUIRE(cup.normals.col(i).dot(Eigen::Vector3d(x.x(), x.y(), 0)) < 0);  // inwards
    max_z = std::max(max_z, x.z());
  }
  CHECK(max_z > p.height - s);
  check_spacing(cup, s, M_PI * ri * ri + 2 * M_PI * ri * (p.height - p.bottom_thickness));

  p.outer_surface = true;
  p.handle = true;
  const tec::PointCloudd full = tec::cup_cloud(p, s);
  int outer = 0, handle = 0;
  const Eigen::Vector3d hc(R, 0, p.handle_height);
  for (tec::Index i = 0; i < full.size(); ++i) {
    const Eigen::Vector3d x = full.point(i);
    if (std::abs(radial(x) - R) < 1e-12 && x.z() <= p.height) {
      ++outer;
    } else if (radial(x) > R) {
      // On the handle: distance tube_radius from the centre circle in the xz-plane.
      const Eigen::Vector3d q = x - hc;
      const double in_plane = std::hypot(q.x(), q.z());
      REQUIRE(std::hypot(in_plane - p.handle_radius, q.y()) == Approx(p.handle_tube_radius).epsilon(1e-9));
      REQUIRE(q.x() >= -1e-12);
      REQUIRE(full.field("target")->values(i) == 0.0);
      ++handle;
    }
  }
  CHECK(outer > 1000);
  CHECK(handle > 100);
  tec::CupParams<double> bad;
  bad.handle = true;
  bad.handle_height = 0.09;
  CHECK_THROWS_AS(tec::cup_cloud(bad), tec::InvalidArgument);
  bad = {};
  bad.wall_thickness = 0.05;
  CHECK_THROWS_AS(tec::cup_cloud(bad), tec::InvalidArgument);
}

TEST_CASE("dirt is painted red on the cleanable surface and read back by pure_red") {
  const tec::PointCloudd plate = tec::plate_cloud<double>();
  const tec::PlateParams<double> p;
  const Eigen::VectorXd target = plate.field("target")->values;
  CHECK(tec::target_from_colors(plate, tec::rules::pure_red()) == target);
  for (tec::Index i = 0; i < plate.size(); ++i)
    REQUIRE((target(i) == 1.0) == ((plate.point(i) - p.dirt.center).norm() <= p.dirt.radius));
  const double fraction = target.mean();
  CHECK(fraction > 0.05);
  CHECK(fraction < 0.3);
  // A band on the cup's inner wall.
  tec::CupParams<double> cp;
  cp.dirt = tec::Dirt<double>::band(0.04, 0.06);
  const tec::PointCloudd cup = tec::cup_cloud(cp);
  const Eigen::VectorXd t = cup.field("target")->values;
  for (tec::Index i = 0; i < cup.size(); ++i) REQUIRE((t(i) == 1.0) == (cup.positions(2, i) >= 0.04 && cup.positions(2, i) <= 0.06));
  cp.dirt = tec::Dirt<double>::none();
  CHECK(tec::cup_cloud(cp).field("target")->values.sum() == 0.0);
  tec::PlateParams<double> red;
  red.color = {255, 10, 10};
  CHECK_THROWS_AS(tec::plate_cloud(red), tec::InvalidArgument);
}

TEST_CASE("text_strokes cover exactly the lit cells of the block font, bowl_text_strokes write upright on the wall") {
  using Seg = tec::Dirt<double>::Segment;
  const auto flat = tec::text_strokes<double>("RLI", [](double u, double v) { return Eigen::Vector3d(u, v, 0); });
  auto distance = [&](const Eigen::Vector3d& x) {
    double best = 1e9;
    for (const Seg& s : flat) {
      const Eigen::Vector3d ab = s.b - s.a;
      const double t = ab.squaredNorm() > 0 ? std::clamp((x - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
      best = std::min(best, (x - s.a - t * ab).norm());
    }
    return best;
  };
  // "R" row 4 is "#.#..": lit cells on the strokes, unlit ones at least a cell away.
  const char* glyphs[3] = {"####.#...##...#####.#.#..#..#.#...#", "#....#....#....#....#....#....#####", ".###...#....#....#....#....#...###."};
  int lit = 0;
  for (int k = 0; k < 3; ++k)
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 5; ++c) {
        const Eigen::Vector3d centre(6.0 * k + c + 0.5, 6.5 - r, 0);
        if (glyphs[k][r * 5 + c] == '#') {
          ++lit;
          CHECK(distance(centre) < 1e-12);
        } else {
          CHECK(distance(centre) > 0.999);
        }
      }
  CHECK(lit == 18 + 11 + 11);
  CHECK_THROWS_AS(tec::text_strokes<double>("R~", [](double u, double v) { return Eigen::Vector3d(u, v, 0); }), tec::InvalidArgument);

  const tec::BowlParams<double> bowl;
  const tec::BowlGeometry<double> g = tec::bowl_geometry(bowl);
  const auto wall = tec::bowl_text_strokes<double>(bowl, "RLI", 0.0, 0.018, 0.037);
  REQUIRE(wall.size() == flat.size());
  const Eigen::Vector3d centre(0, 0, g.center_z);
  double z_lo = 1, z_hi = 0, phi_first = 0, phi_last = 0;
  for (std::size_t i = 0; i < wall.size(); ++i) {
    for (const Eigen::Vector3d& x : {wall[i].a, wall[i].b}) {
      CHECK(std::abs((x - centre).norm() - g.inner_radius) < 1e-12);  // on the inner sphere
      z_lo = std::min(z_lo, x.z()), z_hi = std::max(z_hi, x.z());
    }
    // Read from the axis looking at the +x wall: "R" on the left (+y), "I" on the right.
    if (flat[i].a.x() < 5) phi_first += std::atan2(wall[i].a.y(), wall[i].a.x());
    if (flat[i].a.x() > 12) phi_last += std::atan2(wall[i].a.y(), wall[i].a.x());
  }
  CHECK(phi_first > 0);
  CHECK(phi_last < 0);
  CHECK(z_lo > 0.018);  // cell centres: half a cell inside the letters' span
  CHECK(z_hi < 0.037);
  // Cells are square on the wall: a vertical and a horizontal piece of one cell are as long.
  double up = 0, across = 0;
  for (std::size_t i = 0; i < wall.size(); ++i) {
    const Eigen::Vector3d d = flat[i].b - flat[i].a;
    if (std::abs(d.y()) > 0.5 && std::abs(flat[i].a.y() - 3.5) < 0.6) up = (wall[i].b - wall[i].a).norm();
    if (std::abs(d.x()) > 0.5 && std::abs(flat[i].a.y() - 3.5) < 0.6) across = (wall[i].b - wall[i].a).norm();
  }
  CHECK(up == Approx(across).epsilon(0.05));
  CHECK(up == Approx(0.004).epsilon(0.05));
  CHECK_THROWS_AS(tec::bowl_text_strokes<double>(bowl, "RLI", 0.0, 0.037, 0.018), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::bowl_text_strokes<double>(bowl, "RLI", 0.0, 0.018, 0.09), tec::InvalidArgument);

  // The dirt on the cloud: only inner-wall points within the strokes' half-width.
  tec::BowlParams<double> lettered;
  lettered.dirt = tec::Dirt<double>::strokes(wall, 0.0035);
  const tec::PointCloudd cloud = tec::bowl_cloud(lettered, 0.002);
  const Eigen::VectorXd t = cloud.field("target")->values;
  CHECK(t.sum() > 100);
  CHECK(t.mean() < 0.05);
  for (tec::Index i = 0; i < cloud.size(); ++i)
    if (t(i) == 1.0) REQUIRE((cloud.point(i).z() > 0.0145 && cloud.point(i).z() < 0.0405));
}

TEST_CASE("plate_shape_strokes: separate blobs and strokes with their own widths, on the flat part") {
  const tec::PlateParams<double> p;
  const auto segs = tec::plate_shape_strokes(p);
  tec::Dirt<double> dirt = tec::Dirt<double>::strokes(segs, 0.0);  // every segment has its own half-width
  const double z = p.thickness;
  CHECK(dirt.contains(Eigen::Vector3d(0.035 + 0.019, 0.030, z)));   // inside the 40 mm blob
  CHECK(!dirt.contains(Eigen::Vector3d(0.035 + 0.021, 0.030, z)));
  CHECK(dirt.contains(Eigen::Vector3d(-0.040, -0.040 + 0.011, z)));  // the 24 mm blob
  CHECK(!dirt.contains(Eigen::Vector3d(-0.040, -0.040 + 0.013, z)));
  CHECK(dirt.contains(Eigen::Vector3d(0.030, -0.035 + 0.0045, z)));  // the bent stroke's corner, 10 mm wide
  CHECK(!dirt.contains(Eigen::Vector3d(0.0, 0.0, z)));               // between the shapes
  for (const auto& s : segs) {
    CHECK(s.radius > 0);
    CHECK(s.radius <= 0.020);
    CHECK(std::hypot(s.a.x(), s.a.y()) + s.radius <= 0.0801);
  }
  tec::PlateParams<double> drawn = p;
  drawn.dirt = dirt;
  const Eigen::VectorXd t = tec::plate_cloud(drawn, 0.002).field("target")->values;
  CHECK(t.mean() > 0.03);
  CHECK(t.mean() < 0.15);
  tec::PlateParams<double> small = p;
  small.base_diameter = 0.12;
  CHECK_THROWS_AS(tec::plate_shape_strokes(small), tec::InvalidArgument);
}

TEST_CASE("partial_view of a sphere keeps only the visible cap") {
  // Fibonacci sphere of radius 0.05 at the origin, outward normals.
  tec::PointCloudd sphere;
  const int n = 6000;
  sphere.positions.resize(3, n);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1 - z * z);
    sphere.positions.col(i) = 0.05 * Eigen::Vector3d(rho * std::cos(golden * i), rho * std::sin(golden * i), z);
  }
  sphere.normals = sphere.positions / 0.05;
  const Eigen::Vector3d camera(0.4, 0.1, 0.2);
  tec::PartialViewOptions<double> opt;
  opt.noise_sigma = 0;
  std::vector<tec::Index> kept;
  const tec::PointCloudd view = tec::partial_view(sphere, camera, opt, &kept);
  REQUIRE(static_cast<tec::Index>(kept.size()) == view.size());
  std::vector<bool> is_kept(n, false);
  for (tec::Index i : kept) is_kept[static_cast<std::size_t>(i)] = true;
  int clearly_visible = 0, clearly_visible_kept = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x = sphere.point(i);
    const double facing = sphere.normals.col(i).dot((camera - x).normalized());
    if (is_kept[static_cast<std::size_t>(i)]) REQUIRE(facing > 0);
    if (facing > 0.2) {
      ++clearly_visible;
      clearly_visible_kept += is_kept[static_cast<std::size_t>(i)];
    }
  }
  CHECK(clearly_visible_kept >= 0.97 * clearly_visible);
  CHECK(view.positions == sphere.select(kept).positions);
}

TEST_CASE("partial_view removes points hidden behind an occluder") {
  // Back square 0.2 m wide at z = 0, front square 0.1 m wide at z = 0.05, camera above.
  const tec::PointCloudd back = square(0.1, 0.0, 0.002), front = square(0.05, 0.05, 0.002);
  const tec::PointCloudd both = concat(back, front);
  tec::PartialViewOptions<double> opt;
  opt.noise_sigma = 0;
  opt.surfel_radius = 0.002;
  opt.look_at = Eigen::Vector3d::Zero();
  std::vector<tec::Index> kept;
  (void)tec::partial_view(both, Eigen::Vector3d(0, 0, 1), opt, &kept);
  std::vector<bool> is_kept(static_cast<std::size_t>(both.size()), false);
  for (tec::Index i : kept) is_kept[static_cast<std::size_t>(i)] = true;
  const double shadow = 0.05 / 0.95;  // the front square's edge seen on the back plane
  int wrong = 0;
  for (tec::Index i = 0; i < both.size(); ++i) {
    const Eigen::Vector3d x = both.point(i);
    const bool on_front = i >= back.size();
    const double extent = std::max(std::abs(x.x()), std::abs(x.y()));
    if (on_front) {
      wrong += !is_kept[static_cast<std::size_t>(i)];
    } else if (extent < shadow - 0.004) {
      wrong += is_kept[static_cast<std::size_t>(i)];  // hidden
    } else if (extent > shadow + 0.004) {
      wrong += !is_kept[static_cast<std::size_t>(i)];  // in plain view
    }
  }
  CHECK(wrong == 0);
  // Turned away: nothing is seen from below (back-face culling).
  CHECK(tec::partial_view(both, Eigen::Vector3d(0, 0, -1), opt).size() == 0);
}

TEST_CASE("partial_view adds depth noise of the stated sigma along the viewing rays") {
  const tec::PointCloudd plane = square(0.1, 0.0, 0.002);
  const Eigen::Vector3d camera(0.05, -0.1, 0.6);
  tec::PartialViewOptions<double> opt;
  opt.noise_sigma = 0.002;
  opt.seed = 9;
  std::vector<tec::Index> kept;
  const tec::PointCloudd view = tec::partial_view(plane, camera, opt, &kept);
  REQUIRE(view.size() == plane.size());  // a plane facing the camera is all visible
  double sum = 0, sum2 = 0, lateral = 0;
  for (tec::Index k = 0; k < view.size(); ++k) {
    const Eigen::Vector3d x = plane.point(kept[static_cast<std::size_t>(k)]);
    const Eigen::Vector3d ray = (x - camera).normalized();
    const Eigen::Vector3d moved = view.point(k) - x;
    const double along = moved.dot(ray);
    sum += along;
    sum2 += along * along;
    lateral = std::max(lateral, (moved - along * ray).norm());
  }
  const double m = double(view.size());
  CHECK(sum / m == Approx(0.0).margin(3 * 0.002 / std::sqrt(m)));
  CHECK(std::sqrt(sum2 / m) == Approx(0.002).epsilon(0.03));
  CHECK(lateral < 1e-12);
  // Same seed, same noise; another seed, other noise.
  CHECK(tec::partial_view(plane, camera, opt).positions == view.positions);
  opt.seed = 10;
  CHECK(tec::partial_view(plane, camera, opt).positions != view.positions);
}

TEST_CASE("partial views of the bowl and cup see the inside from above, not the hidden parts") {
  tec::BowlParams<double> bp;
  bp.outer_surface = true;
  const tec::PointCloudd bowl = tec::bowl_cloud(bp);
  const auto g = tec::bowl_geometry(bp);
  tec::PartialViewOptions<double> opt;
  opt.noise_sigma = 0;
  std::vector<tec::Index> kept;
  // Straight above: the whole inside is visible, none of the outer sphere.
  const tec::PointCloudd top = tec::partial_view(bowl, Eigen::Vector3d(0, 0, 0.6), opt, &kept);
  int inner_seen = 0, outer_seen = 0;
  for (tec::Index i : kept) {
    const double d = (bowl.point(i) - Eigen::Vector3d(0, 0, g.center_z)).norm();
    if (std::abs(d - g.outer_radius) < 1e-9) ++outer_seen;
    if (std::abs(d - g.inner_radius) < 1e-9) ++inner_seen;
  }
  const tec::PointCloudd inside = tec::bowl_cloud(tec::BowlParams<double>{});
  CHECK(outer_seen == 0);
  // The lip's splats overhang the top ~3 mm of the inner wall (documented over-occlusion
  // within one surfel radius of an occluding edge): about one ring of the inside is lost.
  CHECK(inner_seen >= 0.94 * double(inside.size()));
  CHECK(inner_seen <= inside.size());
  // From the side, low: the far inside is hidden behind the near wall.
  const tec::PointCloudd side = tec::partial_view(bowl, Eigen::Vector3d(0.5, 0, 0.08), opt, &kept);
  int far_inside = 0;
  for (tec::Index i : kept) {
    const Eigen::Vector3d x = bowl.point(i);
    const double d = (x - Eigen::Vector3d(0, 0, g.center_z)).norm();
    if (std::abs(d - g.inner_radius) < 1e-9 && x.z() < 0.03) ++far_inside;
  }
  CHECK(far_inside == 0);
  CHECK(side.size() > 500);
  CHECK(side.size() < bowl.size() / 2);
}

TEST_CASE("the shapes and views work in float too") {
  tec::CupParams<float> cp;
  cp.outer_surface = true;
  cp.handle = true;
  const tec::PointCloudf cup = tec::cup_cloud(cp);
  const tec::PointCloudd cupd = tec::cup_cloud<double>();
  CHECK(cup.size() > cupd.size());  // the outside and the handle add points
  tec::PartialViewOptions<float> opt;
  opt.noise_sigma = 0.0f;
  const tec::PointCloudf view = tec::partial_view(cup, Eigen::Vector3f(0.2f, -0.15f, 0.35f), opt);
  CHECK(view.size() > 500);
  CHECK(view.size() < cup.size());
  CHECK(tec::bowl_cloud<float>().size() == tec::bowl_cloud<double>().size());
  CHECK(tec::plate_cloud<float>().size() == tec::plate_cloud<double>().size());
}
