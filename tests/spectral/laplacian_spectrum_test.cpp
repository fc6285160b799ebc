// Robust Laplacian against known spectra (L φ = λ M φ, smallest eigenvalues by shift-invert).
// Tolerances are relative errors |λ/λ_ref − 1| over the nonzero eigenvalues checked; the
// values reached (accurate mode, fixed seeds) are in the comments, the bound beside them.
#include "laplacian_support.hpp"

#include <tec/cloud/filters.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/spectral/laplacian.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

using namespace tec;
using tec::test::Points;

namespace {

std::vector<double> square_reference() {  // Neumann unit square: π²(a² + b²)
  const double p2 = std::numbers::pi * std::numbers::pi;
  return {0, p2, p2, 2 * p2, 4 * p2, 4 * p2, 5 * p2, 5 * p2, 8 * p2, 9 * p2, 9 * p2, 10 * p2, 10 * p2,
          13 * p2, 13 * p2, 16 * p2, 16 * p2};
}

std::vector<double> disk_reference() {  // Neumann unit disk: (j'_{m,k})², double for m > 0
  return {0,        3.38996,  3.38996,  9.32836,  9.32836,  14.68197, 17.64999, 17.64999, 28.27637,
          28.27637, 28.42430, 28.42430, 41.16018, 41.16018, 44.97216, 44.97216, 49.21846};
}

std::vector<double> torus_reference() {  // R = 1, r = 1/2 (computed on a fine grid)
  return {0, 0.9975, 0.9975, 3.1783, 3.1783, 3.9069, 4.4892, 5.0549, 5.0549, 6.1806, 6.1806};
}

double error_of(const Points& P, const std::vector<double>& ref, PointCloudLaplacianOptions opt = {}) {
  const auto lm = point_cloud_laplacian(P, opt);
  const auto lambda = test::smallest_eigenvalues(lm, static_cast<Index>(ref.size()));
  CHECK(std::abs(lambda[0]) < 1e-8 * lambda[1]);  // one component: a single zero eigenvalue
  CHECK(lambda[1] > 1e-3 * ref[1]);
  return test::max_rel_error(lambda, ref);
}

}  // namespace

TEST_CASE("spectrum: unit sphere, random samples, l(l+1) with multiplicity 2l+1", "[laplacian][spectrum]") {
  const auto ref = test::sphere_reference(17);  // 16 nonzero: l = 1, 2, 3 and the first l = 4
  // 3000 points: 1.39% (the 16th value, the lowest of the l = 4 cluster); l <= 3: 0.74%;
  // l <= 2: 0.28%. This is the limit of the lumped-mass cotan Laplacian on these points: the
  // exact Delaunay mesh (convex hull) of the same 3000 points gives the same 1.39% (1.32-1.61%
  // over seeds 1-6); see laplacian_accuracy_test.cpp for the closed triangulation it relies on.
  CHECK(error_of(test::random_sphere(3000, 1), ref) < 0.015);
  CHECK(error_of(test::random_sphere(3000, 1), test::sphere_reference(16)) < 0.008);
  CHECK(error_of(test::random_sphere(3000, 1), test::sphere_reference(9)) < 0.0035);
  // 10000 points: 0.40% for all 16 (exact Delaunay mesh: 0.36%)
  CHECK(error_of(test::random_sphere(10000, 2), ref) < 0.005);
  // radius 2: eigenvalues / 4, the same relative errors
  CHECK(error_of(test::random_sphere(3000, 1, 2.0), test::sphere_reference(17, 2.0)) < 0.015);
}

TEST_CASE("spectrum: unit sphere, Fibonacci samples", "[laplacian][spectrum]") {
  // 3000 points: 0.59%; 5000 points: 0.40% (the l = 4 value; upstream at 5000: l = 3 −0.19%)
  CHECK(error_of(test::fibonacci_sphere(3000), test::sphere_reference(17)) < 0.007);
  CHECK(error_of(test::fibonacci_sphere(5000), test::sphere_reference(17)) < 0.005);
}

TEST_CASE("spectrum: Neumann unit square and unit disk", "[laplacian][spectrum]") {
  // Random inside plus random on the boundary (the domain is then the sampled set's hull).
  // 3000 points: square 0.75%, disk 0.75% over the first 16 nonzero eigenvalues (the exact
  // Delaunay triangulation of the same disk points: 0.65%; disk seeds 4-8: 0.72-0.94%).
  CHECK(error_of(test::random_square_with_boundary(3000, 2), square_reference()) < 0.0085);
  CHECK(error_of(test::random_disk_with_boundary(3000, 3), disk_reference()) < 0.0085);
  // Random inside only: the hull of the samples is a smaller domain, eigenvalues a few % high
  // (3.06%).
  CHECK(error_of(test::random_square(3000, 2), square_reference()) < 0.035);
}

