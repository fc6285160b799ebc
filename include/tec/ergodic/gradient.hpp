#pragma once
/// \file
/// Gradient of the potential at the projected agent (paper §IV-A2, Eqs. 32-33, Fig. 2).
///
/// The nN neighbours x_i are projected onto the tangent plane E_a,t: coordinates
/// (ξ_i, η_i) = ((x_i − x'_a)·t1, (x_i − x'_a)·t2) centred at the projected agent. Their
/// potentials h_i = u(x_i) are the heights of a second surface, fitted by a full cubic
/// h ≈ Σ_{a+b≤3} A_ab ξ^a η^b (10 monomials) in weighted least squares (Eq. 32) with
/// weights W = diag(φ(r_i)), r_i² = ξ_i² + η_i² (Eq. 33, the footprint). The gradient at the
/// projected agent is (∂h/∂ξ, ∂h/∂η)(0, 0) = (A_10, A_01), mapped back to 3-D as
/// A_10 t1 + A_01 t2 (tangent to the surface). It is exact when h is a cubic in (ξ, η).
///
/// (The authors' code uses 20 redundant monomial columns and a pseudo-inverse and evaluates
/// at the nearest neighbour, not at the agent; this follows the paper.)
///
/// Numerics: coordinates are scaled by ℓ = RMS of r_i before forming the 10×10 normal
/// equations (solved by a hand-written LDLᵀ with Eigen's diagonal pivoting, on fixed-size
/// arrays, no allocation). If that system is singular or
/// ill-conditioned (smallest pivot of the pivoted LDLᵀ below 1e3 ε times the largest:
/// fewer than 10 effective points, collinear points) the fit falls back to a quadratic (6 monomials), then to a plane (3);
/// `GradientFit::degree` says which was used (0 when even the plane fails: gradient 0).
///
/// Complexity: O(nN · 100) flops. Allocation-free, noexcept.
///
/// \code
/// auto g = tec::cubic_gradient(frame, positions, nb.indices, heights, footprint);
/// agent.step(g.gradient);
/// \endcode

#include <tec/core/types.hpp>
#include <tec/ergodic/concepts.hpp>
#include <tec/ergodic/tangent.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

namespace tec {

/// The result of `cubic_gradient`.
template <RealScalar Scalar>
struct GradientFit {
  Vector3<Scalar> gradient = Vector3<Scalar>::Zero();  ///< ∇u at x'_a, tangent, 3-D
  Scalar d_xi = Scalar(0), d_eta = Scalar(0);           ///< (∂/∂ξ, ∂/∂η) at (0, 0)
  int degree = 0;                                       ///< 3 (cubic), 2, 1, or 0 (failed)
};

namespace detail {
/// The N×N weighted normal equations of one fit, solved by a diagonally pivoted LDLᵀ on
/// plain arrays: a few hundred flops, and no Eigen decomposition to instantiate per size and
/// scalar (cubic_gradient with Eigen's LDLT<Matrix<S, N, N>>, N = 10, 6, 3, was a quarter
/// of a user TU's front-end time; docs/build-time.md). False when a pivot is not positive or the smallest is below
/// 1e3 ε times the largest (rank deficient or ill-conditioned), or the solution is not finite.
template <int N, class Scalar>
bool solve_fit(const Scalar* xs, const Scalar* ys, const Scalar* hs, const Scalar* ws, std::size_t n, Scalar& gx,
               Scalar& gy) noexcept {
  Scalar A[N][N] = {};
  Scalar b[N] = {};
  Scalar m[N];
  for (std::size_t i = 0; i < n; ++i) {
    const Scalar x = xs[i], y = ys[i];
    m[0] = Scalar(1);
    m[1] = x;
    m[2] = y;
    if constexpr (N >= 6) {
      m[3] = x * x;
      m[4] = x * y;
      m[5] = y * y;
    }
    if constexpr (N >= 10) {
      m[6] = x * x * x;
      m[7] = x * x * y;
      m[8] = x * y * y;
      m[9] = y * y * y;
    }
    for (int r = 0; r < N; ++r) {
      const Scalar wr = ws[i] * m[r];
      for (int c = 0; c <= r; ++c) A[r][c] += wr * m[c];
      b[r] += wr * hs[i];
    }
  }
  for (int r = 0; r < N; ++r)
    for (int c = r + 1; c < N; ++c) A[r][c] = A[c][r];
  // Left-looking, pivoting on the largest remaining *original* diagonal, as Eigen's LDLT
  // does: the same pivots, and so the same degree decisions, up to round-off.
  int perm[N];
  for (int k = 0; k < N; ++k) perm[k] = k;
  Scalar D[N], t[N];
  for (int k = 0; k < N; ++k) {
    int p = k;
    for (int j = k + 1; j < N; ++j)
      if (std::abs(A[j][j]) > std::abs(A[p][p])) p = j;
    if (p != k) {  // symmetric swap of rows and columns k, p (L's finished columns included)
      for (int j = 0; j < N; ++j) std::swap(A[k][j], A[p][j]);
      for (int j = 0; j < N; ++j) std::swap(A[j][k], A[j][p]);
      std::swap(b[k], b[p]);
      std::swap(perm[k], perm[p]);
    }
    Scalar d = A[k][k];
    for (int j = 0; j < k; ++j) {
      t[j] = D[j] * A[k][j];
      d -= A[k][j] * t[j];
    }
    if (!(d > Scalar(0))) return false;  // not positive definite (or NaN)
    D[k] = d;
    for (int i = k + 1; i < N; ++i) {
      Scalar v = A[i][k];
      for (int j = 0; j < k; ++j) v -= A[i][j] * t[j];
      A[i][k] = v / d;
    }
  }
  Scalar dmax = D[0], dmin = D[0];
  for (int k = 1; k < N; ++k) {
    dmax = std::max(dmax, D[k]);
    dmin = std::min(dmin, D[k]);
  }
  if (!(dmin > Scalar(1000) * std::numeric_limits<Scalar>::epsilon() * dmax)) return false;
  for (int i = 0; i < N; ++i)  // L y = P b
    for (int j = 0; j < i; ++j) b[i] -= A[i][j] * b[j];
  for (int i = 0; i < N; ++i) b[i] /= D[i];
  for (int i = N - 1; i >= 0; --i)  // Lᵀ x = D⁻¹ y
    for (int j = i + 1; j < N; ++j) b[i] -= A[j][i] * b[j];
  Scalar a[N];
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(b[i])) return false;
    a[perm[i]] = b[i];
  }
  gx = a[1];
  gy = a[2];
  return true;
}
}  // namespace detail

