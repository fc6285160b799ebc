#pragma once
/// \file
/// Rotors, translators and motors (rigid motions) of CGA (§III-B, Eqs. 13-14), their
/// exponential and logarithm, interpolation and the conversions to and from Eigen.
///
/// **Conventions.** A rotor R = cos(θ/2) − sin(θ/2)(n1 e23 + n2 e31 + n3 e12) rotates by +θ
/// about the unit axis n (right-hand rule); it corresponds to the unit quaternion
/// (w, x, y, z) = (cos θ/2, sin θ/2 n). A translator T = 1 − ½ (t1 e1∞ + t2 e2∞ + t3 e3∞)
/// translates by t. The motor M = T R is the map x ↦ R x + t (rotate, then translate), the
/// same as `Eigen::Isometry3` with linear() = R, translation() = t. Objects move by the
/// sandwich X' = M X M̃ (Eq. 13, `apply`); M1 * M2 applies M2 first. M and −M are the same
/// motion (double cover).
///
/// **Exponential and logarithm.** `Motor::exp(Ξ)` = e^{−½ Ξ} for a twist Ξ = (ω, v) (see
/// twist.hpp): the screw motion of unit duration, x ↦ exp([ω]×) x + V(ω) v with
/// V = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×², θ = |ω|; not the decoupled
/// translation·rotation. `log(M)` is its inverse for θ ∈ [0, π] (M is first replaced by
/// −M if its scalar part is negative). Both use Taylor series near θ = 0, so they are exact
/// at the identity and for pure translations, and stay accurate up to θ = π (at θ = π the
/// axis sign is ambiguous; log picks the one given by the rotor's bivector).
/// Precondition of `log`: a normalised motor (M M̃ = 1; use `normalized()` after long
/// products).
///
/// \code
/// using namespace tec::cga;
/// Motord M = Motord::from_isometry(world_T_tool);
/// Lined z = M.apply(Lined(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()));   // Eq. 35
/// Twistd xi = log(M);                   // M == Motord::exp(xi) (up to sign)
/// \endcode
///
/// Complexity: composition 48 multiply-adds; `apply(Vector3)` 18 multiplications + 21
/// additions straight on the eight coefficients, `apply(Point)` that plus 7 + 7 (the
/// e∞ coefficient); `transform(points)` and `RigidTransform` (`rigid_transform()`, for one
/// motor applied to many points one at a time) use a cached rotation matrix: 9 + 9 per point,
/// as `Eigen::Isometry3d`. Other objects (lines, planes, spheres, twists) use the typed sandwich.

#include <tec/cga/primitives.hpp>
#include <tec/cga/twist.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace tec::cga {

/// A rotation (unit rotor), see the file docs.
template <RealScalar Scalar>
class Rotor : public Multivector<Scalar, sets::rotor> {
  TEC_CGA_NAMED_TYPE(Rotor, sets::rotor)
  /// Identity.
  constexpr Rotor() : Base() { (*this)[0] = Scalar(1); }
  /// Rotation by `angle` (rad) about the unit `axis`.
  Rotor(const Vector3<Scalar>& axis, const Scalar& angle) : Base() {
    using std::cos;
    using std::sin;
    const Scalar h = angle / Scalar(2);
    const Scalar s = sin(h);
    (*this)[0] = cos(h);
    this->template at<blade::e23>() = -s * axis.x();
    this->template at<blade::e13>() = s * axis.y();
    this->template at<blade::e12>() = -s * axis.z();
  }
  [[nodiscard]] static Rotor from_quaternion(const Eigen::Quaternion<Scalar>& q) {
    Rotor r;
    r[0] = q.w();
    r.template at<blade::e23>() = -q.x();
    r.template at<blade::e13>() = q.y();
    r.template at<blade::e12>() = -q.z();
    return r;
  }
  [[nodiscard]] static Rotor from_matrix(const Eigen::Matrix<Scalar, 3, 3>& m) {
    return from_quaternion(Eigen::Quaternion<Scalar>(m));
  }
  [[nodiscard]] Eigen::Quaternion<Scalar> quaternion() const {
    return Eigen::Quaternion<Scalar>((*this)[0], -this->template at<blade::e23>(), this->template at<blade::e13>(),
                                     -this->template at<blade::e12>());
  }
  [[nodiscard]] Eigen::Matrix<Scalar, 3, 3> matrix() const { return quaternion().toRotationMatrix(); }
  [[nodiscard]] Vector3<Scalar> apply(const Vector3<Scalar>& x) const { return quaternion() * x; }
  template <class X>
  [[nodiscard]] X apply(const X& x) const {
    return X(product_restricted<X::blades>(*this * x, reverse(*this)));
  }
  [[nodiscard]] Rotor inverse() const { return Rotor(reverse(this->mv())); }
  [[nodiscard]] Rotor normalized() const { return Rotor(this->mv() / norm(this->mv())); }
  friend Rotor operator*(const Rotor& a, const Rotor& b) { return Rotor(a.mv() * b.mv()); }
};

