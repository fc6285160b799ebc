// tec/cga motors: property batteries (identity / near-identity 1e-8 / seeded random, float and
// double) against Eigen's Isometry3 and against power series of the exponential.

#include "cga_test_util.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace tec::cga;
using tec::Vector3;
using tec::cga::test::Family;
using tec::cga::test::Rng;
using tec::cga::test::tol;

namespace {

constexpr Family families[] = {Family::identity, Family::near_identity, Family::random};

/// Distance between motors up to the double cover.
template <class S>
double motor_diff(const Motor<S>& a, const Motor<S>& b) {
  return std::min(double(max_abs_diff(a, b)), double(max_abs_diff(a, Motor<S>(-b.mv()))));
}

/// exp of the 4×4 se(3) matrix [[ω×, v], [0, 0]] by its power series (independent of tec).
Eigen::Matrix4d se3_exp_series(const Eigen::Vector3d& w, const Eigen::Vector3d& v) {
  Eigen::Matrix4d x = Eigen::Matrix4d::Zero();
  x.topLeftCorner<3, 3>() << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  x.topRightCorner<3, 1>() = v;
  Eigen::Matrix4d term = Eigen::Matrix4d::Identity(), sum = Eigen::Matrix4d::Identity();
  for (int k = 1; k < 40; ++k) {
    term = term * x / double(k);
    sum += term;
  }
  return sum;
}

/// e^B by the power series of the geometric product (dense, independent of Motor::exp).
Multivector<double, blade::all> mv_exp_series(const Multivector<double, blade::all>& b) {
  Multivector<double, blade::all> term, sum;
  term[0] = 1;
  sum[0] = 1;
  for (int k = 1; k < 40; ++k) {
    term = (term * b) / double(k);
    sum += term;
  }
  return sum;
}

}  // namespace

TEMPLATE_TEST_CASE("motor exp/log battery", "[cga][motor]", float, double) {
  using S = TestType;
  Rng rng(42);
  for (Family f : families) {
    INFO(tec::cga::test::family_name(f));
    for (int trial = 0; trial < 25; ++trial) {
      const Motor<S> m = tec::cga::test::motor_of<S>(f, rng);
      // exp(log M) = ±M
      const Twist<S> xi = log(m);
      CHECK(motor_diff(Motor<S>::exp(xi), m) < 4 * tol<S>());
      // log(exp B) = B for |θ| < π
      Twist<S> b;
      if (f == Family::identity) b = Twist<S>();
      else if (f == Family::near_identity) b = rng.twist<S>(1e-8, 1e-8);
      else b = rng.twist<S>(3.0, 2.0);
      CHECK(max_abs_diff(log(Motor<S>::exp(b)), b) < 20 * tol<S>());
      // normalised: M M̃ = 1
      CHECK(max_abs_diff(m * m.inverse(), Motor<S>()) < 4 * tol<S>());
    }
  }
  // exactly the identity / exactly a translation
  CHECK(Motor<S>::exp(Twist<S>()) == Motor<S>());
  const Twist<S> zero = log(Motor<S>());
  CHECK(max_abs_diff(zero, Twist<S>()) == 0);
  const Vector3<S> t(S(0.3), S(-1.5), S(2));
  const Motor<S> tm = Motor<S>::exp(Twist<S>::translation(t));
  CHECK(max_abs_diff(tm, Translator<S>(t)) == 0);
  CHECK_THAT((log(tm).linear()), tec::test::IsClose(t, 0.0));
}

TEMPLATE_TEST_CASE("motor exp/log near θ = π", "[cga][motor]", float, double) {
  using S = TestType;
  Rng rng(9);
  const double pi = 3.14159265358979323846;
  for (double gap : {1e-2, 1e-4, 1e-6}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vector3<S> axis = rng.unit3<S>();
      const Twist<S> b(Vector3<S>(axis * S(pi - gap)), rng.vec3<S>());
      const Motor<S> m = Motor<S>::exp(b);
      const Twist<S> back = log(m);
      // the twist is recovered (measured worst: float 5e-7, double 1e-15 at gap 1e-4)
      const double t = std::is_same_v<S, float> ? 2e-4 : 1e-11;
      CHECK(max_abs_diff(back, b) < t);
      CHECK(motor_diff(Motor<S>::exp(back), m) < 4 * tol<S>());
    }
  }
}

