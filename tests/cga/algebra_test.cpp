// tec/cga algebra core: the null-basis tables against an independent reference built from the
// metric alone, typed products against dense products, and the blade sets of typed results.

#include "cga_test_util.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <array>
#include <bit>

using namespace tec::cga;
using tec::cga::test::Rng;
using tec::cga::test::tol;
using tec::Vector3;

namespace {

// ---- an independent reference: geometric product from the metric of the null basis ----------
// Blades as outer products of basis vectors (bit 0 e0, bits 1-3 e1..e3, bit 4 e∞); the product
// of a vector with a blade is v⌋B + v∧B (Laplace expansion), and e_A = a1 ∧ A' = a1 A' − a1⌋A'.
using Dense = std::array<double, 32>;

double metric(int i, int j) {
  if (i == j) return (i >= 1 && i <= 3) ? 1.0 : 0.0;
  if ((i == 0 && j == 4) || (i == 4 && j == 0)) return -1.0;
  return 0.0;
}

Dense vector_times_blade(int v, unsigned b) {
  Dense r{};
  int j = 0;  // contraction v⌋B
  for (int bit = 0; bit < 5; ++bit) {
    if (!(b & (1u << bit))) continue;
    r[b & ~(1u << bit)] += ((j & 1) ? -1.0 : 1.0) * metric(v, bit);
    ++j;
  }
  if (!(b & (1u << v))) {  // wedge v∧B: sign of moving v past the lower vectors of B
    const int below = std::popcount(b & ((1u << v) - 1u));
    r[b | (1u << v)] += (below & 1) ? -1.0 : 1.0;
  }
  return r;
}

Dense vector_times(int v, const Dense& x) {
  Dense r{};
  for (unsigned b = 0; b < 32; ++b) {
    if (x[b] == 0) continue;
    const Dense t = vector_times_blade(v, b);
    for (unsigned k = 0; k < 32; ++k) r[k] += x[b] * t[k];
  }
  return r;
}

Dense ref_blade_times(unsigned a, const Dense& x) {
  if (a == 0) return x;
  const int a1 = std::countr_zero(a);
  const unsigned rest = a & ~(1u << a1);
  // e_A = a1 e_rest − a1⌋e_rest; a1⌋e_rest is a combination of lower blades.
  Dense r = vector_times(a1, ref_blade_times(rest, x));
  int j = 0;
  for (int bit = 0; bit < 5; ++bit) {
    if (!(rest & (1u << bit))) continue;
    const double c = ((j & 1) ? -1.0 : 1.0) * metric(a1, bit);
    ++j;
    if (c == 0) continue;
    const Dense t = ref_blade_times(rest & ~(1u << bit), x);
    for (unsigned k = 0; k < 32; ++k) r[k] -= c * t[k];
  }
  return r;
}

Dense ref_product(const Dense& a, const Dense& b) {
  Dense r{};
  for (unsigned i = 0; i < 32; ++i) {
    if (a[i] == 0) continue;
    const Dense t = ref_blade_times(i, b);
    for (unsigned k = 0; k < 32; ++k) r[k] += a[i] * t[k];
  }
  return r;
}

template <class Scalar, BladeSet B>
Dense to_dense(const Multivector<Scalar, B>& m) {
  Dense d{};
  for (std::size_t k = 0; k < m.size; ++k) d[m.blade_at(k)] = static_cast<double>(m[k]);
  return d;
}

double max_diff(const Dense& a, const Dense& b) {
  double m = 0;
  for (unsigned k = 0; k < 32; ++k) m = std::max(m, std::abs(a[k] - b[k]));
  return m;
}

using Full = Multivector<double, blade::all>;

}  // namespace

