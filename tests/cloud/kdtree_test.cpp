// tec::KdTree against brute force: random clouds, tied distances (grids, duplicates),
// boundaries (k > n, r = 0, far queries), copies, threads, and allocation-free reuse.

#include <tec/cloud/checks.hpp>
#include <tec/cloud/kdtree.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "support/allocation_counter.hpp"

namespace {

using tec::Index;

template <class Scalar>
using Positions = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;

template <class Scalar>
Positions<Scalar> random_cloud(Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Positions<Scalar> p(3, n);
  for (Index i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) p(d, i) = static_cast<Scalar>(u(rng));
  return p;
}

// Integer grid (spacing `step`) m × m × m, points in a shuffled order, each repeated `copies` times.
template <class Scalar>
Positions<Scalar> grid_cloud(int m, Scalar step, int copies, unsigned seed) {
  std::vector<Eigen::Matrix<Scalar, 3, 1>> pts;
  for (int x = 0; x < m; ++x)
    for (int y = 0; y < m; ++y)
      for (int z = 0; z < m; ++z)
        for (int c = 0; c < copies; ++c)
          pts.emplace_back(static_cast<Scalar>(x) * step, static_cast<Scalar>(y) * step, static_cast<Scalar>(z) * step);
  std::mt19937 rng(seed);
  std::shuffle(pts.begin(), pts.end(), rng);
  Positions<Scalar> p(3, static_cast<Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) p.col(static_cast<Index>(i)) = pts[i];
  return p;
}

template <class Scalar>
struct Hit {
  Scalar d2;
  Index index;
  bool operator<(const Hit& o) const { return d2 < o.d2 || (d2 == o.d2 && index < o.index); }
};

// All points sorted by (d², index); d² summed left to right as the tree documents.
template <class Scalar>
std::vector<Hit<Scalar>> brute_sorted(const Positions<Scalar>& p, const Eigen::Matrix<Scalar, 3, 1>& q) {
  std::vector<Hit<Scalar>> all;
  for (Index i = 0; i < p.cols(); ++i) {
    const Scalar dx = p(0, i) - q(0), dy = p(1, i) - q(1), dz = p(2, i) - q(2);
    all.push_back({dx * dx + dy * dy + dz * dz, i});
  }
  std::sort(all.begin(), all.end());
  return all;
}

template <class Scalar>
std::vector<Hit<Scalar>> brute_knn(const Positions<Scalar>& p, const Eigen::Matrix<Scalar, 3, 1>& q, Index k) {
  auto all = brute_sorted(p, q);
  all.resize(static_cast<std::size_t>(std::min<Index>(k, p.cols())));
  return all;
}

template <class Scalar>
std::vector<Hit<Scalar>> brute_radius(const Positions<Scalar>& p, const Eigen::Matrix<Scalar, 3, 1>& q, Scalar r,
                                      Index max_count) {
  std::vector<Hit<Scalar>> in;
  for (const auto& h : brute_sorted(p, q))
    if (h.d2 <= r * r && static_cast<Index>(in.size()) < max_count) in.push_back(h);
  return in;
}

template <class Scalar>
std::vector<Hit<Scalar>> brute_hybrid(const Positions<Scalar>& p, const Eigen::Matrix<Scalar, 3, 1>& q, Scalar r,
                                      Index max_count, Index min_count) {
  auto in = brute_radius(p, q, r, max_count);
  if (static_cast<Index>(in.size()) < min_count) return brute_knn(p, q, min_count);
  return in;
}

template <class Scalar>
bool same(const tec::Neighbors<Scalar>& got, const std::vector<Hit<Scalar>>& want) {
  if (got.size() != static_cast<Index>(want.size()) || got.sq_distances.size() != want.size()) return false;
  for (std::size_t j = 0; j < want.size(); ++j)
    if (got.indices[j] != want[j].index || got.sq_distances[j] != want[j].d2) return false;
  return true;
}

template <class Scalar>
std::vector<Eigen::Matrix<Scalar, 3, 1>> queries_for(const Positions<Scalar>& p, unsigned seed, int count) {
  std::mt19937 rng(seed * 7919u + 1u);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  std::uniform_int_distribution<Index> pick(0, p.cols() - 1);
  std::vector<Eigen::Matrix<Scalar, 3, 1>> qs;
  for (int i = 0; i < count; ++i) {
    if (i % 3 == 0)
      qs.push_back(p.col(pick(rng)));  // exactly on a point
    else
      qs.emplace_back(static_cast<Scalar>(u(rng)), static_cast<Scalar>(u(rng)), static_cast<Scalar>(u(rng)));
  }
  qs.emplace_back(Scalar(50), Scalar(-40), Scalar(30));  // far away
  return qs;
}

}  // namespace

