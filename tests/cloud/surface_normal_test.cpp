// smoothed_normal: the cloud's normals averaged over a disc (biweight), oriented by a hint.

#include <tec/cloud/filters.hpp>
#include <tec/cloud/shapes.hpp>
#include <tec/cloud/surface_normal.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "support/allocation_counter.hpp"

namespace {

using tec::Index;

template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;

template <class S>
double angle_deg(const V3<S>& a, const V3<S>& b) {
  const double c = std::clamp(double(a.normalized().dot(b.normalized())), -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

// A flat 9 cm square at z = 0 on a 3 mm grid, normals ±z (every other one flipped).
template <class S>
tec::PointCloud<S> flipped_plane() {
  tec::PointCloud<S> c;
  const int n = 31;
  c.positions.resize(3, n * n);
  c.normals.resize(3, n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Index k = i * n + j;
      c.positions.col(k) = V3<S>(S(0.003) * S(i - n / 2), S(0.003) * S(j - n / 2), S(0));
      c.normals.col(k) = V3<S>(0, 0, (k % 2) ? S(-1) : S(1));
    }
  return c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEMPLATE_TEST_CASE("smoothed_normal recovers a plane's normal from normals of either sign, on the hint's side", "", float, double) {
  using S = TestType;
  const auto c = flipped_plane<S>();
  const tec::KdTree<S> tree(c);
  tec::Neighbors<S> nb;
  nb.reserve(256);
  for (const S sign : {S(1), S(-1)}) {
    const auto sn = tec::smoothed_normal(tree, c.normals, V3<S>(S(0.004), S(-0.002), S(0.001)), S(0.012), 256, nb, V3<S>(S(0.3), S(0), sign));
    REQUIRE(sn.ok);
    CHECK(sn.count > 40);
    CHECK(sn.normal.z() * sign == Approx(1).margin(1e-6));
    CHECK(sn.normal.norm() == Approx(1).margin(1e-6));
  }
}

TEST_CASE("smoothed_normal removes most of the depth noise from PCA normals on a bowl (the closed loop's use)") {
  // The shipped bowl (inner sphere R ≈ 82 mm) on a 3 mm grid, every point moved along its
  // normal by N(0, 0.8 mm) as a depth camera would; PCA normals of 20 neighbours as the
  // acquisition computes them; evaluated where the wall is within 60° of horizontal.
  const tec::BowlParams<double> bp{};
  const tec::PointCloudd exact = tec::bowl_cloud(bp, 0.003);
  REQUIRE(exact.has_normals());
  tec::PointCloudd noisy = exact;
  std::mt19937 rng(7);
  std::normal_distribution<double> depth(0.0, 0.0008);
  for (Index i = 0; i < noisy.size(); ++i) noisy.positions.col(i) += depth(rng) * exact.normals.col(i);
  noisy.normals.resize(3, 0);
  const tec::PointCloudd with_normals = tec::estimate_normals(noisy, 20, Eigen::Vector3d(0, 0, 1));
  const tec::KdTree<double> tree(with_normals);
  tec::Neighbors<double> nb;
  nb.reserve(256);
  std::vector<double> raw, smooth, first;
  for (Index i = 0; i < exact.size(); ++i) {
    const Eigen::Vector3d ne = exact.normals.col(i);
    if (ne.z() < std::cos(60.0 * 3.14159265358979323846 / 180)) continue;
    raw.push_back(angle_deg<double>(with_normals.normals.col(i), ne));
    const auto sn = tec::smoothed_normal(tree, with_normals.normals, Eigen::Vector3d(noisy.positions.col(i)), 0.012, 256, nb, ne);
    REQUIRE(sn.ok);
    smooth.push_back(angle_deg<double>(sn.normal, ne));
    const auto fo = tec::smoothed_normal(tree, with_normals.normals, Eigen::Vector3d(noisy.positions.col(i)), 0.012, 256, nb, ne, true);
    REQUIRE(fo.ok);
    first.push_back(angle_deg<double>(fo.normal, ne));
  }
  REQUIRE(raw.size() > 500);
  const double m_raw = median(raw), m_smooth = median(smooth);
  INFO("median angle to the exact normal: PCA(20) " << m_raw << " deg, smoothed over 12 mm " << m_smooth << " deg");
  CHECK(m_raw > 1.5);  // the noise is really there
  CHECK(m_smooth < 0.4 * m_raw);
  CHECK(m_smooth < 1.2);
  // The first-order fit on the same noise (it adds the slope's noise, and removes the
  // one-sided bias at the cloud's edge).
  const double m_first = median(first);
  INFO("first order " << m_first << " deg");
  CHECK(m_first < 1.2);
}

TEST_CASE("smoothed_normal's first-order fit reads the normal at the query where a hole makes the disc one-sided") {
  // The shipped bowl on a 3 mm grid with its exact normals and a 12 mm hole cut where the wall
  // tilts 45° (a hole in a camera's cloud). Beside the hole the plain mean is the normal at the
  // disc points' centroid, a few mm away on the 82 mm wall; the first-order fit is not.
  const tec::BowlParams<double> bp{};
  const tec::PointCloudd full = tec::bowl_cloud(bp, 0.003);
  REQUIRE(full.has_normals());
  Index centre = 0;
  double best = 1e9;
  for (Index i = 0; i < full.size(); ++i) {
    const double tilt = std::acos(std::clamp(full.normals(2, i), -1.0, 1.0)) * 180 / 3.14159265358979323846;
    const double score = std::abs(tilt - 45) + 1e3 * std::abs(full.positions(1, i)) + (full.positions(0, i) > 0 ? 0 : 1e3);
    if (score < best) best = score, centre = i;
  }
  const Eigen::Vector3d h = full.positions.col(centre);
  std::vector<Index> keep;
  for (Index i = 0; i < full.size(); ++i)
    if ((full.positions.col(i) - h).norm() > 0.006) keep.push_back(i);
  tec::PointCloudd c;
  c.positions.resize(3, Index(keep.size()));
  c.normals.resize(3, Index(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) {
    c.positions.col(Index(k)) = full.positions.col(keep[k]);
    c.normals.col(Index(k)) = full.normals.col(keep[k]);
  }
  const tec::KdTree<double> tree(c);
  tec::Neighbors<double> nb;
  nb.reserve(256);
  std::vector<double> plain_edge, fo_edge, plain_far, fo_far;
  for (Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.positions.col(i), ne = c.normals.col(i);
    const double d = (p - h).norm();
    if (ne.z() < std::cos(60.0 * 3.14159265358979323846 / 180) || d > 0.03) continue;
    const auto a = tec::smoothed_normal(tree, c.normals, p, 0.012, 256, nb, ne);
    const auto b = tec::smoothed_normal(tree, c.normals, p, 0.012, 256, nb, ne, true);
    REQUIRE(a.ok);
    REQUIRE(b.ok);
    (d < 0.01 ? plain_edge : plain_far).push_back(angle_deg<double>(a.normal, ne));
    (d < 0.01 ? fo_edge : fo_far).push_back(angle_deg<double>(b.normal, ne));
  }
  REQUIRE(plain_edge.size() > 10);
  REQUIRE(plain_far.size() > 50);
  const double me = median(plain_edge), fe = median(fo_edge), mf = median(plain_far), ff = median(fo_far);
  INFO("within 10 mm of the hole: plain " << me << " deg, first order " << fe << " deg; 10-30 mm: plain " << mf << ", first order " << ff);
  CHECK(me > 0.8);        // the one-sided disc's bias is really there (1.07° measured)
  CHECK(fe < 0.25 * me);  // and the first-order fit removes most of it
  CHECK(ff <= mf + 0.05);  // elsewhere it is no worse
}

TEST_CASE("smoothed_normal is continuous in the query point (biweight: points enter with weight 0)") {
  const tec::PointCloudd exact = tec::bowl_cloud(tec::BowlParams<double>{}, 0.003);
  const tec::KdTree<double> tree(exact);
  tec::Neighbors<double> nb;
  nb.reserve(256);
  const Eigen::Vector3d a = exact.positions.col(exact.size() / 3);
  const Eigen::Vector3d hint = exact.normals.col(exact.size() / 3);
  double worst = 0;
  Eigen::Vector3d prev = tec::smoothed_normal(tree, exact.normals, a, 0.012, 256, nb, hint).normal;
  for (int k = 1; k <= 300; ++k) {  // 3 mm in 10 µm steps
    const Eigen::Vector3d q = a + Eigen::Vector3d(1e-5 * k, 0.3e-5 * k, 0);
    const auto sn = tec::smoothed_normal(tree, exact.normals, q, 0.012, 256, nb, hint);
    REQUIRE(sn.ok);
    worst = std::max(worst, angle_deg<double>(sn.normal, prev));
    prev = sn.normal;
  }
  INFO("largest change per 10 µm step: " << worst << " deg");
  CHECK(worst < 0.02);
}

TEST_CASE("smoothed_normal with no point within r returns the hint, not ok") {
  const auto c = flipped_plane<double>();
  const tec::KdTree<double> tree(c);
  tec::Neighbors<double> nb;
  const auto far = tec::smoothed_normal(tree, c.normals, Eigen::Vector3d(0, 0, 1), 0.01, 64, nb, Eigen::Vector3d(0, 2, 0));
  CHECK_FALSE(far.ok);
  CHECK(far.count == 0);
  CHECK(far.normal.isApprox(Eigen::Vector3d::UnitY()));
  const auto zero_hint = tec::smoothed_normal(tree, c.normals, Eigen::Vector3d(0, 0, 1), 0.01, 64, nb);
  CHECK_FALSE(zero_hint.ok);
  CHECK(zero_hint.normal.isApprox(Eigen::Vector3d::UnitZ()));
}

TEST_CASE("smoothed_normal refuses bad input by name") {
  const auto c = flipped_plane<double>();
  const tec::KdTree<double> tree(c);
  tec::Neighbors<double> nb;
  const Eigen::Vector3d q(0, 0, 0);
  const Eigen::Matrix3Xd too_few = c.normals.leftCols(10);
  CHECK_THROWS_AS(tec::smoothed_normal(tree, too_few, q, 0.01, 64, nb), tec::InvalidArgument);
  CHECK_THROWS_WITH(tec::smoothed_normal(tree, too_few, q, 0.01, 64, nb), Catch::Contains("10 normals for 961 points"));
  CHECK_THROWS_WITH(tec::smoothed_normal(tree, c.normals, q, 0.0, 64, nb), Catch::Contains("radius"));
  CHECK_THROWS_AS(tec::smoothed_normal(tree, c.normals, q, std::nan(""), 64, nb), tec::InvalidArgument);
  CHECK_THROWS_WITH(tec::smoothed_normal(tree, c.normals, q, 0.01, 0, nb), Catch::Contains("max_count"));
  CHECK_THROWS_AS(tec::smoothed_normal(tree, c.normals, Eigen::Vector3d(std::nan(""), 0, 0), 0.01, 64, nb), tec::InvalidArgument);
}

TEST_CASE("smoothed_normal does not allocate once its neighbours are reserved") {
  const auto c = flipped_plane<double>();
  const tec::KdTree<double> tree(c);
  tec::Neighbors<double> nb;
  nb.reserve(256);
  const Eigen::Vector3d hint(0, 0, 1);
  double sum = 0;
  const long before = tec::test::allocation_count();
  for (int k = 0; k < 200; ++k) sum += tec::smoothed_normal(tree, c.normals, Eigen::Vector3d(1e-4 * k, 0, 0), 0.012, 256, nb, hint).normal.z();
  for (int k = 0; k < 200; ++k) sum += tec::smoothed_normal(tree, c.normals, Eigen::Vector3d(1e-4 * k, 0, 0), 0.012, 256, nb, hint, true).normal.z();
  CHECK(tec::test::allocation_count() - before == 0);
  CHECK(sum > 399);
}
