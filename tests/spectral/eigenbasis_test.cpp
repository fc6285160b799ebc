// Eigenbasis: exact spectra of grid Laplacians (with multiplicities), a dense reference,
// M-orthonormality and residuals, spectrum slicing with its inertia check, several
// components, bad input and non-convergence.
#include <tec/spectral/checks.hpp>
#include <tec/spectral/eigenbasis.hpp>

#include "spectral/fem_grid.hpp"
#include "support/approx.hpp"

#include <Eigen/Eigenvalues>

#include <catch2/catch.hpp>

#include <cmath>
#include <string>

namespace {

using tec::Index;
using tec::test::grid_laplacian;
using Dense = Eigen::MatrixXd;

// Independent re-check of a basis: max |ΦᵀMΦ − I| and max relative residual
// ‖Lφ − λMφ‖_{M⁻¹} / max(λ, λ_1).
struct Check {
  double orth = 0, residual = 0;
};
Check check(const Eigen::SparseMatrix<double>& L, const Eigen::VectorXd& M, const tec::Eigenbasisd& b) {
  const Dense phi = b.phi();
  Check c;
  c.orth = (phi.transpose() * M.asDiagonal() * phi - Dense::Identity(b.n_eigen(), b.n_eigen())).cwiseAbs().maxCoeff();
  const Dense R = L * phi - M.asDiagonal() * phi * b.eigenvalues().asDiagonal();
  const double scale = std::max(1.0, b.eigenvalues()[std::min<Index>(1, b.n_eigen() - 1)]);
  for (Index k = 0; k < b.n_eigen(); ++k) {
    const double r = (R.col(k).array() / M.array().sqrt()).matrix().norm();
    c.residual = std::max(c.residual, r / std::max(scale, b.eigenvalues()[k]));
  }
  return c;
}

double max_rel_eig_error(const tec::Eigenbasisd& b, const Eigen::VectorXd& exact) {
  double e = 0;
  for (Index k = 0; k < b.n_eigen(); ++k)
    e = std::max(e, std::abs(b.eigenvalues()[k] - exact[k]) / std::max(1.0, exact[k]));
  return e;
}

// ‖P_a − P_b‖ for the M-orthogonal projectors onto two bases' spans (in the M^{1/2} frame).
double subspace_distance(const tec::Eigenbasisd& a, const tec::Eigenbasisd& b) {
  const Eigen::VectorXd s = a.mass().cwiseSqrt();
  const Dense ya = s.asDiagonal() * Dense(a.phi()), yb = s.asDiagonal() * Dense(b.phi());
  return (ya * ya.transpose() - yb * yb.transpose()).cwiseAbs().maxCoeff();
}

}  // namespace

TEST_CASE("single shift: exact eigenvalues of a rectangle grid, M-orthonormal, small residuals") {
  const auto g = grid_laplacian<double>(40, 25, 1.0, 0.6);
  tec::EigenbasisOptions o;
  o.method = tec::EigenMethod::single_shift;
  const auto b = tec::compute_eigenbasis(g.L, g.M, 30, o);
  REQUIRE(b.n_eigen() == 30);
  REQUIRE(b.n_points() == 1000);
  CHECK(b.info().method == tec::EigenMethod::single_shift);
  CHECK(max_rel_eig_error(b, g.exact) < 1e-10);
  const Check c = check(g.L, g.M, b);
  CHECK(c.orth < 1e-13);
  CHECK(c.residual < 3e-8);
  CHECK(b.info().orthonormality < 1e-13);
  CHECK(b.info().max_residual < 1e-10);
  CHECK(b.info().max_residual > 0);
  // φ_0 is the constant 1/√area; λ ascending; the continuum limit π²(m²/a² + n²/b²).
  const double c0 = 1 / std::sqrt(g.M.sum());
  CHECK(std::abs(std::abs(b.phi().col(0).maxCoeff()) - c0) < 1e-9 * c0);
  CHECK(std::abs(b.phi().col(0).maxCoeff() - b.phi().col(0).minCoeff()) < 1e-9 * c0);
  CHECK(std::abs(b.eigenvalues()[1] - M_PI * M_PI) < 0.01 * M_PI * M_PI);
  for (Index k = 1; k < 30; ++k) CHECK(b.eigenvalues()[k - 1] <= b.eigenvalues()[k]);
}