TEST_CASE("Motor::exp equals the power series of e^(-B/2) and the se(3) matrix exponential", "[cga][motor]") {
  Rng rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Twistd xi = rng.twist<double>(2.5, 1.5);
    const Motord m = Motord::exp(xi);
    CHECK(max_abs_diff(m, mv_exp_series(xi.dense() * -0.5)) < 1e-12);
    const Eigen::Matrix4d g = se3_exp_series(xi.angular(), xi.linear());
    CHECK_THAT(m.matrix4(), tec::test::IsClose(g, 1e-12));
  }
}

TEMPLATE_TEST_CASE("motor sandwich agrees with Eigen Isometry3", "[cga][motor]", float, double) {
  using S = TestType;
  Rng rng(17);
  const double t = 10 * tol<S>();
  for (Family f : families) {
    INFO(tec::cga::test::family_name(f));
    for (int trial = 0; trial < 20; ++trial) {
      const Motor<S> m = tec::cga::test::motor_of<S>(f, rng);
      const Eigen::Transform<S, 3, Eigen::Isometry> iso = m.isometry();
      // the isometry is a proper rigid motion and round-trips
      using M3 = Eigen::Matrix<S, 3, 3>;
      const M3 rtr = iso.linear().transpose() * iso.linear();
      CHECK_THAT(rtr, tec::test::IsClose(M3::Identity(), t));
      CHECK(std::abs(double(iso.linear().determinant()) - 1) < t);
      CHECK(motor_diff(Motor<S>::from_isometry(iso), m) < t);
      CHECK(motor_diff(Motor<S>::from_matrix4(m.matrix4()), m) < t);
      CHECK(motor_diff(Motor<S>(Rotor<S>::from_quaternion(m.rotor().quaternion()), m.translation()), m) < t);
      // points (conformal and Euclidean), which stay null
      const Vector3<S> x = rng.vec3<S>(-2, 2);
      const Point<S> px = m.apply(Point<S>(x));
      CHECK_THAT(px.position(), tec::test::IsClose(Vector3<S>(iso * x), t));
      CHECK(std::abs(double(scalar_product(px, px))) < 10 * t);
      CHECK(std::abs(double(px.weight()) - 1) < t);
      CHECK_THAT(m.apply(x), tec::test::IsClose(Vector3<S>(iso * x), t));
      Eigen::Matrix<S, 3, Eigen::Dynamic> many(3, 4);
      many << x, Vector3<S>(-x), Vector3<S>::UnitX(), Vector3<S>::Zero();
      Eigen::Matrix<S, 3, Eigen::Dynamic> expect = (iso.linear() * many).colwise() + iso.translation();
      m.transform(many);
      CHECK_THAT(many, tec::test::IsClose(expect, t));
      // directions
      const Vector3<S> d = rng.unit3<S>();
      CHECK_THAT(m.apply_direction(d), tec::test::IsClose(Vector3<S>(iso.linear() * d), t));
      // lines
      const Vector3<S> y = rng.vec3<S>(-2, 2);
      const Line<S> l = m.apply(Line<S>::through(x, y));
      const Line<S> le = Line<S>::through(iso * x, iso * y);
      CHECK(max_abs_diff(l, le) < 10 * t);
      // planes
      const Vector3<S> n = rng.unit3<S>();
      const S off = S(rng.uniform());
      const Plane<S> e = m.apply(Plane<S>(n, off));
      const Vector3<S> n2 = iso.linear() * n;
      CHECK_THAT(e.normal(), tec::test::IsClose(n2, t));
      CHECK(std::abs(double(e.offset() - (off + n2.dot(iso.translation())))) < t);
      // spheres keep their radius, move their centre
      const Sphere<S> sp = m.apply(Sphere<S>(x, S(0.4)));
      CHECK_THAT(sp.center(), tec::test::IsClose(Vector3<S>(iso * x), t));
      CHECK(std::abs(double(sp.radius()) - 0.4) < t);
    }
  }
}

