#pragma once
/// \file
/// Twists and wrenches as bivectors (§III-B, Eq. 17; Eqs. 37-38, 46), with `Eigen::Vector6`
/// conversions.
///
/// **Vector6 order: [angular; linear]** everywhere in tec: a twist is [ω; v], a wrench is
/// [τ; f]. Reason: it is the paper's order (Eq. 17 lists e23, e13, e12 before e01, e02, e03,
/// and the gains K_L = diag(30, 30, 30, 750, 750, 300) are rotational first), and it is the
/// order of the bivector blocks below. A geometric Jacobian column J_i is the Vector6 of the
/// twist `Twist::from_vector6(J_i)` and back with `vector6()`.
///
/// **Twist** (spatial velocity): ω the angular velocity, v the velocity of the body point
/// that is momentarily at the origin, so a point x moves with ẋ = ω × x + v. Its bivector is
///   Ξ = ω1 e23 + ω2 e31 + ω3 e12 + v1 e1∞ + v2 e2∞ + v3 e3∞        (e31 = −e13),
/// and the motor of the screw motion by Ξ during unit time is exp(−½ Ξ) (`Motor::exp`).
/// The dual of a line L is a zero-pitch twist: `Twist::rotation_about(line)` is the rotation
/// at unit angular speed about L (a revolute joint's screw axis B_i of Eq. 14).
///
/// **Wrench** (Eq. 17): torque τ about the origin and force f,
///   W = τ1 e23 + τ2 e31 + τ3 e12 + f1 e01 + f2 e02 + f3 e03.
/// Pairing: `power(V, W) = ω·τ + v·f = −V·W` (the paper's V·W = −p). A motor moves a wrench
/// by the sandwich followed by dropping the e∞ blades that appear (`Motor::apply(Wrench)`),
/// which is exactly τ' = R τ + t × (R f), f' = R f: no adjoint matrix needed.
/// `to_wrench(V)` is the algebraic twist-to-wrench map of Eq. 38, W = V I_c with
/// I_c = I e0, which sends (ω, v) to (τ, f) = (v, ω) (see its docs).

#include <tec/cga/primitives.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