TEST_CASE("single shift agrees with a dense generalized eigensolver") {
  const auto g = grid_laplacian<double>(20, 15, 1.3, 1.0);
  const Dense Ld = Dense(g.L);
  Eigen::GeneralizedSelfAdjointEigenSolver<Dense> dense(Ld, Dense(g.M.asDiagonal()));
  REQUIRE(dense.info() == Eigen::Success);
  const auto b = tec::compute_eigenbasis(g.L, g.M, 40);
  CHECK(max_rel_eig_error(b, dense.eigenvalues()) < 1e-10);
  CHECK(max_rel_eig_error(b, g.exact) < 1e-10);
}

TEST_CASE("spectrum slicing on a square (double eigenvalues): complete, verified by inertia") {
  const auto g = grid_laplacian<double>(36, 36);
  // nK at a spectral gap so that the subspace is well defined.
  Index nK = 120;
  while (g.exact[nK] - g.exact[nK - 1] < 1e-6 * g.exact[nK]) ++nK;
  tec::EigenbasisOptions o;
  o.method = tec::EigenMethod::sliced;
  o.slice_size = 30;
  o.threads = 2;
  const auto s = tec::compute_eigenbasis(g.L, g.M, nK, o);
  INFO("fallback: " << s.info().fallback_reason);
  REQUIRE(s.info().method == tec::EigenMethod::sliced);
  CHECK(s.info().fallback_reason.empty());
  CHECK(s.info().slices >= 4);
  CHECK(s.info().inertia_count >= nK);
  CHECK(max_rel_eig_error(s, g.exact) < 1e-10);
  const Check c = check(g.L, g.M, s);
  CHECK(c.orth < 1e-13);
  CHECK(c.residual < 3e-8);

  o.method = tec::EigenMethod::single_shift;
  const auto one = tec::compute_eigenbasis(g.L, g.M, nK, o);
  CHECK(subspace_distance(s, one) < 1e-8);
}

TEST_CASE("slicing is complete for several slice sizes and thread counts") {
  const auto g = grid_laplacian<double>(50, 31, 1.0, 0.7);
  for (Index slice : {20, 35, 64}) {
    for (int threads : {1, 2}) {
      tec::EigenbasisOptions o;
      o.method = tec::EigenMethod::sliced;
      o.slice_size = slice;
      o.threads = threads;
      const auto s = tec::compute_eigenbasis(g.L, g.M, 130, o);
      INFO("slice " << slice << " threads " << threads << " fallback: " << s.info().fallback_reason);
      CHECK(s.info().method == tec::EigenMethod::sliced);
      CHECK(max_rel_eig_error(s, g.exact) < 1e-10);
      CHECK(check(g.L, g.M, s).orth < 1e-13);
    }
  }
}

TEST_CASE("automatic method: single below 2 slices, sliced above") {
  const auto g = grid_laplacian<double>(30, 30);
  CHECK(tec::compute_eigenbasis(g.L, g.M, 20).info().method == tec::EigenMethod::single_shift);
  tec::EigenbasisOptions o;
  o.slice_size = 10;
  const auto b = tec::compute_eigenbasis(g.L, g.M, 40, o);
  CHECK(b.info().method == tec::EigenMethod::sliced);
  CHECK(max_rel_eig_error(b, g.exact) < 1e-10);
}

TEST_CASE("two components give two zero eigenvalues, each constant on one component") {
  const auto g = tec::test::two_components(grid_laplacian<double>(15, 12));
  for (auto method : {tec::EigenMethod::single_shift, tec::EigenMethod::sliced}) {
    tec::EigenbasisOptions o;
    o.method = method;
    o.slice_size = 8;
    const auto b = tec::compute_eigenbasis(g.L, g.M, 24, o);
    CHECK(std::abs(b.eigenvalues()[0]) < 1e-9);
    CHECK(std::abs(b.eigenvalues()[1]) < 1e-9);
    CHECK(b.eigenvalues()[2] > 1.0);
    CHECK(max_rel_eig_error(b, g.exact) < 1e-9);
    CHECK(check(g.L, g.M, b).orth < 1e-13);
  }
}