TEST_CASE("basis vectors have the null metric e0·e∞ = −1", "[cga][algebra]") {
  const auto e0 = e_zero<double>();
  const auto ei = e_inf<double>();
  CHECK(scalar_product(e0, ei) == -1.0);
  CHECK(scalar_product(ei, e0) == -1.0);
  CHECK(scalar_product(e0, e0) == 0.0);
  CHECK(scalar_product(ei, ei) == 0.0);
  CHECK(scalar_product(basis<double, blade::e2>(), basis<double, blade::e2>()) == 1.0);
  // e0 e∞ = −1 + e0∧e∞ and e∞ e0 = −1 − e0∧e∞
  const auto p = e0 * ei;
  CHECK(p.get(blade::scalar) == -1.0);
  CHECK(p.get(blade::e0i) == 1.0);
  CHECK((ei * e0).get(blade::e0i) == -1.0);
  // the pseudoscalar squares to −1, the Minkowski plane e0∧e∞ to +1
  CHECK((pseudoscalar<double>() * pseudoscalar<double>()).get(blade::scalar) == -1.0);
  const auto E = e0 ^ ei;
  CHECK((E * E).get(blade::scalar) == 1.0);
}

TEST_CASE("every basis-blade product equals the metric-only reference", "[cga][algebra]") {
  const Full a;
  double worst = 0;
  for (unsigned i = 0; i < 32; ++i)
    for (unsigned j = 0; j < 32; ++j) {
      Full x, y;
      x[i] = 1;
      y[j] = 1;
      Dense xd{}, yd{};
      xd[i] = 1;
      yd[j] = 1;
      worst = std::max(worst, max_diff(to_dense(x * y), ref_product(xd, yd)));
    }
  (void)a;
  CHECK(worst == 0.0);  // all table coefficients are dyadic rationals: exact
}

TEST_CASE("dense products: associativity, reverse, contractions, dual", "[cga][algebra]") {
  Rng rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const auto a = rng.multivector<double, blade::all>();
    const auto b = rng.multivector<double, blade::all>();
    const auto c = rng.multivector<double, blade::all>();
    CHECK(max_abs_diff((a * b) * c, a * (b * c)) < 1e-12);
    CHECK(max_diff(to_dense(a * b), ref_product(to_dense(a), to_dense(b))) < 1e-12);
    CHECK(max_abs_diff(reverse(a * b), reverse(b) * reverse(a)) < 1e-12);
    CHECK(max_abs_diff(undual(dual(a)), a) < 1e-12);
    // outer product of vectors: a∧b = ½(ab − ba); contraction of vectors = metric product
    const auto u = grade<1>(a);
    const auto v = grade<1>(b);
    CHECK(max_abs_diff(u ^ v, ((u * v) - (v * u)) * 0.5) < 1e-12);
    CHECK(std::abs((u | v).get(blade::scalar) - scalar_product(u, v)) < 1e-12);
    // left contraction of a vector on a bivector: u⌋(v∧w) = (u·v) w − (u·w) v
    const auto w = grade<1>(c);
    const auto lhs = u | (v ^ w);
    const auto rhs = w * scalar_product(u, v) - v * scalar_product(u, w);
    CHECK(max_abs_diff(lhs, rhs) < 1e-12);
    CHECK(max_abs_diff(right_contraction(v ^ w, u), -(u | (v ^ w))) < 1e-12);
  }
}