TEMPLATE_TEST_CASE("KdTree knn matches brute force on random clouds", "[cloud][kdtree]", float, double) {
  using S = TestType;
  tec::Neighbors<S> nb;
  for (unsigned seed : {1u, 2u, 3u})
    for (Index n : {Index(1), Index(7), Index(100), Index(1500)})
      for (Index leaf : {Index(1), Index(10)}) {
        const auto p = random_cloud<S>(n, seed);
        const tec::KdTree<S> tree(p, leaf);
        REQUIRE(tree.size() == n);
        for (const auto& q : queries_for(p, seed, 20))
          for (Index k : {Index(0), Index(1), Index(5), Index(30), n, n + 5}) {
            tree.knn(q, k, nb);
            INFO("seed " << seed << " n " << n << " leaf " << leaf << " k " << k << " q " << q.transpose());
            REQUIRE(nb.size() == std::min(k, n));
            REQUIRE(same(nb, brute_knn(p, q, k)));
          }
      }
}

TEMPLATE_TEST_CASE("KdTree radius and hybrid match brute force on random clouds", "[cloud][kdtree]", float, double) {
  using S = TestType;
  tec::Neighbors<S> nb;
  for (unsigned seed : {4u, 5u})
    for (Index n : {Index(3), Index(200), Index(1500)}) {
      const auto p = random_cloud<S>(n, seed);
      const tec::KdTree<S> tree(p);
      for (const auto& q : queries_for(p, seed, 15))
        for (S r : {S(0), S(0.05), S(0.2), S(0.7), S(5)})
          for (Index cap : {Index(0), Index(1), Index(8), Index(500), n + 10}) {
            INFO("seed " << seed << " n " << n << " r " << r << " cap " << cap << " q " << q.transpose());
            tree.radius(q, r, cap, nb);
            REQUIRE(same(nb, brute_radius(p, q, r, cap)));
            for (Index min_count : {Index(0), Index(1), Index(20)}) {
              if (min_count > cap) continue;
              tree.hybrid(q, r, cap, min_count, nb);
              REQUIRE(same(nb, brute_hybrid(p, q, r, cap, min_count)));
            }
          }
    }
}

TEMPLATE_TEST_CASE("KdTree keeps the smallest indices among tied distances", "[cloud][kdtree]", float, double) {
  using S = TestType;
  tec::Neighbors<S> nb;
  // 5×5×5 grid with spacing 0.5 (exact in binary), every point twice, shuffled: ties everywhere.
  for (unsigned seed : {11u, 12u})
    for (Index leaf : {Index(1), Index(3), Index(10)}) {
      const auto p = grid_cloud<S>(5, S(0.5), 2, seed);
      const tec::KdTree<S> tree(p, leaf);
      std::vector<Eigen::Matrix<S, 3, 1>> qs;
      for (Index i = 0; i < p.cols(); i += 17) qs.push_back(p.col(i));  // on grid points
      qs.emplace_back(S(1.25), S(1.25), S(1.25));                       // cell centres: 8 tied corners
      qs.emplace_back(S(1.0), S(0.75), S(1.25));
      qs.emplace_back(S(0), S(0), S(0));
      for (const auto& q : qs) {
        for (Index k : {Index(1), Index(2), Index(3), Index(5), Index(7), Index(9), Index(13), Index(27), Index(40)}) {
          INFO("leaf " << leaf << " k " << k << " q " << q.transpose());
          tree.knn(q, k, nb);
          REQUIRE(same(nb, brute_knn(p, q, k)));
        }
        // Radii exactly on grid distances (inclusive boundary) with caps cutting ties.
        for (S r : {S(0), S(0.5), S(1), S(1.5)})
          for (Index cap : {Index(1), Index(3), Index(6), Index(25), Index(1000)}) {
            INFO("leaf " << leaf << " r " << r << " cap " << cap << " q " << q.transpose());
            tree.radius(q, r, cap, nb);
            REQUIRE(same(nb, brute_radius(p, q, r, cap)));
            tree.hybrid(q, r, cap, std::min<Index>(cap, 4), nb);
            REQUIRE(same(nb, brute_hybrid(p, q, r, cap, std::min<Index>(cap, 4))));
          }
      }
    }
}

