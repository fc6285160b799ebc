#pragma once
// Private: the smallest eigenpair of a small symmetric positive semi-definite matrix, and an
// upper bound on the second-smallest eigenvalue, by shifted inverse iteration with the fourth
// power of the inverse (from one fixed-size Cholesky factorisation; no allocation, generic
// scalar). Used by the 5×5 sphere/plane fit, where λ₁ ≪ λ₂ for any non-degenerate input, so a
// few iterations suffice. The matrix is scaled by 1/trace first, so C⁴ cannot overflow.

#include <Eigen/Core>

#include <cmath>

namespace tec::cga::detail {

template <class Scalar, int N>
struct SmallestEigen {
  Eigen::Matrix<Scalar, N, 1> vector;  ///< unit eigenvector of λ₁
  Scalar value;                        ///< λ₁ (Rayleigh quotient)
  Scalar second;                       ///< a lower bound of λ₂ within a factor N: λ₂/N ≤ second ≤ λ₂ (±δ)
  Scalar trace;                        ///< trace(A) = Σλ
  bool ok;                             ///< false if the factorisation failed (non-finite input)
};

/// In-place Cholesky A = L Lᵀ of a fixed-size SPD matrix, storing L and 1/L_ii (Eigen's
/// generic LLT solve costs ~100 ns at 5×5; this one ~15 ns). False if not positive definite.
template <class Scalar, int N>
struct SmallCholesky {
  Eigen::Matrix<Scalar, N, N> l;
  Eigen::Matrix<Scalar, N, 1> inv_diag;
  bool factor(const Eigen::Matrix<Scalar, N, N>& a) {
    using std::sqrt;
    for (int j = 0; j < N; ++j) {
      Scalar d = a(j, j);
      for (int k = 0; k < j; ++k) d -= l(j, k) * l(j, k);
      if (!(d > Scalar(0))) return false;
      const Scalar ljj = sqrt(d);
      inv_diag(j) = Scalar(1) / ljj;
      l(j, j) = ljj;
      for (int i = j + 1; i < N; ++i) {
        Scalar s = a(i, j);
        for (int k = 0; k < j; ++k) s -= l(i, k) * l(j, k);
        l(i, j) = s * inv_diag(j);
      }
    }
    return true;
  }
  /// x = A⁻¹ b.
  Eigen::Matrix<Scalar, N, 1> solve(const Eigen::Matrix<Scalar, N, 1>& b) const {
    Eigen::Matrix<Scalar, N, 1> y;
    for (int i = 0; i < N; ++i) {
      Scalar s = b(i);
      for (int k = 0; k < i; ++k) s -= l(i, k) * y(k);
      y(i) = s * inv_diag(i);
    }
    for (int i = N - 1; i >= 0; --i) {
      Scalar s = y(i);
      for (int k = i + 1; k < N; ++k) s -= l(k, i) * y(k);
      y(i) = s * inv_diag(i);
    }
    return y;
  }
};

/// Inverse of a fixed-size SPD matrix through its Cholesky factor (false if not SPD).
template <class Scalar, int N>
bool spd_inverse(const Eigen::Matrix<Scalar, N, N>& a, Eigen::Matrix<Scalar, N, N>& inv) {
  SmallCholesky<Scalar, N> llt;
  if (!llt.factor(a)) return false;
  Eigen::Matrix<Scalar, N, N> linv = Eigen::Matrix<Scalar, N, N>::Zero();
  for (int j = 0; j < N; ++j) {
    linv(j, j) = llt.inv_diag(j);
    for (int i = j + 1; i < N; ++i) {
      Scalar s(0);
      for (int k = j; k < i; ++k) s -= llt.l(i, k) * linv(k, j);
      linv(i, j) = s * llt.inv_diag(i);
    }
  }
  inv = linv.transpose() * linv;
  return true;
}

template <class Scalar, int N>
SmallestEigen<Scalar, N> smallest_eigen(const Eigen::Matrix<Scalar, N, N>& a, int max_iterations = 20) {
  using std::sqrt;
  using Vec = Eigen::Matrix<Scalar, N, 1>;
  using Mat = Eigen::Matrix<Scalar, N, N>;
  SmallestEigen<Scalar, N> r{Vec::Zero(), Scalar(0), Scalar(0), a.trace(), false};
  const Scalar eps = Scalar(Eigen::NumTraits<Scalar>::epsilon());
  if (!(r.trace > Scalar(0))) return r;
  // Scale to unit trace, and shift so that the factorisation exists for a singular PSD
  // matrix (exact fits).
  const Scalar inv_trace = Scalar(1) / r.trace;
  Mat shifted = a * inv_trace;
  shifted.diagonal().array() += Scalar(10) * eps;
  Mat c;
  if (!spd_inverse(shifted, c)) return r;
  // (rescaled after each product: only directions matter, and float would overflow)
  Mat c2 = c * c;
  c2 /= c2.cwiseAbs().maxCoeff();
  Mat c4 = c2 * c2;
  c4 /= c4.cwiseAbs().maxCoeff();
  Eigen::Index j0 = 0;
  c4.diagonal().maxCoeff(&j0);
  Vec x = c4.col(j0);
  const Scalar tol = Scalar(16) * eps;
  for (int it = 0; it < max_iterations; ++it) {
    const Scalar n = x.norm();
    if (!(n > Scalar(0)) || !(n < Scalar(Eigen::NumTraits<Scalar>::highest()))) return r;
    x /= n;
    Vec y = c4 * x;
    y /= y.norm();
    const Scalar change = (y - x).squaredNorm();
    x = y;
    if (change < tol * tol) break;
  }
  r.vector = x;
  r.value = x.dot(a * x);
  // Second eigenvalue, for the degeneracy status only: deflate, Â + x xᵀ moves λ₁ above the
  // others (trace 1) and keeps the rest, so its smallest eigenvalue is λ₂ + δ, and
  // 1/trace(inverse) ≤ λ₂ + δ ≤ N/trace(inverse). trace(L⁻ᵀL⁻¹) = ‖L⁻¹‖²_F.
  Mat deflated = shifted;
  deflated.noalias() += x * x.transpose();
  SmallCholesky<Scalar, N> dl;
  if (!dl.factor(deflated)) return r;
  Scalar frob(0);
  for (int jj = 0; jj < N; ++jj) {
    Vec col = Vec::Zero();
    col(jj) = dl.inv_diag(jj);
    frob += col(jj) * col(jj);
    for (int i = jj + 1; i < N; ++i) {
      Scalar acc(0);
      for (int k = jj; k < i; ++k) acc -= dl.l(i, k) * col(k);
      col(i) = acc * dl.inv_diag(i);
      frob += col(i) * col(i);
    }
  }
  const Scalar lower = Scalar(1) / frob - Scalar(10) * eps;
  r.second = (lower > Scalar(0) ? lower : Scalar(0)) * r.trace;
  r.ok = true;
  return r;
}

}  // namespace tec::cga::detail
