#pragma once
// Private: cyclic Jacobi eigen-solver for small symmetric matrices (fixed size, no allocation,
// generic scalar). Jacobi is used for the 5×5 matrix of the sphere/plane fit because it gives
// the small eigenvalues with high relative accuracy, which decides sphere vs. degenerate.

#include <Eigen/Core>

#include <cmath>

namespace tec::cga::detail {

/// Eigen-decomposition of the symmetric N×N matrix `a` (only read). On return `values` are
/// ascending and column k of `vectors` is the unit eigenvector of values(k). Returns the
/// number of sweeps used (≤ max_sweeps).
template <class Scalar, int N>
int symmetric_jacobi(const Eigen::Matrix<Scalar, N, N>& a_in, Eigen::Matrix<Scalar, N, 1>& values,
                     Eigen::Matrix<Scalar, N, N>& vectors, int max_sweeps = 20) {
  using std::abs;
  using std::sqrt;
  Eigen::Matrix<Scalar, N, N> a = a_in;
  vectors.setIdentity();
  const Scalar eps = Scalar(Eigen::NumTraits<Scalar>::epsilon());
  int sweep = 0;
  for (; sweep < max_sweeps; ++sweep) {
    Scalar off(0), diag(0);
    for (int p = 0; p < N; ++p) {
      diag += a(p, p) * a(p, p);
      for (int q = p + 1; q < N; ++q) off += a(p, q) * a(p, q);
    }
    if (!(off > eps * eps * diag * Scalar(1e-4))) break;
    for (int p = 0; p < N - 1; ++p)
      for (int q = p + 1; q < N; ++q) {
        const Scalar apq = a(p, q);
        if (apq == Scalar(0)) continue;
        const Scalar theta = (a(q, q) - a(p, p)) / (Scalar(2) * apq);
        const Scalar t = (theta >= Scalar(0) ? Scalar(1) : Scalar(-1)) / (abs(theta) + sqrt(theta * theta + Scalar(1)));
        const Scalar c = Scalar(1) / sqrt(t * t + Scalar(1));
        const Scalar s = t * c;
        // A ← Jᵀ A J on rows/columns p, q.
        for (int k = 0; k < N; ++k) {
          const Scalar akp = a(k, p), akq = a(k, q);
          a(k, p) = c * akp - s * akq;
          a(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < N; ++k) {
          const Scalar apk = a(p, k), aqk = a(q, k);
          a(p, k) = c * apk - s * aqk;
          a(q, k) = s * apk + c * aqk;
        }
        a(p, q) = Scalar(0);
        a(q, p) = Scalar(0);
        for (int k = 0; k < N; ++k) {
          const Scalar vkp = vectors(k, p), vkq = vectors(k, q);
          vectors(k, p) = c * vkp - s * vkq;
          vectors(k, q) = s * vkp + c * vkq;
        }
      }
  }
  for (int k = 0; k < N; ++k) values(k) = a(k, k);
  // sort ascending (insertion sort, N is tiny)
  for (int i = 1; i < N; ++i)
    for (int j = i; j > 0 && values(j) < values(j - 1); --j) {
      std::swap(values(j), values(j - 1));
      vectors.col(j).swap(vectors.col(j - 1));
    }
  return sweep;
}

}  // namespace tec::cga::detail