TEST_CASE("typed products have exactly the predicted blades and match dense ones", "[cga][algebra]") {
  STATIC_REQUIRE(decltype(Motord() * Motord())::blades == sets::motor);
  STATIC_REQUIRE(decltype(Rotord().mv() * Rotord().mv())::blades == sets::rotor);
  STATIC_REQUIRE(decltype(Translatord().mv() * Translatord().mv())::blades == sets::translator);
  STATIC_REQUIRE(decltype((Pointd() ^ Pointd()) ^ e_inf<double>())::blades == sets::line);
  STATIC_REQUIRE(decltype(((Pointd() ^ Pointd()) ^ Pointd()) ^ e_inf<double>())::blades == sets::plane);
  STATIC_REQUIRE(decltype(Pointd() ^ Pointd())::blades == sets::bivector);
  STATIC_REQUIRE(decltype(dual(Lined()))::blades == sets::twist);
  STATIC_REQUIRE(decltype(dual(Planed()))::blades == sets::dual_plane);
  STATIC_REQUIRE(decltype(Pointd() | Pointd())::blades == blade::set(blade::scalar));
  STATIC_REQUIRE(decltype(e_inf<double>() ^ e_inf<double>())::size == 0);
  // a motor times a line: odd grades 1 and 3 and the pseudoscalar part… only what can occur
  STATIC_REQUIRE((decltype(Motord() * Lined())::blades & blade::grade_set(0)) == 0);
  STATIC_REQUIRE(std::is_same_v<decltype(Motord().apply(Lined())), Lined>);
  STATIC_REQUIRE(std::is_same_v<decltype(Motord().apply(Pointd())), Pointd>);

  Rng rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const Motord m1 = rng.motor<double>();
    const Motord m2 = rng.motor<double>();
    const Lined l = Lined(rng.vec3<double>(), rng.unit3<double>());
    const Pointd p(rng.vec3<double>());
    const auto dm = m1.dense() * m2.dense();
    CHECK(max_abs_diff(m1 * m2, dm) < 1e-14);  // blades outside the motor set are zero in dense
    const auto ml = m1.dense() * l.dense();
    CHECK(max_abs_diff(m1 * l, ml) < 1e-14);
    const auto sandwich_dense = (m1.dense() * l.dense()) * reverse(m1.dense());
    CHECK(max_abs_diff(m1.apply(l), sandwich_dense) < 1e-13);  // and nothing outside line blades
    CHECK(max_abs_diff(m1.apply(p), (m1.dense() * p.dense()) * reverse(m1.dense())) < 1e-13);
    const auto v = rng.multivector<double, sets::vector>();  // any grade-1 element
    CHECK(max_abs_diff(m1.apply_vector(v), (m1.dense() * v.dense()) * reverse(m1.dense())) < 1e-13);
    CHECK(max_abs_diff(m1.apply_vector(v), sandwich(m1.mv(), v)) < 1e-13);
    CHECK(max_abs_diff(m1 * m2, Motord(m1.mv() * m2.mv())) < 1e-14);  // dual-quaternion path
    CHECK(max_abs_diff(p ^ l, p.dense() ^ l.dense()) < 1e-14);
    CHECK(max_abs_diff(p | l, p.dense() | l.dense()) < 1e-14);
  }
}

TEMPLATE_TEST_CASE("conformal points: embedding, distance, nullness", "[cga][algebra]", float, double) {
  using S = TestType;
  Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3<S> x = rng.vec3<S>(-2, 2), y = rng.vec3<S>(-2, 2);
    const Point<S> p(x), q(y);
    CHECK(std::abs(double(scalar_product(p, p))) < 4 * tol<S>());
    CHECK(double(scalar_product(p, e_inf<S>())) == -1.0);
    CHECK_THAT((p.position()), tec::test::IsClose(x, 4 * tol<S>()));
    CHECK(std::abs(double(p.squared_distance(q) - (x - y).squaredNorm())) < 20 * tol<S>());
    const Point<S> scaled(p.mv() * S(3));
    CHECK_THAT((scaled.position()), tec::test::IsClose(x, 4 * tol<S>()));
  }
}

