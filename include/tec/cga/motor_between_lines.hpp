#pragma once
/// \file
/// The motor between two lines (Eq. 36 of the paper; method note §3, gafro's normalisation).
///
/// For unit lines l1 (`from`) and l2 (`to`) the unnormalised motor 1 + l2 l1 moves l1 onto
/// l2. Its squared norm is the "dual number" K = (1 + l2 l1)(1 + l2 l1)~ = 2 + l1 l2 + l2 l1 =
/// k0 + k4 with k0 = ⟨K⟩₀ and k4 = ⟨K⟩₄ ∝ e123∞ (k4² = 0). Hence the normalisation C of
/// Eq. 36 is not a plain norm but the dual-number square root, and
///   M = (1 + l2 l1) (1/√k0) (1 − k4 / (2 k0)),     M l1 M̃ = l2,   M M̃ = 1.
/// M is the screw motion along the common normal of the two lines: a rotation by their
/// angle and a translation by their distance.
///
/// **Direction.** `motor_between_lines(from, to)` returns the M with M·from·M̃ = to. The
/// paper's M_{L_ee L_a⊥} (Eq. 36, "transforms L_ee into L_a,⊥") is
/// `motor_between_lines(L_ee, L_a_perp)` = (1 + L_a⊥ L_ee)/C.
///
/// **Orientation and degenerate cases.** Lines are oriented (by their direction): the motor
/// maps direction onto direction. Equal lines give the identity; parallel lines a pure
/// translation (k0 = 4). Anti-parallel lines make k0 → 0 and the motor that reverses a line
/// is not unique (any half-turn about an axis perpendicular to it): below k0 < √ε the
/// function composes a half-turn about the axis through the closest point of `from` along
/// d1 × s (s the offset between the lines; any axis ⟂ d1 if they coincide) with the
/// well-conditioned motor from the reversed line to `to`. The result is continuous in the
/// lines except at exactly anti-parallel configurations, where no continuous choice exists.
/// k0 is computed as |d1 + d2|² (= 2 + 2⟨l2 l1⟩₀ for unit lines) so that it keeps its
/// relative accuracy near anti-parallel lines. Measured worst |M l1 M̃ − l2| over random
/// lines with coordinates up to 2: 2.7e-13 (double), 4.3e-5 (float, just above the branch
/// switch).
///
/// Preconditions: both lines have non-zero direction (they are normalised here).
/// Complexity: two line products and one motor product (~100 multiply-adds).
///
/// \code
/// using namespace tec::cga;
/// Lined l_ee = M_q.apply(Lined(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()));  // Eq. 35
/// Motord m = motor_between_lines(l_ee, l_target);   // m.apply(l_ee) == l_target (normalised)
/// Twistd v = log(m);                                 // Eq. 37
/// \endcode

#include <tec/cga/motor.hpp>
#include <tec/cga/primitives.hpp>

#include <cmath>

namespace tec::cga {

namespace detail {
/// Eq. 36 with the dual-number normalisation; lines already normalised, k0 not tiny.
template <class Scalar>
Motor<Scalar> motor_between_unit_lines(const Line<Scalar>& l1, const Line<Scalar>& l2, Scalar& k0_out) {
  using std::sqrt;
  const auto p21 = product_restricted<sets::motor>(l2, l1);  // l2 l1 (its blades are a motor's)
  const Scalar c4 = p21.template at<blade::e123i>();
  // ⟨l2 l1⟩₀ = d1·d2 for unit lines, so k0 = 2 + 2 d1·d2 = |d1 + d2|²: computed this way
  // it keeps its relative accuracy near anti-parallel lines (2 + 2⟨l2 l1⟩₀ cancels).
  const Scalar k0 = (l1.direction() + l2.direction()).squaredNorm();
  const Scalar k4 = Scalar(2) * c4;
  k0_out = k0;
  Motor<Scalar> m(p21);
  m[0] = k0 / Scalar(2);  // 1 + ⟨l2 l1⟩₀
  // (1/√k0)(1 − k4/(2 k0)): a scalar plus an e123∞ part, which commutes with motors.
  const Scalar s = Scalar(1) / sqrt(k0);
  Multivector<Scalar, blade::set(blade::scalar, blade::e123i)> c;
  c[0] = s;
  c[1] = -s * k4 / (Scalar(2) * k0);
  return Motor<Scalar>(product_restricted<sets::motor>(m, c));
}
}  // namespace detail

/// The motor M with M·from·M̃ = to (lines normalised first, orientation kept), Eq. 36.
template <RealScalar Scalar>
[[nodiscard]] Motor<Scalar> motor_between_lines(const Line<Scalar>& from, const Line<Scalar>& to) {
  using std::sqrt;
  const Line<Scalar> l1 = from.normalized();
  const Line<Scalar> l2 = to.normalized();
  Scalar k0;
  const Motor<Scalar> m = detail::motor_between_unit_lines(l1, l2, k0);
  const Scalar threshold = sqrt(Scalar(Eigen::NumTraits<Scalar>::epsilon()));
  if (k0 > threshold) return m;
  // Anti-parallel: half-turn about an axis ⟂ d1 through l1's closest point to l2, then the
  // well-conditioned motor from the reversed l1 to l2.
  const Vector3<Scalar> d1 = l1.direction();
  const Vector3<Scalar> p1 = l1.closest_point_to_origin();
  const Vector3<Scalar> p2 = l2.closest_point(p1);
  const Vector3<Scalar> s = p2 - p1;
  Vector3<Scalar> axis = d1.cross(s);
  if (!(axis.norm() > threshold * (Scalar(1) + Scalar(s.norm())))) axis = d1.unitOrthogonal();
  axis.normalize();
  const Scalar pi = Scalar(3.14159265358979323846264338327950288L);
  const Twist<Scalar> half_turn(Twist<Scalar>::rotation_about(Line<Scalar>(p1, axis)).mv() * pi);
  const Motor<Scalar> flip = Motor<Scalar>::exp(half_turn);
  Scalar k0b;
  const Motor<Scalar> rest = detail::motor_between_unit_lines(l1.flipped(), l2, k0b);
  return rest * flip;
}

}  // namespace tec::cga