TEST_CASE("spectrum: torus R = 1, r = 1/2", "[laplacian][spectrum]") {
  // the 10 nonzero reference values: 0.50% at 3000 random points
  CHECK(error_of(test::random_torus(3000, 4), torus_reference()) < 0.006);
}

TEST_CASE("spectrum: disconnected components give as many zero eigenvalues", "[laplacian][spectrum]") {
  Points P(3, 3000);
  P.leftCols(1000) = test::random_sphere(1000, 7);
  P.middleCols(1000, 1000) = test::random_sphere(1000, 8, 0.5).colwise() + Eigen::Vector3d(5, 0, 0);
  P.rightCols(1000) = test::random_torus(1000, 9).colwise() + Eigen::Vector3d(0, 6, 0);
  const auto lm = point_cloud_laplacian(P);
  const auto lambda = test::smallest_eigenvalues(lm, 5);
  for (int j = 0; j < 3; ++j) CHECK(std::abs(lambda[j]) < 1e-8);
  CHECK(lambda[3] > 0.5);  // the torus' first nonzero value, 0.9975 (coarse: 1000 points)
  CHECK(lm.degenerate_points == 0);
}

TEST_CASE("compat mode reproduces upstream's two defects", "[laplacian][spectrum][compat]") {
  const auto ref = test::sphere_reference(17);
  const PointCloudLaplacianOptions compat{.mode = LaplacianMode::compat};
  SECTION("tripled soup: eigenvalues 4-7% low on random samples (accurate: within 1.4%)") {
    const Points P = test::random_sphere(3000, 1);
    const auto lm = point_cloud_laplacian(P, compat);
    const auto lambda = test::smallest_eigenvalues(lm, 17);
    for (Index j = 1; j < 17; ++j) {
      CHECK(lambda[j] / ref[static_cast<std::size_t>(j)] < 0.975);
      CHECK(lambda[j] / ref[static_cast<std::size_t>(j)] > 0.90);
    }
    // a regular (Fibonacci) sample has consistent fans: compat is fine there (0.84%)
    CHECK(error_of(test::fibonacci_sphere(3000), ref, compat) < 0.01);
  }
  SECTION("translation-dependent normals: moving the cloud changes the spectrum") {
    const Points P = test::random_sphere(3000, 1);
    const Points Q = P.colwise() + Eigen::Vector3d(3, 0, 0);
    const auto a = test::smallest_eigenvalues(point_cloud_laplacian(P, compat), 4);
    const auto b = test::smallest_eigenvalues(point_cloud_laplacian(Q, compat), 4);
    CHECK(std::abs(b[1] / a[1] - 1) > 0.01);
    const double mass_ratio = point_cloud_laplacian(Q, compat).M.sum() / point_cloud_laplacian(P, compat).M.sum();
    CHECK(std::abs(mass_ratio - 1) > 0.005);  // -0.8% here
    // accurate mode: the same translation changes nothing beyond round-off
    const auto c = test::smallest_eigenvalues(point_cloud_laplacian(P), 4);
    const auto d = test::smallest_eigenvalues(point_cloud_laplacian(Q), 4);
    CHECK(std::abs(d[1] / c[1] - 1) < 1e-9);
  }
}

TEST_CASE("compat mode against upstream robust_laplacian's own matrices on the bunny", "[laplacian][spectrum][compat]") {
  // compat equals upstream to round-off (measured: 2996 points ‖ΔL‖/‖L‖ 3.6e-16, masses within
  // 1.5e-15; 9097 points 7.6e-16, 8.3e-15; every row equal). Before the tufted cover and the
  // flips followed upstream's order: 9.1e-3 / 84 rows / 32% and 3.6e-3 / 164 rows / 12%.
  for (const char* file : {"robust_laplacian_bunny_2996.bin", "robust_laplacian_bunny_9097.bin"}) {
    CAPTURE(file);
    const auto ref = test::load_upstream_laplacian(file);
    LaplacianWorkspace<double> ws;
    const auto lm = point_cloud_laplacian(ref.points, {.mode = LaplacianMode::compat}, ws);
    REQUIRE(lm.L.rows() == ref.lm.L.rows());
    CHECK(lm.L.nonZeros() == ref.lm.L.nonZeros());  // the same sparsity: the same intrinsic triangulation
    const Eigen::SparseMatrix<double> D = lm.L - ref.lm.L;
    CHECK(D.norm() / ref.lm.L.norm() < 1e-13);
    double worst_entry = 0;  // relative to the row's diagonal
    for (Index j = 0; j < D.outerSize(); ++j)
      for (Eigen::SparseMatrix<double>::InnerIterator it(D, j); it; ++it)
        worst_entry = std::max(worst_entry, std::abs(it.value()) / ref.lm.L.coeff(j, j));
    CHECK(worst_entry < 1e-11);
    CHECK(((lm.M - ref.lm.M).array() / ref.lm.M.array()).abs().maxCoeff() < 1e-12);
    CHECK(lm.degenerate_points == 0);
    CHECK(ws.stats.flips > 1000);  // the flip order matters here: 2740 / 9258 flips
    const auto mine = test::smallest_eigenvalues(lm, 31), theirs = test::smallest_eigenvalues(ref.lm, 31);
    double worst = 0;
    for (Index j = 1; j < 31; ++j) worst = std::max(worst, std::abs(mine[j] / theirs[j] - 1));
    CHECK(worst < 1e-8);  // the eigensolver's tolerance
  }
}

