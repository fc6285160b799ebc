// The potential's gradient (Eqs. 32-33): exact for cubics in the tangent coordinates, at
// the projected agent (not at a neighbour), and close to the surface gradient of a smooth
// field on a sphere.
#include <tec/ergodic/ergodic.hpp>

#include "ergodic/ergodic_fixture.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

using tec::Index;

TEST_CASE("cubic gradient is exact for cubic heights, in any tilted plane") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    tec::TangentFrame<double> f;
    f.normal = Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized();
    tec::tangent_basis(f.normal, f.t1, f.t2);
    f.origin = Eigen::Vector3d(U(rng), U(rng), U(rng));
    f.ok = true;
    double A[10];
    for (double& a : A) a = U(rng);
    const int n = 20;
    Eigen::Matrix3Xd X(3, n);
    std::vector<Index> idx;
    Eigen::VectorXd h(n);
    for (int i = 0; i < n; ++i) {
      const double x = 0.004 * U(rng), y = 0.004 * U(rng), z = 0.001 * U(rng);  // off-plane offsets ignored
      X.col(i) = f.origin + x * f.t1 + y * f.t2 + z * f.normal;
      h[i] = A[0] + A[1] * x + A[2] * y + A[3] * x * x + A[4] * x * y + A[5] * y * y + A[6] * x * x * x +
             A[7] * x * x * y + A[8] * x * y * y + A[9] * y * y * y;
      idx.push_back(i);
    }
    const auto g = tec::cubic_gradient(f, X, idx, h, tec::GaussianFootprintd(0.005));
    REQUIRE(g.degree == 3);
    CHECK(g.d_xi == Approx(A[1]).epsilon(1e-8));
    CHECK(g.d_eta == Approx(A[2]).epsilon(1e-8));
    const Eigen::Vector3d expect = A[1] * f.t1 + A[2] * f.t2;
    CHECK((g.gradient - expect).norm() < 1e-8 * expect.norm());
  }
}

TEST_CASE("cubic gradient falls back to lower degrees on too few points") {
  tec::TangentFrame<double> f;
  f.ok = true;
  Eigen::Matrix3Xd X(3, 4);
  X << 0.001, -0.001, 0.0, 0.002, 0.0, 0.001, -0.002, 0.001, 0, 0, 0, 0;
  std::vector<Index> idx{0, 1, 2, 3};
  Eigen::VectorXd h(4);
  for (int i = 0; i < 4; ++i) h[i] = 1.0 + 3.0 * X(0, i) - 2.0 * X(1, i);
  const auto g = tec::cubic_gradient(f, X, idx, h, tec::DiskFootprintd(0.01));
  CHECK(g.degree == 1);
  CHECK(g.d_xi == Approx(3.0).epsilon(1e-10));
  CHECK(g.d_eta == Approx(-2.0).epsilon(1e-10));
}

TEST_CASE("gradient of a known field on a sphere is its tangential part") {
  const auto& sc = tec::test::sphere_scene();
  // u(x) = a·x + 30 (x·b)^2 restricted to the sphere; surface gradient (I − nnᵀ) ∇u.
  const Eigen::Vector3d a(1.0, -2.0, 0.5), b(0.2, 0.7, -0.4);
  Eigen::VectorXd u(sc.X.cols());
  for (Index i = 0; i < u.size(); ++i) u[i] = a.dot(sc.X.col(i)) + 30.0 * std::pow(b.dot(sc.X.col(i)), 2);
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  double worst = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Vector3d dir = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
    const Eigen::Vector3d agent = dir * (sc.radius + 0.001);
    tec::Neighborsd nb;
    sc.tree.knn(agent, 20, nb);
    const auto f = tec::tangent_frame(sc.X, nb.indices, agent, dir);
    REQUIRE(f.ok);
    Eigen::VectorXd hv(20);
    for (int j = 0; j < 20; ++j) hv[j] = u[nb.indices[static_cast<std::size_t>(j)]];
    const auto g = tec::cubic_gradient(f, sc.X, nb.indices, hv, tec::GaussianFootprintd(0.0075));
    const Eigen::Vector3d x = f.origin;
    const Eigen::Vector3d grad = a + 60.0 * b.dot(x) * b;
    const Eigen::Vector3d n = x.normalized();
    const Eigen::Vector3d expect = grad - n * n.dot(grad);
    worst = std::max(worst, (g.gradient - expect).norm() / expect.norm());
    CHECK(std::abs(g.gradient.dot(f.normal)) < 1e-12);
  }
  INFO("worst relative error " << worst);
  CHECK(worst < 2e-2);  // curvature: h ~ 4.5 mm on R = 50 mm
}
