// tec/cga motor between lines (Eq. 36): maps the first line onto the second, identity for equal
// lines, degenerate parallel / anti-parallel cases, float and double.

#include "cga_test_util.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

using namespace tec::cga;
using tec::Vector3;
using tec::cga::test::Rng;
using tec::cga::test::tol;

namespace {
template <class S>
void check_maps(const Line<S>& from, const Line<S>& to, double t) {
  const Motor<S> m = motor_between_lines(from, to);
  CHECK(max_abs_diff(m.apply(from.normalized()), to.normalized()) < t);
  CHECK(max_abs_diff(m * m.inverse(), Motor<S>()) < t);  // a proper, normalised motor
}
}  // namespace

TEMPLATE_TEST_CASE("motor between lines maps the first onto the second", "[cga][lines]", float, double) {
  using S = TestType;
  Rng rng(101);
  const double t = 20 * tol<S>();
  SECTION("random lines") {
    for (int trial = 0; trial < 50; ++trial) {
      const Line<S> a(rng.vec3<S>(-2, 2), Vector3<S>(rng.unit3<S>() * S(rng.uniform(0.2, 3))));
      const Line<S> b(rng.vec3<S>(-2, 2), Vector3<S>(rng.unit3<S>() * S(rng.uniform(0.2, 3))));
      check_maps(a, b, t);
      // it is the screw along the common normal: the angle is the angle between directions
      const Motor<S> m = motor_between_lines(a, b);
      const double angle = std::acos(std::clamp(double(a.normalized().direction().dot(b.normalized().direction())), -1.0, 1.0));
      CHECK(std::abs(double(log(m).angular().norm()) - angle) < 1e3 * t);
    }
  }
  SECTION("equal lines give the identity; near-identity lines a near-identity motor") {
    for (int trial = 0; trial < 20; ++trial) {
      const Line<S> a(rng.vec3<S>(), rng.unit3<S>());
      CHECK(max_abs_diff(motor_between_lines(a, a), Motor<S>()) < t);
      const Motor<S> small = Motor<S>::exp(rng.twist<S>(1e-8, 1e-8));
      const Line<S> b = small.apply(a);
      const Motor<S> m = motor_between_lines(a, b);
      CHECK(max_abs_diff(m.apply(a), b) < t);
      CHECK(max_abs_diff(m, Motor<S>()) < t + 1e-7);
    }
  }
  SECTION("parallel lines give a pure translation") {
    for (int trial = 0; trial < 20; ++trial) {
      const Vector3<S> d = rng.unit3<S>();
      const Line<S> a(rng.vec3<S>(), d);
      const Line<S> b(rng.vec3<S>(), d);
      check_maps(a, b, t);
      const Motor<S> m = motor_between_lines(a, b);
      CHECK(log(m).angular().norm() < t);
    }
  }
  SECTION("anti-parallel and nearly anti-parallel lines") {
    // gaps on both sides of the switch to the half-turn branch (k0 ≈ gap² vs √ε)
    for (double gap : {0.0, 1e-9, 1e-6, 1e-4, 1e-2, 2e-2, 3e-2, 0.1, 0.3}) {
      for (int trial = 0; trial < 10; ++trial) {
        const Vector3<S> d = rng.unit3<S>();
        const Vector3<S> p = rng.vec3<S>();
        const Line<S> a(p, d);
        // b: reversed direction tilted by `gap`, through another point (or the same line)
        const Vector3<S> tilt = d.unitOrthogonal();
        const Vector3<S> db = (-d + tilt * S(gap)).normalized();
        const Vector3<S> pb = trial % 2 ? Vector3<S>(p) : Vector3<S>(p + rng.vec3<S>());
        check_maps(a, Line<S>(pb, db), 10 * t);
      }
    }
  }
}

TEST_CASE("motor between lines reproduces a known relative pose (Eq. 35-37 use)", "[cga][lines]") {
  // End-effector z-axis line at a pose, and the target line: the motor maps one to the other
  // and its log is the rotation between the axes about their common normal.
  const Motord pose(Rotord(Eigen::Vector3d::UnitX(), 0.4), Eigen::Vector3d(0.3, 0.1, 0.5));
  const Lined z(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  const Lined l_ee = pose.apply(z);
  const Lined target(Eigen::Vector3d(0.35, 0.1, 0.2), Eigen::Vector3d(0, 0, -1));
  const Motord m = motor_between_lines(l_ee, target);
  CHECK(max_abs_diff(m.apply(l_ee), target) < 1e-12);
  const Twistd v = log(m);
  // the rotation angle is the angle between the directions
  const double expected = std::acos(l_ee.normalized().direction().dot(target.direction()));
  CHECK(std::abs(v.angular().norm() - expected) < 1e-12);
  // the rotation axis is perpendicular to both directions
  CHECK(std::abs(v.angular().dot(l_ee.direction())) < 1e-12);
  CHECK(std::abs(v.angular().dot(target.direction())) < 1e-12);
}

TEST_CASE("a non-double scalar (long double) runs the whole module", "[cga][scalar]") {
  // Nothing in tec/cga assumes double: exp/log, lines, fit and tangent space in long double.
  using S = long double;
  Rng rng(77);
  const Twist<S> xi(Vector3<S>(S(0.3), S(-1.2), S(0.5)), Vector3<S>(S(0.1), S(0.2), S(-0.4)));
  const Motor<S> m = Motor<S>::exp(xi);
  CHECK(double(max_abs_diff(log(m), xi)) < 1e-15);
  const Line<S> a(Vector3<S>(S(0.1), S(0), S(0.2)), Vector3<S>(S(0), S(0), S(1)));
  const Line<S> b = m.apply(a);
  CHECK(double(max_abs_diff(motor_between_lines(a, b).apply(a), b.normalized())) < 1e-15);
  Eigen::Matrix<S, 3, Eigen::Dynamic> pts(3, 20);
  for (int i = 0; i < 20; ++i) pts.col(i) = Vector3<S>(S(0.2), S(0.1), S(0.3)) + rng.unit3<S>() * S(0.05);
  const TangentSpace<S> ts = tangent_space(pts, Vector3<S>(S(0.2), S(0.1), S(0.4)));
  REQUIRE(ts.ok);
  CHECK(std::abs(double(ts.fit.radius() - S(0.05))) < 1e-15);
  CHECK(double((ts.position - Vector3<S>(S(0.2), S(0.1), S(0.35))).norm()) < 1e-15);
}