TEST_CASE("a noisy single-view scan of a cylinder strip: accurate near the analytic spectrum, compat in camera coordinates far off",
          "[laplacian][spectrum][scan]") {
  // The strip of benchmarks/operator_study.hpp (docs/laplacian.md, "Which operator on real scans"):
  // r = 40 mm, 100 mm long, +-65 deg about the top, intrinsically a flat a x b rectangle with a
  // free border (lambda = pi^2 (m^2/a^2 + n^2/b^2)). Sampled as a camera 0.44 m above sees it:
  // 0.7 mm jittered raw spacing, 1 mm RMS depth noise along the ray (correlated over 5-12 mm,
  // as a depth camera's), then the 3 mm voxel grid. The same cloud with the camera at the
  // origin (as a raw RGB-D frame comes) must not change accurate mode, and is what makes
  // compat's translation-dependent normal centre go wrong.
  const double pi = std::numbers::pi, r = 0.04, a = 0.1, phi = 65 * pi / 180, b = 2 * phi * r;
  const Eigen::Vector3d camera(0.03, -0.05, 0.44);
  Random rng(7);
  std::vector<std::pair<Eigen::Vector3d, double>> waves;
  for (int k = 0; k < 24; ++k) {
    const Eigen::Vector3d dir(rng.normal<double>(), rng.normal<double>(), rng.normal<double>());
    waves.push_back({dir.normalized() * (2 * pi / rng.uniform<double>(5e-3, 12e-3)), rng.uniform<double>(0, 2 * pi)});
  }
  std::vector<Eigen::Vector3d> raw;
  const double step = 0.7e-3;
  for (double x = -a / 2; x <= a / 2; x += step)
    for (double s = -b / 2; s <= b / 2; s += step) {
      const double xx = std::clamp(x + step * rng.uniform<double>(-0.5, 0.5), -a / 2, a / 2);
      const double t = std::clamp(s + step * rng.uniform<double>(-0.5, 0.5), -b / 2, b / 2) / r;
      const Eigen::Vector3d p(xx, r * std::sin(t), r + r * std::cos(t));
      double g = 0;
      for (const auto& [k, phase] : waves) g += std::cos(k.dot(p) + phase);
      const double depth = 1e-3 * (0.3 * rng.normal<double>() + 0.954 * g * std::sqrt(2.0 / 24));
      raw.push_back(p + depth * (p - camera).normalized());
    }
  PointCloud<double> cloud;
  cloud.positions.resize(3, static_cast<Index>(raw.size()));
  for (std::size_t i = 0; i < raw.size(); ++i) cloud.positions.col(static_cast<Index>(i)) = raw[i];
  cloud = voxel_grid(cloud, 3e-3);
  std::vector<double> ref;
  for (int m = 0; m <= 10; ++m)
    for (int n = 0; n <= 10; ++n) ref.push_back(pi * pi * (m * m / (a * a) + n * n / (b * b)));
  std::sort(ref.begin(), ref.end());
  constexpr Index count = 21;
  auto mean_error = [&](const Points& P, LaplacianMode mode) {
    const auto lambda = test::smallest_eigenvalues(point_cloud_laplacian(P, {.n_neighbors = 40, .mode = mode}), count);
    double e = 0;
    for (Index k = 1; k < count; ++k) e += std::abs(lambda[k] / ref[static_cast<std::size_t>(k)] - 1) / (count - 1);
    return e;
  };
  const Points world = cloud.positions;
  const Points in_camera_frame = world.colwise() - camera;
  const double accurate = mean_error(world, LaplacianMode::accurate);
  const double accurate_camera = mean_error(in_camera_frame, LaplacianMode::accurate);
  const double compat = mean_error(world, LaplacianMode::compat);
  const double compat_camera = mean_error(in_camera_frame, LaplacianMode::compat);
  CAPTURE(cloud.size(), accurate, compat, compat_camera);
  // measured (mean |dlambda| over lambda_1..20): accurate 7.5 %, compat 8.9 %,
  // compat in camera coordinates 21.1 %; the depth noise, not the mode, makes most of the 7.5 %
  CHECK(accurate < 0.10);
  CHECK(std::abs(accurate_camera - accurate) < 1e-6);
  CHECK(compat_camera > 2 * accurate);
  CHECK(compat >= accurate);
}