/// A translation, see the file docs.
template <RealScalar Scalar>
class Translator : public Multivector<Scalar, sets::translator> {
  TEC_CGA_NAMED_TYPE(Translator, sets::translator)
  constexpr Translator() : Base() { (*this)[0] = Scalar(1); }
  explicit Translator(const Vector3<Scalar>& t) : Base() {
    (*this)[0] = Scalar(1);
    this->template at<blade::e1i>() = -t.x() / Scalar(2);
    this->template at<blade::e2i>() = -t.y() / Scalar(2);
    this->template at<blade::e3i>() = -t.z() / Scalar(2);
  }
  [[nodiscard]] Vector3<Scalar> translation() const {
    return Vector3<Scalar>(Scalar(-2) * this->template at<blade::e1i>(), Scalar(-2) * this->template at<blade::e2i>(),
                           Scalar(-2) * this->template at<blade::e3i>());
  }
  template <class X>
  [[nodiscard]] X apply(const X& x) const {
    return X(product_restricted<X::blades>(*this * x, reverse(*this)));
  }
  [[nodiscard]] Translator inverse() const { return Translator(reverse(this->mv())); }
  friend Translator operator*(const Translator& a, const Translator& b) { return Translator(a.mv() * b.mv()); }
};

namespace detail {
// Series-safe coefficients of the SO(3)/SE(3) exponential and logarithm.
template <class Scalar>
struct ExpCoefficients {
  Scalar cos_half;   // cos(θ/2)
  Scalar half_sinc;  // sin(θ/2)/θ
  Scalar a;          // (1 − cos θ)/θ²
  Scalar b;          // (θ − sin θ)/θ³
};
template <class Scalar>
ExpCoefficients<Scalar> exp_coefficients(const Scalar& theta2) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  // Below this θ² the 3-term series are exact to rounding (error ~ θ⁶/10⁵). The series also
  // keep derivatives finite at θ = 0 for autodiff scalars (√θ² has none there).
  const Scalar small = Scalar(Eigen::NumTraits<Scalar>::epsilon()) > Scalar(1e-10) ? Scalar(1e-3) : Scalar(1e-5);
  if (theta2 < small) {
    return {Scalar(1) - theta2 / Scalar(8) + theta2 * theta2 / Scalar(384),
            Scalar(0.5) - theta2 / Scalar(48) + theta2 * theta2 / Scalar(3840),
            Scalar(0.5) - theta2 / Scalar(24) + theta2 * theta2 / Scalar(720),
            Scalar(1) / Scalar(6) - theta2 / Scalar(120) + theta2 * theta2 / Scalar(5040)};
  }
  const Scalar theta = sqrt(theta2);
  return {cos(theta / Scalar(2)), sin(theta / Scalar(2)) / theta, (Scalar(1) - cos(theta)) / theta2,
          (theta - sin(theta)) / (theta2 * theta)};
}
}  // namespace detail

