// tec/cga with an autodiff scalar (Eigen's forward-mode AutoDiffScalar, 6 derivatives): the
// motor exponential, point and line transforms, the logarithm and the motor between lines
// compile and run with it, give the double values, and their derivatives match central
// finite differences of the double functions (and known Jacobians: d log(exp B)/dB = I,
// d exp(B)/dB at 0 = −½ on the twist blades, d(M l1 M̃)/dl1-parameters = 0 for the motor
// between lines). Own file: the AutoDiff instantiations are the slowest to compile.

#include "cga_test_util.hpp"
#include "support/approx.hpp"

#include <tec/cga/cga.hpp>

#include <unsupported/Eigen/AutoDiff>

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>

using namespace tec::cga;
using tec::Vector3;
using tec::cga::test::Rng;

namespace {

using Deriv = Eigen::Matrix<double, 6, 1>;
using AD = Eigen::AutoDiffScalar<Deriv>;
using V6 = Eigen::Matrix<double, 6, 1>;

static_assert(tec::RealScalar<AD>, "AutoDiffScalar must model tec::RealScalar");

/// The six parameters p as active AD variables (derivative of p_k is the unit vector k).
Eigen::Matrix<AD, 6, 1> seeded(const V6& p) {
  Eigen::Matrix<AD, 6, 1> r;
  for (int k = 0; k < 6; ++k) r(k) = AD(p(k), 6, k);
  return r;
}

Vector3<AD> constant3(const Eigen::Vector3d& x) { return Vector3<AD>(AD(x.x()), AD(x.y()), AD(x.z())); }

Twist<AD> twist_of(const Eigen::Matrix<AD, 6, 1>& p) {
  return Twist<AD>(Vector3<AD>(p(0), p(1), p(2)), Vector3<AD>(p(3), p(4), p(5)));
}

/// Values and Jacobian (rows: outputs, columns: the 6 parameters) of an AD result.
template <BladeSet B>
Eigen::MatrixXd jacobian(const Multivector<AD, B>& m) {
  Eigen::MatrixXd j(Eigen::Index(m.size), 6);
  for (std::size_t k = 0; k < m.size; ++k) j.row(Eigen::Index(k)) = m[k].derivatives().transpose();
  return j;
}
template <int N>
Eigen::MatrixXd jacobian(const Eigen::Matrix<AD, N, 1>& v) {
  Eigen::MatrixXd j(N, 6);
  for (int k = 0; k < N; ++k) j.row(k) = v(k).derivatives().transpose();
  return j;
}
/// A twist's Jacobian in its [ω; v] order (Twist::vector6).
Eigen::MatrixXd jacobian(const Twist<AD>& t) { return jacobian(t.vector6()); }
template <BladeSet B>
Eigen::VectorXd values(const Multivector<AD, B>& m) {
  Eigen::VectorXd v(Eigen::Index(m.size));
  for (std::size_t k = 0; k < m.size; ++k) v(Eigen::Index(k)) = m[k].value();
  return v;
}
template <BladeSet B>
Eigen::VectorXd values(const Multivector<double, B>& m) {
  Eigen::VectorXd v(Eigen::Index(m.size));
  for (std::size_t k = 0; k < m.size; ++k) v(Eigen::Index(k)) = m[k];
  return v;
}

/// Central finite differences of f: R^6 → R^m at p (step h).
Eigen::MatrixXd finite_differences(const std::function<Eigen::VectorXd(const V6&)>& f, const V6& p, double h = 1e-6) {
  const Eigen::VectorXd f0 = f(p);
  Eigen::MatrixXd j(f0.size(), 6);
  for (int k = 0; k < 6; ++k) {
    V6 a = p, b = p;
    a(k) += h;
    b(k) -= h;
    j.col(k) = (f(a) - f(b)) / (2 * h);
  }
  return j;
}

Twistd twist_of(const V6& p) { return Twistd(Eigen::Vector3d(p.head<3>()), Eigen::Vector3d(p.tail<3>())); }

}  // namespace

