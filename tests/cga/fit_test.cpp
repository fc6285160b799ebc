// tec/cga sphere/plane fit (Eqs. 23-26), projection (Eq. 27), normal line (Eq. 28), tangent
// plane (Eq. 29): exact recovery without noise, bounded error with noise, degenerate statuses.

#include "cga_test_util.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <vector>

using namespace tec::cga;
using tec::Vector3;
using tec::cga::test::Rng;
using tec::cga::test::tol;

namespace {
template <class S>
using Points = Eigen::Matrix<S, 3, Eigen::Dynamic>;

/// k points on a spherical cap of the sphere (c, r) within `half_angle` of the direction `axis`.
template <class S>
Points<S> sphere_patch(Rng& rng, const Vector3<S>& c, S r, const Vector3<S>& axis, double half_angle, int k, double noise = 0) {
  Points<S> p(3, k);
  const Vector3<S> u = axis.unitOrthogonal(), w = axis.cross(u);
  for (int i = 0; i < k; ++i) {
    const double th = half_angle * std::sqrt(rng.uniform(0, 1)), ph = rng.uniform(0, 6.283185307179586);
    const Vector3<S> d = (axis * S(std::cos(th)) + (u * S(std::cos(ph)) + w * S(std::sin(ph))) * S(std::sin(th))).normalized();
    p.col(i) = c + d * S(r + noise * rng.uniform());
  }
  return p;
}

template <class S>
Points<S> plane_patch(Rng& rng, const Vector3<S>& o, const Vector3<S>& n, double size, int k, double noise = 0) {
  Points<S> p(3, k);
  const Vector3<S> u = n.unitOrthogonal(), w = n.cross(u);
  for (int i = 0; i < k; ++i)
    p.col(i) = o + u * S(size * rng.uniform()) + w * S(size * rng.uniform()) + n * S(noise * rng.uniform());
  return p;
}
}  // namespace

TEMPLATE_TEST_CASE("fit recovers spheres and planes exactly without noise", "[cga][fit]", float, double) {
  using S = TestType;
  Rng rng(201);
  for (int trial = 0; trial < 20; ++trial) {
    // a 5 mm-scale patch half a metre from the origin, as in the exploration step
    const Vector3<S> c = rng.vec3<S>(-0.5, 0.5);
    const S r = S(rng.uniform(0.01, 0.2));
    const Vector3<S> axis = rng.unit3<S>();
    const Points<S> p = sphere_patch<S>(rng, c, r, axis, 0.5, 20);
    const SurfaceFit<S> fit = fit_sphere_or_plane(p);
    REQUIRE(fit.kind == SurfaceKind::sphere);
    const double t = std::is_same_v<S, float> ? 2e-4 : 1e-9;  // relative to the radius
    CHECK_THAT(fit.center(), tec::test::IsClose(c, t * double(r)));
    CHECK(std::abs(double(fit.radius() - r)) < t * double(r));
    CHECK(double(fit.rms_distance) < t * double(r));
    // the same through the other entry points
    std::vector<Vector3<S>> pts;
    for (int i = 0; i < p.cols(); ++i) pts.emplace_back(p.col(i));
    const SurfaceFit<S> f2 = fit_sphere_or_plane(std::span<const Vector3<S>>(pts));
    CHECK_THAT(f2.center(), tec::test::IsClose(fit.center(), 1e-3 * t * double(r)));
    std::vector<int> idx{19, 3, 5, 7, 11, 13, 0, 1, 2};
    const SurfaceFit<S> f3 = fit_sphere_or_plane_at(p, idx);
    CHECK_THAT(f3.center(), tec::test::IsClose(c, 10 * t * double(r)));
    // planes
    const Vector3<S> n = rng.unit3<S>();
    const Points<S> q = plane_patch<S>(rng, c, n, 0.01, 20);
    const SurfaceFit<S> pf = fit_sphere_or_plane(q);
    REQUIRE(pf.kind == SurfaceKind::plane);
    const double sign = pf.normal().dot(n) > 0 ? 1.0 : -1.0;
    CHECK_THAT(Vector3<S>(pf.normal() * S(sign)), tec::test::IsClose(n, std::is_same_v<S, float> ? 1e-3 : 1e-9));
    CHECK(std::abs(double(pf.offset()) * sign - double(n.dot(c))) < (std::is_same_v<S, float> ? 2e-5 : 1e-11));
  }
}