template <RealScalar Scalar>
class RigidTransform;

/// A rigid motion (motor), see the file docs.
template <RealScalar Scalar>
class Motor : public Multivector<Scalar, sets::motor> {
  TEC_CGA_NAMED_TYPE(Motor, sets::motor)
  /// Identity.
  constexpr Motor() : Base() { (*this)[0] = Scalar(1); }
  /// M = T(t) R: rotate by R, then translate by t.
  Motor(const Rotor<Scalar>& r, const Vector3<Scalar>& t) : Motor(Translator<Scalar>(t) * r) {}
  [[nodiscard]] static Motor identity() { return Motor(); }
  [[nodiscard]] static Motor from_isometry(const Eigen::Transform<Scalar, 3, Eigen::Isometry>& iso) {
    return Motor(Rotor<Scalar>::from_matrix(iso.linear()), iso.translation());
  }
  /// From a 4×4 homogeneous matrix (precondition: its 3×3 block is a rotation).
  [[nodiscard]] static Motor from_matrix4(const Eigen::Matrix<Scalar, 4, 4>& m) {
    return Motor(Rotor<Scalar>::from_matrix(m.template topLeftCorner<3, 3>()), m.template topRightCorner<3, 1>());
  }
  /// The screw motion e^{−½ Ξ} by the twist Ξ during unit time.
  [[nodiscard]] static Motor exp(const Twist<Scalar>& xi) {
    const Vector3<Scalar> w = xi.angular();
    const Vector3<Scalar> v = xi.linear();
    const auto k = detail::exp_coefficients<Scalar>(w.squaredNorm());
    Rotor<Scalar> r;
    r[0] = k.cos_half;
    r.template at<blade::e23>() = -k.half_sinc * w.x();
    r.template at<blade::e13>() = k.half_sinc * w.y();
    r.template at<blade::e12>() = -k.half_sinc * w.z();
    const Vector3<Scalar> wv = w.cross(v);
    const Vector3<Scalar> t = v + k.a * wv + k.b * w.cross(wv);
    return Motor(r, t);
  }

  /// The rotation part R (scalar and e12, e13, e23 blades).
  [[nodiscard]] Rotor<Scalar> rotor() const { return Rotor<Scalar>(this->mv().template project<sets::rotor>()); }
  /// The translation t of M = T(t) R (precondition: normalised).
  [[nodiscard]] Vector3<Scalar> translation() const {
    const auto tr = product_restricted<blade::set(blade::e1i, blade::e2i, blade::e3i)>(this->mv(), reverse(rotor().mv()));
    return Vector3<Scalar>(Scalar(-2) * tr[0], Scalar(-2) * tr[1], Scalar(-2) * tr[2]);
  }
  [[nodiscard]] Eigen::Matrix<Scalar, 3, 3> rotation_matrix() const { return rotor().matrix(); }
  [[nodiscard]] Eigen::Transform<Scalar, 3, Eigen::Isometry> isometry() const {
    Eigen::Transform<Scalar, 3, Eigen::Isometry> iso;
    iso.linear() = rotation_matrix();
    iso.translation() = translation();
    iso.makeAffine();
    return iso;
  }
  [[nodiscard]] Eigen::Matrix<Scalar, 4, 4> matrix4() const { return isometry().matrix(); }