TEST_CASE("check_target_reachable: near-zero eigenvalues beyond the first and the target on the other part") {
  const auto one = grid_laplacian<double>(15, 12);
  const auto g = tec::test::two_components(one);
  const Index n = one.L.rows();  // points 0..n-1: part A, n..2n-1: part B
  const auto b = tec::compute_eigenbasis(g.L, g.M, 24);
  CHECK(tec::near_zero_eigenvalues(b) == 2);
  CHECK(tec::near_zero_eigenvalues(tec::compute_eigenbasis(one.L, one.M, 12)) == 1);
  Eigen::VectorXd target = Eigen::VectorXd::Zero(2 * n);
  target.segment(n + 10, 20).setOnes();  // all of it on part B
  const std::vector<Index> on_a{3}, on_b{n + 40}, both{5, n + 7}, twice_a{2, 50};
  const std::string msg = tec::check_target_reachable(b, target, on_a);
  INFO(msg);
  CHECK(msg.find("2 eigenvalues near 0") != std::string::npos);
  CHECK(msg.find("at least 2 disconnected parts") != std::string::npos);
  CHECK(msg.find("100 % of the target lies on parts no agent starts on") != std::string::npos);
  CHECK(msg.find("Start an agent on each part") != std::string::npos);
  CHECK(tec::check_target_reachable(b, target, twice_a).find("100 %") != std::string::npos);
  CHECK(tec::check_target_reachable(b, target, on_b).empty());
  CHECK(tec::check_target_reachable(b, target, both).empty());
  // Half on each part, one agent on A: half out of reach (the parts have equal mass).
  target.segment(10, 20).setOnes();
  CHECK(tec::check_target_reachable(b, target, on_a).find(" 50 % of the target") != std::string::npos);
  // A connected basis never complains.
  const auto c = tec::compute_eigenbasis(one.L, one.M, 12);
  CHECK(tec::check_target_reachable(c, Eigen::VectorXd::Ones(n), std::vector<Index>{0}).empty());
  CHECK_THROWS_AS(tec::check_target_reachable(b, Eigen::VectorXd::Ones(3), on_a), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::check_target_reachable(b, target, std::vector<Index>{2 * n}), tec::InvalidArgument);
}

TEST_CASE("float instantiation") {
  const auto g = grid_laplacian<float>(20, 20);
  const auto b = tec::compute_eigenbasis(g.L, g.M, 12);
  REQUIRE(b.n_eigen() == 12);
  for (Index k = 1; k < 12; ++k) CHECK(std::abs(b.eigenvalues()[k] - g.exact[k]) < 2e-3f * g.exact[k]);
  const Eigen::MatrixXf phi = b.phi();
  CHECK((phi.transpose() * g.M.asDiagonal() * phi - Eigen::MatrixXf::Identity(12, 12)).cwiseAbs().maxCoeff() < 1e-3f);
}

TEST_CASE("float is solved in double and rounded") {
  // (Spectra instantiated once per program: docs/build-time.md)
  const auto g = grid_laplacian<float>(16, 16);
  const auto bf = tec::compute_eigenbasis(g.L, g.M, 10);
  const Eigen::SparseMatrix<double> Ld = g.L.cast<double>();
  const auto bd = tec::compute_eigenbasis(Ld, Eigen::VectorXd(g.M.cast<double>()), 10);
  CHECK((bf.eigenvalues() - bd.eigenvalues().cast<float>()).norm() == 0.0f);
  CHECK((bf.phi() - bd.phi().cast<float>()).norm() == 0.0f);
  CHECK(bf.info().max_residual == bd.info().max_residual);
  CHECK(bf.info().max_residual <= 1e-8);  // double's bound
}

