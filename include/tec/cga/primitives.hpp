#pragma once
/// \file
/// Geometric primitives of CGA with readable constructors and accessors (§III-B, Eqs. 8-12).
///
/// Every primitive is a thin class over `Multivector<Scalar, Blades>` with the blade set
/// of its kind, so the algebra (`*`, `^`, `|`, `dual`, `Motor::apply`, …) applies directly
/// and a motor applied to a primitive gives the same primitive type.
///
/// | type        | representation (OPNS, as the paper)        | blades                  |
/// |-------------|--------------------------------------------|-------------------------|
/// | `Point`     | P = e0 + x + ½|x|² e∞ (Eq. 8)              | grade 1                 |
/// | `PointPair` | P ∧ Q                                      | grade 2                 |
/// | `Line`      | P ∧ Q ∧ e∞ (Eq. 10)                        | e01i e02i e03i e12i e13i e23i |
/// | `Circle`    | P ∧ Q ∧ R                                  | grade 3                 |
/// | `Plane`     | P ∧ Q ∧ R ∧ e∞ (Eq. 11)                    | e012i e013i e023i e123i |
/// | `Sphere`    | P ∧ Q ∧ R ∧ S (Eq. 12)                     | grade 4                 |
/// | `DualSphere`| σ = C(c) − ½ r² e∞ (IPNS; σ·P = ½(r² − |x−c|²)) | grade 1            |
/// | `DualPlane` | π = n + d e∞ (IPNS; π·P = n·x − d)          | e1 e2 e3 ei             |
///
/// Conventions: a point's *weight* is its e0 coefficient (−P·e∞); `position()` divides by
/// it. A line's direction d and moment m = p × d (Plücker coordinates, p any point on the
/// line) are read from L = Σ d_k e0∧e_k∧e∞ + (m1 e23 + m2 e31 + m3 e12)∧e∞; so
/// `Line::through(p, q)` has direction q − p. `Plane::through(p, q, r)` has normal
/// (q − p) × (r − p) (right-hand rule); `Plane(n, d)` is the plane n·x = d.
/// `dual(Sphere)` is a positive multiple of the DualSphere with the same centre/radius
/// only up to orientation: accessors of rounds are invariant to scale and sign.

#include <tec/cga/multivector.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <cmath>
#include <utility>