  /// The sandwich M X M̃ (Eq. 13), same type as X. X's blade set must be closed under motors
  /// (true for every named type; for a Wrench the e∞ blades that appear are dropped, which
  /// is the wrench transform, see twist.hpp).
  template <class X>
  [[nodiscard]] X apply(const X& x) const {
    return X(product_restricted<X::blades>(*this * x, reverse(this->mv())));
  }
  /// A conformal point (Eq. 8) or any grade-1 element X = a e0 + x + b e∞ (dual spheres,
  /// dual planes): equal to the sandwich M X M̃ (Eq. 13), computed on the motor's eight
  /// coefficients without the generic product, X' = a e0 + x' + b' e∞ with x' = R x + a t:
  /// - weight a = 1 (every point built by `Point(x)`, i.e. normalised): x' by the direct
  ///   formula of `apply(Vector3)` and b' = (b − ½|x|²) + ½|x'|². This is exact for any
  ///   weight-1 vector (|x'|² = |x|² + 2 t·Rx + |t|² for a = 1), and for a null point, where
  ///   b = ½|x|², it is the embedding C(M x) of the transformed Euclidean point (the
  ///   bracket is then exactly 0 for a point built by `Point(x)`, so the result carries the
  ///   same ½|x'|² rounding as `Point(M.apply(x))`; tests check both).
  /// - otherwise (a ≠ 1, e.g. a scaled point, a dual plane with a = 0): the general form
  ///   b' = b + t·x' − ½ a|t|² (= b + t·Rx + ½ a|t|²), with t extracted once.
  /// Precondition: M normalised (as for every sandwich written with M̃ = M⁻¹).
  [[nodiscard]] Point<Scalar> apply(const Point<Scalar>& x) const { return Point<Scalar>(apply_vector(x)); }
  [[nodiscard]] DualSphere<Scalar> apply(const DualSphere<Scalar>& x) const { return DualSphere<Scalar>(apply_vector(x)); }
  [[nodiscard]] Multivector<Scalar, sets::vector> apply_vector(const Multivector<Scalar, sets::vector>& x) const {
    const Scalar a = x.template at<blade::e0>();
    const Scalar b = x.template at<blade::ei>();
    const Vector3<Scalar> e(x.template at<blade::e1>(), x.template at<blade::e2>(), x.template at<blade::e3>());
    Multivector<Scalar, sets::vector> r;
    r.template at<blade::e0>() = a;
    if (a == Scalar(1)) {
      const Vector3<Scalar> y = rotate_translate<true>(e, a);
      r.template at<blade::e1>() = y.x();
      r.template at<blade::e2>() = y.y();
      r.template at<blade::e3>() = y.z();
      // Scalar sums, not Vector3::squaredNorm: Eigen's 2-wide packet load of a vector just
      // written as scalars stalls store forwarding (measured 2x slower).
      const Scalar e2 = e.x() * e.x() + e.y() * e.y() + e.z() * e.z();
      const Scalar y2 = y.x() * y.x() + y.y() * y.y() + y.z() * y.z();
      r.template at<blade::ei>() = (b - e2 / Scalar(2)) + y2 / Scalar(2);
    } else {
      const Vector3<Scalar> y = rotate_translate<false>(e, a);
      const Vector3<Scalar> t = translation();
      r.template at<blade::e1>() = y.x();
      r.template at<blade::e2>() = y.y();
      r.template at<blade::e3>() = y.z();
      const Scalar ty = t.x() * y.x() + t.y() * y.y() + t.z() * y.z();
      const Scalar t2 = t.x() * t.x() + t.y() * t.y() + t.z() * t.z();
      r.template at<blade::ei>() = b + ty - a * t2 / Scalar(2);
    }
    return r;
  }
  /// A Euclidean point: R x + t, by x' = x + 2 (w A + r × A + q0 r) with A = r × x − q
  /// (see `rotate_translate`): 18 multiplications and 21 additions on the eight
  /// coefficients, no rotation matrix or translation vector built. Precondition: M
  /// normalised. For one motor applied to many points one at a time, `rigid_transform()`
  /// once and then `RigidTransform::apply` (9 + 9 flops per point) is cheaper.
  [[nodiscard]] Vector3<Scalar> apply(const Vector3<Scalar>& x) const { return rotate_translate<true>(x, Scalar(1)); }
  /// A line (Eq. 13 on Eq. 10): equal to the sandwich M L M̃ for a normalised motor, computed
  /// on Plücker coordinates, d' = R d, m' = R m + t × R d (two quaternion rotations and the
  /// translation: ~90 flops instead of the ~200 of the generic typed sandwich).
  [[nodiscard]] Line<Scalar> apply(const Line<Scalar>& l) const {
    const Vector3<Scalar> d = apply_direction(l.direction());
    const Vector3<Scalar> m = apply_direction(l.moment());
    const Vector3<Scalar> t = translation();
    return Line<Scalar>::from_plucker(
        d, Vector3<Scalar>(m.x() + (t.y() * d.z() - t.z() * d.y()), m.y() + (t.z() * d.x() - t.x() * d.z()),
                           m.z() + (t.x() * d.y() - t.y() * d.x())));
  }
  /// A direction (free vector): R d, by the quaternion formula d + w u + r × u, u = 2 r × d.
  [[nodiscard]] Vector3<Scalar> apply_direction(const Vector3<Scalar>& d) const {
    const Scalar w = (*this)[0];
    const Scalar rx = -this->template at<blade::e23>(), ry = this->template at<blade::e13>(),
                 rz = -this->template at<blade::e12>();
    const Scalar ux = Scalar(2) * (ry * d.z() - rz * d.y());
    const Scalar uy = Scalar(2) * (rz * d.x() - rx * d.z());
    const Scalar uz = Scalar(2) * (rx * d.y() - ry * d.x());
    return Vector3<Scalar>(d.x() + w * ux + (ry * uz - rz * uy), d.y() + w * uy + (rz * ux - rx * uz),
                           d.z() + w * uz + (rx * uy - ry * ux));
  }
  /// Many Euclidean points (3 × n, in place): one rotation matrix, then a matrix product.
  template <class Derived>
  void transform(Eigen::MatrixBase<Derived>& points) const {
    const Eigen::Matrix<Scalar, 3, 3> r = rotation_matrix();
    const Vector3<Scalar> t = translation();
    points = (r * points).colwise() + t;
  }
  /// The motion as a cached rotation matrix and translation (`RigidTransform`), for applying
  /// one motor to many points one at a time (see RigidTransform). Precondition: normalised.
  [[nodiscard]] RigidTransform<Scalar> rigid_transform() const;