TEMPLATE_TEST_CASE("KdTree exact on a deep tree over a lattice with inexact spacing", "[cloud][kdtree]", float,
                   double) {
  using S = TestType;
  // 40^3 lattice, spacing 0.1 (not representable: ties come out of rounding), leaf size 1, so
  // the tree is ~16 levels deep and nanoflann's incremental bounds round many times.
  const auto p = grid_cloud<S>(40, S(0.1), 1, 7);
  const tec::KdTree<S> tree(p, 1);
  tec::Neighbors<S> nb;
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> cell(0, 39);
  for (int t = 0; t < 30; ++t) {
    Eigen::Matrix<S, 3, 1> q(static_cast<S>(cell(rng)) * S(0.1), static_cast<S>(cell(rng)) * S(0.1),
                             static_cast<S>(cell(rng)) * S(0.1));
    if (t % 2) q += Eigen::Matrix<S, 3, 1>::Constant(S(0.05));  // cell centre
    const auto all = brute_sorted(p, q);  // once per query: 64k points
    for (Index k : {Index(7), Index(19), Index(33)}) {
      INFO("q " << q.transpose() << " k " << k);
      tree.knn(q, k, nb);
      REQUIRE(same(nb, std::vector<Hit<S>>(all.begin(), all.begin() + k)));
    }
    for (S r : {S(0.1), S(0.2)}) {
      INFO("q " << q.transpose() << " r " << r);
      std::vector<Hit<S>> in;
      for (const auto& h : all)
        if (h.d2 <= r * r) in.push_back(h);
      REQUIRE(!in.empty());  // at least q's own lattice point (or the cell's corners at r = 0.2)
      tree.radius(q, r, 1000, nb);
      REQUIRE(same(nb, in));
      const auto cap = std::min<std::size_t>(in.size(), 5);
      tree.radius(q, r, static_cast<Index>(cap), nb);
      REQUIRE(same(nb, std::vector<Hit<S>>(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(cap))));
    }
  }
}

TEMPLATE_TEST_CASE("KdTree boundary cases: r = 0, duplicates, far queries, k > n", "[cloud][kdtree]", float, double) {
  using S = TestType;
  Positions<S> p(3, 6);
  p << 0, 1, 0, 0, 1, 0,  //
      0, 0, 1, 0, 0, 0,   //
      0, 0, 0, 1, 0, 0;   // points 0 and 5 coincide, 1 and 4 coincide
  const tec::KdTree<S> tree(p);
  tec::Neighbors<S> nb;

  tree.radius(p.col(5), S(0), 10, nb);  // r = 0 finds exactly the coincident points
  REQUIRE(nb.indices == std::vector<Index>{0, 5});
  REQUIRE(nb.sq_distances == std::vector<S>{S(0), S(0)});
  tree.radius(p.col(1), S(0), 1, nb);
  REQUIRE(nb.indices == std::vector<Index>{1});

  tree.radius(Eigen::Matrix<S, 3, 1>(S(0.5), S(0.5), S(0.5)), S(0), 10, nb);
  REQUIRE(nb.empty());

  tree.radius(p.col(0), S(1), 10, nb);  // inclusive: distance exactly 1
  REQUIRE(nb.indices == std::vector<Index>{0, 5, 1, 2, 3, 4});

  const Eigen::Matrix<S, 3, 1> far(S(1e4), S(-1e4), S(1e4));
  tree.knn(far, 100, nb);  // k > n
  REQUIRE(nb.size() == 6);
  REQUIRE(same(nb, brute_knn(p, far, 100)));
  tree.radius(far, S(1), 100, nb);
  REQUIRE(nb.empty());
  tree.hybrid(far, S(1), 500, 3, nb);  // falls back to the 3 nearest
  REQUIRE(same(nb, brute_knn(p, far, 3)));
  tree.hybrid(p.col(0), S(1), 500, 3, nb);  // radius gives 6 >= 3: no fallback
  REQUIRE(nb.size() == 6);
  tree.hybrid(p.col(0), S(1), 2, 2, nb);  // capped at max_count
  REQUIRE(nb.indices == std::vector<Index>{0, 5});
  tree.knn(far, 0, nb);
  REQUIRE(nb.empty());

  // Single point tree.
  const tec::KdTree<S> one(Positions<S>(Eigen::Matrix<S, 3, 1>(S(1), S(2), S(3))));
  one.knn(far, 5, nb);
  REQUIRE(nb.indices == std::vector<Index>{0});
}

