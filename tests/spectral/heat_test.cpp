// Heat integrators: mass conservation, maximum principles, spectral vs implicit vs the exact
// semi-discrete flow as nK grows, the coefficient-state form against the two-pass loop over
// hundreds of steps, and no allocation per step (Eigen's and the global operator new).
#define EIGEN_RUNTIME_NO_MALLOC
#include <tec/spectral/heat.hpp>

#include "spectral/fem_grid.hpp"
#include "support/approx.hpp"

#include <Eigen/Eigenvalues>

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include "support/allocation_counter.hpp"

// Every member compiles for both scalars.
template class tec::SpectralHeatIntegrator<double>;
template class tec::SpectralHeatIntegrator<float>;
template class tec::ImplicitHeatIntegrator<double>;
template class tec::ImplicitHeatIntegrator<float>;
template class tec::SpectralHeatState<double>;
template class tec::SpectralHeatState<float>;
template class tec::Eigenbasis<float>;

namespace {

using tec::Index;
using tec::test::grid_laplacian;
using Dense = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;

struct Fixture {
  tec::test::GridLaplacian<double> g;
  tec::Eigenbasisd basis;
  Fixture(int nx, int ny, Index nK) : g(grid_laplacian<double>(nx, ny)), basis(tec::compute_eigenbasis(g.L, g.M, nK)) {}
};

Vec random_positive(Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(0.0, 1.0);
  Vec u(n);
  for (Index i = 0; i < n; ++i) u[i] = d(rng);
  return u;
}

// The exact semi-discrete flow e^{−t M⁻¹L} u via a dense generalized eigendecomposition.
Vec exact_flow(const tec::test::GridLaplacian<double>& g, const Vec& u, double t) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Dense> es(Dense(g.L), Dense(g.M.asDiagonal()));
  const Dense& V = es.eigenvectors();  // M-orthonormal
  const Vec a = V.transpose() * g.M.cwiseProduct(u);
  return V * ((-t * es.eigenvalues().array()).exp() * a.array()).matrix();
}

double m_norm(const Vec& u, const Vec& M) { return std::sqrt(u.dot(M.cwiseProduct(u))); }

}  // namespace