  /// M̃ (the inverse motion for a normalised motor).
  [[nodiscard]] Motor inverse() const { return Motor(reverse(this->mv())); }
  /// The nearest proper motor: R/|R| and the translation read from M R̃ / |R|².
  [[nodiscard]] Motor normalized() const {
    const Scalar r2 = norm_squared(rotor().mv());
    using std::sqrt;
    const Scalar rn = sqrt(r2);
    const Rotor<Scalar> r(rotor().mv() / rn);
    const auto tr = product_restricted<blade::set(blade::e1i, blade::e2i, blade::e3i)>(this->mv(), reverse(rotor().mv()));
    const Vector3<Scalar> t(Scalar(-2) * tr[0] / r2, Scalar(-2) * tr[1] / r2, Scalar(-2) * tr[2] / r2);
    return Motor(r, t);
  }
  /// The motor with non-negative scalar part representing the same motion.
  [[nodiscard]] Motor canonical() const { return (*this)[0] < Scalar(0) ? Motor(-this->mv()) : *this; }

  /// Composition (a after b). Computed as a dual-quaternion product: M = R + e123 Q e∞ with
  /// R ↔ (s, −e23, e13, −e12) and Q ↔ (e123∞, e1∞, e2∞, e3∞) as quaternions, so
  /// M1 M2 = R1 R2 + e123 (R1 Q2 + Q1 R2) e∞: three quaternion products (Eigen vectorises
  /// them), the same 48 multiplications as the blade table (tests check they agree).
  friend Motor operator*(const Motor& a, const Motor& b) {
    const auto ra = a.real_quaternion(), rb = b.real_quaternion();
    const auto qa = a.dual_quaternion(), qb = b.dual_quaternion();
    const Eigen::Quaternion<Scalar> r = ra * rb;
    const Eigen::Quaternion<Scalar> q1 = ra * qb, q2 = qa * rb;
    Motor m;
    m[0] = r.w();
    m.template at<blade::e23>() = -r.x();
    m.template at<blade::e13>() = r.y();
    m.template at<blade::e12>() = -r.z();
    m.template at<blade::e123i>() = q1.w() + q2.w();
    m.template at<blade::e1i>() = q1.x() + q2.x();
    m.template at<blade::e2i>() = q1.y() + q2.y();
    m.template at<blade::e3i>() = q1.z() + q2.z();
    return m;
  }

