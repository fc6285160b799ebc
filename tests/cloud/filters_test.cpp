// Filters with PCL semantics: voxel grid, pass-through, statistical outlier removal,
// normal estimation, non-finite removal.

#include <tec/cloud/filters.hpp>

#include <catch2/catch.hpp>

#include "support/approx.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <vector>

namespace {

using tec::Index;
using tec::test::IsClose;
using U8x3 = Eigen::Matrix<std::uint8_t, 3, 1>;

template <class S>
using Cloud = tec::PointCloud<S>;
template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;

template <class S>
Cloud<S> from_points(const std::vector<std::array<double, 3>>& pts) {
  Cloud<S> c;
  c.positions.resize(3, static_cast<Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int d = 0; d < 3; ++d) c.positions(d, static_cast<Index>(i)) = static_cast<S>(pts[i][static_cast<std::size_t>(d)]);
  return c;
}

template <class S>
Cloud<S> random_cloud(Index n, unsigned seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  Cloud<S> c;
  c.positions.resize(3, n);
  for (Index i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) c.positions(d, i) = static_cast<S>(u(rng));
  return c;
}

// Adds colours, alphas, unit normals and one field with values derived from the index.
template <class S>
void decorate(Cloud<S>& c) {
  const Index n = c.size();
  c.colors.resize(3, n);
  c.alphas.resize(1, n);
  c.normals.resize(3, n);
  Eigen::Matrix<S, Eigen::Dynamic, 1> f(n);
  for (Index i = 0; i < n; ++i) {
    c.colors.col(i) << static_cast<std::uint8_t>(i % 256), static_cast<std::uint8_t>((3 * i) % 256),
        static_cast<std::uint8_t>((7 * i) % 256);
    c.alphas(i) = static_cast<std::uint8_t>((5 * i) % 256);
    c.normals.col(i) = V3<S>(S(1), static_cast<S>(i % 5), S(2)).normalized();
    f(i) = static_cast<S>(i);
  }
  c.set_field("heat", f);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
TEMPLATE_TEST_CASE("voxel_grid averages the points, colours, normals and fields of a voxel", "[cloud][filters]",
                   float, double) {
  using S = TestType;
  // Points 0 and 1 share voxel (0,0,0) with leaf 1; point 2 is alone in voxel (2,0,0).
  auto c = from_points<S>({{0.0, 0.0, 0.0}, {0.5, 0.25, 0.75}, {2.5, 0.5, 0.5}});
  c.colors.resize(3, 3);
  c.colors << 10, 11, 200,  //
      20, 20, 0,            //
      31, 30, 255;
  c.alphas.resize(1, 3);
  c.alphas << 254, 255, 7;
  c.normals.resize(3, 3);
  c.normals << 1, 0, 0,  //
      0, 1, 0,           //
      0, 0, 1;
  c.set_field("heat", Eigen::Matrix<S, Eigen::Dynamic, 1>((Eigen::Matrix<S, Eigen::Dynamic, 1>(3) << 1, 2, 9).finished()));

  const auto v = tec::voxel_grid(c, 1.0);
  REQUIRE(v.size() == 2);
  REQUIRE_NOTHROW(v.validate());
  CHECK_THAT(V3<S>(v.positions.col(0)), IsClose(V3<S>(S(0.25), S(0.125), S(0.375)), 1e-7));
  CHECK_THAT(V3<S>(v.positions.col(1)), IsClose(V3<S>(S(2.5), S(0.5), S(0.5)), 0.0));
  // (10+11)/2 = 10.5 -> 11, 20, (31+30)/2 = 30.5 -> 31; alpha 254.5 -> 255.
  CHECK(v.colors.col(0) == U8x3(11, 20, 31));
  CHECK(v.colors.col(1) == U8x3(200, 0, 255));
  CHECK(v.alphas(0) == 255);
  CHECK(v.alphas(1) == 7);
  const S r = std::sqrt(S(0.5));
  CHECK_THAT(V3<S>(v.normals.col(0)), IsClose(V3<S>(r, r, S(0)), 1e-6));
  CHECK_THAT(V3<S>(v.normals.col(1)), IsClose(V3<S>(S(0), S(0), S(1)), 0.0));
  REQUIRE(v.field("heat") != nullptr);
  CHECK(v.field("heat")->values(0) == Approx(1.5));
  CHECK(v.field("heat")->values(1) == Approx(9.0));

  const auto labels = tec::voxel_grid_labels(c, S(1));
  CHECK(labels.voxel_count == 2);
  CHECK(labels.labels == std::vector<Index>{0, 0, 1});
}

TEMPLATE_TEST_CASE("voxel_grid on a lattice: counts, centroids and deterministic order", "[cloud][filters]", float,
                   double) {
  using S = TestType;
  // 10×10×10 lattice with spacing 1, shuffled; leaf 2 -> 5×5×5 voxels of 8 points each.
  std::vector<std::array<double, 3>> pts;
  for (int x = 0; x < 10; ++x)
    for (int y = 0; y < 10; ++y)
      for (int z = 0; z < 10; ++z) pts.push_back({double(x), double(y), double(z)});
  std::mt19937 rng(5);
  std::shuffle(pts.begin(), pts.end(), rng);
  auto c = from_points<S>(pts);
  const auto v = tec::voxel_grid(c, 2.0);
  REQUIRE(v.size() == 125);
  // Ascending key: x fastest, then y, then z.
  Index j = 0;
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 5; ++x, ++j) {
        const V3<S> want(S(2 * x + 0.5), S(2 * y + 0.5), S(2 * z + 0.5));
        INFO("voxel " << j);
        CHECK_THAT(V3<S>(v.positions.col(j)), IsClose(want, 1e-6));
      }
  const auto labels = tec::voxel_grid_labels(c, S(2));
  std::vector<int> count(125, 0);
  for (Index l : labels.labels) ++count[static_cast<std::size_t>(l)];
  CHECK(std::all_of(count.begin(), count.end(), [](int k) { return k == 8; }));
  // The same points in another order give the same output.
  std::shuffle(pts.begin(), pts.end(), rng);
  CHECK(tec::voxel_grid(from_points<S>(pts), 2.0).positions.isApprox(v.positions));
  // Leaf larger than the extent: one voxel at the centroid.
  const auto one = tec::voxel_grid(c, 100.0);
  REQUIRE(one.size() == 1);
  CHECK_THAT(V3<S>(one.positions.col(0)), IsClose(V3<S>::Constant(S(4.5)), 1e-5));
}

TEST_CASE("voxel_grid matches a brute-force voxel map on a random cloud", "[cloud][filters]") {
  auto c = random_cloud<double>(5000, 17, 0.1);
  decorate(c);
  const double leaf = 0.013;
  const Eigen::Vector3d lo = c.positions.rowwise().minCoeff();
  std::map<std::tuple<long, long, long>, std::vector<Index>> voxels;  // key order (z, y, x)
  for (Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d q = ((c.positions.col(i) - lo) / leaf).array().floor();
    voxels[{long(q.z()), long(q.y()), long(q.x())}].push_back(i);
  }
  const auto v = tec::voxel_grid(c, leaf);
  REQUIRE(v.size() == static_cast<Index>(voxels.size()));
  REQUIRE_NOTHROW(v.validate());
  Index j = 0;
  for (const auto& [key, members] : voxels) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    double heat = 0;
    Eigen::Vector3d red_etc = Eigen::Vector3d::Zero();
    for (Index i : members) {
      centroid += c.positions.col(i);
      heat += c.field("heat")->values(i);
      red_etc += c.colors.col(i).cast<double>();
    }
    const double m = static_cast<double>(members.size());
    INFO("voxel " << j);
    CHECK_THAT(Eigen::Vector3d(v.positions.col(j)), IsClose(Eigen::Vector3d(centroid / m), 1e-12));
    CHECK(v.field("heat")->values(j) == Approx(heat / m));
    for (int d = 0; d < 3; ++d) CHECK(int(v.colors(d, j)) == int(std::floor(red_etc(d) / m + 0.5)));
    CHECK(v.normals.col(j).norm() == Approx(1.0));
    ++j;
  }
}

