// Robust Laplacian: structural properties (symmetry, L·1 = 0, PSD, ΣM = area), invariances
// (rigid motion, scaling, permutation), and bad input. Spectra against known values live in
// laplacian_spectrum_test.cpp.
#include "laplacian_support.hpp"

#include <tec/spectral/laplacian.hpp>
#include <support/approx.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <limits>
#include <numbers>
#include <numeric>

using namespace tec;
using tec::test::Points;

namespace {

Eigen::MatrixXd dense(const Eigen::SparseMatrix<double>& A) { return Eigen::MatrixXd(A); }

void check_structure(const LaplacianMatrices<double>& lm, double tol = 1e-12) {
  const Index n = lm.L.rows();
  REQUIRE(lm.L.cols() == n);
  REQUIRE(lm.M.size() == n);
  REQUIRE(lm.L.isCompressed());
  const Eigen::SparseMatrix<double> Lt = lm.L.transpose();
  CHECK((Lt - lm.L).norm() == 0.0);  // exactly symmetric by construction
  const Eigen::VectorXd row_sums = lm.L * Eigen::VectorXd::Ones(n);
  const double scale = lm.L.diagonal().cwiseAbs().maxCoeff();
  Index degenerate = 0;
  for (Index i = 0; i < n; ++i) {
    CHECK(lm.M[i] > 0);
    CHECK(lm.L.coeff(i, i) > 0);
    if (row_sums[i] == 1.0 && lm.L.col(i).nonZeros() == 1) {
      ++degenerate;
      continue;
    }
    CHECK(std::abs(row_sums[i]) <= tol * scale);
  }
  CHECK(degenerate == lm.degenerate_points);
  CHECK(lm.L.coeffs().allFinite());
  CHECK(lm.M.allFinite());
}

double min_eigenvalue(const Eigen::SparseMatrix<double>& L) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(dense(L), Eigen::EigenvaluesOnly);
  return es.eigenvalues()[0];
}

}  // namespace

TEST_CASE("point_cloud_laplacian: symmetric, zero row sums, PSD, mass = area on a sphere", "[laplacian]") {
  for (const auto mode : {LaplacianMode::accurate, LaplacianMode::compat}) {
    CAPTURE(mode == LaplacianMode::compat);
    const Points P = test::random_sphere(600, 11);
    const auto lm = point_cloud_laplacian(P, {.mode = mode});
    check_structure(lm);
    CHECK(lm.degenerate_points == 0);
    CHECK(min_eigenvalue(lm.L) > -1e-9 * lm.L.diagonal().maxCoeff());
    // ΣM at 600 random points: accurate +5.7% (overlapping triangles of inconsistent fans;
    // +1.8% at 3000, +1% at 20000), compat +0.5% here (at origin; low for larger clouds).
    const double area = lm.M.sum();
    CHECK(std::abs(area / (4 * std::numbers::pi) - 1) < 0.07);
    // off-diagonals of an intrinsic Delaunay cotan Laplacian are <= 0
    double max_off = -1;
    for (Index j = 0; j < lm.L.outerSize(); ++j)
      for (Eigen::SparseMatrix<double>::InnerIterator it(lm.L, j); it; ++it)
        if (it.row() != it.col()) max_off = std::max(max_off, it.value());
    CHECK(max_off <= 1e-9);
  }
}

TEST_CASE("point_cloud_laplacian: float instantiation agrees with double", "[laplacian]") {
  const Points P = test::random_sphere(400, 5);
  const Eigen::Matrix<float, 3, Eigen::Dynamic> Pf = P.cast<float>();
  const auto lf = point_cloud_laplacian(Pf);
  const auto ld = point_cloud_laplacian(P);
  REQUIRE(lf.L.rows() == 400);
  CHECK(std::abs(lf.M.sum() / ld.M.sum() - 1) < 1e-3);
  const Eigen::VectorXf r = lf.L * Eigen::VectorXf::Ones(400);
  CHECK(r.cwiseAbs().maxCoeff() < 1e-4f * lf.L.diagonal().maxCoeff());
}