 private:
  /// R x + a t on the eight coefficients. With the rotor's quaternion (w, r) =
  /// (s, −e23, e13, −e12) and the dual part q0 = e123∞, q = (e1∞, e2∞, e3∞), M = T R gives
  /// (q0, q) = −½ (0, t)(w, r), i.e. t = 2 (q0 r − w q − r × q). With the quaternion
  /// rotation R x = x + w u + r × u, u = 2 r × x, the sum collapses to
  ///   R x + a t = x + 2 (w A + r × A + a q0 r),   A = r × x − a q.
  /// UnitWeight: a = 1 (the multiplications by a are dropped).
  template <bool UnitWeight>
  Vector3<Scalar> rotate_translate(const Vector3<Scalar>& x, const Scalar& a) const {
    const Scalar w = (*this)[0];
    const Scalar rx = -this->template at<blade::e23>(), ry = this->template at<blade::e13>(),
                 rz = -this->template at<blade::e12>();
    const Scalar q0 = this->template at<blade::e123i>();
    Scalar qx = this->template at<blade::e1i>(), qy = this->template at<blade::e2i>(), qz = this->template at<blade::e3i>();
    Scalar aq0 = q0;
    if constexpr (!UnitWeight) {
      qx *= a;
      qy *= a;
      qz *= a;
      aq0 *= a;
    }
    const Scalar ax = (ry * x.z() - rz * x.y()) - qx;
    const Scalar ay = (rz * x.x() - rx * x.z()) - qy;
    const Scalar az = (rx * x.y() - ry * x.x()) - qz;
    const Scalar bx = w * ax + (ry * az - rz * ay) + aq0 * rx;
    const Scalar by = w * ay + (rz * ax - rx * az) + aq0 * ry;
    const Scalar bz = w * az + (rx * ay - ry * ax) + aq0 * rz;
    return Vector3<Scalar>(x.x() + (bx + bx), x.y() + (by + by), x.z() + (bz + bz));
  }
  Eigen::Quaternion<Scalar> real_quaternion() const {
    return Eigen::Quaternion<Scalar>((*this)[0], -this->template at<blade::e23>(), this->template at<blade::e13>(),
                                     -this->template at<blade::e12>());
  }
  Eigen::Quaternion<Scalar> dual_quaternion() const {
    return Eigen::Quaternion<Scalar>(this->template at<blade::e123i>(), this->template at<blade::e1i>(),
                                     this->template at<blade::e2i>(), this->template at<blade::e3i>());
  }
};

