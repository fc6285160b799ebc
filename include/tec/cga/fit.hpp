#pragma once
/// \file
/// Least-squares sphere-or-plane fit to points (the tangent space of the paper, Eqs. 23-26).
///
/// **Maths.** A dual sphere σ = a e0 + u + b e∞ (a dual plane when a = 0) and a conformal
/// point P = C(x) (Eq. 8) satisfy, with the null metric e0·e∞ = −1,
///   P·σ = u·x − b − ½ a |x|² = w·v,   w = [x1, x2, x3, −1, −½|x|²],   v = [u1, u2, u3, b, a].
/// So Σ ω_i (P_i·σ)² (Eq. 23, optional weights ω_i) is vᵀ B v with B = Σ ω_i w_i w_iᵀ
/// (Eqs. 24-25): the metric enters through the −1 and −½ of w, i.e. B is *not* the Gram
/// matrix of the points' conformal coordinates (1, x, ½|x|²). Its eigenvector of the
/// smallest eigenvalue is v; Eq. 26 assembles X* = σ (the paper's labels v0…v4 are read so
/// that w·v = P·X* holds: the e0 coefficient is the one multiplying −½|x|²). a = 0 means
/// a plane.
///
/// **Numerics (differences from a literal reading).** The points are first centred at their
/// weighted mean and scaled by their RMS spread (y = (x − c)/s), B is built from y, and the
/// fitted σ is mapped back exactly. Without this, the unit-norm constraint of the eigen-
/// problem depends on where the origin is, and in float B loses all digits for a 5 mm patch
/// half a metre from the robot base. The eigenvector is found by shifted inverse iteration
/// on one fixed-size 5×5 Cholesky factorisation (λ₁ ≪ λ₂ for every non-degenerate input, so
/// it converges in a few steps; a full 5×5 eigen-solve costs ~1 µs and is not needed), and
/// a bound of λ₂ from the deflated matrix (for the status).
///
/// **Status** (`SurfaceKind`): `sphere`; `plane` (a = 0, or radius > `max_radius_ratio` ×
/// spread: the "huge sphere" of a planar patch); `too_few_points` (fewer than 4 points with
/// positive weight); `degenerate` (coincident or collinear points, points on one circle,
/// an imaginary sphere, non-finite input: the lower bound of the second-smallest eigenvalue
/// is below `degenerate_tolerance` × trace(B), so the fit is not unique).
///
/// **Allocation-free.** Every overload works on fixed-size 5×5 storage on the stack; no
/// workspace object is needed. Inputs: an Eigen 3×k expression (block, Map, matrix), a span
/// of Vector3, or a 3×n matrix plus a range of column indices (e.g. kNN results).
///
/// Complexity: O(k) to accumulate B (15 multiply-adds per point) + one 5×5 Cholesky and a few
/// triangular solves.
///
/// \code
/// using namespace tec::cga;
/// SurfaceFitd fit = fit_sphere_or_plane(cloud.positions, neighbour_indices);
/// if (fit.is_sphere()) use(fit.center(), fit.radius());
/// \endcode

#include <tec/cga/detail/smallest_eigen.hpp>
#include <tec/cga/primitives.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <span>

namespace tec::cga {

/// What a fit found.
enum class SurfaceKind { sphere, plane, too_few_points, degenerate };

inline const char* to_string(SurfaceKind k) {
  switch (k) {
    case SurfaceKind::sphere: return "sphere";
    case SurfaceKind::plane: return "plane";
    case SurfaceKind::too_few_points: return "too_few_points";
    case SurfaceKind::degenerate: return "degenerate";
  }
  return "?";
}

template <RealScalar Scalar>
struct FitOptions {
  /// A sphere whose radius exceeds this multiple of the points' RMS spread is reported as
  /// the plane it approximates (deviation over the patch below spread / (2·ratio)).
  Scalar max_radius_ratio = Scalar(1e3);
  /// λ₂ / trace(B) below this ⇒ `degenerate` (default 100 ε).
  Scalar degenerate_tolerance = Scalar(100) * Scalar(Eigen::NumTraits<Scalar>::epsilon());
};

/// The result of `fit_sphere_or_plane`.
template <RealScalar Scalar>
struct SurfaceFit {
  SurfaceKind kind = SurfaceKind::too_few_points;
  /// X* of Eq. 26: a DualSphere with weight 1 (sphere) or weight 0 and unit normal (plane).
  DualSphere<Scalar> dual;
  /// Weighted RMS of the geometric distances of the points to the fitted surface.
  Scalar rms_distance = Scalar(0);
  /// Smallest eigenvalue λ₁ of the (normalised) 5×5 matrix B, a lower bound of the
  /// second-smallest λ₂ (λ₂/5 ≤ bound ≤ λ₂), and trace(B) = Σλ, the scale of both.
  Scalar smallest_eigenvalue = Scalar(0);
  Scalar second_eigenvalue = Scalar(0);
  Scalar trace = Scalar(0);
  /// The normalisation used: weighted centroid and RMS spread of the points.
  Vector3<Scalar> centroid = Vector3<Scalar>::Zero();
  Scalar spread = Scalar(0);