TEMPLATE_TEST_CASE("motor composition is associative and matches Eigen", "[cga][motor]", float, double) {
  using S = TestType;
  Rng rng(23);
  const double t = 10 * tol<S>();
  for (Family f : families) {
    INFO(tec::cga::test::family_name(f));
    for (int trial = 0; trial < 20; ++trial) {
      const Motor<S> a = tec::cga::test::motor_of<S>(f, rng), b = rng.motor<S>(), c = tec::cga::test::motor_of<S>(f, rng);
      STATIC_REQUIRE(std::is_same_v<decltype(a * b), Motor<S>>);
      CHECK(max_abs_diff((a * b) * c, a * (b * c)) < t);
      const Eigen::Matrix<S, 4, 4> ab = a.matrix4() * b.matrix4();
      CHECK_THAT((a * b).matrix4(), tec::test::IsClose(ab, t));
      CHECK(motor_diff(a * a.inverse(), Motor<S>()) < t);
      // normalisation projects a perturbed motor back onto the group
      Motor<S> noisy = a;
      for (std::size_t k = 0; k < noisy.size; ++k) noisy[k] += S(1e-3 * rng.uniform());
      const Motor<S> fixed = noisy.normalized();
      CHECK(max_abs_diff(fixed * fixed.inverse(), Motor<S>()) < t);
      CHECK(motor_diff(fixed, a) < 1e-2);
    }
  }
}

TEMPLATE_TEST_CASE("twists and wrenches: transforms, pairing, Eq. 38", "[cga][twist]", float, double) {
  using S = TestType;
  Rng rng(31);
  const double t = 20 * tol<S>();
  for (int trial = 0; trial < 20; ++trial) {
    const Motor<S> m = rng.motor<S>();
    const Eigen::Matrix<S, 3, 3> r = m.rotation_matrix();
    const Vector3<S> p = m.translation();
    const Vector3<S> w = rng.vec3<S>(), v = rng.vec3<S>();
    // Vector6 round trip, order [angular; linear]
    const Twist<S> xi(w, v);
    CHECK_THAT(xi.vector6().template head<3>().eval(), tec::test::IsClose(w, 0.0));
    CHECK_THAT(Twist<S>::from_vector6(xi.vector6()).vector6(), tec::test::IsClose(xi.vector6(), 0.0));
    // twist transform = adjoint: ω' = R ω, v' = R v + t × R ω
    const Twist<S> xi2 = m.apply(xi);
    CHECK_THAT(xi2.angular(), tec::test::IsClose(Vector3<S>(r * w), t));
    CHECK_THAT(xi2.linear(), tec::test::IsClose(Vector3<S>(r * v + p.cross(r * w)), t));
    // velocity semantics: d/ds exp(s Ξ) x at s = 0 equals ω × x + v
    const Vector3<S> x = rng.vec3<S>();
    if constexpr (std::is_same_v<S, double>) {
      const double h = 1e-6;
      const Vector3<S> fd = (Motor<S>::exp(Twist<S>(xi.mv() * h)).apply(x) - Motor<S>::exp(Twist<S>(xi.mv() * -h)).apply(x)) / (2 * h);
      CHECK_THAT(fd, tec::test::IsClose(xi.velocity_at(x), 1e-8));
    }
    // wrench transform: τ' = R τ + t × R f, f' = R f; power is invariant
    const Vector3<S> tau = rng.vec3<S>(), f = rng.vec3<S>();
    const Wrench<S> wr(tau, f);
    const Wrench<S> wr2 = m.apply(wr);
    CHECK_THAT(wr2.force(), tec::test::IsClose(Vector3<S>(r * f), t));
    CHECK_THAT(wr2.torque(), tec::test::IsClose(Vector3<S>(r * tau + p.cross(r * f)), t));
    CHECK(std::abs(double(power(xi, wr) - (w.dot(tau) + v.dot(f)))) < t);
    CHECK(std::abs(double(power(xi2, wr2) - power(xi, wr))) < 10 * t);
    // Eq. 38: V I_c = (τ, f) = (v, ω)
    const Wrench<S> wl = to_wrench(xi);
    CHECK_THAT(wl.torque(), tec::test::IsClose(v, t));
    CHECK_THAT(wl.force(), tec::test::IsClose(w, t));
    // a line's rotation twist rotates about that line
    const Line<S> axis(rng.vec3<S>(), rng.unit3<S>());
    const S angle = S(rng.uniform(-3, 3));
    const Motor<S> rot = Motor<S>::exp(Twist<S>(Twist<S>::rotation_about(axis).mv() * angle));
    const Vector3<S> on = axis.closest_point(x);
    CHECK_THAT(rot.apply(on), tec::test::IsClose(on, t));
    CHECK(std::abs(double(axis.distance(rot.apply(x)) - axis.distance(x))) < t);
    const Vector3<S> d = axis.normalized().direction();
    const Vector3<S> u0 = x - on, u1 = rot.apply(x) - on;
    CHECK(std::abs(double(std::atan2(double(d.dot(u0.cross(u1))), double(u0.dot(u1))) - angle)) < 10 * t);
  }
}