TEST_CASE("fit: the paper's matrix (Eqs. 24-25) is built from w = [x, -1, -x²/2]", "[cga][fit]") {
  // P·σ must equal w·v for the eigenvector layout v = [u, b, a]: check on random data, and that
  // the fitted σ annihilates the points: P_i · X* = 0 (Eq. 23 at its minimum, no noise).
  Rng rng(7);
  const Points<double> p = sphere_patch<double>(rng, Vector3<double>(0.1, -0.2, 0.3), 0.05, Vector3<double>::UnitZ(), 1.0, 12);
  const SurfaceFitd fit = fit_sphere_or_plane(p);
  REQUIRE(fit.is_sphere());
  for (int i = 0; i < p.cols(); ++i) CHECK(std::abs(scalar_product(Pointd(Vector3<double>(p.col(i))), fit.dual)) < 1e-13);
  const Vector3<double> x(0.3, 0.4, -0.5);
  const DualSphered s(Vector3<double>(1, 2, 3), 0.7);
  Eigen::Matrix<double, 5, 1> w, v;
  w << x, -1, -0.5 * x.squaredNorm();
  v << s.get(blade::e1), s.get(blade::e2), s.get(blade::e3), s.get(blade::ei), s.get(blade::e0);
  CHECK(std::abs(w.dot(v) - scalar_product(Pointd(x), s)) < 1e-14);
}

TEMPLATE_TEST_CASE("fit with noise stays within bounds, and with weights", "[cga][fit]", float, double) {
  using S = TestType;
  Rng rng(301);
  const double noise = 1e-4;  // 0.1 mm on a 5 cm sphere, 20 points
  double worst_c = 0, worst_r = 0, worst_n = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3<S> c = rng.vec3<S>(-0.5, 0.5);
    const S r = S(0.05);
    const Points<S> p = sphere_patch<S>(rng, c, r, rng.unit3<S>(), 0.6, 20, noise);
    const SurfaceFit<S> fit = fit_sphere_or_plane(p);
    REQUIRE(fit.is_sphere());
    worst_c = std::max(worst_c, double((fit.center() - c).norm()));
    worst_r = std::max(worst_r, std::abs(double(fit.radius() - r)));
    CHECK(double(fit.rms_distance) < noise);
    const Vector3<S> n = rng.unit3<S>();
    const SurfaceFit<S> pf = fit_sphere_or_plane(plane_patch<S>(rng, c, n, 0.005, 20, noise));
    REQUIRE(pf.ok());
    const Vector3<S> pn = pf.is_plane() ? pf.normal() : Vector3<S>((Vector3<S>(c) - pf.center()).normalized());
    worst_n = std::max(worst_n, 1.0 - std::abs(double(pn.dot(n))));
  }
  INFO("worst centre error " << worst_c << ", radius error " << worst_r << ", normal 1-|cos| " << worst_n);
  CHECK(worst_c < 0.1 * 0.05);  // a 60° cap with 0.2 % noise: centre within 10 % of r
  CHECK(worst_r < 0.1 * 0.05);
  CHECK(worst_n < 1e-3);        // ±0.1 mm on a 1 cm patch: normal within ~2.5°
  // weights: outliers with zero weight are ignored
  const Vector3<S> c(S(0.2), S(0.1), S(0.4));
  Points<S> p = sphere_patch<S>(rng, c, S(0.03), Vector3<S>::UnitZ(), 0.8, 24);
  Eigen::Matrix<S, Eigen::Dynamic, 1> w = Eigen::Matrix<S, Eigen::Dynamic, 1>::Ones(24);
  for (int i = 0; i < 4; ++i) {
    p.col(i) += Vector3<S>(S(0.01), S(-0.02), S(0.015));
    w(i) = S(0);
  }
  const SurfaceFit<S> fw = fit_sphere_or_plane(p, w);
  REQUIRE(fw.is_sphere());
  CHECK_THAT(fw.center(), tec::test::IsClose(c, std::is_same_v<S, float> ? 1e-4 : 1e-10));
  const SurfaceFit<S> fu = fit_sphere_or_plane(p);
  CHECK(double((fu.center() - c).norm()) > 1e-3);  // unweighted, the outliers do move it
}