/// A rigid motion x ↦ R x + t stored as its 3×3 rotation matrix and translation (12
/// scalars, plus ½|t|²): the "motor as 3×4 matrix" view, built once by
/// `Motor::rigid_transform()`.
///
/// **Why it exists.** A motor stores 8 numbers; applying it to a point directly
/// (`Motor::apply`) costs 18 multiplications and 21 additions, because R and t are implied
/// by the coefficients. A 3×4 matrix applies in 9 + 9, like `Eigen::Isometry3d`. Building
/// the matrix costs about two point applications, so when one motor moves many points one
/// at a time (a loop over a neighbourhood, a stream of contacts), convert it once:
/// \code
/// const tec::cga::RigidTransformd world_T_tool = world_M_tool.rigid_transform();
/// for (const auto& x : contacts) sink(world_T_tool.apply(x));          // 18 flops each
/// \endcode
/// For a 3×n block at once `Motor::transform` does the same internally. Composition, exp,
/// log, interpolation and line/plane transforms stay with `Motor` (a matrix does not give
/// them); `motor()` converts back.
///
/// `apply(Point)` computes the exact sandwich of any grade-1 element X = a e0 + x + b e∞:
/// X' = a e0 + (R x + a t) + (b + t·R x + a ½|t|²) e∞, which for a null point of weight a
/// is a C(R p + t) (the embedding of the transformed Euclidean point, weight kept).
template <RealScalar Scalar>
class RigidTransform {
 public:
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  /// Identity.
  RigidTransform() : r_(Matrix3::Identity()), t_(Vector3<Scalar>::Zero()), half_t2_(Scalar(0)) {}
  /// From a rotation matrix (precondition: orthonormal, det 1; not checked) and translation.
  RigidTransform(const Matrix3& rotation, const Vector3<Scalar>& translation)
      : r_(rotation), t_(translation), half_t2_(translation.squaredNorm() / Scalar(2)) {}
  /// The motion of a normalised motor (same as `m.rigid_transform()`).
  explicit RigidTransform(const Motor<Scalar>& m) : RigidTransform(m.rotation_matrix(), m.translation()) {}
  /// From an isometry (its linear part must be a rotation).
  explicit RigidTransform(const Eigen::Transform<Scalar, 3, Eigen::Isometry>& iso)
      : RigidTransform(Matrix3(iso.linear()), Vector3<Scalar>(iso.translation())) {}

  [[nodiscard]] const Matrix3& rotation() const { return r_; }
  [[nodiscard]] const Vector3<Scalar>& translation() const { return t_; }
  /// R x + t (written out per coefficient: Eigen's Matrix3 * Vector3 product measured 1.7x
  /// the latency of this in a dependent chain x ← T x).
  [[nodiscard]] Vector3<Scalar> apply(const Vector3<Scalar>& x) const {
    return Vector3<Scalar>(row(0, x) + t_.x(), row(1, x) + t_.y(), row(2, x) + t_.z());
  }
  /// R d.
  [[nodiscard]] Vector3<Scalar> apply_direction(const Vector3<Scalar>& d) const {
    return Vector3<Scalar>(row(0, d), row(1, d), row(2, d));
  }
  /// The sandwich M X M̃ of a conformal point (see the class docs), exact for any weight.
  [[nodiscard]] Point<Scalar> apply(const Point<Scalar>& x) const { return Point<Scalar>(apply_vector(x)); }
  [[nodiscard]] DualSphere<Scalar> apply(const DualSphere<Scalar>& x) const { return DualSphere<Scalar>(apply_vector(x)); }
  [[nodiscard]] Multivector<Scalar, sets::vector> apply_vector(const Multivector<Scalar, sets::vector>& x) const {
    const Scalar a = x.template at<blade::e0>();
    const Vector3<Scalar> e(x.template at<blade::e1>(), x.template at<blade::e2>(), x.template at<blade::e3>());
    const Scalar rx = row(0, e), ry = row(1, e), rz = row(2, e);
    Multivector<Scalar, sets::vector> r;
    r.template at<blade::e0>() = a;
    r.template at<blade::e1>() = rx + a * t_.x();
    r.template at<blade::e2>() = ry + a * t_.y();
    r.template at<blade::e3>() = rz + a * t_.z();
    r.template at<blade::ei>() = x.template at<blade::ei>() + (t_.x() * rx + t_.y() * ry + t_.z() * rz) + a * half_t2_;
    return r;
  }
  /// Many points (3 × n, in place), as one matrix product.
  template <class Derived>
  void transform(Eigen::MatrixBase<Derived>& points) const {
    points = (r_ * points).colwise() + t_;
  }
  /// The motor of this motion (R from the matrix via a quaternion).
  [[nodiscard]] Motor<Scalar> motor() const { return Motor<Scalar>(Rotor<Scalar>::from_matrix(r_), t_); }
  [[nodiscard]] Eigen::Transform<Scalar, 3, Eigen::Isometry> isometry() const {
    Eigen::Transform<Scalar, 3, Eigen::Isometry> iso;
    iso.linear() = r_;
    iso.translation() = t_;
    iso.makeAffine();
    return iso;
  }