namespace tec::cga {

template <RealScalar Scalar>
using Vector6 = Eigen::Matrix<Scalar, 6, 1>;

/// A twist (screw / velocity / motor generator) bivector, see the file docs.
template <RealScalar Scalar>
class Twist : public Multivector<Scalar, sets::twist> {
  TEC_CGA_NAMED_TYPE(Twist, sets::twist)
  constexpr Twist() = default;
  Twist(const Vector3<Scalar>& angular, const Vector3<Scalar>& linear) : Base() {
    this->template at<blade::e23>() = angular.x();
    this->template at<blade::e13>() = -angular.y();
    this->template at<blade::e12>() = angular.z();
    this->template at<blade::e1i>() = linear.x();
    this->template at<blade::e2i>() = linear.y();
    this->template at<blade::e3i>() = linear.z();
  }
  /// From [ω; v].
  [[nodiscard]] static Twist from_vector6(const Vector6<Scalar>& xi) {
    return Twist(Vector3<Scalar>(xi.template head<3>()), Vector3<Scalar>(xi.template tail<3>()));
  }
  /// Rotation at unit angular speed about the (normalised) line, right-handed about its
  /// direction: Ξ = −dual(L̂) (a revolute joint's screw axis).
  [[nodiscard]] static Twist rotation_about(const Line<Scalar>& l) {
    const Line<Scalar> n = l.normalized();
    const Vector3<Scalar> d = n.direction();
    return Twist(d, Vector3<Scalar>(-d.cross(n.closest_point_to_origin())));
  }
  /// Pure translation at velocity v.
  [[nodiscard]] static Twist translation(const Vector3<Scalar>& v) { return Twist(Vector3<Scalar>::Zero(), v); }
  [[nodiscard]] Vector3<Scalar> angular() const {
    return Vector3<Scalar>(this->template at<blade::e23>(), -this->template at<blade::e13>(), this->template at<blade::e12>());
  }
  [[nodiscard]] Vector3<Scalar> linear() const {
    return Vector3<Scalar>(this->template at<blade::e1i>(), this->template at<blade::e2i>(), this->template at<blade::e3i>());
  }
  /// [ω; v].
  [[nodiscard]] Vector6<Scalar> vector6() const {
    const Vector3<Scalar> w = angular(), v = linear();
    Vector6<Scalar> r;
    for (int k = 0; k < 3; ++k) {
      r(k) = w(k);  // element-wise: g++ 12 warns (array-bounds) on Eigen's comma initialiser
      r(k + 3) = v(k);
    }
    return r;
  }
  /// Velocity of the point x: ω × x + v.
  [[nodiscard]] Vector3<Scalar> velocity_at(const Vector3<Scalar>& x) const { return angular().cross(x) + linear(); }
};

/// A wrench bivector (Eq. 17), see the file docs.
template <RealScalar Scalar>
class Wrench : public Multivector<Scalar, sets::wrench> {
  TEC_CGA_NAMED_TYPE(Wrench, sets::wrench)
  constexpr Wrench() = default;
  Wrench(const Vector3<Scalar>& torque, const Vector3<Scalar>& force) : Base() {
    this->template at<blade::e23>() = torque.x();
    this->template at<blade::e13>() = -torque.y();
    this->template at<blade::e12>() = torque.z();
    this->template at<blade::e01>() = force.x();
    this->template at<blade::e02>() = force.y();
    this->template at<blade::e03>() = force.z();
  }
  /// From [τ; f].
  [[nodiscard]] static Wrench from_vector6(const Vector6<Scalar>& w) {
    return Wrench(Vector3<Scalar>(w.template head<3>()), Vector3<Scalar>(w.template tail<3>()));
  }
  /// Torque about the origin.
  [[nodiscard]] Vector3<Scalar> torque() const {
    return Vector3<Scalar>(this->template at<blade::e23>(), -this->template at<blade::e13>(), this->template at<blade::e12>());
  }
  [[nodiscard]] Vector3<Scalar> force() const {
    return Vector3<Scalar>(this->template at<blade::e01>(), this->template at<blade::e02>(), this->template at<blade::e03>());
  }
  /// [τ; f].
  [[nodiscard]] Vector6<Scalar> vector6() const {
    const Vector3<Scalar> t = torque(), f = force();
    Vector6<Scalar> r;
    for (int k = 0; k < 3; ++k) {
      r(k) = t(k);
      r(k + 3) = f(k);
    }
    return r;
  }
};

/// Power of a wrench on a twist, ω·τ + v·f = −(V·W) (paper, after Eq. 17).
template <RealScalar Scalar>
[[nodiscard]] Scalar power(const Twist<Scalar>& v, const Wrench<Scalar>& w) {
  return -scalar_product(v, w);
}

/// The conjugate pseudoscalar I_c = I e0 of Eq. 38.
template <RealScalar Scalar>
constexpr auto conjugate_pseudoscalar() { return pseudoscalar<Scalar>() * e_zero<Scalar>(); }

/// Eq. 38: W = V I_c, I_c = I e0, keeping the wrench blades of Eq. 17. The full product
/// also has a grade-4 part (v1 e023∞ − v2 e013∞ + v3 e012∞), which is dropped. For
/// V = (ω, v) the result is the wrench (τ, f) = (v, ω): the linear part of the twist lands
/// in the torque slot and the angular part in the force slot (tests/cga check this). Use it
/// as the paper does (W_L = V I_c, W_V of Eq. 46), with the gains ordered accordingly; a
/// physical stiffness map would instead be `Wrench(K_rot ω, K_lin v)`.
template <RealScalar Scalar>
[[nodiscard]] Wrench<Scalar> to_wrench(const Twist<Scalar>& v) {
  return Wrench<Scalar>(product_restricted<sets::wrench>(v, conjugate_pseudoscalar<Scalar>()));
}

using Twistd = Twist<double>;
using Twistf = Twist<float>;
using Wrenchd = Wrench<double>;
using Wrenchf = Wrench<float>;
using Vector6d = Vector6<double>;
using Vector6f = Vector6<float>;

}  // namespace tec::cga