TEMPLATE_TEST_CASE("fit degenerate inputs give a clear status", "[cga][fit]", float, double) {
  using S = TestType;
  Rng rng(401);
  Points<S> three(3, 3);
  three << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  CHECK(fit_sphere_or_plane(three).kind == SurfaceKind::too_few_points);
  CHECK(fit_sphere_or_plane(Points<S>(3, 0)).kind == SurfaceKind::too_few_points);
  Points<S> line(3, 10);
  for (int i = 0; i < 10; ++i) line.col(i) = Vector3<S>(S(0.1), S(0.2), S(0.3)) + Vector3<S>(S(1), S(2), S(-1)) * S(0.01 * i);
  CHECK(fit_sphere_or_plane(line).kind == SurfaceKind::degenerate);
  Points<S> same(3, 6);
  same.colwise() = Vector3<S>(S(1), S(2), S(3));
  CHECK(fit_sphere_or_plane(same).kind == SurfaceKind::degenerate);
  Points<S> circle(3, 8);
  for (int i = 0; i < 8; ++i) circle.col(i) = Vector3<S>(S(std::cos(0.7 * i)), S(std::sin(0.7 * i)), S(0.5));
  CHECK(fit_sphere_or_plane(circle).kind == SurfaceKind::degenerate);
  // a nearly planar patch of a 10 km sphere is reported as a plane
  const Points<S> flat = sphere_patch<S>(rng, Vector3<S>(S(0), S(0), S(-1e4)), S(1e4), Vector3<S>::UnitZ(), 1e-6, 20);
  const SurfaceFit<S> ff = fit_sphere_or_plane(flat);
  CHECK(ff.kind == SurfaceKind::plane);
  CHECK(std::abs(double(ff.normal().z())) > 1 - 1e-4);
  // weights: fewer than four positive weights
  Points<S> four = sphere_patch<S>(rng, Vector3<S>::Zero(), S(1), Vector3<S>::UnitZ(), 1.0, 6);
  Eigen::Matrix<S, Eigen::Dynamic, 1> w = Eigen::Matrix<S, Eigen::Dynamic, 1>::Zero(6);
  w(0) = w(1) = w(2) = S(1);
  CHECK(fit_sphere_or_plane(four, w).kind == SurfaceKind::too_few_points);
}