TEST_CASE("point_cloud_laplacian: a float cloud is built in double and rounded", "[laplacian]") {
  // (one build per program instead of per scalar: docs/build-time.md)
  const Eigen::Matrix<float, 3, Eigen::Dynamic> Pf = test::random_sphere(400, 6).cast<float>();
  for (const auto mode : {LaplacianMode::accurate, LaplacianMode::compat}) {
    LaplacianWorkspace<float> ws;
    const auto lf = point_cloud_laplacian(Pf, {.mode = mode}, ws);
    LaplacianWorkspace<double> wd;
    const Eigen::Matrix<double, 3, Eigen::Dynamic> Pd = Pf.cast<double>();
    const auto ld = point_cloud_laplacian(Pd, {.mode = mode}, wd);
    const Eigen::SparseMatrix<float> rounded = ld.L.cast<float>();
    CHECK((lf.L - rounded).norm() == 0.0f);
    CHECK(lf.L.nonZeros() == ld.L.nonZeros());
    CHECK((lf.M - ld.M.cast<float>()).norm() == 0.0f);
    CHECK(lf.degenerate_points == ld.degenerate_points);
    CHECK(ws.stats.flips == wd.stats.flips);
    CHECK(ws.filled_triangles == wd.filled_triangles);
  }
}

TEST_CASE("point_cloud_laplacian: the PointCloud overload equals the positions overload", "[laplacian]") {
  PointCloud<double> cloud;
  cloud.positions = test::random_torus(500, 3);
  const auto a = point_cloud_laplacian(cloud);
  const auto b = point_cloud_laplacian(cloud.positions);
  CHECK((a.L - b.L).norm() == 0.0);
  CHECK((a.M - b.M).norm() == 0.0);
}

TEST_CASE("point_cloud_laplacian: thread count does not change the result", "[laplacian]") {
  const Points P = test::random_sphere(5000, 21);
  for (const auto mode : {LaplacianMode::accurate, LaplacianMode::compat}) {
    const auto one = point_cloud_laplacian(P, {.mode = mode, .threads = 1});
    const auto two = point_cloud_laplacian(P, {.mode = mode, .threads = 2});
    const auto three = point_cloud_laplacian(P, {.mode = mode, .threads = 3});
    CHECK((one.L - two.L).norm() == 0.0);
    CHECK((one.L - three.L).norm() == 0.0);
    CHECK((one.M - two.M).norm() == 0.0);
  }
}

TEST_CASE("point_cloud_laplacian: bad input is rejected with the point named", "[laplacian][errors]") {
  Points P = test::random_sphere(100, 1);
  SECTION("fewer points than n_neighbors + 1") {
    const Points few = P.leftCols(30);
    CHECK_THROWS_AS(point_cloud_laplacian(few), InvalidArgument);
    CHECK_THROWS_WITH(point_cloud_laplacian(few), Catch::Contains("30 points") && Catch::Contains("31"));
    CHECK_NOTHROW(point_cloud_laplacian(Points(P.leftCols(31))));
    CHECK_NOTHROW(point_cloud_laplacian(few, {.n_neighbors = 10}));
  }
  SECTION("NaN and Inf coordinates") {
    P(1, 42) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(point_cloud_laplacian(P), InvalidArgument);
    CHECK_THROWS_WITH(point_cloud_laplacian(P), Catch::Contains("point 42"));
    P(1, 42) = 0;
    P(2, 7) = -std::numeric_limits<double>::infinity();
    CHECK_THROWS_WITH(point_cloud_laplacian(P), Catch::Contains("point 7"));
  }
  SECTION("bad options") {
    CHECK_THROWS_AS(point_cloud_laplacian(P, {.n_neighbors = 2}), InvalidArgument);
    CHECK_THROWS_AS(point_cloud_laplacian(P, {.mollify_factor = -1}), InvalidArgument);
    CHECK_THROWS_AS(point_cloud_laplacian(P, {.mollify_factor = std::numeric_limits<double>::infinity()}),
                    InvalidArgument);
  }
  SECTION("all points collinear: no triangle at all") {
    Points line(3, 50);
    for (Index i = 0; i < 50; ++i) line.col(i) << 0.1 * static_cast<double>(i), 0, 0;
    CHECK_THROWS_AS(point_cloud_laplacian(line), Error);
    CHECK_THROWS_WITH(point_cloud_laplacian(line), Catch::Contains("collinear"));
  }
}

namespace {

double rel_diff(const Eigen::SparseMatrix<double>& A, const Eigen::SparseMatrix<double>& B) {
  return (A - B).norm() / A.norm();
}

}  // namespace