/// Maximum number of neighbours `cubic_gradient` uses (the first ones; nN = 20 in the paper).
inline constexpr std::size_t max_gradient_neighbours = 64;

/// Eqs. 32-33: the gradient at `frame.origin` of the field whose values at the points
/// `positions.col(indices[j])` are `heights[j]`, weights from `footprint`.
template <RealScalar Scalar, class Indices, class Heights, Footprint<Scalar> F>
[[nodiscard]] GradientFit<Scalar> cubic_gradient(const TangentFrame<Scalar>& frame,
                                                 const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& positions,
                                                 const Indices& indices, const Heights& heights,
                                                 const F& footprint) noexcept {
  Scalar xs[max_gradient_neighbours], ys[max_gradient_neighbours], hs[max_gradient_neighbours],
      ws[max_gradient_neighbours];
  std::size_t n = 0;
  Scalar r2sum = Scalar(0);
  for (auto it = std::begin(indices); it != std::end(indices) && n < max_gradient_neighbours; ++it, ++n) {
    const auto c = frame.coordinates(positions.col(*it));
    xs[n] = c[0];
    ys[n] = c[1];
    const Scalar r2 = c[0] * c[0] + c[1] * c[1];
    r2sum += r2;
    ws[n] = static_cast<Scalar>(footprint.weight(r2));
    hs[n] = static_cast<Scalar>(heights[static_cast<Index>(n)]);
  }
  GradientFit<Scalar> out;
  if (n == 0 || !(r2sum > Scalar(0))) return out;
  const Scalar ell = std::sqrt(r2sum / Scalar(n));
  for (std::size_t i = 0; i < n; ++i) {
    xs[i] /= ell;
    ys[i] /= ell;
  }
  Scalar gx = 0, gy = 0;
  if (n >= 10 && detail::solve_fit<10>(xs, ys, hs, ws, n, gx, gy)) out.degree = 3;
  else if (n >= 6 && detail::solve_fit<6>(xs, ys, hs, ws, n, gx, gy)) out.degree = 2;
  else if (n >= 3 && detail::solve_fit<3>(xs, ys, hs, ws, n, gx, gy)) out.degree = 1;
  else return out;
  out.d_xi = gx / ell;
  out.d_eta = gy / ell;
  out.gradient = frame.to_world(out.d_xi, out.d_eta);
  return out;
}

}  // namespace tec