TEST_CASE("bad arguments are InvalidArgument, naming the problem") {
  const auto g = grid_laplacian<double>(10, 10);
  CHECK_THROWS_AS(tec::compute_eigenbasis(g.L, g.M, 0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::compute_eigenbasis(g.L, g.M, 100), tec::InvalidArgument);
  CHECK_THROWS_WITH(tec::compute_eigenbasis(g.L, g.M, 100), Catch::Contains("nK = 100"));
  Eigen::VectorXd bad = g.M;
  bad[7] = -1;
  CHECK_THROWS_WITH(tec::compute_eigenbasis(g.L, bad, 5), Catch::Contains("M[7]"));
  CHECK_THROWS_AS(tec::compute_eigenbasis(g.L, Eigen::VectorXd(g.M.head(50)), 5), tec::InvalidArgument);
  Eigen::SparseMatrix<double> asym = g.L;
  asym.coeffRef(0, 1) += 0.5;
  CHECK_THROWS_WITH(tec::compute_eigenbasis(asym, g.M, 5), Catch::Contains("not symmetric"));
  Eigen::SparseMatrix<double> nan = g.L;
  nan.coeffRef(3, 3) = NAN;
  CHECK_THROWS_AS(tec::compute_eigenbasis(nan, g.M, 5), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::Eigenbasisd(tec::Eigenbasisd::Matrix::Zero(4, 2), Eigen::Vector2d(2, 1), Eigen::Vector4d::Ones()),
                  tec::InvalidArgument);
}

TEST_CASE("non-convergence is a NumericalError that says what to change") {
  const auto g = grid_laplacian<double>(30, 30);
  tec::EigenbasisOptions o;
  o.method = tec::EigenMethod::single_shift;
  o.max_iterations = 1;
  o.ncv = 41;
  o.tolerance = 1e-14;
  CHECK_THROWS_AS(tec::compute_eigenbasis(g.L, g.M, 40, o), tec::NumericalError);
  CHECK_THROWS_WITH(tec::compute_eigenbasis(g.L, g.M, 40, o), Catch::Contains("max_iterations") &&
                                                                  Catch::Contains("connectivity"));
}

TEST_CASE("verify_eigenpairs rejects pairs that are not eigenpairs") {
  const auto g = grid_laplacian<double>(12, 12);
  const auto b = tec::compute_eigenbasis(g.L, g.M, 6);
  Dense v = b.phi();
  Eigen::VectorXd lam = b.eigenvalues();
  v.col(3) += 1e-3 * v.col(4);  // no longer an eigenvector (and not orthonormal)
  CHECK_THROWS_AS(tec::verify_eigenpairs<double>(g.L, g.M, lam, v), tec::NumericalError);
  // Duplicate vectors are linearly dependent.
  v = b.phi();
  v.col(2) = v.col(1);
  lam[2] = lam[1];
  CHECK_THROWS_WITH(tec::verify_eigenpairs<double>(g.L, g.M, lam, v), Catch::Contains("linearly independent"));
  // Exact pairs pass and stay put.
  const auto again = tec::verify_eigenpairs<double>(g.L, g.M, b.eigenvalues(), Dense(b.phi()));
  CHECK_THAT(Dense(again.phi()), tec::test::IsClose(Dense(b.phi()), 1e-12));
}

#include <tec/cloud/sampling.hpp>
#include <tec/spectral/laplacian.hpp>

TEST_CASE("bunny 2996, nK = 100: slicing equals the single-shift solve on an irregular spectrum") {
  const auto cloud = tec::bunny_cloud<double>(TEC_DATA_DIR, 2996);
  const auto lm = tec::point_cloud_laplacian(cloud);
  tec::EigenbasisOptions o;
  o.method = tec::EigenMethod::single_shift;
  const auto one = tec::compute_eigenbasis(lm, 100, o);
  o.method = tec::EigenMethod::sliced;
  const auto sliced = tec::compute_eigenbasis(lm, 100, o);
  INFO("fallback: " << sliced.info().fallback_reason);
  REQUIRE(sliced.info().method == tec::EigenMethod::sliced);
  CHECK(sliced.info().inertia_count >= 100);
  double worst = 0;
  for (Index k = 1; k < 100; ++k)
    worst = std::max(worst, std::abs(sliced.eigenvalues()[k] - one.eigenvalues()[k]) / one.eigenvalues()[k]);
  CHECK(worst < 1e-9);
  CHECK(std::abs(one.eigenvalues()[0]) < 1e-9 * one.eigenvalues()[1]);
  const Check c = check(lm.L, lm.M, sliced);
  CHECK(c.orth < 1e-13);
  CHECK(c.residual < 3e-8);
  CHECK(sliced.info().max_residual < 1e-10);
}

// ---- the subspace eigenbasis for large clouds and the size rule (subspace_eigenbasis.hpp) ----
#include <tec/spectral/subspace_eigenbasis.hpp>

namespace {
struct SubspaceCase {
  tec::PointCloudd cloud;
  tec::LaplacianMatrices<double> lm;
  tec::Eigenbasisd exact;
};
const SubspaceCase& bunny_4000() {
  static const SubspaceCase c = [] {
    SubspaceCase s;
    s.cloud = tec::bunny_cloud<double>(TEC_DATA_DIR, 4000);
    s.lm = tec::point_cloud_laplacian(s.cloud);
    s.exact = tec::compute_eigenbasis(s.lm, 40);
    return s;
  }();
  return c;
}
}  // namespace

TEST_CASE("subspace eigenbasis (bunny 4000, nK = 30): upper bounds within 10% of the exact, M-orthonormal") {
  const auto& c = bunny_4000();
  const Index nK = 30;
  tec::SubspaceEigenbasisReport report;
  const auto sub = tec::compute_subspace_eigenbasis(c.cloud.positions, c.lm.L, c.lm.M, nK, {.residuals = true}, &report);
  REQUIRE(sub.n_eigen() == nK);
  REQUIRE(sub.n_points() == 4000);
  CHECK(sub.info().method == tec::EigenMethod::subspace);
  CHECK(report.basis_size > nK);
  CHECK(report.basis_size <= 3 * report.centres);
  const Check k = check(c.lm.L, c.lm.M, sub);
  CHECK(k.orth < 1e-9);
  CHECK(sub.info().orthonormality < 1e-9);
  CHECK(sub.info().max_eigen_residual > 0);  // asked for: measured (an approximation is not exact)
  CHECK(sub.info().max_eigen_residual < 10.0);  // measured 4.5: relative to small eigenvalues
  CHECK(std::abs(sub.eigenvalues()[0]) < 1e-6 * sub.eigenvalues()[1]);  // constants are in the span
  double worst = 0;
  for (Index i = 1; i < nK; ++i) {
    const double e = c.exact.eigenvalues()[i];
    const double s = sub.eigenvalues()[i];
    INFO("k = " << i << ": exact " << e << ", subspace " << s);
    CHECK(s >= e * (1 - 1e-8));  // Courant-Fischer: Ritz values bound from above
    worst = std::max(worst, (s - e) / e);
  }
  INFO("worst relative eigenvalue error " << worst);
  CHECK(worst < 0.10);  // measured 8.1% (m = 300 functions for 4000 points)
  // without the tangent-linear functions the same number of functions is much worse
  tec::SubspaceEigenbasisOptions constant_only;
  constant_only.linear = false;
  const auto flat = tec::compute_subspace_eigenbasis(c.cloud.positions, c.lm.L, c.lm.M, nK, constant_only);
  double worst_flat = 0;
  for (Index i = 1; i < nK; ++i)
    worst_flat = std::max(worst_flat, (flat.eigenvalues()[i] - c.exact.eigenvalues()[i]) / c.exact.eigenvalues()[i]);
  CHECK(worst_flat > worst);
  // one block inverse iteration with the fine operator brings it much closer
  tec::SubspaceEigenbasisOptions refine;
  refine.refinement_steps = 1;
  const auto refined = tec::compute_subspace_eigenbasis(c.cloud.positions, c.lm.L, c.lm.M, nK, refine);
  double worst_refined = 0;
  for (Index i = 1; i < nK; ++i)
    worst_refined =
        std::max(worst_refined, (refined.eigenvalues()[i] - c.exact.eigenvalues()[i]) / c.exact.eigenvalues()[i]);
  INFO("refined " << worst_refined << ", constant-only " << worst_flat);
  CHECK(worst_refined < worst / 4);
  CHECK(check(c.lm.L, c.lm.M, refined).orth < 1e-9);
}

TEST_CASE("size rule: exact below subspace_from_points, subspace from there, the override wins") {
  using tec::EigenSolver;
  tec::SizedEigenbasisOptions o;
  CHECK(tec::choose_eigen_solver(39999, 200, o) == EigenSolver::exact);
  CHECK(tec::choose_eigen_solver(40000, 200, o) == EigenSolver::subspace);
  CHECK(tec::choose_eigen_solver(40000, 2000, o) == EigenSolver::exact);  // m = 20000 is not below nP/4
  o.subspace_from_points = 1000;
  CHECK(tec::choose_eigen_solver(4000, 30, o) == EigenSolver::subspace);
  o.solver = EigenSolver::exact;
  CHECK(tec::choose_eigen_solver(1'000'000, 200, o) == EigenSolver::exact);
  o.solver = EigenSolver::subspace;
  CHECK(tec::choose_eigen_solver(100, 200, o) == EigenSolver::subspace);
  o.solver = EigenSolver::automatic;
  o.subspace_from_points = 0;
  CHECK_THROWS_AS(tec::choose_eigen_solver(100, 10, o), tec::InvalidArgument);

  const auto& c = bunny_4000();
  // the default rule keeps a 4000-point cloud on the exact path: the same result as compute_eigenbasis
  const auto by_size = tec::compute_eigenbasis_by_size(c.cloud.positions, c.lm.L, c.lm.M, 40);
  CHECK(by_size.info().method != tec::EigenMethod::subspace);
  CHECK((by_size.eigenvalues() - c.exact.eigenvalues()).cwiseAbs().maxCoeff() == 0.0);
  tec::SizedEigenbasisOptions forced;
  forced.solver = EigenSolver::subspace;
  CHECK(tec::compute_eigenbasis_by_size(c.cloud.positions, c.lm.L, c.lm.M, 20, forced).info().method ==
        tec::EigenMethod::subspace);
}

TEST_CASE("subspace eigenbasis: bad input is InvalidArgument naming the problem") {
  const auto& c = bunny_4000();
  const auto& X = c.cloud.positions;
  auto throws_with = [&](Index nK, const tec::SubspaceEigenbasisOptions& o, const std::string& what) {
    try {
      (void)tec::compute_subspace_eigenbasis(X, c.lm.L, c.lm.M, nK, o);
      FAIL("no exception for " << what);
    } catch (const tec::InvalidArgument& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(what) != std::string::npos);
    }
  };
  throws_with(0, {}, "nK = 0");
  throws_with(4000, {}, "nK = 4000");
  throws_with(500, {}, "m = 5000");  // basis_factor 10 x nK 500 > nP: m > n
  throws_with(30, {.basis_factor = 1.0}, "basis_factor");
  throws_with(30, {.support_factor = 0.9}, "support_factor");
  throws_with(30, {.refinement_steps = -1}, "refinement_steps");
  const Eigen::Matrix3Xd fewer = X.leftCols(3999);
  CHECK_THROWS_AS(tec::compute_subspace_eigenbasis(fewer, c.lm.L, c.lm.M, 30), tec::InvalidArgument);
  Eigen::VectorXd bad_mass = c.lm.M;
  bad_mass[17] = -1;
  try {
    (void)tec::compute_subspace_eigenbasis(X, c.lm.L, bad_mass, 30);
    FAIL("negative mass accepted");
  } catch (const tec::InvalidArgument& e) {
    CHECK(std::string(e.what()).find("M[17]") != std::string::npos);
  }
  tec::EigenbasisOptions exact;
  exact.method = tec::EigenMethod::subspace;
  CHECK_THROWS_AS(tec::compute_eigenbasis(c.lm, 10, exact), tec::InvalidArgument);
}

TEST_CASE("Weyl's rule for nK: eigenpairs_for_detail and resolved_wavelength invert each other") {
  CHECK(tec::eigenpairs_for_detail(1.0, std::sqrt(std::numbers::pi / 200.0) * (1 + 1e-12)) == 200);
  CHECK(tec::eigenpairs_for_detail(0.6, 0.03) == static_cast<Index>(std::ceil(std::numbers::pi * 0.6 / 9e-4)));
  const double l = tec::resolved_wavelength(0.057, 200);
  CHECK(tec::eigenpairs_for_detail(0.057 * 10, l * (1 + 1e-12)) == 2000);  // ten times the area, ten times nK
  CHECK_THROWS_AS(tec::eigenpairs_for_detail(0.0, 0.01), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::eigenpairs_for_detail(1.0, -1.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::resolved_wavelength(1.0, 0), tec::InvalidArgument);
}
