// Robust Laplacian against known spectra (L φ = λ M φ, smallest eigenvalues by shift-invert).
// Tolerances are relative errors |λ/λ_ref − 1| over the nonzero eigenvalues checked; the
// values reached (accurate mode, fixed seeds) are in the comments, the bound beside them.
#include "laplacian_support.hpp"

#include <tec/spectral/laplacian.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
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