 private:
  Scalar row(int i, const Vector3<Scalar>& x) const { return r_(i, 0) * x.x() + r_(i, 1) * x.y() + r_(i, 2) * x.z(); }
  Matrix3 r_;
  Vector3<Scalar> t_;
  Scalar half_t2_;
};

template <RealScalar Scalar>
RigidTransform<Scalar> Motor<Scalar>::rigid_transform() const {
  return RigidTransform<Scalar>(*this);
}

template <RealScalar Scalar>
Motor<Scalar> operator*(const Translator<Scalar>& t, const Rotor<Scalar>& r) {
  return Motor<Scalar>(t.mv() * r.mv());
}

/// The twist Ξ with Motor::exp(Ξ) = ±M, rotation angle in [0, π] (precondition: M normalised).
template <RealScalar Scalar>
[[nodiscard]] Twist<Scalar> log(const Motor<Scalar>& motor) {
  using std::atan2;
  using std::sqrt;
  const Motor<Scalar> m = motor.canonical();
  const Scalar w = m[0];
  const Vector3<Scalar> qv(-m.template at<blade::e23>(), m.template at<blade::e13>(), -m.template at<blade::e12>());
  const Scalar n2 = qv.squaredNorm();
  // ω = (θ / |q_v|) q_v with θ = 2 atan2(|q_v|, w); series for small |q_v| (which also keeps
  // autodiff derivatives finite at the identity: √|q_v|² is only taken away from 0).
  Scalar scale;
  const Scalar small = Scalar(Eigen::NumTraits<Scalar>::epsilon()) > Scalar(1e-10) ? Scalar(1e-3) : Scalar(1e-5);
  if (n2 < small * w * w) {
    const Scalar r2 = n2 / (w * w);
    scale = (Scalar(2) / w) * (Scalar(1) - r2 / Scalar(3) + r2 * r2 / Scalar(5));
  } else {
    const Scalar n = sqrt(n2);
    scale = Scalar(2) * atan2(n, w) / n;
  }
  const Vector3<Scalar> omega = scale * qv;
  const Vector3<Scalar> t = m.translation();
  // v = V⁻¹ t, V⁻¹ = I − ½[ω]× + c [ω]×², c = (1 − θ sin θ / (2 (1 − cos θ))) / θ².
  const Scalar theta2 = omega.squaredNorm();
  Scalar c;
  if (theta2 < small) {
    c = Scalar(1) / Scalar(12) + theta2 / Scalar(720) + theta2 * theta2 / Scalar(30240);
  } else {
    using std::cos;
    using std::sin;
    const Scalar theta = sqrt(theta2);
    c = (Scalar(1) - theta * sin(theta) / (Scalar(2) * (Scalar(1) - cos(theta)))) / theta2;
  }
  const Vector3<Scalar> wt = omega.cross(t);
  const Vector3<Scalar> v = t - wt / Scalar(2) + c * omega.cross(wt);
  return Twist<Scalar>(omega, v);
}

/// Screw interpolation M(s) = M0 exp(s log(M̃0 M1)), s ∈ [0, 1] (shortest way).
template <RealScalar Scalar>
[[nodiscard]] Motor<Scalar> interpolate(const Motor<Scalar>& m0, const Motor<Scalar>& m1, const Scalar& s) {
  const Twist<Scalar> xi = log(Motor<Scalar>(m0.inverse() * m1));
  return m0 * Motor<Scalar>::exp(Twist<Scalar>(xi.mv() * s));
}

using Rotord = Rotor<double>;
using Rotorf = Rotor<float>;
using Translatord = Translator<double>;
using Translatorf = Translator<float>;
using Motord = Motor<double>;
using Motorf = Motor<float>;
using RigidTransformd = RigidTransform<double>;
using RigidTransformf = RigidTransform<float>;

}  // namespace tec::cga