TEMPLATE_TEST_CASE("projection, normal line and tangent plane (Eqs. 27-29)", "[cga][fit]", float, double) {
  using S = TestType;
  Rng rng(501);
  const double t = 20 * tol<S>();
  for (int trial = 0; trial < 30; ++trial) {
    const Vector3<S> c = rng.vec3<S>();
    const S r = S(rng.uniform(0.1, 1));
    const Sphere<S> sp(c, r);
    const Vector3<S> x = rng.vec3<S>(-2, 2);
    const Vector3<S> expect = c + (x - c).normalized() * r;
    const auto pp = project(Point<S>(x), sp);
    REQUIRE(pp.has_value());
    CHECK_THAT(pp->position(), tec::test::IsClose(expect, t));
    CHECK(std::abs(double(scalar_product(*pp, sp.dual_sphere()))) < t);  // lands on the sphere
    // plane
    const Vector3<S> n = rng.unit3<S>();
    const S d = S(rng.uniform());
    const Plane<S> e(n, d);
    const auto pe = project(Point<S>(x), e);
    REQUIRE(pe.has_value());
    CHECK_THAT(pe->position(), tec::test::IsClose(Vector3<S>(x - n * (n.dot(x) - d)), t));
    // normal line and tangent plane (Eqs. 28-29) on a sphere fit
    const Points<S> pts = sphere_patch<S>(rng, c, r, Vector3<S>((x - c).normalized()), 0.3, 20);
    const TangentSpace<S> ts = tangent_space(pts, x);
    REQUIRE(ts.ok);
    REQUIRE(ts.fit.is_sphere());
    const double tf = std::is_same_v<S, float> ? 1e-3 : 1e-8;
    CHECK_THAT(ts.position, tec::test::IsClose(expect, tf));
    CHECK_THAT(ts.normal, tec::test::IsClose(Vector3<S>((x - c).normalized()), tf));  // outward by default
    CHECK_THAT(ts.normal_line.direction(), tec::test::IsClose(ts.normal, t));
    CHECK(double(ts.normal_line.distance(c)) < tf);  // the normal passes through the centre
    CHECK(double(ts.normal_line.distance(ts.position)) < t);
    CHECK_THAT(ts.tangent_plane.normal(), tec::test::IsClose(ts.normal, tf));
    CHECK(std::abs(double(ts.tangent_plane.signed_distance(ts.position))) < tf);
    CHECK(std::abs(double(ts.distance - ((x - c).norm() - r))) < tf);
    // the hint flips the orientation
    const TangentSpace<S> th = tangent_space(pts, x, Vector3<S>(-ts.normal));
    CHECK_THAT(th.normal, tec::test::IsClose(Vector3<S>(-ts.normal), t));
    CHECK_THAT(th.normal_line.direction(), tec::test::IsClose(th.normal, t));
    CHECK_THAT(th.tangent_plane.normal(), tec::test::IsClose(th.normal, tf));
    // plane fit: normal +n (by the fit's sign), projection is the orthogonal one
    const Points<S> flat = plane_patch<S>(rng, c, n, 0.05, 20);
    const TangentSpace<S> tp = tangent_space(flat, x, n);
    REQUIRE(tp.ok);
    REQUIRE(tp.fit.is_plane());
    CHECK_THAT(tp.normal, tec::test::IsClose(n, tf));
    CHECK_THAT(tp.position, tec::test::IsClose(Vector3<S>(x - n * n.dot(x - c)), tf));
    CHECK_THAT(tp.tangent_plane.normal(), tec::test::IsClose(n, tf));
  }
  // the agent at the sphere centre has no unique projection
  const Sphere<S> unit(Vector3<S>::Zero(), S(1));
  CHECK_FALSE(project(Point<S>(Vector3<S>::Zero()), unit).has_value());
}

TEST_CASE("smallest eigenpair of 5x5 PSD matrices agrees with Eigen's SelfAdjointEigenSolver", "[cga][fit]") {
  Rng rng(601);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, 5, 5> q = Eigen::Matrix<double, 5, 5>::Zero();
    for (int r = 0; r < 5; ++r)
      for (int c = 0; c < 5; ++c) q(r, c) = rng.uniform();
    const Eigen::Matrix<double, 5, 5> basis = Eigen::HouseholderQR<Eigen::Matrix<double, 5, 5>>(q).householderQ();
    Eigen::Matrix<double, 5, 1> lam;
    // λ₁ from 0 (exact fit) to 1e-2, the rest in [0.1, 10]; scaled by a random weight
    const double scale = std::pow(10.0, rng.uniform(-8, 8));
    lam << (trial % 5 == 0 ? 0.0 : std::pow(10.0, rng.uniform(-12, -2))), rng.uniform(0.1, 1), rng.uniform(1, 3), rng.uniform(3, 6), rng.uniform(6, 10);
    const Eigen::Matrix<double, 5, 5> a = scale * basis * lam.asDiagonal() * basis.transpose();
    const auto e = tec::cga::detail::smallest_eigen(a);
    REQUIRE(e.ok);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> ref(a);
    const Eigen::Matrix<double, 5, 1> v = ref.eigenvectors().col(0);
    CHECK(1 - std::abs(v.dot(e.vector)) < 1e-12);
    CHECK(std::abs(e.value - scale * lam(0)) < 1e-13 * scale * lam.sum());
    CHECK(e.second <= scale * lam(1) * (1 + 1e-12));  // documented bracket λ₂/5 ≤ second ≤ λ₂
    CHECK(e.second >= scale * lam(1) / 5 * (1 - 1e-12));
    CHECK(std::abs(e.trace - scale * lam.sum()) < 1e-12 * scale * lam.sum());
  }
}