TEMPLATE_TEST_CASE("KdTree rejects bad input and bad query parameters", "[cloud][kdtree]", float, double) {
  using S = TestType;
  CHECK_THROWS_AS(tec::KdTree<S>(Positions<S>(3, 0)), tec::InvalidArgument);
  Positions<S> p = random_cloud<S>(10, 1);
  p(1, 7) = std::numeric_limits<S>::quiet_NaN();
  CHECK_THROWS_WITH(tec::KdTree<S>(p), Catch::Contains("point 7"));
  p(1, 7) = std::numeric_limits<S>::infinity();
  CHECK_THROWS_AS(tec::KdTree<S>(p), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::KdTree<S>(random_cloud<S>(10, 1), 0), tec::InvalidArgument);

  const tec::KdTree<S> tree(random_cloud<S>(10, 1));
  tec::Neighbors<S> nb;
  const Eigen::Matrix<S, 3, 1> q = Eigen::Matrix<S, 3, 1>::Zero();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  CHECK_THROWS_AS(tree.knn(q, -1, nb), tec::InvalidArgument);
  CHECK_THROWS_AS(tree.radius(q, S(-1), 5, nb), tec::InvalidArgument);
  CHECK_THROWS_AS(tree.radius(q, nan, 5, nb), tec::InvalidArgument);
  CHECK_THROWS_AS(tree.radius(q, S(1), -1, nb), tec::InvalidArgument);
  CHECK_THROWS_AS(tree.hybrid(q, S(1), 5, 6, nb), tec::InvalidArgument);
  CHECK_THROWS_AS(tree.hybrid(q, S(1), 5, -1, nb), tec::InvalidArgument);
  CHECK_THROWS_AS(tree.knn(Eigen::Matrix<S, 3, 1>(nan, S(0), S(0)), 3, nb), tec::InvalidArgument);
  // An infinite radius is allowed: the max_count nearest.
  tree.radius(q, std::numeric_limits<S>::infinity(), 4, nb);
  CHECK(nb.size() == 4);
}

TEST_CASE("KdTree from a PointCloud, copies and moves are independent of the source", "[cloud][kdtree]") {
  tec::PointCloudd cloud;
  cloud.positions = random_cloud<double>(300, 9);
  tec::KdTree tree0(cloud);  // CTAD from the cloud
  static_assert(std::is_same_v<decltype(tree0), tec::KdTree<double>>);
  const Eigen::Vector3d q(0.1, -0.2, 0.3);
  const auto want = brute_knn(cloud.positions, q, 12);
  tec::Neighborsd nb;

  auto* copy = new tec::KdTree<double>(tree0);
  tec::KdTree<double> moved(std::move(tree0));
  CHECK(tree0.size() == 0);  // moved-from: empty, queries return nothing
  tree0.knn(q, 3, nb);
  CHECK(nb.empty());
  moved.knn(q, 12, nb);
  CHECK(same(nb, want));
  tec::KdTree<double> assigned(random_cloud<double>(5, 1));
  assigned = *copy;
  delete copy;  // the assigned copy must not depend on the deleted object
  assigned.knn(q, 12, nb);
  CHECK(same(nb, want));
  CHECK(assigned.positions() == cloud.positions);

  tec::KdTree deduced(Positions<float>(random_cloud<float>(4, 2)));  // CTAD from positions
  static_assert(std::is_same_v<decltype(deduced), tec::KdTree<float>>);
}