TEMPLATE_TEST_CASE("rotor conventions and interpolation", "[cga][motor]", float, double) {
  using S = TestType;
  Rng rng(37);
  const double t = 10 * tol<S>();
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3<S> axis = rng.unit3<S>();
    const S angle = S(rng.uniform(-3, 3));
    const Rotor<S> r(axis, angle);
    const Eigen::AngleAxis<S> aa(angle, axis);
    CHECK_THAT(r.matrix(), tec::test::IsClose(aa.toRotationMatrix(), t));
    const Eigen::Quaternion<S> q(aa);
    CHECK_THAT(r.quaternion().coeffs(), tec::test::IsClose(q.coeffs(), t));
    const Vector3<S> x = rng.vec3<S>();
    CHECK_THAT(r.apply(Point<S>(x)).position(), tec::test::IsClose(Vector3<S>(aa * x), t));
    // interpolation: end points, midpoint is the half screw
    const Motor<S> m0 = rng.motor<S>(), m1 = rng.motor<S>(2.0);
    CHECK(motor_diff(interpolate(m0, m1, S(0)), m0) < t);
    CHECK(motor_diff(interpolate(m0, m1, S(1)), m1) < 10 * t);
    const Motor<S> h = interpolate(m0, m1, S(0.5));
    const Motor<S> rel = h.inverse() * m1;
    CHECK(motor_diff(rel, Motor<S>(m0.inverse() * h)) < 10 * t);
  }
}