TEST_CASE("point_cloud_laplacian: invariant under rigid motion, scaling and permutation", "[laplacian][invariance]") {
  const Points P = test::random_torus(2000, 17);
  const auto base = point_cloud_laplacian(P);
  REQUIRE(base.degenerate_points == 0);
  SECTION("rigid motion: L and M unchanged to round-off") {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    const Points Q = (R * P).colwise() + Eigen::Vector3d(12.5, -3, 40);
    const auto moved = point_cloud_laplacian(Q);
    CHECK(rel_diff(base.L, moved.L) < 1e-9);
    CHECK(test::max_abs_diff(base.M, moved.M) < 1e-9 * base.M.maxCoeff());
  }
  SECTION("uniform scaling by s: L unchanged (cotangents), M scaled by s²") {
    const double s = 0.037;
    const auto scaled = point_cloud_laplacian(Points(s * P));
    CHECK(rel_diff(base.L, scaled.L) < 1e-9);
    CHECK(test::max_abs_diff(Eigen::VectorXd(s * s * base.M), scaled.M) < 1e-9 * s * s * base.M.maxCoeff());
  }
  SECTION("permutation of the input: L and M permuted accordingly") {
    std::vector<int> perm(2000);
    std::iota(perm.begin(), perm.end(), 0);
    std::mt19937 rng(3);
    std::shuffle(perm.begin(), perm.end(), rng);
    Points Q(3, 2000);  // Q.col(j) = P.col(perm[j])
    for (Index j = 0; j < 2000; ++j) Q.col(j) = P.col(perm[static_cast<std::size_t>(j)]);
    const auto permuted = point_cloud_laplacian(Q);
    CHECK(permuted.L.nonZeros() == base.L.nonZeros());
    double worst_l = 0;  // permuted.L(r, c) must equal base.L(perm[r], perm[c])
    for (Index c = 0; c < permuted.L.outerSize(); ++c)
      for (Eigen::SparseMatrix<double>::InnerIterator it(permuted.L, c); it; ++it)
        worst_l = std::max(worst_l, std::abs(it.value() - base.L.coeff(perm[static_cast<std::size_t>(it.row())],
                                                                        perm[static_cast<std::size_t>(c)])));
    CHECK(worst_l < 1e-9 * base.L.diagonal().maxCoeff());
    double worst = 0;
    for (Index j = 0; j < 2000; ++j)
      worst = std::max(worst, std::abs(permuted.M[j] - base.M[perm[static_cast<std::size_t>(j)]]));
    CHECK(worst < 1e-12 * base.M.maxCoeff());
  }
}

TEST_CASE("point_cloud_laplacian: duplicate points and degenerate neighbourhoods", "[laplacian][errors]") {
  SECTION("duplicated points: finite, symmetric, PSD, spectrum still right") {
    Points P = test::random_sphere(1500, 4);
    for (Index i = 0; i < 50; ++i) P.col(1400 + i) = P.col(i * 7);  // 50 exact duplicates
    const auto lm = point_cloud_laplacian(P);
    check_structure(lm, 1e-9);
    CHECK(min_eigenvalue(lm.L) > -1e-9 * lm.L.diagonal().maxCoeff());
    const auto lambda = test::smallest_eigenvalues(lm, 4);
    CHECK(std::abs(lambda[1] / 2.0 - 1) < 0.03);
    // every copy is tied to its original by a strong edge and shares its mass (before the fix,
    // accurate mode left 2 of these 50 copies isolated: L_ii = 1, M_ii ~ 1e-10 M_orig)
    CHECK(lm.degenerate_points == 0);
    for (Index c = 0; c < 50; ++c) {
      const Index copy = 1400 + c, orig = 7 * c;
      CAPTURE(copy);
      CHECK(-lm.L.coeff(orig, copy) > 1e3 * lm.L.coeff(orig + 1, orig + 1));  // 7c + 1: no copy
      CHECK(lm.M[copy] == Approx(lm.M[orig]).epsilon(1e-12));
    }
    // ... and the spectrum is the one of the cloud without the copies
    Points distinct(3, 1450);  // the 50 points the copies overwrote are gone
    distinct << P.leftCols(1400), P.rightCols(50);
    const auto alone = test::smallest_eigenvalues(point_cloud_laplacian(distinct), 4);
    for (Index j = 1; j < 4; ++j) CHECK(lambda[j] == Approx(alone[j]).epsilon(1e-6));
  }
  SECTION("planar-only cloud (a flat square): fine, no degenerate points") {
    const auto lm = point_cloud_laplacian(test::random_square(800, 5));
    check_structure(lm);
    CHECK(lm.degenerate_points == 0);
  }
  SECTION("a collinear strand attached to a surface: its points are degenerate, treated as documented") {
    Points P(3, 1040);
    P.leftCols(1000) = test::random_square(1000, 6);
    for (Index i = 0; i < 40; ++i) P.col(1000 + i) << 5 + 0.01 * static_cast<double>(i), 5, 5;  // far away, on a line
    const auto lm = point_cloud_laplacian(P);
    check_structure(lm);
    CHECK(lm.degenerate_points == 40);
    const double min_mass = lm.M.head(1000).minCoeff();
    for (Index i = 1000; i < 1040; ++i) {
      CHECK(lm.L.coeff(i, i) == 1.0);
      CHECK(lm.L.col(i).nonZeros() == 1);
      CHECK(lm.M[i] == Approx(1e-3 * min_mass).epsilon(1e-12));
    }
  }
}