TEST_CASE("autodiff: exp of a twist and its action on points", "[cga][autodiff]") {
  Rng rng(101);
  for (int trial = 0; trial < 10; ++trial) {
    V6 p;
    p << rng.unit3<double>() * rng.uniform(0.1, 2.5), rng.vec3<double>();
    const Eigen::Vector3d x = rng.vec3<double>(-2, 2);
    const Motor<AD> m = Motor<AD>::exp(twist_of(seeded(p)));
    // values are the double ones
    CHECK_THAT(values(m), tec::test::IsClose(values(Motord::exp(twist_of(p))), 1e-15));
    // d exp(B) / dB
    const auto exp_d = [](const V6& q) { return values(Motord::exp(twist_of(q))); };
    CHECK_THAT(jacobian(m), tec::test::IsClose(finite_differences(exp_d, p), 1e-8));
    // d (exp(B) x) / dB through the direct formula, the conformal point, the cached matrix and
    // the generic sandwich, against finite differences
    const auto point_d = [&](const V6& q) { return Eigen::VectorXd(Motord::exp(twist_of(q)).apply(x)); };
    const Eigen::MatrixXd j_fd = finite_differences(point_d, p);
    const Vector3<AD> y = m.apply(constant3(x));
    CHECK_THAT(jacobian(y), tec::test::IsClose(j_fd, 1e-8));
    CHECK_THAT(jacobian(m.rigid_transform().apply(constant3(x))), tec::test::IsClose(j_fd, 1e-8));
    const Point<AD> py = m.apply(Point<AD>(constant3(x)));
    CHECK_THAT(jacobian(py.position()), tec::test::IsClose(j_fd, 1e-8));
    const auto conformal_d = [&](const V6& q) { return values(Motord::exp(twist_of(q)).apply(Pointd(x))); };
    CHECK_THAT(jacobian(py), tec::test::IsClose(finite_differences(conformal_d, p), 1e-8));
    CHECK_THAT(jacobian(sandwich(m.mv(), Point<AD>(constant3(x)).mv())), tec::test::IsClose(jacobian(py), 1e-12));
    // a line
    const Lined l(rng.vec3<double>(), rng.unit3<double>());
    const Line<AD> l_ad = Line<AD>::from_plucker(constant3(l.direction()), constant3(l.moment()));
    const auto line_d = [&](const V6& q) { return values(Motord::exp(twist_of(q)).apply(l)); };
    CHECK_THAT(jacobian(m.apply(l_ad)), tec::test::IsClose(finite_differences(line_d, p), 1e-8));
  }
}

TEST_CASE("autodiff: exp at the identity and for pure translations has exact derivatives", "[cga][autodiff]") {
  // e^{−B/2} = 1 − B/2 + O(B²): at B = 0 the Jacobian is −½ on the twist's own blades.
  const Motor<AD> m0 = Motor<AD>::exp(twist_of(seeded(V6::Zero())));
  Eigen::MatrixXd expect = Eigen::MatrixXd::Zero(8, 6);
  // Motor storage: 1, e12, e13, e23, e1i, e2i, e3i, e123i; twist: ω1 e23 − ω2 e13 + ω3 e12 + v e_k∞
  expect(3, 0) = -0.5;  // e23 ← ω1
  expect(2, 1) = 0.5;   // e13 ← ω2 (e31 = −e13)
  expect(1, 2) = -0.5;  // e12 ← ω3
  expect(4, 3) = expect(5, 4) = expect(6, 5) = -0.5;
  CHECK_THAT(jacobian(m0), tec::test::IsClose(expect, 1e-15));
  CHECK(jacobian(m0).allFinite());
  // log at the identity: d log(exp(B))/dB = I
  CHECK_THAT(jacobian(log(m0)), tec::test::IsClose(Eigen::MatrixXd::Identity(6, 6), 1e-15));
  // a pure translation: ω = 0 exactly, v ≠ 0
  V6 p;
  p << 0, 0, 0, 0.3, -1.2, 0.8;
  const Motor<AD> mt = Motor<AD>::exp(twist_of(seeded(p)));
  const auto exp_d = [](const V6& q) { return values(Motord::exp(twist_of(q))); };
  CHECK(jacobian(mt).allFinite());
  CHECK_THAT(jacobian(mt), tec::test::IsClose(finite_differences(exp_d, p), 1e-8));
  CHECK_THAT(jacobian(log(mt)), tec::test::IsClose(Eigen::MatrixXd::Identity(6, 6), 1e-12));
}

TEST_CASE("autodiff: log of a motor", "[cga][autodiff]") {
  Rng rng(103);
  for (int trial = 0; trial < 10; ++trial) {
    // d log(exp B)/dB = I for |θ| < π
    V6 b;
    b << rng.unit3<double>() * rng.uniform(0.05, 3.0), rng.vec3<double>(-2, 2);
    const Twist<AD> back = log(Motor<AD>::exp(twist_of(seeded(b))));
    CHECK_THAT(values(back), tec::test::IsClose(values(twist_of(b)), 1e-12));
    CHECK_THAT(jacobian(back), tec::test::IsClose(Eigen::MatrixXd::Identity(6, 6), 1e-9));
    // d log(M0 exp(p)) / dp at p ≠ 0 against finite differences (right perturbation of a
    // random motor M0: the Jacobian is the inverse right Jacobian, not the identity)
    const Motord m0 = rng.motor<double>(2.0, 1.0);
    V6 p;
    p << rng.unit3<double>() * rng.uniform(0.05, 0.5), rng.vec3<double>(-0.5, 0.5);
    const Motor<AD> m0_ad(m0.cast<AD>());
    const Twist<AD> l = log(m0_ad * Motor<AD>::exp(twist_of(seeded(p))));
    const auto log_d = [&](const V6& q) { return Eigen::VectorXd(log(m0 * Motord::exp(twist_of(q))).vector6()); };
    CHECK_THAT(values(l), tec::test::IsClose(values(log(m0 * Motord::exp(twist_of(p)))), 1e-12));
    CHECK_THAT(jacobian(l), tec::test::IsClose(finite_differences(log_d, p), 1e-7));
  }
}