TEST_CASE("KdTree const queries are safe from several threads", "[cloud][kdtree]") {
  const auto p = random_cloud<double>(4000, 21);
  const tec::KdTree<double> tree(p);
  const auto qs = queries_for(p, 21, 300);
  std::vector<std::vector<Index>> expected(qs.size());
  {
    tec::Neighborsd nb;
    for (std::size_t i = 0; i < qs.size(); ++i) {
      tree.hybrid(qs[i], 0.15, 60, 10, nb);
      expected[i] = nb.indices;
    }
  }
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      tec::Neighborsd nb;
      for (int rep = 0; rep < 5; ++rep)
        for (std::size_t i = static_cast<std::size_t>(t); i < qs.size(); ++i) {
          tree.hybrid(qs[i], 0.15, 60, 10, nb);
          if (nb.indices != expected[i]) mismatches.fetch_add(1);
        }
    });
  for (auto& th : threads) th.join();
  CHECK(mismatches.load() == 0);
}

TEMPLATE_TEST_CASE("KdTree queries with a warmed Neighbors do not allocate", "[cloud][kdtree]", float, double) {
  using S = TestType;
  const auto p = random_cloud<S>(3000, 31);
  const tec::KdTree<S> tree(p);
  const auto qs = queries_for(p, 31, 200);
  tec::Neighbors<S> nb;
  nb.reserve(500);
  const long before = tec::test::allocation_count();
  long results = 0;
  for (const auto& q : qs) {
    tree.knn(q, 30, nb);
    results += nb.size();
    tree.radius(q, S(0.2), 500, nb);
    results += nb.size();
    tree.hybrid(q, S(0.05), 500, 20, nb);  // often falls back to kNN
    results += nb.size();
  }
  const long after = tec::test::allocation_count();
  CHECK(after - before == 0);
  CHECK(results > 0);
  // And the counter works: a fresh Neighbors must allocate.
  tec::Neighbors<S> fresh;
  tree.knn(qs[0], 30, fresh);
  CHECK(tec::test::allocation_count() > after);
}

TEMPLATE_TEST_CASE("point_spacing leaves isolated outliers out and reports them", "[cloud][kdtree]", float, double) {
  using S = TestType;
  const auto p = random_cloud<S>(400, 43);
  const S clean = tec::point_spacing(tec::KdTree<S>(p));
  const auto plain = tec::spacing_report(tec::KdTree<S>(p));
  CHECK(plain.outliers.empty());
  CHECK(plain.message().empty());
  CHECK(plain.spacing == plain.mean_all);  // no outlier: the plain mean, bit for bit
  // One point far away (10 m, and near the float limit): before, h moved by 8.9/3.9 and 2.6e35.
  for (const S far : {S(10), S(3e38)}) {
    Positions<S> q(3, p.cols() + 1);
    q.leftCols(p.cols()) = p;
    q.col(p.cols()) << far, S(0), S(0);
    const auto r = tec::spacing_report(tec::KdTree<S>(q));
    INFO("far = " << far);
    CHECK(std::isfinite(static_cast<double>(r.spacing)));
    CHECK(static_cast<double>(r.spacing) == Approx(static_cast<double>(clean)).epsilon(0.02));
    REQUIRE(r.outliers.size() == 1);
    CHECK(r.outliers[0] == p.cols());
    CHECK(r.mean_all > S(1.05) * r.spacing);  // 10 m: +10 %; 3e38: inf or 1e36
    const std::string m = r.message();
    CHECK(m.find("1 of 401 points are isolated") != std::string::npos);
    CHECK(m.find("(points 400)") != std::string::npos);
    CHECK(m.find("Remove them from the cloud") != std::string::npos);
    CHECK(tec::point_spacing(tec::KdTree<S>(q)) == r.spacing);
  }
  CHECK_THROWS_AS(tec::spacing_report(tec::KdTree<S>(p), 3, S(1)), tec::InvalidArgument);
}