  [[nodiscard]] bool ok() const { return kind == SurfaceKind::sphere || kind == SurfaceKind::plane; }
  [[nodiscard]] bool is_sphere() const { return kind == SurfaceKind::sphere; }
  [[nodiscard]] bool is_plane() const { return kind == SurfaceKind::plane; }
  /// Sphere centre and radius (precondition is_sphere()).
  [[nodiscard]] Vector3<Scalar> center() const { return dual.center(); }
  [[nodiscard]] Scalar radius() const { return dual.radius(); }
  /// Plane normal (unit) and offset of n·x = d (precondition is_plane()).
  [[nodiscard]] Vector3<Scalar> normal() const { return DualPlane<Scalar>(dual.template project<sets::dual_plane>()).normal(); }
  [[nodiscard]] Scalar offset() const { return dual.template at<blade::ei>(); }
  [[nodiscard]] Sphere<Scalar> sphere() const { return Sphere<Scalar>::from_dual(dual); }
  [[nodiscard]] Plane<Scalar> plane() const { return Plane<Scalar>::from_dual(DualPlane<Scalar>(dual.template project<sets::dual_plane>())); }
  /// The primal X of Eq. 26 (a grade-4 multivector: sphere or plane), X = −undual(X*).
  [[nodiscard]] Multivector<Scalar, sets::quadvector> primal() const { return -undual(dual); }
  /// Signed distance of x to the surface (outside/along the normal positive).
  [[nodiscard]] Scalar signed_distance(const Vector3<Scalar>& x) const {
    if (is_plane()) return normal().dot(x) - offset();
    return Scalar((x - center()).norm()) - radius();
  }
};

namespace detail {

template <class Scalar, class PointAt, class WeightAt>
SurfaceFit<Scalar> fit_impl(std::size_t count, PointAt point_at, WeightAt weight_at, const FitOptions<Scalar>& opt) {
  using std::abs;
  using std::sqrt;
  SurfaceFit<Scalar> fit;
  // Weighted centroid and RMS spread.
  Scalar wsum(0);
  Vector3<Scalar> c = Vector3<Scalar>::Zero();
  std::size_t positive = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const Scalar w = weight_at(i);
    if (w > Scalar(0)) ++positive;
    wsum += w;
    c += w * point_at(i);
  }
  if (positive < 4 || !(wsum > Scalar(0))) {
    fit.kind = SurfaceKind::too_few_points;
    return fit;
  }
  c /= wsum;
  Scalar var(0);
  for (std::size_t i = 0; i < count; ++i) var += weight_at(i) * (point_at(i) - c).squaredNorm();
  const Scalar s = sqrt(var / wsum);
  fit.centroid = c;
  fit.spread = s;
  if (!(s > Scalar(0)) || !(s < Scalar(Eigen::NumTraits<Scalar>::highest()))) {
    fit.kind = SurfaceKind::degenerate;
    return fit;
  }
  // B = Σ ω w wᵀ with w = [y, −1, −½|y|²] (Eqs. 24-25), upper triangle.
  const Scalar inv_s = Scalar(1) / s;
  Eigen::Matrix<Scalar, 5, 5> b = Eigen::Matrix<Scalar, 5, 5>::Zero();
  for (std::size_t i = 0; i < count; ++i) {
    const Scalar om = weight_at(i);
    const Vector3<Scalar> y = (point_at(i) - c) * inv_s;
    Eigen::Matrix<Scalar, 5, 1> w;
    w(0) = y.x();
    w(1) = y.y();
    w(2) = y.z();
    w(3) = Scalar(-1);
    w(4) = Scalar(-0.5) * y.squaredNorm();
    for (int r = 0; r < 5; ++r) {
      const Scalar owr = om * w(r);
      for (int q = r; q < 5; ++q) b(r, q) += owr * w(q);
    }
  }
  for (int r = 0; r < 5; ++r)
    for (int q = 0; q < r; ++q) b(r, q) = b(q, r);
  const SmallestEigen<Scalar, 5> eig = smallest_eigen(b);
  fit.smallest_eigenvalue = eig.value;
  fit.second_eigenvalue = eig.second;
  fit.trace = eig.trace;
  if (!eig.ok || !(eig.second > opt.degenerate_tolerance * eig.trace)) {
    fit.kind = SurfaceKind::degenerate;
    return fit;
  }
  const auto& vec = eig.vector;
  // v = [u, b, a] in normalised coordinates; map σ back to x = c + s y:
  // A = a/s², U = A c + u/s, Bc = ½ A |c|² + u·c/s + b.
  const Vector3<Scalar> u(vec(0), vec(1), vec(2));
  const Scalar bb = vec(3), a = vec(4);
  // Radius in normalised units: r'² = |u/a|² − 2 b/a.
  bool plane = (a == Scalar(0));
  if (!plane) {
    const Scalar r2 = u.squaredNorm() / (a * a) - Scalar(2) * bb / a;
    if (!(r2 > Scalar(0))) {
      fit.kind = SurfaceKind::degenerate;  // imaginary sphere
      return fit;
    }
    plane = r2 > opt.max_radius_ratio * opt.max_radius_ratio;
  }
  if (plane) {
    const Scalar un = sqrt(u.squaredNorm());
    if (!(un > Scalar(0))) {
      fit.kind = SurfaceKind::degenerate;
      return fit;
    }
    const Vector3<Scalar> n = u / un;
    // plane in y: n·y = b/|u| ⇒ n·x = n·c + s b/|u|
    fit.kind = SurfaceKind::plane;
    fit.dual = DualSphere<Scalar>(DualPlane<Scalar>(n, Scalar(n.dot(c) + s * bb / un)));
  } else {
    // centre and radius in y, then in x
    const Vector3<Scalar> cy = u / a;
    const Scalar ry = sqrt(cy.squaredNorm() - Scalar(2) * bb / a);
    fit.kind = SurfaceKind::sphere;
    fit.dual = DualSphere<Scalar>(Vector3<Scalar>(c + s * cy), Scalar(s * ry));
  }
  Scalar acc(0);
  if (fit.is_plane()) {
    const Vector3<Scalar> n = fit.normal();
    const Scalar d0 = fit.offset();
    for (std::size_t i = 0; i < count; ++i) {
      const Scalar d = n.dot(point_at(i)) - d0;
      acc += weight_at(i) * d * d;
    }
  } else {
    const Vector3<Scalar> cs = fit.center();
    const Scalar rs = fit.radius();
    for (std::size_t i = 0; i < count; ++i) {
      const Scalar d = Scalar((point_at(i) - cs).norm()) - rs;
      acc += weight_at(i) * d * d;
    }
  }
  fit.rms_distance = sqrt(acc / wsum);
  return fit;
}

}  // namespace detail