TEST_CASE("voxel_grid drops non-finite points and rejects bad leaf sizes", "[cloud][filters]") {
  auto c = from_points<double>({{0, 0, 0}, {0.1, 0.1, 0.1}, {5, 5, 5}});
  c.positions(1, 1) = std::numeric_limits<double>::quiet_NaN();
  const auto labels = tec::voxel_grid_labels(c, 1.0);
  CHECK(labels.labels == std::vector<Index>{0, -1, 1});
  CHECK(tec::voxel_grid(c, 1.0).size() == 2);
  CHECK(tec::voxel_grid(tec::PointCloudd{}, 1.0).empty());

  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
    CHECK_THROWS_AS(tec::voxel_grid(c, bad), tec::InvalidArgument);
  // A tiny leaf for the extent would overflow the integer voxel indices.
  auto huge = from_points<double>({{-1e6, -1e6, -1e6}, {1e6, 1e6, 1e6}});
  CHECK_THROWS_WITH(tec::voxel_grid(huge, 1e-9), Catch::Contains("overflow"));
  CHECK_NOTHROW(tec::voxel_grid(huge, 10.0));  // 2e5 cells per axis, 8e15 in all: fine
}

TEST_CASE("voxel_grid in float keeps centroids accurate far from the origin", "[cloud][filters]") {
  // Points 1 km from the origin, leaf 3 mm: offsets accumulate from the voxel's first point.
  auto c = from_points<float>({{1000.0, 1000.0, 1000.0}, {1000.001, 1000.0, 1000.0}});
  const auto v = tec::voxel_grid(c, 0.003f);
  REQUIRE(v.size() == 1);
  const float want = (c.positions(0, 0) + c.positions(0, 1)) / 2;  // exact midpoint representable or nearby
  CHECK(std::abs(v.positions(0, 0) - want) <= 1e-4f);
}

