#pragma once
/// \file
/// Projection onto a sphere or plane, the normal line and the tangent plane: the tangent
/// space of the agent (paper §IV-A1, Eqs. 22 and 27-29), and the whole per-tick step.
///
/// **Maths.** With X the OPNS sphere or plane (grade 4) and P_a the agent's point:
///  - Eq. 27: P'_a = split[((P_a ∧ e∞)·X)·X]. (P_a ∧ e∞)·X is the dual of the line through
///    P_a perpendicular to X, and its contraction with X again is the point pair where that
///    line meets X; `project` returns the pair's point nearest to P_a (for a plane the other
///    point is e∞, weight 0). "·" is the left contraction.
///  - Eq. 28: L_a⊥ = X* ∧ P'_a ∧ e∞, the surface normal line through P'_a.
///  - Eq. 29: E_a,t = L*_a⊥ ∧ P'_a ∧ e∞, the tangent plane at P'_a.
///
/// **Orientation.** Eq. 28 gives, for a sphere (X* with weight +1), the direction P'_a − c
/// (outward from the centre) and for a plane X* = n + d e∞ the direction −n. The normal's
/// sign cannot be decided from the neighbours alone (a concave patch has its centre outside
/// the object), so `tangent_space` takes an orientation hint h: the returned normal n
/// satisfies n·h ≥ 0 (e.g. h = previous normal, or the direction towards the camera); with
/// h = 0 the outward-from-centre / +n convention is used. The normal line always has unit
/// direction equal to `normal` and the tangent plane has that normal.
///
/// **Degenerate cases** (status, nothing throws): the fit is not a sphere or plane
/// (`fit.kind`), or the agent is at the sphere's centre (no unique projection): `ok` false.
///
/// Allocation-free; a 20-neighbour step (fit + projection + line + plane) is ~1 µs on a
/// laptop core (benchmarks/cga).
///
/// \code
/// using namespace tec::cga;
/// auto ts = tangent_space_at(cloud.positions, knn_indices, agent, previous_normal);
/// if (ts.ok) { agent = ts.position; target_line = ts.normal_line; }
/// \endcode

#include <tec/cga/fit.hpp>
#include <tec/cga/primitives.hpp>

#include <cmath>
#include <optional>