TEST_CASE("autodiff: the motor between lines", "[cga][autodiff]") {
  Rng rng(107);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector3d p1 = rng.vec3<double>(), d1 = rng.unit3<double>();
    const Lined l2(rng.vec3<double>(), rng.unit3<double>());
    const Line<AD> l2_ad = Line<AD>::from_plucker(constant3(l2.direction()), constant3(l2.moment()));
    // l1(q) = Line(p1 + q[0:3], d1 + q[3:6]) around q = 0
    const auto line1 = [&](const V6& q) { return Lined(Eigen::Vector3d(p1 + q.head<3>()), Eigen::Vector3d(d1 + q.tail<3>())); };
    const Eigen::Matrix<AD, 6, 1> q = seeded(V6::Zero());
    const Line<AD> l1_ad(Vector3<AD>(constant3(p1) + Vector3<AD>(q(0), q(1), q(2))),
                         Vector3<AD>(constant3(d1) + Vector3<AD>(q(3), q(4), q(5))));
    const Motor<AD> m = motor_between_lines(l1_ad, l2_ad);
    const auto mbl_d = [&](const V6& qq) { return values(motor_between_lines(line1(qq), l2)); };
    CHECK_THAT(values(m), tec::test::IsClose(mbl_d(V6::Zero()), 1e-14));
    CHECK_THAT(jacobian(m), tec::test::IsClose(finite_differences(mbl_d, V6::Zero()), 1e-7));
    // M l̂1 M̃ = l̂2 for every l1, so its derivative vanishes
    const Line<AD> mapped = m.apply(l1_ad.normalized());
    CHECK_THAT(values(mapped), tec::test::IsClose(values(l2.normalized()), 1e-12));
    CHECK_THAT(jacobian(mapped), tec::test::IsClose(Eigen::MatrixXd::Zero(6, 6), 1e-12));
    // and its logarithm (the controller's Eq. 37 twist), chained through both
    const auto log_d = [&](const V6& qq) { return Eigen::VectorXd(log(motor_between_lines(line1(qq), l2)).vector6()); };
    CHECK_THAT(jacobian(log(m)), tec::test::IsClose(finite_differences(log_d, V6::Zero()), 1e-7));
  }
}

TEST_CASE("autodiff: the tangent-space step (fit, Eq. 27 projection) in the agent position", "[cga][autodiff]") {
  Rng rng(109);
  for (int trial = 0; trial < 5; ++trial) {
    // 20 points on a 5 cm sphere patch, the agent just outside it
    const Eigen::Vector3d c = Eigen::Vector3d(0.4, 0, 0) + 0.1 * rng.vec3<double>();
    const Eigen::Vector3d axis = rng.unit3<double>();
    Eigen::Matrix<double, 3, Eigen::Dynamic> pts(3, 20);
    for (int i = 0; i < 20; ++i) pts.col(i) = c + 0.05 * (axis + 0.3 * rng.vec3<double>()).normalized();
    const Eigen::Vector3d agent = c + 0.052 * (axis + 0.1 * rng.vec3<double>()).normalized();
    Eigen::Matrix<AD, 3, Eigen::Dynamic> pts_ad(3, 20);
    for (int i = 0; i < 20; ++i) pts_ad.col(i) = constant3(Eigen::Vector3d(pts.col(i)));
    const Eigen::Matrix<AD, 6, 1> q = seeded(V6::Zero());
    const Vector3<AD> agent_ad = constant3(agent) + Vector3<AD>(q(0), q(1), q(2));
    const auto ts = tangent_space(pts_ad, agent_ad);
    REQUIRE(ts.ok);
    REQUIRE(ts.fit.is_sphere());
    const auto position_d = [&](const V6& qq) { return Eigen::VectorXd(tangent_space(pts, Eigen::Vector3d(agent + qq.head<3>())).position); };
    CHECK_THAT(jacobian(ts.position).leftCols(3), tec::test::IsClose(finite_differences(position_d, V6::Zero()).leftCols(3), 1e-7));
    // on a sphere of radius r: d(projection)/d(agent) = r/|x − c| (I − n nᵀ), n the normal
    const auto fit = tangent_space(pts, agent);
    const Eigen::Vector3d n = fit.normal;
    const double ratio = (fit.position - fit.fit.center()).norm() / (agent - fit.fit.center()).norm();
    const Eigen::Matrix3d expect = ratio * (Eigen::Matrix3d::Identity() - n * n.transpose());
    CHECK_THAT(Eigen::Matrix3d(jacobian(ts.position).leftCols(3)), tec::test::IsClose(expect, 1e-9));
  }
}