TEST_CASE("accurate mode ties every exact duplicate on the bunny (issue: 96 of 500 copies were isolated)",
          "[laplacian][errors]") {
  const auto bunny = test::load_upstream_laplacian("robust_laplacian_bunny_2996.bin").points;
  const Index n = bunny.cols(), copies = 500;
  Points P(3, n + copies);
  P.leftCols(n) = bunny;
  std::mt19937 rng(5);
  std::vector<Index> orig(static_cast<std::size_t>(copies));
  for (Index c = 0; c < copies; ++c) {  // drawn with replacement: some points get two or more copies
    orig[static_cast<std::size_t>(c)] = std::uniform_int_distribution<Index>(0, n - 1)(rng);
    P.col(n + c) = P.col(orig[static_cast<std::size_t>(c)]);
  }
  const auto lm = point_cloud_laplacian(P);
  const auto alone = point_cloud_laplacian(bunny);
  check_structure(lm, 1e-9);
  CHECK(lm.degenerate_points == 0);
  Index isolated = 0, untied = 0;
  for (Index c = 0; c < copies; ++c) {
    const Index copy = n + c, o = orig[static_cast<std::size_t>(c)];
    isolated += lm.L.col(copy).nonZeros() == 1;
    // tied to its original (the group's lowest index) by 10⁶ × the bunny's own diagonal there
    untied += !(-lm.L.coeff(o, copy) > 0.99e6 * alone.L.coeff(o, o));
    CHECK(lm.M[copy] == Approx(lm.M[o]).epsilon(1e-12));
  }
  CHECK(isolated == 0);
  CHECK(untied == 0);
  CHECK(lm.M.minCoeff() > 1e-3 * lm.M.maxCoeff());
  // the spectrum is the bunny's without the copies
  const auto with = test::smallest_eigenvalues(lm, 6), without = test::smallest_eigenvalues(alone, 6);
  for (Index j = 1; j < 6; ++j) CHECK(with[j] == Approx(without[j]).epsilon(1e-6));
}

TEST_CASE("compat's upstream-order cover and flips equal tec's own where the Delaunay triangulation is unique",
          "[laplacian][compat]") {
  // A bumpy, jittered grid mesh with random diagonals: many non-Delaunay edges, no coincident
  // faces and no cocircular quads, so every flip order ends in the same intrinsic Delaunay
  // triangulation. The two implementations of the cover and the flips (upstream's halfedge
  // order for compat, tec's flat arrays otherwise) must then give the same L and M.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  const int g = 40;
  Points P(3, g * g);
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j) {
      const double x = (i + u(rng)) / g, y = (j + u(rng)) / g;
      P.col(i * g + j) << x, y, 0.08 * std::sin(7 * x) * std::cos(5 * y);
    }
  std::vector<std::int32_t> soup;
  std::bernoulli_distribution coin(0.5);
  for (int i = 0; i + 1 < g; ++i)
    for (int j = 0; j + 1 < g; ++j) {
      const std::int32_t a = i * g + j, b = a + g, c = b + 1, d = a + 1;
      if (coin(rng)) soup.insert(soup.end(), {a, b, c, a, c, d});
      else soup.insert(soup.end(), {a, b, d, b, c, d});
    }
  detail::TuftedWorkspace<double> ws;
  detail::TuftedStats ours_stats, upstream_stats;
  Eigen::SparseMatrix<double> L0, L1;
  Eigen::VectorXd M0, M1;
  Index d0 = 0, d1 = 0;
  detail::tufted_laplacian(P, soup, 1e-5, 1.0, false, ws, L0, M0, d0, &ours_stats);
  detail::tufted_laplacian(P, soup, 1e-5, 1.0, true, ws, L1, M1, d1, &upstream_stats);
  CHECK(ours_stats.flips > 300);
  CHECK(upstream_stats.flips > 300);
  CHECK(L0.nonZeros() == L1.nonZeros());
  CHECK(rel_diff(L0, L1) < 1e-12);
  CHECK(test::max_abs_diff(M0, M1) < 1e-12 * M0.maxCoeff());
  CHECK(std::abs(upstream_stats.epsilon - ours_stats.epsilon) <= 1e-15);
}