TEST_CASE("knn_components, check_target_reachable and check_units name the problem and what to do", "[cloud][kdtree]") {
  // Two clusters 10 apart (each 2 wide), the target on the second.
  const auto a = random_cloud<double>(200, 5);
  Positions<double> two(3, 400);
  two.leftCols(200) = a;
  two.rightCols(200) = a.colwise() + Eigen::Vector3d(10.0, 0, 0);
  const tec::KdTree<double> tree(two);
  const auto parts = tec::knn_components(tree, 10);
  REQUIRE(parts.count() == 2);
  CHECK(parts.sizes == std::vector<Index>{200, 200});
  CHECK(parts.label[0] != parts.label[399]);
  CHECK(parts.label[0] == parts.label[199]);
  CHECK(tec::knn_components(tec::KdTree<double>(a), 10).count() == 1);
  Eigen::VectorXd target = Eigen::VectorXd::Zero(400);
  target.tail(50).setConstant(2.0);
  const std::vector<Index> first{0}, second{300}, both{1, 250};
  const std::string m = tec::check_target_reachable(parts, target, first);
  INFO(m);
  CHECK(m.find("2 disconnected parts") != std::string::npos);
  CHECK(m.find("100 % of the target lies on 1 part no agent starts on") != std::string::npos);
  CHECK(m.find("Start an agent on each part") != std::string::npos);
  CHECK(tec::check_target_reachable(parts, target, second).empty());
  CHECK(tec::check_target_reachable(parts, target, both).empty());
  CHECK_THROWS_AS(tec::check_target_reachable(parts, target, std::vector<Index>{400}), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::check_target_reachable(parts, Eigen::VectorXd::Ones(3), first), tec::InvalidArgument);
  // Units: a cloud in millimetres (h = 3.9) with the default radius in metres.
  const std::string mm = tec::check_units(3.9, 0.0075);
  INFO(mm);
  CHECK(mm.find("the footprint radius 0.0075 is below the point spacing h = 3.9") != std::string::npos);
  CHECK(mm.find("if the cloud is in millimetres, scale it by 0.001") != std::string::npos);
  CHECK(tec::check_units(0.0039, 0.0075).find("under twice") != std::string::npos);
  CHECK(tec::check_units(0.0039, 0.0075).find("at least 0.0078") != std::string::npos);
  CHECK(tec::check_units(0.0039, 0.012).empty());
  CHECK(tec::check_units(0.0039f, 0.012f).empty());
  CHECK_THROWS_AS(tec::check_units(0.0, 0.01), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::check_units(0.004, std::numeric_limits<double>::quiet_NaN()), tec::InvalidArgument);
}

TEMPLATE_TEST_CASE("point_spacing is the mean distance to the k nearest other points", "[cloud][kdtree]", float,
                   double) {
  using S = TestType;
  // Grid with spacing 0.5: every point has at least 3 neighbours at exactly 0.5.
  const tec::KdTree<S> grid(grid_cloud<S>(4, S(0.5), 1, 3));
  CHECK(tec::point_spacing(grid) == S(0.5));
  // With duplicates the nearest other point is at 0: k = 1 gives 0.
  const tec::KdTree<S> dup(grid_cloud<S>(3, S(0.5), 2, 3));
  CHECK(tec::point_spacing(dup, 1) == S(0));

  // Random cloud against brute force.
  const auto p = random_cloud<S>(400, 41);
  const tec::KdTree<S> tree(p);
  for (Index k : {Index(1), Index(3), Index(8)}) {
    double total = 0;
    for (Index i = 0; i < p.cols(); ++i) {
      auto hits = brute_sorted<S>(p, p.col(i));
      double local = 0;
      Index used = 0;
      for (const auto& h : hits) {
        if (h.index == i) continue;
        if (used++ == k) break;
        local += std::sqrt(static_cast<double>(h.d2));
      }
      total += local / static_cast<double>(k);
    }
    const double want = total / static_cast<double>(p.cols());
    CHECK(static_cast<double>(tec::point_spacing(tree, k)) == Approx(want).epsilon(1e-5));
  }
  // Two points: k = 3 uses the only other point.
  Positions<S> two(3, 2);
  two << 0, 3, 0, 4, 0, 0;
  CHECK(tec::point_spacing(tec::KdTree<S>(two)) == S(5));
  CHECK_THROWS_AS(tec::point_spacing(tree, 0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::point_spacing(tec::KdTree<S>(Positions<S>(Eigen::Matrix<S, 3, 1>::Zero()))),
                  tec::InvalidArgument);
}