TEST_CASE("diffusion_time_step is alpha h^2 (Eq. 21) and rejects bad input") {
  CHECK(tec::diffusion_time_step(10.0, 2.363e-3) == Approx(5.583769e-5).epsilon(1e-6));
  CHECK(tec::diffusion_time_step(2.0f, 0.5f) == 0.5f);
  // The scalar is h's: a double alpha with a float h (the README's float variant) is a float dt.
  static_assert(std::is_same_v<decltype(tec::diffusion_time_step(10.0, 0.5f)), float>);
  CHECK(tec::diffusion_time_step(10.0, 0.5f) == 2.5f);
  CHECK_THROWS_AS(tec::diffusion_time_step(0.0, 1.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::diffusion_time_step(1.0, -1.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::diffusion_time_step(std::nan(""), 1.0), tec::InvalidArgument);
}

TEST_CASE("integrators reject bad construction arguments") {
  Fixture f(10, 10, 8);
  CHECK_THROWS_AS(tec::SpectralHeatIntegratord(f.basis, 0.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::SpectralHeatIntegratord(f.basis, INFINITY), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::ImplicitHeatIntegratord(f.g.L, f.g.M, -1.0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::ImplicitHeatIntegratord(f.g.L, Vec(f.g.M.head(50)), 1e-3), tec::InvalidArgument);
  Vec bad = f.g.M;
  bad[3] = 0;
  CHECK_THROWS_WITH(tec::ImplicitHeatIntegratord(f.g.L, bad, 1e-3), Catch::Contains("M[3]"));
  Eigen::SparseMatrix<double> neg = -f.g.L;  // negative definite: Cholesky of M + dt L fails
  CHECK_THROWS_AS(tec::ImplicitHeatIntegratord(neg, f.g.M, 1.0), tec::NumericalError);
}

// The integrator and the state keep references: temporaries must not compile.
static_assert(std::is_constructible_v<tec::SpectralHeatIntegratord, const tec::Eigenbasisd&, double>);
static_assert(!std::is_constructible_v<tec::SpectralHeatIntegratord, tec::Eigenbasisd, double>,
              "a temporary eigenbasis would dangle");
static_assert(!std::is_constructible_v<tec::SpectralHeatIntegratord, const tec::Eigenbasisd&&, double>);
static_assert(std::is_constructible_v<tec::SpectralHeatIntegratord, tec::Eigenbasisd&, double, tec::SpectralHeatOptions>);
static_assert(!std::is_constructible_v<tec::SpectralHeatIntegratord, tec::Eigenbasisd, double, tec::SpectralHeatOptions>);
static_assert(std::is_constructible_v<tec::SpectralHeatState<double>, const tec::SpectralHeatIntegratord&>);
static_assert(!std::is_constructible_v<tec::SpectralHeatState<double>, tec::SpectralHeatIntegratord>,
              "a temporary integrator would dangle");
static_assert(!std::is_constructible_v<tec::SpectralHeatField<double>, tec::SpectralHeatIntegratord>);

TEST_CASE("a state rebound to a moved integrator steps as before") {
  Fixture f(10, 10, 8);
  tec::SpectralHeatIntegratord h1(f.basis, 1e-3), h2(f.basis, 1e-3);
  tec::SpectralHeatState<double> s1(h1), s2(h2);
  Vec u0 = Vec::LinSpaced(f.basis.n_points(), 0.0, 1.0);
  s1.assign(u0);
  s2.assign(u0);
  tec::SpectralHeatIntegratord moved(std::move(h2));
  s2.rebind(moved);
  for (int t = 0; t < 5; ++t) {
    s1.step();
    s2.step();
  }
  Vec a(f.basis.n_points()), b(f.basis.n_points());
  s1.field(a);
  s2.field(b);
  CHECK((a - b).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("both integrators conserve the total heat 1^T M u") {
  Fixture f(30, 30, 60);
  const double dt = tec::diffusion_time_step(10.0, 1.0 / 29);
  tec::SpectralHeatIntegratord spectral(f.basis, dt);
  tec::ImplicitHeatIntegratord implicit(f.g.L, f.g.M, dt);
  const Vec u0 = random_positive(f.g.L.rows(), 7);
  const double mass0 = f.g.M.dot(u0);
  Vec us = u0, ui = u0;
  for (int s = 0; s < 200; ++s) {
    spectral.step(us);
    implicit.step(ui);
  }
  // Spectral: exact up to φ_0 being constant and e^{−λ_0 δt} = 1, i.e. to round-off.
  CHECK(std::abs(f.g.M.dot(us) - mass0) < 1e-12 * mass0);
  CHECK(std::abs(f.g.M.dot(ui) - mass0) < 1e-12 * mass0);
  // After many steps both tend to the mean.
  CHECK((us.array() - mass0 / f.g.M.sum()).abs().maxCoeff() < 1e-6);
}

TEST_CASE("implicit Euler obeys the discrete maximum principle exactly") {
  const auto g = grid_laplacian<double>(25, 20, 1.0, 0.8);
  for (double dt : {1e-5, 1e-3, 1e-1}) {
    tec::ImplicitHeatIntegratord implicit(g.L, g.M, dt);
    Vec u = random_positive(g.L.rows(), 11);
    Vec delta = Vec::Zero(g.L.rows());
    delta[137] = 1;
    for (int s = 0; s < 50; ++s) {
      const double lo = u.minCoeff(), hi = u.maxCoeff();
      implicit.step(u);
      implicit.step(delta);
      CHECK(u.minCoeff() >= lo - 1e-13 * hi);  // to round-off
      CHECK(u.maxCoeff() <= hi + 1e-13 * hi);
      CHECK(delta.minCoeff() >= -1e-15);
    }
  }
}

TEST_CASE("spectral step obeys the maximum principle within the truncation") {
  Fixture f(30, 24, 50);
  tec::SpectralHeatIntegratord spectral(f.basis, 2e-4);
  const Index n = f.g.L.rows();
  SECTION("u in span(Phi): exact (the exact heat flow of a band-limited field)") {
    Vec a = Vec::Zero(50);
    a[0] = 1.0 * std::sqrt(f.g.M.sum());  // constant 1
    std::mt19937 rng(3);
    std::normal_distribution<double> d(0, 0.05);
    for (Index k = 1; k < 50; ++k) a[k] = d(rng);
    Vec u(n);
    spectral.reconstruct(a, u);
    for (int s = 0; s < 100; ++s) {
      const double lo = u.minCoeff(), hi = u.maxCoeff();
      spectral.step(u);
      CHECK(u.minCoeff() >= lo - 1e-12);
      CHECK(u.maxCoeff() <= hi + 1e-12);
    }
  }
  SECTION("general u: violation at most |u - Pi u|_inf, and it shrinks as nK grows") {
    Vec delta = Vec::Zero(n);
    delta[300] = 1 / f.g.M[300];
    std::vector<double> undershoot;
    for (Index nK : {20, 80, 320}) {
      const auto basis = tec::compute_eigenbasis(f.g.L, f.g.M, nK);
      tec::SpectralHeatIntegratord h(basis, 2e-3);
      Vec proj(n), a(nK);
      h.project(delta, a);
      h.reconstruct(a, proj);
      const double trunc = (delta - proj).cwiseAbs().maxCoeff();
      Vec u = delta;
      h.step(u);
      CHECK(u.minCoeff() >= delta.minCoeff() - trunc - 1e-12);
      CHECK(u.maxCoeff() <= delta.maxCoeff() + trunc + 1e-12);
      undershoot.push_back(std::max(0.0, -u.minCoeff()) / u.maxCoeff());
    }
    CHECK(undershoot[2] < undershoot[0]);
    CHECK(undershoot[2] < 5e-3);
    CHECK(undershoot[1] < undershoot[0]);
  }
}

TEST_CASE("spectral and implicit agree as nK grows (and with the exact flow)") {
  const auto g = grid_laplacian<double>(24, 24);
  const Index n = g.L.rows();
  Vec u0 = Vec::Zero(n);
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i) u0[j * 24 + i] = 1;  // an indicator: many modes
  const double T = 0.01;
  const Vec exact = exact_flow(g, u0, T);
  // Implicit Euler with many small steps: first order in the step.
  const int N = 400;
  tec::ImplicitHeatIntegratord implicit(g.L, g.M, T / N);
  Vec ui = u0;
  for (int s = 0; s < N; ++s) implicit.step(ui);
  const double implicit_error = m_norm(ui - exact, g.M) / m_norm(exact, g.M);
  CHECK(implicit_error < 2e-3);
  std::vector<double> to_exact, to_implicit;
  for (Index nK : {8, 32, 128, 575}) {
    const auto basis = tec::compute_eigenbasis(g.L, g.M, nK, tec::EigenbasisOptions{.method = tec::EigenMethod::single_shift});
    tec::SpectralHeatIntegratord h(basis, T);
    Vec us = u0;
    h.step(us);
    to_exact.push_back(m_norm(us - exact, g.M) / m_norm(exact, g.M));
    to_implicit.push_back(m_norm(us - ui, g.M) / m_norm(exact, g.M));
  }
  for (std::size_t k = 1; k < to_exact.size(); ++k) {
    CHECK(to_exact[k] < to_exact[k - 1]);
    CHECK(to_implicit[k] < to_implicit[k - 1]);
  }
  CHECK(to_exact.back() < 1e-10);                    // all modes: the exact flow
  CHECK(to_implicit.back() < 1.01 * implicit_error);  // what is left is implicit Euler's time error
}

TEST_CASE("coefficient state equals the two-pass loop u <- H u, u <- u + s over hundreds of steps") {
  Fixture f(32, 28, 90);
  const Index n = f.g.L.rows();
  const double dt = tec::diffusion_time_step(10.0, 1.0 / 31);
  tec::SpectralHeatIntegratord heat(f.basis, dt);
  tec::SpectralHeatStated state(heat);
  const Vec u0 = random_positive(n, 5) / n;
  Vec u = u0;  // the two-pass reference
  state.assign(u0);
  std::mt19937 rng(42);
  std::uniform_int_distribution<Index> pick(0, n - 1);
  std::uniform_int_distribution<int> count(0, 25);
  std::uniform_real_distribution<double> value(0.0, 1.0 / n);
  Vec field(n), coeffs(90), ref_coeffs(90);
  double worst = 0, worst_eval = 0, worst_coeff = 0;
  for (int t = 0; t < 500; ++t) {
    heat.step(u);
    state.step();
    const int ns = count(rng);
    for (int k = 0; k < ns; ++k) {
      const Index i = pick(rng);
      const double v = value(rng);
      u[i] += v;
      state.add_source(i, v);
    }
    const double scale = u.cwiseAbs().maxCoeff();
    if (t % 10 == 0 || t == 499) {
      state.field(field);
      worst = std::max(worst, (field - u).cwiseAbs().maxCoeff() / scale);
      state.coefficients(coeffs);
      heat.project(u, ref_coeffs);
      worst_coeff = std::max(worst_coeff, (coeffs - ref_coeffs).cwiseAbs().maxCoeff() / ref_coeffs.cwiseAbs().maxCoeff());
      CHECK(std::abs(state.total_mass() - f.g.M.dot(u)) < 1e-12 * f.g.M.dot(u));
    }
    std::vector<Index> pts;
    for (int k = 0; k < 20; ++k) pts.push_back(pick(rng));
    Vec out(20);
    state.evaluate(pts, out);
    for (int k = 0; k < 20; ++k) {
      worst_eval = std::max(worst_eval, std::abs(out[k] - u[pts[static_cast<std::size_t>(k)]]) / scale);
      CHECK(state.value(pts[static_cast<std::size_t>(k)]) == out[k]);
    }
  }
  INFO("field " << worst << " evaluate " << worst_eval << " coefficients " << worst_coeff);
  CHECK(worst < 1e-12);
  CHECK(worst_eval < 1e-12);
  CHECK(worst_coeff < 1e-12);
  CHECK(worst > 0);  // the two forms really are computed differently
}

TEST_CASE("coefficient state with a persistent source tracked per changed point equals the two-pass loop") {
  Fixture f(30, 26, 100);
  const Index n = f.g.L.rows();
  tec::SpectralHeatIntegratord heat(f.basis, tec::diffusion_time_step(10.0, 1.0 / 29));
  tec::SpectralHeatStated state(heat);
  const Vec u0 = random_positive(n, 9) / n;
  Vec u = u0, s = Vec::Zero(n);
  state.assign(u0);
  std::mt19937 rng(17);
  std::uniform_int_distribution<Index> pick(0, n - 1);
  std::uniform_real_distribution<double> value(0.0, 1.0 / n);
  Vec field(n);
  double worst = 0;
  for (int t = 0; t < 400; ++t) {
    heat.step(u);
    state.step();
    for (int k = 0; k < 30; ++k) {  // the source changes under a "footprint"; sometimes to 0
      const Index i = pick(rng);
      s[i] = (k % 4 == 0) ? 0.0 : value(rng);
      state.set_source(i, s[i]);
    }
    u += s;
    const Index probe = pick(rng);
    CHECK(state.source(probe) == s[probe]);
    if (t % 20 == 0 || t == 399) {
      state.field(field);
      worst = std::max(worst, (field - u).cwiseAbs().maxCoeff() / u.cwiseAbs().maxCoeff());
      CHECK(std::abs(state.total_mass() - f.g.M.dot(u)) < 1e-12 * f.g.M.dot(u));
      const Index i = pick(rng);
      CHECK(std::abs(state.value(i) - u[i]) < 1e-12 * u.cwiseAbs().maxCoeff());
    }
  }
  INFO("worst " << worst);
  CHECK(worst < 1e-12);
  CHECK(worst > 0);
}

TEST_CASE("coefficient state: assign_coefficients, sources on one point, support bookkeeping") {
  Fixture f(12, 12, 20);
  tec::SpectralHeatIntegratord heat(f.basis, 1e-3);
  tec::SpectralHeatStated state(heat);
  Vec a = Vec::LinSpaced(20, 1.0, 0.0);
  state.assign_coefficients(a);
  CHECK(state.source_support().empty());
  state.add_source(5, 1.0);
  state.add_source(5, 2.0);
  state.add_source(9, 0.5);
  REQUIRE(state.source_support().size() == 2);
  Vec u(144);
  heat.reconstruct(a, u);
  u[5] += 3.0;
  u[9] += 0.5;
  Vec field(144);
  state.field(field);
  CHECK_THAT(field, tec::test::IsClose(u, 1e-13));
  state.step();
  heat.step(u);
  CHECK(state.source_support().empty());
  state.field(field);
  CHECK_THAT(field, tec::test::IsClose(u, 1e-13));
}

TEST_CASE("no allocation per step (EIGEN_RUNTIME_NO_MALLOC and operator new)") {
  Fixture f(30, 30, 64);
  const Index n = f.g.L.rows();
  tec::SpectralHeatIntegratord spectral(f.basis, 1e-3);
  tec::ImplicitHeatIntegratord implicit(f.g.L, f.g.M, 1e-3);
  tec::SpectralHeatStated state(spectral);
  Vec u = random_positive(n, 1), v = u, field(n), a(64), out(8);
  const std::vector<Index> pts{1, 5, 77, 300, 301, 302, 650, 899};
  state.assign(u);
  const long before = tec::test::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int t = 0; t < 50; ++t) {
    spectral.step(u);
    implicit.step(v);
    state.step();
    for (Index i = 0; i < 40; ++i) state.add_source((i * 37 + t) % n, 1e-3);
    for (Index i = 0; i < 30; ++i) state.set_source((i * 53 + 7 * t) % n, 1e-3 * double(t % 3));
    state.evaluate(pts, out);
    (void)state.value(3);
  }
  state.field(field);
  state.coefficients(a);
  spectral.project(u, a);
  spectral.reconstruct(a, u);
  state.assign(u);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(tec::test::allocation_count() == before);
  CHECK(std::isfinite(field.sum() + v.sum() + out.sum()));
}

TEST_CASE("float instantiation") {
  const auto g = grid_laplacian<float>(16, 16);
  const auto basis = tec::compute_eigenbasis(g.L, g.M, 20);
  tec::SpectralHeatIntegratorf spectral(basis, 1e-3f);
  tec::ImplicitHeatIntegratorf implicit(g.L, g.M, 1e-3f);
  Eigen::VectorXf u = Eigen::VectorXf::Ones(256), v = u;
  u[10] = 5;
  v[10] = 5;
  const float m0 = g.M.dot(u);
  for (int s = 0; s < 20; ++s) {
    spectral.step(u);
    implicit.step(v);
  }
  CHECK(std::abs(g.M.dot(u) - m0) < 1e-4f * m0);
  CHECK(std::abs(g.M.dot(v) - m0) < 1e-5f * m0);
}