/// Fit to the columns of a 3×k Eigen expression (block, Map, matrix), unit weights.
template <class Derived>
[[nodiscard]] SurfaceFit<typename Derived::Scalar> fit_sphere_or_plane(
    const Eigen::MatrixBase<Derived>& points, const FitOptions<typename Derived::Scalar>& options = {}) {
  using Scalar = typename Derived::Scalar;
  static_assert(Derived::RowsAtCompileTime == 3 || Derived::RowsAtCompileTime == Eigen::Dynamic, "points must be 3 × k");
  return detail::fit_impl<Scalar>(
      static_cast<std::size_t>(points.cols()), [&](std::size_t i) { return Vector3<Scalar>(points.col(Index(i))); },
      [](std::size_t) { return Scalar(1); }, options);
}

/// Weighted fit to the columns of a 3×k expression; `weights` has k non-negative entries.
template <class Derived, class WDerived>
[[nodiscard]] SurfaceFit<typename Derived::Scalar> fit_sphere_or_plane(
    const Eigen::MatrixBase<Derived>& points, const Eigen::MatrixBase<WDerived>& weights,
    const FitOptions<typename Derived::Scalar>& options = {}) {
  using Scalar = typename Derived::Scalar;
  return detail::fit_impl<Scalar>(
      static_cast<std::size_t>(points.cols()), [&](std::size_t i) { return Vector3<Scalar>(points.col(Index(i))); },
      [&](std::size_t i) { return Scalar(weights(Index(i))); }, options);
}

/// Fit to a span of points, optional weights (empty span = unit weights; else same size).
template <RealScalar Scalar>
[[nodiscard]] SurfaceFit<Scalar> fit_sphere_or_plane(std::span<const Vector3<Scalar>> points,
                                                     std::span<const Scalar> weights = {},
                                                     const FitOptions<Scalar>& options = {}) {
  return detail::fit_impl<Scalar>(
      points.size(), [&](std::size_t i) { return points[i]; },
      [&](std::size_t i) { return weights.empty() ? Scalar(1) : weights[i]; }, options);
}

/// Fit to the columns `indices` of a 3×n matrix (e.g. a cloud's positions and its kNN
/// result), without copying; `indices` is any random-access range of integers.
template <class Derived, class Indices>
  requires requires(const Indices& r) { r.size(); r[0]; }
[[nodiscard]] SurfaceFit<typename Derived::Scalar> fit_sphere_or_plane_at(
    const Eigen::MatrixBase<Derived>& positions, const Indices& indices,
    const FitOptions<typename Derived::Scalar>& options = {}) {
  using Scalar = typename Derived::Scalar;
  return detail::fit_impl<Scalar>(
      static_cast<std::size_t>(indices.size()),
      [&](std::size_t i) { return Vector3<Scalar>(positions.col(Index(indices[i]))); },
      [](std::size_t) { return Scalar(1); }, options);
}

using SurfaceFitd = SurfaceFit<double>;
using SurfaceFitf = SurfaceFit<float>;

}  // namespace tec::cga
