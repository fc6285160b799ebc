#pragma once
/// \file
/// Private: allocation-free solves with an Eigen simplicial Cholesky factor (LLT or LDLT),
/// and the shift-invert operator (L − σM)⁻¹ Spectra needs, built on SimplicialLDLT.

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <string>

namespace tec::detail {

/// x = A⁻¹ b for a factor of A (P A Pᵀ = L D Lᵀ or L Lᵀ) without allocating: `work` has
/// A.rows() entries; `b` and `x` may be the same array. Eigen's own solve() allocates when it
/// applies the inverse permutation in place, hence this.
template <class Factor, class Scalar>
void factor_solve(const Factor& factor, Scalar* work, const Scalar* b, Scalar* x, Index n) {
  Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, 1>> y(work, n);
  const auto& perm = factor.permutationP().indices();
  if (perm.size() > 0) {
    for (Index i = 0; i < n; ++i) y[perm[i]] = b[i];
  } else {
    for (Index i = 0; i < n; ++i) y[i] = b[i];
  }
  factor.matrixL().solveInPlace(y);
  if constexpr (requires { factor.vectorD(); }) y.array() /= factor.vectorD().array();
  factor.matrixU().solveInPlace(y);
  if (perm.size() > 0) {
    for (Index i = 0; i < n; ++i) x[i] = y[perm[i]];
  } else {
    for (Index i = 0; i < n; ++i) x[i] = y[i];
  }
}

/// Spectra operator y = (L − σ M)⁻¹ x through a sparse LDLᵀ (AMD ordering). M is the lumped
/// (diagonal) mass, or any sparse SPD mass (the subspace eigenbasis's reduced pencil).
/// The symbolic analysis is done once; `set_shift` refactorises numerically and records the
/// inertia: by Sylvester's law the number of negative pivots of D equals the number of
/// generalized eigenvalues of (L, M) below σ.
template <class Scalar_>
class ShiftInvertLdlt {
 public:
  using Scalar = Scalar_;
  using Sparse = Eigen::SparseMatrix<Scalar>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  ShiftInvertLdlt(const Sparse& L, const Vector& M) : L_(L), work_(L.rows()) {
    mass_.resize(L.rows(), L.cols());
    mass_.reserve(Eigen::VectorXi::Constant(L.cols(), 1));
    for (Index i = 0; i < L.rows(); ++i) mass_.insert(i, i) = M[i];
  }
  ShiftInvertLdlt(const Sparse& L, const Sparse& B) : L_(L), mass_(B), work_(L.rows()) {}

  [[nodiscard]] Index rows() const { return L_.rows(); }
  [[nodiscard]] Index cols() const { return L_.cols(); }

  /// Factorises L − σM (no-op if σ is the current shift). Throws NumericalError on a zero pivot.
  void set_shift(const Scalar& sigma) {
    if (factorized_ && sigma == sigma_) return;
    A_ = L_ - sigma * mass_;
    if (!analyzed_) {
      ldlt_.analyzePattern(A_);
      analyzed_ = true;
    }
    ldlt_.factorize(A_);
    if (ldlt_.info() != Eigen::Success)
      throw NumericalError("eigenbasis: the LDL^T factorisation of L - sigma*M failed at sigma = " +
                           std::to_string(static_cast<double>(sigma)) +
                           " (zero pivot: sigma is an eigenvalue, or L/M contain NaN/Inf)");
    const auto d = ldlt_.vectorD();
    negative_ = 0;
    for (Index i = 0; i < d.size(); ++i) negative_ += d[i] < Scalar(0) ? 1 : 0;
    sigma_ = sigma;
    factorized_ = true;
  }

  /// Number of eigenvalues below the current shift (Sylvester's law of inertia).
  [[nodiscard]] Index negative_pivots() const { return negative_; }
  [[nodiscard]] Scalar shift() const { return sigma_; }

  void perform_op(const Scalar* x_in, Scalar* y_out) const {
    factor_solve(ldlt_, work_.data(), x_in, y_out, L_.rows());
  }

 private:
  const Sparse& L_;
  Sparse mass_, A_;
  Eigen::SimplicialLDLT<Sparse, Eigen::Lower, Eigen::AMDOrdering<typename Sparse::StorageIndex>> ldlt_;
  mutable Vector work_;
  Scalar sigma_{0};
  Index negative_ = 0;
  bool analyzed_ = false, factorized_ = false;
};

/// Spectra B operator for a diagonal mass: y = M x.
template <class Scalar_>
class DiagonalMassOp {
 public:
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  explicit DiagonalMassOp(const Vector& M) : M_(M) {}
  [[nodiscard]] Index rows() const { return M_.size(); }
  [[nodiscard]] Index cols() const { return M_.size(); }
  void perform_op(const Scalar* x_in, Scalar* y_out) const {
    const Index n = M_.size();
    for (Index i = 0; i < n; ++i) y_out[i] = M_[i] * x_in[i];
  }

 private:
  const Vector& M_;
};

}  // namespace tec::detail