// ---------------------------------------------------------------------------------------------
TEMPLATE_TEST_CASE("pass_through keeps the inclusive range or its complement", "[cloud][filters]", float, double) {
  using S = TestType;
  auto c = from_points<S>({{0, 0, 0.0}, {0, 0, 0.5}, {0, 0, 1.0}, {0, 0, 1.5}, {0, 0, 0.75}, {0, 0, 0.7}});
  c.positions(0, 5) = std::numeric_limits<S>::quiet_NaN();  // dropped in both modes
  decorate(c);
  CHECK(tec::pass_through_indices(c, tec::Axis::z, 0.5, 1.0) == std::vector<Index>{1, 2, 4});
  CHECK(tec::pass_through_indices(c, tec::Axis::z, 0.5, 1.0, true) == std::vector<Index>{0, 3});
  CHECK(tec::pass_through_indices(c, 2, 0.5, 0.5) == std::vector<Index>{1});
  CHECK(tec::pass_through_indices(c, tec::Axis::x, -std::numeric_limits<S>::infinity(),
                                  std::numeric_limits<S>::infinity()) == std::vector<Index>{0, 1, 2, 3, 4});
  const auto out = tec::pass_through(c, tec::Axis::z, 0.5, 1.0);
  REQUIRE(out.size() == 3);
  REQUIRE_NOTHROW(out.validate());
  CHECK(out.colors.col(2) == c.colors.col(4));
  CHECK(out.alphas(1) == c.alphas(2));
  CHECK(out.normals.col(2) == c.normals.col(4));
  CHECK(out.field("heat")->values(2) == S(4));
  CHECK(tec::pass_through(c, 1, 1.0, 2.0).empty());

  CHECK_THROWS_AS(tec::pass_through(c, tec::Axis::z, 1.0, 0.5), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::pass_through(c, tec::Axis::z, std::numeric_limits<S>::quiet_NaN(), 1.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::pass_through(c, 3, 0.0, 1.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::pass_through(c, -1, 0.0, 1.0), tec::InvalidArgument);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("statistical_outlier_removal removes planted outliers and keeps the plane", "[cloud][filters]") {
  // 30 × 30 plane with 1 cm spacing and small jitter, plus 10 isolated outliers 0.3-0.5 m away.
  std::mt19937 rng(3);
  std::normal_distribution<double> jitter(0.0, 1e-4);
  std::vector<std::array<double, 3>> pts;
  for (int x = 0; x < 30; ++x)
    for (int y = 0; y < 30; ++y) pts.push_back({0.01 * x + jitter(rng), 0.01 * y + jitter(rng), jitter(rng)});
  const Index plane = static_cast<Index>(pts.size());
  for (int o = 0; o < 10; ++o)
    pts.push_back({0.05 * o - 0.1, 0.6 - 0.08 * o, (o % 2 ? 1 : -1) * (0.3 + 0.02 * o)});
  // Interleave: put the outliers at random places in the order, and track them.
  std::vector<Index> order(pts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Index>(i);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::array<double, 3>> shuffled;
  std::vector<Index> expected_kept;
  for (std::size_t i = 0; i < order.size(); ++i) {
    shuffled.push_back(pts[static_cast<std::size_t>(order[i])]);
    if (order[i] < plane) expected_kept.push_back(static_cast<Index>(i));
  }
  auto c = from_points<double>(shuffled);
  decorate(c);

  std::vector<Index> kept;
  const auto out = tec::statistical_outlier_removal(c, 8, 1.0, &kept);
  CHECK(kept == expected_kept);
  REQUIRE(out.size() == plane);
  CHECK(out.colors.col(5) == c.colors.col(kept[5]));
  CHECK(out.field("heat")->values(7) == c.field("heat")->values(kept[7]));

  // Without the outliers, a generous threshold keeps the whole clean plane; a tighter one
  // removes only border points (their neighbourhoods are one-sided, so d̄ is larger).
  const auto clean = tec::pass_through(c, tec::Axis::z, -0.01, 0.01);
  REQUIRE(clean.size() == plane);
  CHECK(tec::statistical_outlier_removal(clean, 8, 10.0).size() == plane);
  const auto tight = tec::statistical_outlier_removal_indices(clean, 8, 1.0);
  CHECK(static_cast<Index>(tight.size()) < plane);
  std::vector<bool> is_kept(static_cast<std::size_t>(plane), false);
  for (Index i : tight) is_kept[static_cast<std::size_t>(i)] = true;
  for (Index i = 0; i < plane; ++i) {
    const double x = clean.positions(0, i) / 0.01, y = clean.positions(1, i) / 0.01;
    const bool border = x < 0.5 || x > 28.5 || y < 0.5 || y > 28.5;
    if (!border) CHECK(is_kept[static_cast<std::size_t>(i)]);
  }
}

TEST_CASE("statistical_outlier_removal follows PCL's rule exactly (brute force)", "[cloud][filters]") {
  auto c = random_cloud<double>(300, 23);
  c.positions(2, 10) = std::numeric_limits<double>::infinity();  // dropped
  const Index k = 6;
  const double m = 0.5;
  std::vector<Index> finite;
  for (Index i = 0; i < c.size(); ++i)
    if (i != 10) finite.push_back(i);
  std::vector<double> dbar;
  for (Index i : finite) {
    std::vector<double> d;
    for (Index j : finite)
      if (j != i) d.push_back((c.positions.col(i) - c.positions.col(j)).norm());
    std::sort(d.begin(), d.end());
    double s = 0;
    for (Index t = 0; t < k; ++t) s += d[static_cast<std::size_t>(t)];
    dbar.push_back(s / k);
  }
  double mean = 0;
  for (double d : dbar) mean += d;
  mean /= static_cast<double>(dbar.size());
  double var = 0;
  for (double d : dbar) var += (d - mean) * (d - mean);
  var /= static_cast<double>(dbar.size() - 1);
  const double threshold = mean + m * std::sqrt(var);
  std::vector<Index> want;
  for (std::size_t t = 0; t < finite.size(); ++t)
    if (dbar[t] <= threshold) want.push_back(finite[t]);
  REQUIRE(want.size() < finite.size());  // the rule removes something here
  CHECK(tec::statistical_outlier_removal_indices(c, k, m) == want);

  // k larger than the cloud: all other points; tiny clouds are returned whole.
  CHECK_NOTHROW(tec::statistical_outlier_removal(random_cloud<double>(5, 1), 50, 1.0));
  CHECK(tec::statistical_outlier_removal(random_cloud<double>(1, 1), 5, 1.0).size() == 1);
  CHECK(tec::statistical_outlier_removal(tec::PointCloudd{}, 5, 1.0).empty());
  CHECK_THROWS_AS(tec::statistical_outlier_removal(c, 0, 1.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::statistical_outlier_removal(c, 5, std::numeric_limits<double>::quiet_NaN()),
                  tec::InvalidArgument);
  CHECK_THROWS_AS(tec::statistical_outlier_removal(c, 5, std::numeric_limits<double>::infinity()),
                  tec::InvalidArgument);
}

// ---------------------------------------------------------------------------------------------
TEMPLATE_TEST_CASE("estimate_normals on a tilted plane, oriented towards the viewpoint", "[cloud][filters]", float,
                   double) {
  using S = TestType;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::array<double, 3>> pts;
  for (int i = 0; i < 600; ++i) {
    const double x = u(rng), y = u(rng);
    pts.push_back({x, y, 0.1 * x + 0.2 * y + 1.0});
  }
  auto c = from_points<S>(pts);
  decorate(c);  // existing normals get replaced, other attributes kept
  const V3<S> up = V3<S>(S(-0.1), S(-0.2), S(1)).normalized();

  const auto above = tec::estimate_normals(c, 10, V3<S>(S(0), S(0), S(10)));
  REQUIRE(above.has_normals());
  CHECK(above.colors == c.colors);
  CHECK(above.field("heat")->values == c.field("heat")->values);
  for (Index i = 0; i < above.size(); ++i) {
    INFO("point " << i);
    CHECK_THAT(V3<S>(above.normals.col(i)), IsClose(up, 1e-4));
  }
  // Default viewpoint = origin, which lies below this plane: normals point down.
  const auto towards_origin = tec::estimate_normals(c, 10);
  for (Index i = 0; i < c.size(); ++i) CHECK_THAT(V3<S>(towards_origin.normals.col(i)), IsClose(V3<S>(-up), 1e-4));
  // No viewpoint: unit normals along ±up.
  const auto unoriented = tec::estimate_normals(c, 10, std::nullopt);
  for (Index i = 0; i < c.size(); ++i) CHECK(std::abs(unoriented.normals.col(i).dot(up)) == Approx(1.0).epsilon(1e-4));
  // Curvature (surface variation) of a plane is ~0.
  Eigen::Matrix<S, Eigen::Dynamic, 1> curvature;
  (void)tec::estimate_normals(tec::KdTree<S>(c), 10, std::nullopt, &curvature);
  REQUIRE(curvature.size() == c.size());
  CHECK(curvature.maxCoeff() < S(1e-4));
}

TEMPLATE_TEST_CASE("estimate_normals on a sphere point radially, towards the viewpoint", "[cloud][filters]", float,
                   double) {
  using S = TestType;
  std::mt19937 rng(12);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::array<double, 3>> pts;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d p(g(rng), g(rng), g(rng));
    p = 0.5 * p.normalized() + Eigen::Vector3d(0.1, 0.2, 0.3);
    pts.push_back({p.x(), p.y(), p.z()});
  }
  const auto c = from_points<S>(pts);
  const V3<S> centre(S(0.1), S(0.2), S(0.3));
  // Viewpoint at the centre: every normal points inwards.
  const auto inwards = tec::estimate_normals(c, 12, centre);
  Eigen::Matrix<S, Eigen::Dynamic, 1> curvature;
  const auto outwards = tec::estimate_normals(tec::KdTree<S>(c), 12, V3<S>(centre * S(100)), &curvature);
  S worst_in = 1, worst_curv = 0, mean_in = 0;
  Index outward_count = 0;
  for (Index i = 0; i < c.size(); ++i) {
    const V3<S> radial = (c.positions.col(i) - centre).normalized();
    worst_in = std::min(worst_in, -inwards.normals.col(i).dot(radial));
    mean_in += -inwards.normals.col(i).dot(radial) / static_cast<S>(c.size());
    if (outwards.col(i).dot(radial) > 0) ++outward_count;
    worst_curv = std::max(worst_curv, curvature(i));
  }
  CHECK(worst_in > S(0.99));    // every normal within 8 degrees of the radial direction, oriented
  CHECK(mean_in > S(0.9995));  // and on average within 1.8 degrees
  CHECK(worst_curv < S(0.05));
  // A far viewpoint in the direction (10, 20, 30)·100: points facing it get outward normals.
  CHECK(outward_count > c.size() / 3);
  CHECK(outward_count < c.size());
}

TEST_CASE("estimate_normals rejects bad parameters and non-finite points", "[cloud][filters]") {
  auto c = random_cloud<double>(20, 2);
  CHECK_THROWS_AS(tec::estimate_normals(c, 2), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::estimate_normals(random_cloud<double>(2, 2), 5), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::estimate_normals(c, 5, Eigen::Vector3d(std::nan(""), 0, 0)), tec::InvalidArgument);
  c.positions(0, 4) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(tec::estimate_normals(c, 5), Catch::Contains("point 4"));
}

// ---------------------------------------------------------------------------------------------
TEMPLATE_TEST_CASE("remove_non_finite drops NaN/inf points, counts them, keeps attributes", "[cloud][filters]", float,
                   double) {
  using S = TestType;
  auto c = random_cloud<S>(8, 4);
  decorate(c);
  c.positions(0, 1) = std::numeric_limits<S>::quiet_NaN();
  c.positions(2, 5) = -std::numeric_limits<S>::infinity();
  c.normals(0, 2) = std::numeric_limits<S>::quiet_NaN();  // normals are not inspected
  Index dropped = -1;
  const auto out = tec::remove_non_finite(c, &dropped);
  CHECK(dropped == 2);
  CHECK(tec::finite_indices(c) == std::vector<Index>{0, 2, 3, 4, 6, 7});
  REQUIRE(out.size() == 6);
  CHECK(out.positions.allFinite());
  CHECK(out.colors.col(4) == c.colors.col(6));
  CHECK(out.field("heat")->values(4) == S(6));
  CHECK(tec::remove_non_finite(tec::PointCloud<S>{}).empty());
}

TEST_CASE("average_by_label averages user groups and rejects bad labels", "[cloud][filters]") {
  auto c = from_points<double>({{0, 0, 0}, {1, 0, 0}, {5, 5, 5}, {0, 2, 0}});
  decorate(c);
  const tec::VoxelLabels groups{{1, 1, -1, 0}, 2};
  const auto out = tec::average_by_label(c, groups);
  REQUIRE(out.size() == 2);
  CHECK_THAT(Eigen::Vector3d(out.positions.col(0)), IsClose(Eigen::Vector3d(0, 2, 0), 0.0));
  CHECK_THAT(Eigen::Vector3d(out.positions.col(1)), IsClose(Eigen::Vector3d(0.5, 0, 0), 1e-15));
  CHECK(out.field("heat")->values(1) == Approx(0.5));
  // voxel_grid is average_by_label of voxel_grid_labels.
  auto r = random_cloud<double>(2000, 77, 0.05);
  decorate(r);
  const auto direct = tec::voxel_grid(r, 0.01);
  const auto via = tec::average_by_label(r, tec::voxel_grid_labels(r, 0.01));
  CHECK(direct.positions == via.positions);
  CHECK(direct.colors == via.colors);
  CHECK(direct.normals == via.normals);
  CHECK(direct.fields[0].values == via.fields[0].values);

  CHECK_THROWS_AS(tec::average_by_label(c, tec::VoxelLabels{{0, 0, 0}, 1}), tec::InvalidArgument);      // count
  CHECK_THROWS_AS(tec::average_by_label(c, tec::VoxelLabels{{0, 0, 2, 0}, 2}), tec::InvalidArgument);   // range
  CHECK_THROWS_AS(tec::average_by_label(c, tec::VoxelLabels{{0, 0, 0, 0}, 2}), tec::InvalidArgument);   // empty group
  CHECK_THROWS_AS(tec::average_by_label(c, tec::VoxelLabels{{0, -2, 0, 0}, 1}), tec::InvalidArgument);  // below -1
}
