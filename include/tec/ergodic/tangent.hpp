#pragma once
/// \file
/// The agent's tangent space (paper §IV-A1, Eqs. 22-29) as the exploration uses it: the nN
/// nearest neighbours of the agent, the CGA sphere-or-plane fit (Eqs. 23-26,
/// <tec/cga/fit.hpp>), the projected agent x'_a (Eq. 27), the normal line L_a⊥ (Eq. 28) and
/// the tangent plane E_a,t (Eq. 29) from <tec/cga/tangent_space.hpp>, plus an orthonormal
/// tangent basis (t1, t2, n) for the coordinates of the coverage (Eq. 31) and of the
/// gradient fit (Eqs. 32-33).
///
/// Conventions: (t1, t2, n) is right-handed, t1 = normalise(a × n) with a the coordinate
/// axis least aligned with n (deterministic). The normal is oriented by a hint (previous
/// normal, or the cloud's normal at the nearest point): n·hint ≥ 0.
///
/// Degenerate neighbourhoods (fit not a sphere/plane, agent at the sphere's centre): `ok`
/// is false and the frame falls back to the nearest neighbour as x'_a with the hint as the
/// normal (or +z when the hint is zero). Nothing throws; nothing allocates.
///
/// \code
/// tec::Neighbors<double> nb; tree.knn(agent, 20, nb);
/// auto f = tec::tangent_frame(tree.positions(), nb.indices, agent, previous_normal);
/// robot_target = f.normal_line;
/// \endcode

#include <tec/cga/fit.hpp>
#include <tec/cga/primitives.hpp>
#include <tec/cga/tangent_space.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include <cmath>
#include <span>

namespace tec {

/// The tangent space of one agent at one tick.
template <RealScalar Scalar>
struct TangentFrame {
  bool ok = false;                                      ///< fit ok and projection unique
  Vector3<Scalar> origin = Vector3<Scalar>::Zero();     ///< x'_a, the projected agent (Eq. 27)
  Vector3<Scalar> normal = Vector3<Scalar>::UnitZ();    ///< unit n (oriented by the hint)
  Vector3<Scalar> t1 = Vector3<Scalar>::UnitX();        ///< unit tangent
  Vector3<Scalar> t2 = Vector3<Scalar>::UnitY();        ///< n × t1
  cga::Line<Scalar> normal_line;                        ///< L_a⊥ (Eq. 28), direction n
  cga::SurfaceKind kind = cga::SurfaceKind::too_few_points;  ///< what the fit found

  /// Tangent coordinates (ξ, η) of x and the squared in-plane distance ξ² + η² (Eq. 31).
  [[nodiscard]] Eigen::Matrix<Scalar, 2, 1> coordinates(const Vector3<Scalar>& x) const noexcept {
    const Vector3<Scalar> d = x - origin;
    return {d.dot(t1), d.dot(t2)};
  }
  /// Maps a tangent vector (gξ, gη) to 3-D.
  [[nodiscard]] Vector3<Scalar> to_world(Scalar gx, Scalar gy) const noexcept { return gx * t1 + gy * t2; }
};

/// Completes n to a right-handed orthonormal basis (t1, t2, n), deterministically.
template <RealScalar Scalar>
void tangent_basis(const Vector3<Scalar>& n, Vector3<Scalar>& t1, Vector3<Scalar>& t2) noexcept {
  const Scalar ax = std::abs(n.x()), ay = std::abs(n.y()), az = std::abs(n.z());
  Vector3<Scalar> a = Vector3<Scalar>::UnitX();
  if (ay <= ax && ay <= az) a = Vector3<Scalar>::UnitY();
  else if (az <= ax && az <= ay) a = Vector3<Scalar>::UnitZ();
  t1 = a.cross(n).normalized();
  t2 = n.cross(t1);
}

/// Eqs. 23-29 on the columns `indices` of `positions` (the agent's nN nearest neighbours,
/// nearest first), with `hint` orienting the normal.
template <RealScalar Scalar, class Indices>
[[nodiscard]] TangentFrame<Scalar> tangent_frame(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& positions,
                                                 const Indices& indices, const Vector3<Scalar>& agent,
                                                 const Vector3<Scalar>& hint = Vector3<Scalar>::Zero()) {
  TangentFrame<Scalar> f;
  const auto ts = cga::tangent_space_at(positions, indices, agent, hint);
  f.kind = ts.fit.kind;
  if (ts.ok && ts.position.allFinite() && ts.normal.allFinite()) {
    f.ok = true;
    f.origin = ts.position;
    f.normal = ts.normal;
    f.normal_line = ts.normal_line;
  } else {
    f.ok = false;
    if (std::size(indices) > 0) f.origin = positions.col(*std::begin(indices));
    else f.origin = agent;
    const Scalar hn = hint.norm();
    f.normal = hn > Scalar(0) ? Vector3<Scalar>(hint / hn) : Vector3<Scalar>::UnitZ();
    f.normal_line = cga::Line<Scalar>(f.origin, f.normal);
  }
  tangent_basis(f.normal, f.t1, f.t2);
  return f;
}

}  // namespace tec
