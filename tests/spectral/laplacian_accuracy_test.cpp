// Robust Laplacian, accurate mode: the soup repair that brings random samples to the accuracy
// of the exact Delaunay mesh of the same points (sampling voids filled, fin triangles
// dropped), and that it leaves real holes open and keeps every invariance.
#include "laplacian_support.hpp"

#include <tec/spectral/laplacian.hpp>
#include <support/approx.hpp>

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <vector>

using namespace tec;
using tec::test::Points;

TEST_CASE("accurate mode: random sphere samples triangulate to a closed sphere", "[laplacian][accuracy]") {
  // A closed triangulation of a sphere with n vertices has 2n − 4 triangles and 3n − 6 edges.
  // Seed 1 has one sampling void (three points not among each other's 30 nearest neighbours:
  // no fan finds their triangle); left open it cost 0.7% on the 16th eigenvalue.
  const Index n = 3000;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    CAPTURE(seed);
    LaplacianWorkspace<double> ws;
    const auto lm = point_cloud_laplacian(test::random_sphere(n, seed), {}, ws);
    CHECK(static_cast<Index>(ws.soup.size() / 3) == 2 * n - 4);
    CHECK(ws.stats.unique_edges == 3 * n - 6);
    CHECK(lm.degenerate_points == 0);
    // ΣM = area of the inscribed polyhedron: −0.20% at 3000 points
    CHECK(std::abs(lm.M.sum() / (4 * std::numbers::pi) - 1) < 0.0025);
    if (seed == 1) CHECK(ws.filled_triangles >= 1);
  }
  SECTION("compat mode does not repair (upstream's soup)") {
    LaplacianWorkspace<double> ws;
    (void)point_cloud_laplacian(test::random_sphere(n, 1), {.mode = LaplacianMode::compat}, ws);
    CHECK(ws.filled_triangles == 0);
    CHECK(ws.dropped_triangles == 0);
  }
}

TEST_CASE("accurate mode: a real hole stays open", "[laplacian][accuracy]") {
  // The unit sphere without the cap z > 0.8 (area 0.4π): its boundary (19 edges here: the
  // boundary fans chord the rim) is above the 3-edge void limit and stays open.
  const Points all = test::random_sphere(4000, 3);
  std::vector<Index> keep;
  for (Index i = 0; i < all.cols(); ++i)
    if (all(2, i) <= 0.8) keep.push_back(i);
  Points P(3, static_cast<Index>(keep.size()));
  for (std::size_t j = 0; j < keep.size(); ++j) P.col(static_cast<Index>(j)) = all.col(keep[j]);
  const Index n = P.cols();
  LaplacianWorkspace<double> ws;
  const auto lm = point_cloud_laplacian(P, {}, ws);
  // boundary edges of the soup (used by one triangle): the cut's circle, left open
  std::map<std::pair<int, int>, int> use;
  for (std::size_t f = 0; f < ws.soup.size() / 3; ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = ws.soup[3 * f + c], b = ws.soup[3 * f + (c + 1) % 3];
      ++use[{std::min(a, b), std::max(a, b)}];
    }
  Index boundary = 0;
  double boundary_length = 0;
  for (const auto& [e, count] : use)
    if (count == 1) {
      ++boundary;
      boundary_length += (P.col(e.first) - P.col(e.second)).norm();
    }
  CAPTURE(n, boundary, boundary_length);
  CHECK(boundary >= 12);
  CHECK(boundary_length > 0.95 * 2 * std::numbers::pi * 0.6);  // goes around the circle z = 0.8
  CHECK(std::abs(lm.M.sum() / (3.6 * std::numbers::pi) - 1) < 0.005);  // −0.23%
  const auto lambda = test::smallest_eigenvalues(lm, 3);
  CHECK(std::abs(lambda[0]) < 1e-8);
  CHECK(lambda[1] > 0.5);  // one component, nothing glued across the hole
}

namespace {

double rel_diff(const Eigen::SparseMatrix<double>& A, const Eigen::SparseMatrix<double>& B) {
  return (A - B).norm() / A.norm();
}

}  // namespace

TEST_CASE("accurate mode: the repair keeps rigid-motion and permutation invariance", "[laplacian][accuracy][invariance]") {
  const Points P = test::random_sphere(3000, 1);  // has a void that gets filled
  LaplacianWorkspace<double> ws;
  const auto base = point_cloud_laplacian(P, {}, ws);
  REQUIRE(ws.filled_triangles >= 1);
  SECTION("rigid motion") {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(2.1, Eigen::Vector3d(-1, 0.5, 2).normalized()).toRotationMatrix();
    const Points Q = (R * P).colwise() + Eigen::Vector3d(-7, 30, 2.5);
    const auto moved = point_cloud_laplacian(Q);
    CHECK(rel_diff(base.L, moved.L) < 1e-9);
    CHECK(test::max_abs_diff(base.M, moved.M) < 1e-9 * base.M.maxCoeff());
  }
  SECTION("permutation") {
    std::vector<int> perm(3000);
    std::iota(perm.begin(), perm.end(), 0);
    std::mt19937 rng(11);
    std::shuffle(perm.begin(), perm.end(), rng);
    Points Q(3, 3000);
    for (Index j = 0; j < 3000; ++j) Q.col(j) = P.col(perm[static_cast<std::size_t>(j)]);
    const auto permuted = point_cloud_laplacian(Q);
    REQUIRE(permuted.L.nonZeros() == base.L.nonZeros());
    double worst_l = 0, worst_m = 0;
    for (Index c = 0; c < permuted.L.outerSize(); ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(permuted.L, c); it; ++it)
        worst_l = std::max(worst_l, std::abs(it.value() - base.L.coeff(perm[static_cast<std::size_t>(it.row())],
                                                                        perm[static_cast<std::size_t>(c)])));
      worst_m = std::max(worst_m, std::abs(permuted.M[c] - base.M[perm[static_cast<std::size_t>(c)]]));
    }
    CHECK(worst_l < 1e-9 * base.L.diagonal().maxCoeff());
    CHECK(worst_m < 1e-12 * base.M.maxCoeff());
  }
}