namespace tec::cga {

namespace sets {
using namespace blade;
inline constexpr BladeSet vector = grade_set(1);
inline constexpr BladeSet bivector = grade_set(2);
inline constexpr BladeSet trivector = grade_set(3);
inline constexpr BladeSet quadvector = grade_set(4);
inline constexpr BladeSet line = set(e01i, e02i, e03i, e12i, e13i, e23i);
inline constexpr BladeSet plane = set(e012i, e013i, e023i, e123i);
inline constexpr BladeSet dual_plane = set(e1, e2, e3, ei);
inline constexpr BladeSet rotor = set(scalar, e12, e13, e23);
inline constexpr BladeSet translator = set(scalar, e1i, e2i, e3i);
inline constexpr BladeSet motor = set(scalar, e12, e13, e23, e1i, e2i, e3i, e123i);
inline constexpr BladeSet twist = set(e12, e13, e23, e1i, e2i, e3i);
inline constexpr BladeSet wrench = set(e12, e13, e23, e01, e02, e03);
}  // namespace sets

/// Defines the boilerplate of a named type over Multivector<Scalar, SET>: the base alias,
/// and explicit construction from any multivector whose blades are a subset of SET
/// (explicit, so that e.g. a Twist never silently becomes a Motor in an overload).
#define TEC_CGA_NAMED_TYPE(NAME, SET)                                                  \
 public:                                                                              \
  using Base = Multivector<Scalar, SET>;                                              \
  explicit constexpr NAME(const std::array<Scalar, Base::size>& c) : Base(c) {}       \
  template <BladeSet Other>                                                           \
    requires((Other & ~(SET)) == 0)                                                   \
  explicit constexpr NAME(const Multivector<Scalar, Other>& m) : Base(m.template project<SET>()) {} \
  constexpr const Base& mv() const { return *this; }

template <RealScalar Scalar>
class DualSphere;

/// A conformal point (Eq. 8): P = w (e0 + x + ½|x|² e∞) with weight w (1 when built here).
template <RealScalar Scalar>
class Point : public Multivector<Scalar, sets::vector> {
  TEC_CGA_NAMED_TYPE(Point, sets::vector)
  /// The origin e0.
  constexpr Point() : Base() { this->template at<blade::e0>() = Scalar(1); }
  /// The conformal embedding C(x) (Eq. 8).
  explicit Point(const Vector3<Scalar>& x) : Base() {
    this->template at<blade::e0>() = Scalar(1);
    this->template at<blade::e1>() = x.x();
    this->template at<blade::e2>() = x.y();
    this->template at<blade::e3>() = x.z();
    // The same scalar sum as Motor::apply(Point) uses (so its (b − ½|x|²) bracket is 0).
    this->template at<blade::ei>() = (x.x() * x.x() + x.y() * x.y() + x.z() * x.z()) / Scalar(2);
  }
  Point(const Scalar& x, const Scalar& y, const Scalar& z) : Point(Vector3<Scalar>(x, y, z)) {}
  /// The weight w (the e0 coefficient, −P·e∞).
  [[nodiscard]] constexpr Scalar weight() const { return this->template at<blade::e0>(); }
  /// The Euclidean point (precondition: weight ≠ 0).
  [[nodiscard]] Vector3<Scalar> position() const {
    const Scalar w = weight();
    return Vector3<Scalar>(this->template at<blade::e1>() / w, this->template at<blade::e2>() / w,
                           this->template at<blade::e3>() / w);
  }
  /// Scaled to weight 1.
  [[nodiscard]] Point normalized() const { return Point(Base(*this) / weight()); }
  /// |x − y|² = −2 P·Q / (w_P w_Q).
  [[nodiscard]] Scalar squared_distance(const Point& q) const {
    return Scalar(-2) * scalar_product(*this, q) / (weight() * q.weight());
  }
};

/// A point pair P ∧ Q (a 0-sphere); `split()` returns its two points (Eq. 27's split).
template <RealScalar Scalar>
class PointPair : public Multivector<Scalar, sets::bivector> {
  TEC_CGA_NAMED_TYPE(PointPair, sets::bivector)
  constexpr PointPair() = default;
  [[nodiscard]] static PointPair through(const Vector3<Scalar>& p, const Vector3<Scalar>& q) {
    return PointPair(Point<Scalar>(p) ^ Point<Scalar>(q));
  }
  /// T² = ⟨T T⟩₀: positive for a real pair (= ¼|p − q|⁴ for P ∧ Q of unit-weight points),
  /// zero for a tangent (flat) pair, negative for an imaginary pair.
  [[nodiscard]] Scalar square() const { return scalar_product(*this, *this); }
  /// The two points {P, Q} of T = P ∧ Q in that order, normalised; precondition square() > 0
  /// (for square() ≤ 0 both returned points are the same, the pair's centre-like point).
  /// P ∝ (T − √T²)(v⌋T), Q ∝ (T + √T²)(v⌋T) for any vector v with v·P ≠ 0 ≠ v·Q; v = e0 + e∞.
  [[nodiscard]] std::pair<Point<Scalar>, Point<Scalar>> split() const {
    const auto [p, q] = split_unnormalized();
    return {p.normalized(), q.normalized()};
  }
  /// The two points before normalisation (a point at infinity, such as the e∞ of a flat
  /// point P ∧ e∞, has weight 0 and cannot be normalised).
  [[nodiscard]] std::pair<Point<Scalar>, Point<Scalar>> split_unnormalized() const {
    using std::sqrt;
    const Scalar t2 = square();
    const Scalar s = t2 > Scalar(0) ? sqrt(t2) : Scalar(0);
    // v⌋T = (v·P) Q − (v·Q) P with v = e0 + e∞: v·X ≠ 0 for every finite point and for e∞,
    // so this also splits a flat point P ∧ e∞ (e∞⌋T would lose P there).
    const auto d = (e_zero<Scalar>() + e_inf<Scalar>()) | *this;
    const auto tp = product_restricted<sets::vector>(*this, d);
    return {Point<Scalar>(tp - d * s), Point<Scalar>(tp + d * s)};
  }
};

/// A line (Eq. 10), L = P ∧ Q ∧ e∞, with Plücker accessors.
template <RealScalar Scalar>
class Line : public Multivector<Scalar, sets::line> {
  TEC_CGA_NAMED_TYPE(Line, sets::line)
  constexpr Line() = default;
  /// The line through `point` with direction `direction` (any non-zero length: kept as is).
  Line(const Vector3<Scalar>& point, const Vector3<Scalar>& direction) : Line(from_plucker(direction, point.cross(direction))) {}
  /// The line through p and q, direction q − p (Eq. 10).
  [[nodiscard]] static Line through(const Vector3<Scalar>& p, const Vector3<Scalar>& q) { return Line(p, Vector3<Scalar>(q - p)); }
  /// From Plücker coordinates: direction d, moment m = p × d (precondition d·m = 0).
  [[nodiscard]] static Line from_plucker(const Vector3<Scalar>& d, const Vector3<Scalar>& m) {
    Line l;
    l.template at<blade::e01i>() = d.x();
    l.template at<blade::e02i>() = d.y();
    l.template at<blade::e03i>() = d.z();
    l.template at<blade::e23i>() = m.x();
    l.template at<blade::e13i>() = -m.y();
    l.template at<blade::e12i>() = m.z();
    return l;
  }
  /// Direction d (not normalised; |d| is the line's weight).
  [[nodiscard]] Vector3<Scalar> direction() const {
    return Vector3<Scalar>(this->template at<blade::e01i>(), this->template at<blade::e02i>(), this->template at<blade::e03i>());
  }
  /// Moment m = p × d.
  [[nodiscard]] Vector3<Scalar> moment() const {
    return Vector3<Scalar>(this->template at<blade::e23i>(), -this->template at<blade::e13i>(), this->template at<blade::e12i>());
  }
  /// The point of the line closest to the origin, d × m / |d|².
  [[nodiscard]] Vector3<Scalar> closest_point_to_origin() const {
    const Vector3<Scalar> d = direction();
    return d.cross(moment()) / d.squaredNorm();
  }
  /// The point of the line closest to x.
  [[nodiscard]] Vector3<Scalar> closest_point(const Vector3<Scalar>& x) const {
    const Vector3<Scalar> d = direction();
    const Vector3<Scalar> p0 = closest_point_to_origin();
    return p0 + d * (d.dot(x - p0) / d.squaredNorm());
  }
  /// Scaled to unit direction (then L² = 1). Precondition: direction ≠ 0.
  [[nodiscard]] Line normalized() const { return Line(Base(*this) / Scalar(direction().norm())); }
  /// The same line with the opposite orientation.
  [[nodiscard]] Line flipped() const { return Line(-Base(*this)); }
  /// Distance from x to the line.
  [[nodiscard]] Scalar distance(const Vector3<Scalar>& x) const { return Scalar((x - closest_point(x)).norm()); }
};

/// A circle P ∧ Q ∧ R.
template <RealScalar Scalar>
class Circle : public Multivector<Scalar, sets::trivector> {
  TEC_CGA_NAMED_TYPE(Circle, sets::trivector)
  constexpr Circle() = default;
  [[nodiscard]] static Circle through(const Vector3<Scalar>& p, const Vector3<Scalar>& q, const Vector3<Scalar>& r) {
    return Circle((Point<Scalar>(p) ^ Point<Scalar>(q)) ^ Point<Scalar>(r));
  }
  /// Centre: the point C e∞ C (proportional to the centre's conformal point).
  [[nodiscard]] Vector3<Scalar> center() const {
    const auto c = product_restricted<sets::vector>(*this * e_inf<Scalar>(), *this);
    return Point<Scalar>(c).position();
  }
  /// Radius² = −⟨C Ĉ⟩₀ / ⟨(e∞⌋C)²⟩₀ (negative for an imaginary circle).
  [[nodiscard]] Scalar radius_squared() const {
    const auto d = e_inf<Scalar>() | *this;
    return scalar_product(*this, involute(*this)) / scalar_product(d, d);
  }
  [[nodiscard]] Scalar radius() const {
    using std::sqrt;
    return sqrt(radius_squared());
  }
  /// Unit normal of the carrier plane (right-hand rule for `through(p, q, r)`).
  [[nodiscard]] Vector3<Scalar> normal() const;
};

/// A dual (IPNS) plane π = n + d e∞: the plane n·x = d (π·C(x) = n·x − d).
template <RealScalar Scalar>
class DualPlane : public Multivector<Scalar, sets::dual_plane> {
  TEC_CGA_NAMED_TYPE(DualPlane, sets::dual_plane)
  constexpr DualPlane() = default;
  DualPlane(const Vector3<Scalar>& n, const Scalar& d) : Base() {
    this->template at<blade::e1>() = n.x();
    this->template at<blade::e2>() = n.y();
    this->template at<blade::e3>() = n.z();
    this->template at<blade::ei>() = d;
  }
  /// The normal n as stored (unit if built from a unit normal).
  [[nodiscard]] Vector3<Scalar> normal() const {
    return Vector3<Scalar>(this->template at<blade::e1>(), this->template at<blade::e2>(), this->template at<blade::e3>());
  }
  /// The offset d of n·x = d, divided by |n|.
  [[nodiscard]] Scalar offset() const { return this->template at<blade::ei>() / Scalar(normal().norm()); }
  /// Signed distance n̂·x − offset.
  [[nodiscard]] Scalar signed_distance(const Vector3<Scalar>& x) const {
    const Vector3<Scalar> n = normal();
    return (n.dot(x) - this->template at<blade::ei>()) / Scalar(n.norm());
  }
};

/// A plane (Eq. 11), E = P ∧ Q ∧ R ∧ e∞ (OPNS); E = −undual(π) with π its DualPlane.
template <RealScalar Scalar>
class Plane : public Multivector<Scalar, sets::plane> {
  TEC_CGA_NAMED_TYPE(Plane, sets::plane)
  constexpr Plane() = default;
  /// The plane n·x = d (n need not be unit; normal() returns n/|n|).
  Plane(const Vector3<Scalar>& n, const Scalar& d) : Plane(from_dual(DualPlane<Scalar>(n, d))) {}
  [[nodiscard]] static Plane from_dual(const DualPlane<Scalar>& pi) { return Plane(-undual(pi)); }
  /// The plane through three points (Eq. 11), normal (q − p) × (r − p).
  [[nodiscard]] static Plane through(const Vector3<Scalar>& p, const Vector3<Scalar>& q, const Vector3<Scalar>& r) {
    return Plane(((Point<Scalar>(p) ^ Point<Scalar>(q)) ^ Point<Scalar>(r)) ^ e_inf<Scalar>());
  }
  /// The dual plane π with E = −undual(π), i.e. π = −dual(E)... up to the sign convention
  /// that makes `through(p, q, r)` have normal (q − p) × (r − p).
  [[nodiscard]] DualPlane<Scalar> dual_plane() const { return DualPlane<Scalar>(-dual(this->mv())); }
  [[nodiscard]] Vector3<Scalar> normal() const { return dual_plane().normal().normalized(); }
  [[nodiscard]] Scalar offset() const { return dual_plane().offset(); }
  [[nodiscard]] Scalar signed_distance(const Vector3<Scalar>& x) const { return dual_plane().signed_distance(x); }
};

/// A dual (IPNS) sphere σ = w (C(c) − ½ r² e∞); σ·C(x) = ½ w (r² − |x − c|²). With weight 0
/// it is a dual plane (the limit r → ∞, the case v0 = 0 of Eq. 26).
template <RealScalar Scalar>
class DualSphere : public Multivector<Scalar, sets::vector> {
  TEC_CGA_NAMED_TYPE(DualSphere, sets::vector)
  constexpr DualSphere() = default;
  DualSphere(const Vector3<Scalar>& c, const Scalar& r) : Base() {
    this->template at<blade::e0>() = Scalar(1);
    this->template at<blade::e1>() = c.x();
    this->template at<blade::e2>() = c.y();
    this->template at<blade::e3>() = c.z();
    this->template at<blade::ei>() = (c.squaredNorm() - r * r) / Scalar(2);
  }
  /// The e0 coefficient (0 for a plane).
  [[nodiscard]] constexpr Scalar weight() const { return this->template at<blade::e0>(); }
  [[nodiscard]] Vector3<Scalar> center() const {
    const Scalar w = weight();
    return Vector3<Scalar>(this->template at<blade::e1>() / w, this->template at<blade::e2>() / w,
                           this->template at<blade::e3>() / w);
  }
  /// r² = σ² / w² (negative for an imaginary sphere).
  [[nodiscard]] Scalar radius_squared() const { return scalar_product(*this, *this) / (weight() * weight()); }
  [[nodiscard]] Scalar radius() const {
    using std::sqrt;
    return sqrt(radius_squared());
  }
};

/// A sphere (Eq. 12), S = P ∧ Q ∧ R ∧ T (OPNS); S ∝ undual(σ).
template <RealScalar Scalar>
class Sphere : public Multivector<Scalar, sets::quadvector> {
  TEC_CGA_NAMED_TYPE(Sphere, sets::quadvector)
  constexpr Sphere() = default;
  Sphere(const Vector3<Scalar>& c, const Scalar& r) : Sphere(from_dual(DualSphere<Scalar>(c, r))) {}
  [[nodiscard]] static Sphere from_dual(const DualSphere<Scalar>& s) { return Sphere(-undual(s)); }
  /// The sphere through four points (Eq. 12; precondition: not coplanar).
  [[nodiscard]] static Sphere through(const Vector3<Scalar>& p, const Vector3<Scalar>& q, const Vector3<Scalar>& r,
                                      const Vector3<Scalar>& s) {
    return Sphere(((Point<Scalar>(p) ^ Point<Scalar>(q)) ^ Point<Scalar>(r)) ^ Point<Scalar>(s));
  }
  [[nodiscard]] DualSphere<Scalar> dual_sphere() const { return DualSphere<Scalar>(-dual(this->mv())); }
  [[nodiscard]] Vector3<Scalar> center() const { return dual_sphere().center(); }
  [[nodiscard]] Scalar radius_squared() const { return dual_sphere().radius_squared(); }
  [[nodiscard]] Scalar radius() const { return dual_sphere().radius(); }
};

template <RealScalar Scalar>
Vector3<Scalar> Circle<Scalar>::normal() const {
  return Plane<Scalar>(*this ^ e_inf<Scalar>()).normal();
}

using Pointd = Point<double>;
using Pointf = Point<float>;
using PointPaird = PointPair<double>;
using PointPairf = PointPair<float>;
using Lined = Line<double>;
using Linef = Line<float>;
using Circled = Circle<double>;
using Circlef = Circle<float>;
using Planed = Plane<double>;
using Planef = Plane<float>;
using DualPlaned = DualPlane<double>;
using DualPlanef = DualPlane<float>;
using Sphered = Sphere<double>;
using Spheref = Sphere<float>;
using DualSphered = DualSphere<double>;
using DualSpheref = DualSphere<float>;

}  // namespace tec::cga