TEMPLATE_TEST_CASE("direct point and line formulas equal the sandwich, RigidTransform equals the motor", "[cga][motor]", float, double) {
  using S = TestType;
  using Vec = Multivector<S, tec::cga::sets::vector>;
  Rng rng(41);
  const double t = 10 * tol<S>();
  for (Family f : families) {
    INFO(tec::cga::test::family_name(f));
    for (int trial = 0; trial < 25; ++trial) {
      const Motor<S> m = tec::cga::test::motor_of<S>(f, rng);
      const Eigen::Transform<S, 3, Eigen::Isometry> iso = m.isometry();
      const RigidTransform<S> g = m.rigid_transform();
      const Vector3<S> x = rng.vec3<S>(-2, 2);
      // Euclidean points and directions: the 8-coefficient formula and the cached matrix
      CHECK_THAT(m.apply(x), tec::test::IsClose(Vector3<S>(iso * x), t));
      CHECK_THAT(g.apply(x), tec::test::IsClose(Vector3<S>(iso * x), t));
      CHECK_THAT(m.apply_direction(x), tec::test::IsClose(Vector3<S>(iso.linear() * x), t));
      CHECK_THAT(g.apply_direction(x), tec::test::IsClose(Vector3<S>(iso.linear() * x), t));
      CHECK_THAT(g.rotation(), tec::test::IsClose(m.rotation_matrix(), 0.0));
      CHECK_THAT(g.translation(), tec::test::IsClose(m.translation(), 0.0));
      CHECK(motor_diff(g.motor(), m) < t);
      CHECK_THAT(g.isometry().matrix(), tec::test::IsClose(iso.matrix(), 0.0));
      CHECK(motor_diff(RigidTransform<S>(iso).motor(), m) < t);
      // a normalised conformal point: fast path = generic sandwich = embedding of M x
      const Point<S> p(x);
      const Point<S> mp = m.apply(p);
      CHECK(max_abs_diff(mp, sandwich(m.mv(), p.mv())) < 4 * t);
      CHECK(max_abs_diff(mp, Point<S>(m.apply(x))) < t);
      CHECK(max_abs_diff(g.apply(p), Point<S>(m.apply(x))) < 4 * t);
      CHECK(std::abs(double(scalar_product(mp, mp))) < 4 * t);
      // the weight-1 path is exact for non-null vectors of weight 1 too (a dual sphere)
      const DualSphere<S> sphere(x, S(0.7));
      CHECK(max_abs_diff(m.apply(sphere), sandwich(m.mv(), sphere.mv())) < 4 * t);
      CHECK(std::abs(double(m.apply(sphere).radius() - S(0.7))) < 4 * t);
      // the general path: weight != 1 (a scaled point keeps its weight), weight 0 (a dual
      // plane, a direction at infinity) and a random grade-1 vector
      const Point<S> scaled(Vec(p.mv() * S(-2.5)));
      const Point<S> ms = m.apply(scaled);
      CHECK(max_abs_diff(ms, sandwich(m.mv(), scaled.mv())) < 10 * t);
      CHECK(std::abs(double(ms.weight() + S(2.5))) == 0);
      CHECK_THAT(ms.position(), tec::test::IsClose(Vector3<S>(iso * x), t));
      const DualPlane<S> plane(rng.unit3<S>(), S(rng.uniform()));
      CHECK(max_abs_diff(m.apply_vector(plane), sandwich(m.mv(), plane.mv())) < 4 * t);
      CHECK(max_abs_diff(g.apply_vector(plane), sandwich(m.mv(), plane.mv())) < 4 * t);
      // lines: the Plücker formula equals the generic sandwich
      const Line<S> line(rng.vec3<S>(), rng.vec3<S>());
      CHECK(max_abs_diff(m.apply(line), Line<S>(sandwich(m.mv(), line.mv()))) < 4 * t);
      const Vec v = rng.multivector<S, tec::cga::sets::vector>();
      CHECK(max_abs_diff(m.apply_vector(v), sandwich(m.mv(), v)) < 4 * t);
      CHECK(max_abs_diff(g.apply_vector(v), sandwich(m.mv(), v)) < 4 * t);
      // many points
      Eigen::Matrix<S, 3, Eigen::Dynamic> many(3, 3), expect(3, 3);
      many << x, Vector3<S>(-x), Vector3<S>::UnitY();
      expect = (iso.linear() * many).colwise() + iso.translation();
      g.transform(many);
      CHECK_THAT(many, tec::test::IsClose(expect, t));
    }
  }
  // the identity is exact on every path
  const Vector3<S> x(S(0.25), S(-1.5), S(3));
  CHECK(Motor<S>().apply(x) == x);
  CHECK(Motor<S>().apply(Point<S>(x)) == Point<S>(x));
  CHECK(RigidTransform<S>().apply(Point<S>(x)) == Point<S>(x));
}