namespace tec::cga {

/// Eq. 27: projection of the point P onto the sphere or plane X (OPNS, grade 4). Empty when
/// the projection is not unique (P at the sphere's centre) or X is degenerate.
template <RealScalar Scalar, BladeSet B>
  requires((B & ~sets::quadvector) == 0)
[[nodiscard]] std::optional<Point<Scalar>> project(const Point<Scalar>& p, const Multivector<Scalar, B>& x) {
  using std::abs;
  const auto dual_line = (p ^ e_inf<Scalar>()) | x;
  const PointPair<Scalar> pair((dual_line | x));
  const auto [a, b] = pair.split_unnormalized();
  auto finite = [](const Point<Scalar>& q) {
    Scalar m(0);
    for (std::size_t k = 0; k < q.size; ++k) m = abs(q[k]) > m ? abs(q[k]) : m;
    const Scalar tiny = Scalar(1e3) * Scalar(Eigen::NumTraits<Scalar>::epsilon());
    return m > Scalar(0) && abs(q.weight()) > tiny * m;
  };
  const bool fa = finite(a), fb = finite(b);
  if (!fa && !fb) return std::nullopt;
  if (fa && fb) {
    const Point<Scalar> na = a.normalized(), nb = b.normalized();
    const Point<Scalar> pn = p.normalized();
    return pn.squared_distance(na) <= pn.squared_distance(nb) ? na : nb;
  }
  return fa ? a.normalized() : b.normalized();
}

/// Eq. 27 on a fit result.
template <RealScalar Scalar>
[[nodiscard]] std::optional<Point<Scalar>> project(const Point<Scalar>& p, const SurfaceFit<Scalar>& fit) {
  if (!fit.ok()) return std::nullopt;
  return project(p, fit.primal());
}

/// Eq. 28: the line X* ∧ P ∧ e∞ through P, perpendicular to the surface with dual X*
/// (normalised; orientation as in the file docs).
template <RealScalar Scalar, BladeSet B>
  requires((B & ~sets::vector) == 0)
[[nodiscard]] Line<Scalar> normal_line(const Multivector<Scalar, B>& dual_surface, const Point<Scalar>& p) {
  return Line<Scalar>((dual_surface ^ p) ^ e_inf<Scalar>()).normalized();
}

/// Eq. 29: the plane through P perpendicular to the line L, E = −(L* ∧ P ∧ e∞); the sign is
/// chosen so that `normal()` equals L's direction (L* ∧ P ∧ e∞ alone has the opposite one).
template <RealScalar Scalar>
[[nodiscard]] Plane<Scalar> tangent_plane(const Line<Scalar>& normal, const Point<Scalar>& p) {
  return Plane<Scalar>(-((dual(normal) ^ p) ^ e_inf<Scalar>()));
}

/// The tangent space of the agent (one exploration tick).
template <RealScalar Scalar>
struct TangentSpace {
  SurfaceFit<Scalar> fit;
  bool ok = false;                                    ///< fit ok and projection unique
  Vector3<Scalar> position = Vector3<Scalar>::Zero();  ///< x'_a, the agent on the surface
  Vector3<Scalar> normal = Vector3<Scalar>::Zero();    ///< unit normal (oriented by the hint)
  Line<Scalar> normal_line;                           ///< L_a⊥ (Eq. 28), unit direction = normal
  Plane<Scalar> tangent_plane;                        ///< E_a,t (Eq. 29), normal = normal
  Scalar distance = Scalar(0);                        ///< (x_a − x'_a)·normal
};

/// Projection, normal line and tangent plane for a given fit (Eqs. 27-29).
template <RealScalar Scalar>
[[nodiscard]] TangentSpace<Scalar> tangent_space(const SurfaceFit<Scalar>& fit, const Vector3<Scalar>& agent,
                                                 const Vector3<Scalar>& hint = Vector3<Scalar>::Zero()) {
  TangentSpace<Scalar> ts;
  ts.fit = fit;
  if (!fit.ok()) return ts;
  const Point<Scalar> pa(agent);
  const auto pp = project(pa, fit.primal());
  if (!pp) return ts;
  Line<Scalar> l = normal_line(fit.dual, *pp);
  Vector3<Scalar> n = l.direction();
  if (fit.is_plane()) {  // Eq. 28 gives −n for a plane: use +n as the default orientation
    l = l.flipped();
    n = -n;
  }
  if (n.dot(hint) < Scalar(0)) {
    l = l.flipped();
    n = -n;
  }
  ts.ok = true;
  ts.position = pp->position();
  ts.normal = n;
  ts.normal_line = l;
  ts.tangent_plane = tangent_plane(l, *pp);
  ts.distance = (agent - ts.position).dot(n);
  return ts;
}

/// The whole step: fit to the 3×k neighbours (Eqs. 23-26), then Eqs. 27-29.
template <class Derived>
[[nodiscard]] TangentSpace<typename Derived::Scalar> tangent_space(
    const Eigen::MatrixBase<Derived>& neighbours, const Vector3<typename Derived::Scalar>& agent,
    const Vector3<typename Derived::Scalar>& hint = Vector3<typename Derived::Scalar>::Zero(),
    const FitOptions<typename Derived::Scalar>& options = {}) {
  return tangent_space(fit_sphere_or_plane(neighbours, options), agent, hint);
}

/// The whole step on the columns `indices` of a 3×n matrix (kNN result), no copy.
template <class Derived, class Indices>
[[nodiscard]] TangentSpace<typename Derived::Scalar> tangent_space_at(
    const Eigen::MatrixBase<Derived>& positions, const Indices& indices, const Vector3<typename Derived::Scalar>& agent,
    const Vector3<typename Derived::Scalar>& hint = Vector3<typename Derived::Scalar>::Zero(),
    const FitOptions<typename Derived::Scalar>& options = {}) {
  return tangent_space(fit_sphere_or_plane_at(positions, indices, options), agent, hint);
}

using TangentSpaced = TangentSpace<double>;
using TangentSpacef = TangentSpace<float>;

}  // namespace tec::cga