TEMPLATE_TEST_CASE("primitives: constructors and accessors", "[cga][primitives]", float, double) {
  using S = TestType;
  Rng rng(5);
  const double t = 100 * tol<S>();
  for (int trial = 0; trial < 10; ++trial) {
    const Vector3<S> p = rng.vec3<S>(), q = rng.vec3<S>(), r = rng.vec3<S>(), s = rng.vec3<S>();
    // lines: Plücker coordinates, points on the line make P ∧ L vanish (Eq. 9)
    const Line<S> l = Line<S>::through(p, q);
    CHECK_THAT((l.direction()), tec::test::IsClose(Vector3<S>(q - p), t));
    CHECK_THAT((l.moment()), tec::test::IsClose(Vector3<S>(p.cross(q - p)), t));
    const Vector3<S> mid = (p + q) / S(2);
    CHECK(max_abs_diff(Point<S>(mid) ^ l, Multivector<S, blade::grade_set(4)>()) < t);
    CHECK(double(l.distance(mid)) < t);
    const Vector3<S> off = mid + (q - p).cross(r).normalized() * S(0.5);
    CHECK(std::abs(double(l.distance(off)) - 0.5) < t);
    CHECK(std::abs(double(scalar_product(l.normalized(), l.normalized())) - 1.0) < t);
    // planes
    const Plane<S> e = Plane<S>::through(p, q, r);
    const Vector3<S> n = (q - p).cross(r - p).normalized();
    CHECK_THAT((e.normal()), tec::test::IsClose(n, t));
    CHECK(std::abs(double(e.offset() - n.dot(p))) < t);
    CHECK(max_abs_diff(Point<S>(s) ^ Plane<S>(n, n.dot(s)), Multivector<S, blade::grade_set(5)>()) < t);
    CHECK(std::abs(double(e.signed_distance(s) - n.dot(s - p))) < t);
    // spheres from four points and from centre + radius
    const Sphere<S> sp = Sphere<S>::through(p, q, r, s);
    const Vector3<S> c = sp.center();
    const double rad = double((p - c).norm());
    CHECK(std::abs(double((s - c).norm()) - rad) < 1e3 * t * (1 + rad));
    CHECK(std::abs(double(sp.radius()) - rad) < 1e3 * t * (1 + rad));
    const Sphere<S> sp2(p, S(0.7));
    CHECK_THAT((sp2.center()), tec::test::IsClose(p, t));
    CHECK(std::abs(double(sp2.radius()) - 0.7) < t);
    CHECK(std::abs(double(scalar_product(sp2.dual_sphere(), Point<S>(Vector3<S>(p + q.normalized() * S(0.7)))))) < t);
    // circles
    const Circle<S> ci = Circle<S>::through(p, q, r);
    const Vector3<S> cc = ci.center();
    CHECK(std::abs(double((p - cc).norm() - (q - cc).norm())) < 1e2 * t);
    CHECK(std::abs(double((r - cc).norm() - ci.radius())) < 1e2 * t);
    CHECK(std::abs(double(n.dot(cc - p))) < 1e2 * t);
    CHECK_THAT((ci.normal()), tec::test::IsClose(n, 10 * t));
    // point pairs split back into their points
    const auto [a, b] = PointPair<S>::through(p, q).split();
    CHECK_THAT((a.position()), tec::test::IsClose(p, 10 * t));
    CHECK_THAT((b.position()), tec::test::IsClose(q, 10 * t));
  }
}

TEMPLATE_TEST_CASE("meet: intersections of planes, lines and spheres", "[cga][algebra]", float, double) {
  using S = TestType;
  Rng rng(9);
  const double t = 100 * tol<S>();
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3<S> n1 = rng.unit3<S>(), n2 = rng.unit3<S>();
    const S d1 = S(rng.uniform()), d2 = S(rng.uniform());
    const Plane<S> e1(n1, d1), e2(n2, d2);
    const auto m = meet(e1, e2);
    STATIC_REQUIRE((decltype(m)::blades & ~sets::line) == 0);  // two planes meet in a line
    const Line<S> l(m);
    const Vector3<S> dir = l.normalized().direction();
    CHECK(std::abs(std::abs(double(dir.dot(n1.cross(n2).normalized()))) - 1) < t);
    const Vector3<S> p = l.closest_point_to_origin();
    CHECK(std::abs(double(n1.dot(p) - d1)) < t);
    CHECK(std::abs(double(n2.dot(p) - d2)) < t);
    // a line meets a plane in a flat point P ∧ e∞ whose point is the intersection
    const Line<S> a(rng.vec3<S>(), rng.unit3<S>());
    const auto fp = meet(a, e1);
    STATIC_REQUIRE((decltype(fp)::blades & ~blade::grade_set(2)) == 0);
    const Vector3<S> pa = a.closest_point_to_origin(), da = a.direction();
    const Vector3<S> x = pa + da * ((d1 - n1.dot(pa)) / n1.dot(da));
    // flat point: coefficients of e_k∞ over e0∞ give the point (up to sign conventions)
    const PointPair<S> f(fp);
    const auto [q0, q1] = f.split_unnormalized();
    const bool first = std::abs(double(q0.weight())) > std::abs(double(q1.weight()));
    CHECK_THAT((first ? q0 : q1).normalized().position(), tec::test::IsClose(x, 1e2 * t * (1 + double(x.norm()))));
  }
}
