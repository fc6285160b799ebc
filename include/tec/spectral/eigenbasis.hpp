#pragma once
/// \file
/// The Laplacian eigenbasis (paper Eq. 20): the nK smallest pairs of L φ_k = λ_k M φ_k,
/// M-orthonormal (Φᵀ M Φ = I), λ ascending, verified before they are returned.
///
/// Conventions: L is the weak Laplacian, symmetric positive semi-definite with zero row sums
/// (so λ_0 = 0 with φ_0 constant on a connected cloud); M is the diagonal of the lumped
/// mass, positive (units: area). λ has units 1/length², Φ units 1/length (φᵀ M φ = 1).
///
/// Two methods, both built on Spectra's `SymGEigsShiftSolver` in shift-invert mode with a
/// sparse LDLᵀ of L − σM (`detail::ShiftInvertLdlt`) and a diagonal B operator:
/// - `single_shift`: one solve at a small negative, scale-aware shift σ₀ = −f·4π/ΣM
///   (f = `shift_factor`), which keeps L − σ₀M positive definite; selection LargestMagn on
///   ν = 1/(λ − σ), sorting ascending.
/// - `sliced` (spectrum slicing, Vallet & Lévy 2008; Campos & Roman 2012): the wanted
///   index range is cut into slices of about `slice_size` pairs; slice 0 is the plain solve
///   for the lowest pairs, slice j ≥ 1 is a shift-invert solve around an interior shift
///   σ_j placed by Weyl's law λ_k ≈ 4πk/area and then calibrated with the exact
///   eigenvalue count below σ_j (Sylvester's law of inertia: the number of negative pivots
///   of the LDLᵀ of L − σM). Slices overlap, are solved in parallel (`threads`), and are
///   merged at cuts placed in the widest spectral gap of each overlap (so a cluster of
///   multiple eigenvalues is never split between slices). Completeness is then checked
///   exactly: the merged count below τ (a point in the gap after λ_{nK−1}) and below every
///   interior shift must equal the inertia of L − τM. If any check fails the computation
///   falls back to `single_shift` and `EigenbasisInfo::fallback_reason` says why.
///   `automatic` chooses slicing from nK ≥ 2·slice_size on.
///
/// Verification, for either method (the thresholds are `EigenbasisOptions` members):
/// - orthonormality e = max |ΦᵀMΦ − I|; when e > 100 ε the basis is re-orthonormalised
///   with the k×k Cholesky factor R of ΦᵀMΦ (Φ ← Φ R⁻¹) and e is measured again, which
///   must be ≤ `orthonormality_tolerance`;
/// - λ_k is replaced by the Rayleigh quotient φ_kᵀ L φ_k of the orthonormalised vector;
/// - per-column backward error η_k = ‖M^{-1/2}(Lφ_k − λ_k Mφ_k)‖₂ / (β ‖M^{1/2}φ_k‖₂), with
///   β = max_i Σ_j |L_ij| / M_i the Gershgorin bound of λ_max(M⁻¹L), must be ≤
///   `residual_tolerance`.
///
/// Errors: `InvalidArgument` for nK < 1, nK ≥ nP, mismatched sizes, non-positive or
/// non-finite mass, a non-symmetric L; `NumericalError` for non-convergence, too few
/// converged pairs, a failed factorisation or a failed verification, with what to change.
///
/// float: L and M are converted to double (L symmetrised), solved and verified in double
/// with double's defaults, and Φ and λ rounded to float; `info` is the double solve's. At
/// least as accurate as a float solve, and Spectra's solver is instantiated once per program
/// (docs/build-time.md).
///
/// Complexity: O(nnz(factor)) per operator application, O(nP·ncv²) dense work per Lanczos
/// restart, O(nP·nK²) for the verification.
///
/// \code
/// auto lm = tec::point_cloud_laplacian(cloud.positions);   // L, M
/// tec::Eigenbasis<double> basis = tec::compute_eigenbasis(lm, 100);
/// double lambda1 = basis.eigenvalues()[1];
/// auto phi_row = basis.phi().row(42);                       // point 42's 100 coefficients
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/spectral/detail/sparse_factor.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <Spectra/SymGEigsShiftSolver.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace tec {

/// How `compute_eigenbasis` solves the eigenproblem.
enum class EigenMethod {
  automatic,     ///< `sliced` when nK ≥ 2·slice_size, else `single_shift`
  single_shift,  ///< one shift-invert Lanczos solve at σ₀ < 0
  sliced,        ///< spectrum slicing with inertia checks, slices in parallel
  /// set by compute_subspace_eigenbasis (<tec/spectral/subspace_eigenbasis.hpp>) on its
  /// approximate result; compute_eigenbasis refuses it (InvalidArgument)
  subspace,
};

/// Options of `compute_eigenbasis`. A value of 0 means "automatic" where stated. A float
/// problem is solved in double (file comment), so its defaults are double's.
struct EigenbasisOptions {
  EigenMethod method = EigenMethod::automatic;
  /// Lanczos basis size per solve; 0: min(nP, max(2·nev + 1, nev + 20)) with nev the
  /// number of pairs that solve asks for.
  Index ncv = 0;
  /// Maximum Lanczos restarts per solve.
  Index max_iterations = 1000;
  /// Spectra's relative convergence tolerance; 0: 1e-10 for double, 1000 ε otherwise.
  double tolerance = 0;
  /// σ₀ = −shift_factor · 4π/ΣM (scale-aware: 4π/ΣM is Weyl's estimate of λ_1); 0: 1e-6
  /// for double, 0.05 otherwise (a tiny shift makes L − σM too ill-conditioned in float).
  double shift_factor = 0;
  /// Target number of pairs per slice (sliced method); 0: 50.
  Index slice_size = 0;
  /// Threads for the slices; 0: std::thread::hardware_concurrency(). Capped at the slice count.
  int threads = 0;
  /// Bound on the per-column backward error η_k; 0: 1e-8 for double, sqrt(ε)·10 otherwise.
  double residual_tolerance = 0;
  /// Bound on max |ΦᵀMΦ − I| after re-orthonormalisation; 0: 1e4 ε.
  double orthonormality_tolerance = 0;
};

/// What `compute_eigenbasis` did and reached.
struct EigenbasisInfo {
  EigenMethod method = EigenMethod::single_shift;  ///< the method that produced the result
  std::string fallback_reason;                     ///< non-empty if slicing fell back
  Index slices = 1;
  std::vector<double> shifts;          ///< σ of each solve (after calibration)
  Index iterations = 0;                ///< Lanczos restarts, summed over solves
  Index operations = 0;                ///< operator applications, summed over solves
  double max_residual = 0;             ///< max_k η_k (see the file comment)
  /// max_k ‖Lφ_k − λ_k Mφ_k‖_{M⁻¹} / max(|λ_k|, λ_{nK−1}/nK): the residual relative to the
  /// eigenvalue (reported, not enforced)
  double max_eigen_residual = 0;
  double orthonormality_before = 0;    ///< max |ΦᵀMΦ − I| of the solver's vectors
  double orthonormality = 0;           ///< the same after re-orthonormalisation
  bool reorthonormalised = false;
  Index inertia_count = -1;            ///< eigenvalues below inertia_shift (sliced), -1 if unchecked
  double inertia_shift = 0;
};

/// The nK smallest eigenpairs of (L, M) and the mass they are orthonormal in. Immutable.
///
/// Φ is stored row-major (nP × nK): the nK coefficients of one point, Φ_i, are contiguous,
/// which is what per-tick code reads (evaluating u at a few points, adding a sparse source).
template <RealScalar Scalar_>
class Eigenbasis {
 public:
  using Scalar = Scalar_;
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  Eigenbasis() = default;

  /// Takes Φ (nP × nK), λ (nK, ascending) and M (nP, positive). Throws InvalidArgument if the
  /// sizes disagree, λ is not ascending or M is not positive. Does not check Φᵀ M Φ = I.
  Eigenbasis(Matrix phi, Vector lambda, Vector mass, EigenbasisInfo info = {})
      : phi_(std::move(phi)), lambda_(std::move(lambda)), mass_(std::move(mass)), info_(std::move(info)) {
    if (phi_.cols() != lambda_.size() || phi_.rows() != mass_.size())
      throw InvalidArgument("Eigenbasis: phi is " + std::to_string(phi_.rows()) + "x" +
                            std::to_string(phi_.cols()) + " but there are " + std::to_string(lambda_.size()) +
                            " eigenvalues and " + std::to_string(mass_.size()) + " masses");
    for (Index k = 1; k < lambda_.size(); ++k)
      if (!(lambda_[k - 1] <= lambda_[k]))
        throw InvalidArgument("Eigenbasis: eigenvalues are not ascending at index " + std::to_string(k));
    for (Index i = 0; i < mass_.size(); ++i)
      if (!(mass_[i] > Scalar(0)) || !std::isfinite(static_cast<double>(mass_[i])))
        throw InvalidArgument("Eigenbasis: mass " + std::to_string(i) + " is not positive and finite");
  }

  /// Φ, nP × nK, row-major, M-orthonormal columns.
  [[nodiscard]] const Matrix& phi() const noexcept { return phi_; }
  /// λ, ascending (λ_0 ≈ 0 for a connected cloud).
  [[nodiscard]] const Vector& eigenvalues() const noexcept { return lambda_; }
  /// Diagonal of the lumped mass M.
  [[nodiscard]] const Vector& mass() const noexcept { return mass_; }
  [[nodiscard]] Index n_points() const noexcept { return phi_.rows(); }
  [[nodiscard]] Index n_eigen() const noexcept { return phi_.cols(); }
  /// Total area ΣM.
  [[nodiscard]] Scalar area() const { return mass_.sum(); }
  [[nodiscard]] const EigenbasisInfo& info() const noexcept { return info_; }

 private:
  Matrix phi_;
  Vector lambda_;
  Vector mass_;
  EigenbasisInfo info_;
};

using Eigenbasisd = Eigenbasis<double>;
using Eigenbasisf = Eigenbasis<float>;

namespace detail {

template <class Scalar>
struct EigenSlice {
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> values;                 // ascending
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> vectors;  // nP × count, M-orthonormal
  Scalar shift{0};
  Scalar radius{0};          // every eigenvalue within radius of shift was found
  Index below_shift = -1;    // inertia at shift (interior slices)
  Index iterations = 0, operations = 0;
};

inline Index default_ncv(Index nev, Index n, Index requested) {
  if (requested > 0) return std::min(n, std::max(requested, nev + 1));
  return std::min(n, std::max(2 * nev + 1, nev + 20));
}

/// One shift-invert solve for the `nev` eigenvalues nearest `sigma`. If `target_below` ≥ 0,
/// first moves sigma until the inertia count below it is within `slack` of `target_below`.
template <class Scalar>
EigenSlice<Scalar> solve_near(const Eigen::SparseMatrix<Scalar>& L, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M,
                              Scalar sigma, Index nev, Index ncv, Index maxit, Scalar tol, Index target_below,
                              Index slack) {
  ShiftInvertLdlt<Scalar> op(L, M);
  DiagonalMassOp<Scalar> bop(M);
  op.set_shift(sigma);
  if (target_below >= 0) {
    for (int round = 0; round < 8; ++round) {
      const Index below = op.negative_pivots();
      if (std::abs(below - target_below) <= slack) break;
      // λ grows about linearly in the index (Weyl): rescale, with bounded steps.
      Scalar factor = (Scalar(target_below) + Scalar(0.5)) / (Scalar(below) + Scalar(0.5));
      factor = std::clamp(factor, Scalar(0.4), Scalar(2.5));
      sigma *= factor;
      op.set_shift(sigma);
    }
  }
  EigenSlice<Scalar> out;
  out.shift = sigma;
  out.below_shift = op.negative_pivots();
  const Index n = L.rows();
  nev = std::min(nev, n - 1);
  ncv = default_ncv(nev, n, ncv);
  Spectra::SymGEigsShiftSolver<ShiftInvertLdlt<Scalar>, DiagonalMassOp<Scalar>, Spectra::GEigsMode::ShiftInvert>
      solver(op, bop, nev, ncv, sigma);
  solver.init();
  Index nconv = 0;
  try {
    nconv = solver.compute(Spectra::SortRule::LargestMagn, maxit, tol, Spectra::SortRule::SmallestAlge);
  } catch (const tec::Error&) {
    throw;
  } catch (const std::exception& e) {  // Spectra's own failures (e.g. its tridiagonal QR)
    throw NumericalError(std::string("eigenbasis: Spectra failed at sigma = ") + std::to_string(double(sigma)) +
                         ": " + e.what() + ". Try another EigenbasisOptions::shift_factor or ncv");
  }
  out.iterations = solver.num_iterations();
  out.operations = solver.num_operations();
  if (solver.info() != Spectra::CompInfo::Successful || nconv < nev) {
    const char* what = solver.info() == Spectra::CompInfo::NumericalIssue ? "hit a numerical issue"
                                                                            : "did not converge";
    throw NumericalError("eigenbasis: the shift-invert Lanczos solve at sigma = " + std::to_string(double(sigma)) +
                         " " + what + ": " + std::to_string(nconv) + " of " + std::to_string(nev) +
                         " pairs converged after " + std::to_string(out.iterations) +
                         " restarts (ncv = " + std::to_string(ncv) +
                         "). Raise EigenbasisOptions::max_iterations or ncv, ask for fewer eigenpairs, "
                         "or check the Laplacian's connectivity (many near-zero eigenvalues mean "
                         "several components)");
  }
  out.values = solver.eigenvalues();
  out.vectors = solver.eigenvectors();
  out.radius = 0;
  for (Index k = 0; k < out.values.size(); ++k) out.radius = std::max(out.radius, std::abs(out.values[k] - sigma));
  return out;
}

template <class Scalar>
Index inertia_below(const Eigen::SparseMatrix<Scalar>& L, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M,
                    Scalar tau) {
  ShiftInvertLdlt<Scalar> op(L, M);
  op.set_shift(tau);
  return op.negative_pivots();
}

/// Merges overlapping slices (ordered by shift). Returns false with a reason on a gap or an
/// inertia mismatch.
template <class Scalar>
bool merge_slices(const Eigen::SparseMatrix<Scalar>& L, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M,
                  std::vector<EigenSlice<Scalar>>& slices, Index nK,
                  Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& values,
                  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& vectors, EigenbasisInfo& info,
                  std::string& reason) {
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const std::size_t S = slices.size();
  std::vector<Scalar> cuts(S + 1, -inf);
  cuts[S] = inf;
  for (std::size_t j = 0; j + 1 < S; ++j) {
    const auto& a = slices[j];
    const auto& b = slices[j + 1];
    const Scalar hi = a.values.maxCoeff();
    const Scalar lo = b.values.minCoeff();
    if (!(lo < hi)) {
      reason = "slices " + std::to_string(j) + " and " + std::to_string(j + 1) + " do not overlap (" +
               std::to_string(double(hi)) + " < " + std::to_string(double(lo)) + ")";
      return false;
    }
    std::vector<Scalar> u;
    for (Index k = 0; k < a.values.size(); ++k)
      if (a.values[k] >= lo && a.values[k] <= hi) u.push_back(a.values[k]);
    for (Index k = 0; k < b.values.size(); ++k)
      if (b.values[k] >= lo && b.values[k] <= hi) u.push_back(b.values[k]);
    std::sort(u.begin(), u.end());
    Scalar cut = (lo + hi) / 2, best = -1;
    for (std::size_t k = 0; k + 1 < u.size(); ++k)
      if (u[k + 1] - u[k] > best) {
        best = u[k + 1] - u[k];
        cut = (u[k] + u[k + 1]) / 2;
      }
    cuts[j + 1] = std::max(cut, cuts[j]);
  }
  std::vector<std::pair<Scalar, std::pair<std::size_t, Index>>> picked;
  for (std::size_t j = 0; j < S; ++j)
    for (Index k = 0; k < slices[j].values.size(); ++k) {
      const Scalar v = slices[j].values[k];
      if (v >= cuts[j] && v < cuts[j + 1]) picked.push_back({v, {j, k}});
    }
  std::sort(picked.begin(), picked.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  const Index total = static_cast<Index>(picked.size());
  if (total < nK) {
    reason = "the slices found " + std::to_string(total) + " distinct pairs, fewer than the " + std::to_string(nK) +
             " asked for (Weyl's estimate of the spectrum was too far off)";
    return false;
  }
  // Exact completeness: eigenvalue counts by inertia against what the slices found.
  auto found_below = [&](Scalar t) {
    Index c = 0;
    for (const auto& p : picked) c += p.first < t ? 1 : 0;
    return c;
  };
  for (std::size_t j = 1; j < S; ++j) {
    const Scalar s = slices[j].shift;
    if (s >= picked.back().first) continue;
    bool ambiguous = false;  // a shift on an eigenvalue makes the inertia count ambiguous
    for (const auto& p : picked) ambiguous = ambiguous || std::abs(p.first - s) <= Scalar(1e-7) * std::abs(s);
    if (ambiguous) continue;
    if (found_below(s) != slices[j].below_shift) {
      reason = "inertia check failed at the shift of slice " + std::to_string(j) + ": " +
               std::to_string(slices[j].below_shift) + " eigenvalues below " + std::to_string(double(s)) +
               ", the slices found " + std::to_string(found_below(s));
      return false;
    }
  }
  // τ in the first genuine gap at or after λ_{nK−1} (never inside a cluster of equal values,
  // where the inertia would be ambiguous).
  const Scalar unit = std::max(std::abs(picked.back().first), std::numeric_limits<Scalar>::min());
  const Scalar gap = Scalar(1e-7) * unit;
  Scalar tau = std::numeric_limits<Scalar>::quiet_NaN();
  for (Index m = nK; m < total; ++m) {
    const Scalar lo = picked[static_cast<std::size_t>(m - 1)].first, hi = picked[static_cast<std::size_t>(m)].first;
    if (hi - lo > gap) {
      tau = (lo + hi) / 2;
      break;
    }
  }
  if (!(tau == tau)) {
    reason = "no spectral gap above the wanted eigenvalues within the slices (raise slice_size)";
    return false;
  }
  const Index count = inertia_below(L, M, tau);
  info.inertia_count = count;
  info.inertia_shift = static_cast<double>(tau);
  if (count != found_below(tau)) {
    reason = "inertia check failed: " + std::to_string(count) + " eigenvalues below " +
             std::to_string(double(tau)) + ", the slices found " + std::to_string(found_below(tau));
    return false;
  }
  values.resize(nK);
  vectors.resize(L.rows(), nK);
  for (Index k = 0; k < nK; ++k) {
    const auto& p = picked[static_cast<std::size_t>(k)];
    values[k] = p.first;
    vectors.col(k) = slices[p.second.first].vectors.col(p.second.second);
  }
  return true;
}

template <class Scalar>
double default_or(double value, double for_double, double otherwise) {
  if (value > 0) return value;
  return std::is_same_v<Scalar, double> ? for_double : otherwise;
}

}  // namespace detail

/// Verifies (and re-orthonormalises) pairs of (L, M): see the file comment. `vectors` is
/// nP × k column-major, `values` k. Throws NumericalError naming the failed bound.
template <RealScalar Scalar>
Eigenbasis<Scalar> verify_eigenpairs(const Eigen::SparseMatrix<Scalar>& L,
                                     const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M,
                                     Eigen::Matrix<Scalar, Eigen::Dynamic, 1> values,
                                     Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> vectors,
                                     const EigenbasisOptions& options = {}, EigenbasisInfo info = {}) {
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Dense = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const Index n = vectors.rows(), k = vectors.cols();
  const double eps = static_cast<double>(Eigen::NumTraits<Scalar>::epsilon());
  const double orth_tol = detail::default_or<Scalar>(options.orthonormality_tolerance, 1e4 * eps, 1e4 * eps);
  const double res_tol = detail::default_or<Scalar>(options.residual_tolerance, 1e-8, 10 * std::sqrt(eps));

  const Vector sqrt_m = M.cwiseSqrt();
  Dense Y = sqrt_m.asDiagonal() * vectors;  // Y = M^{1/2} Φ: orthonormal in the plain inner product
  auto gram_error = [&](const Dense& y) {
    Dense G = Dense::Zero(k, k);
    G.template selfadjointView<Eigen::Lower>().rankUpdate(y.transpose());
    G.template triangularView<Eigen::StrictlyUpper>() = G.transpose();
    const double e = static_cast<double>((G - Dense::Identity(k, k)).cwiseAbs().maxCoeff());
    return std::pair<Dense, double>(std::move(G), e);
  };
  auto [G, e0] = gram_error(Y);
  info.orthonormality_before = e0;
  info.orthonormality = e0;
  if (!(e0 <= 100 * eps)) {
    Eigen::LLT<Dense> llt(G);
    if (llt.info() != Eigen::Success)
      throw NumericalError("eigenbasis: the eigenvectors are not linearly independent (Phi^T M Phi is not positive "
                           "definite, max |Phi^T M Phi - I| = " + std::to_string(e0) +
                           "); tighten EigenbasisOptions::tolerance or raise ncv");
    llt.matrixU().template solveInPlace<Eigen::OnTheRight>(Y);
    info.reorthonormalised = true;
    info.orthonormality = gram_error(Y).second;
  }
  if (!(info.orthonormality <= orth_tol))
    throw NumericalError("eigenbasis: max |Phi^T M Phi - I| = " + std::to_string(info.orthonormality) +
                         " exceeds the tolerance " + std::to_string(orth_tol));
  vectors = sqrt_m.cwiseInverse().asDiagonal() * Y;

  // Rayleigh quotients and backward errors.
  const Dense LPhi = L * vectors;
  Scalar beta = 0;
  for (Index j = 0; j < L.outerSize(); ++j) {
    Scalar row = 0;  // L symmetric: column sums of |L| are row sums
    for (typename Eigen::SparseMatrix<Scalar>::InnerIterator it(L, j); it; ++it) row += std::abs(it.value());
    beta = std::max(beta, row / M[j]);
  }
  double worst = 0;
  for (Index c = 0; c < k; ++c) {
    values[c] = vectors.col(c).dot(LPhi.col(c));
    const Vector r = (LPhi.col(c) - values[c] * M.cwiseProduct(vectors.col(c))).cwiseQuotient(sqrt_m);
    const double eta = static_cast<double>(r.norm() / (beta * Y.col(c).norm()));
    worst = std::max(worst, std::isfinite(eta) ? eta : INFINITY);
    double scale = std::max(std::abs(static_cast<double>(values[c])), static_cast<double>(values[k - 1]) / double(k));
    if (!(scale > 0)) scale = static_cast<double>(beta);
    info.max_eigen_residual = std::max(info.max_eigen_residual, static_cast<double>(r.norm()) / scale);
  }
  info.max_residual = worst;
  if (!(worst <= res_tol))
    throw NumericalError("eigenbasis: the largest backward error max_k |L phi_k - lambda_k M phi_k| / (|L| |phi_k|) "
                         "is " + std::to_string(worst) + ", above the tolerance " + std::to_string(res_tol) +
                         "; tighten EigenbasisOptions::tolerance or raise ncv");
  // Rayleigh quotients can swap nearly equal neighbours: restore ascending order.
  std::vector<Index> order(static_cast<std::size_t>(k));
  std::iota(order.begin(), order.end(), Index(0));
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return values[a] < values[b]; });
  typename Eigenbasis<Scalar>::Matrix phi(n, k);
  Vector lambda(k);
  for (Index c = 0; c < k; ++c) {
    phi.col(c) = vectors.col(order[static_cast<std::size_t>(c)]);
    lambda[c] = values[order[static_cast<std::size_t>(c)]];
  }
  return Eigenbasis<Scalar>(std::move(phi), std::move(lambda), M, std::move(info));
}

namespace detail {

/// compute_eigenbasis after its checks: the shift-invert solves (sliced or single shift) and
/// the verification. compute_eigenbasis runs it in double for a float problem.
template <RealScalar Scalar>
Eigenbasis<Scalar> solve_eigenbasis(const Eigen::SparseMatrix<Scalar>& L, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M,
                                    Index nK, const EigenbasisOptions& options) {
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Dense = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const Scalar tol = static_cast<Scalar>(detail::default_or<Scalar>(
      options.tolerance, 1e-10, 1000 * static_cast<double>(Eigen::NumTraits<Scalar>::epsilon())));
  const Scalar area = M.sum();
  const Scalar weyl = Scalar(4 * std::numbers::pi) / area;  // λ_k ≈ weyl · k
  const Scalar sigma0 = -static_cast<Scalar>(detail::default_or<Scalar>(options.shift_factor, 1e-6, 0.05)) * weyl;
  const Index slice = options.slice_size > 0 ? options.slice_size : 50;

  EigenMethod method = options.method;
  if (method == EigenMethod::automatic) method = nK >= 2 * slice ? EigenMethod::sliced : EigenMethod::single_shift;
  const Index S = (nK + slice - 1) / slice;
  if (method == EigenMethod::sliced && S < 2) method = EigenMethod::single_shift;

  EigenbasisInfo info;
  if (method == EigenMethod::sliced) {
    const Index per = (nK + S - 1) / S;
    const Index margin = std::max<Index>(4, per / 5);
    std::vector<detail::EigenSlice<Scalar>> slices(static_cast<std::size_t>(S));
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(S));
    std::atomic<Index> next{0};
    auto worker = [&] {
      for (Index j = next++; j < S; j = next++) {
        try {
          if (j == 0) {
            slices[0] = detail::solve_near<Scalar>(L, M, sigma0, per + margin, options.ncv, options.max_iterations,
                                                   tol, -1, 0);
          } else {
            const Index center = j * per + per / 2;
            slices[static_cast<std::size_t>(j)] = detail::solve_near<Scalar>(
                L, M, weyl * Scalar(center), per + 2 * margin, options.ncv, options.max_iterations, tol, center,
                margin / 2);
          }
        } catch (...) {
          errors[static_cast<std::size_t>(j)] = std::current_exception();
        }
      }
    };
    int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
    threads = static_cast<int>(std::clamp<Index>(threads, 1, S));
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    std::string reason;
    for (Index j = 0; j < S && reason.empty(); ++j)
      if (errors[static_cast<std::size_t>(j)]) {
        try {
          std::rethrow_exception(errors[static_cast<std::size_t>(j)]);
        } catch (const std::exception& e) {
          reason = "slice " + std::to_string(j) + ": " + e.what();
        }
      }
    Vector values;
    Dense vectors;
    if (reason.empty()) {
      for (const auto& s : slices) {
        info.iterations += s.iterations;
        info.operations += s.operations;
        info.shifts.push_back(static_cast<double>(s.shift));
      }
      info.slices = S;
      info.method = EigenMethod::sliced;
      if (detail::merge_slices<Scalar>(L, M, slices, nK, values, vectors, info, reason)) {
        slices.clear();
        return verify_eigenpairs<Scalar>(L, M, std::move(values), std::move(vectors), options, std::move(info));
      }
    }
    info = EigenbasisInfo{};
    info.fallback_reason = reason;
  }
  auto single = detail::solve_near<Scalar>(L, M, sigma0, nK, options.ncv, options.max_iterations, tol, -1, 0);
  info.method = EigenMethod::single_shift;
  info.slices = 1;
  info.shifts = {static_cast<double>(sigma0)};
  info.iterations += single.iterations;
  info.operations += single.operations;
  return verify_eigenpairs<Scalar>(L, M, std::move(single.values), std::move(single.vectors), options,
                                   std::move(info));
}

}  // namespace detail

/// The nK smallest eigenpairs of L φ = λ M φ (Eq. 20), verified. See the file comment.
/// \param L  weak Laplacian, nP × nP, symmetric PSD (both triangles stored)
/// \param M  diagonal of the lumped mass, nP, positive
/// \param nK number of pairs, 1 ≤ nK < nP
template <RealScalar Scalar>
Eigenbasis<Scalar> compute_eigenbasis(const Eigen::SparseMatrix<Scalar>& L,
                                      const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M, Index nK,
                                      const EigenbasisOptions& options = {}) {
  const Index n = L.rows();
  if (L.cols() != n || M.size() != n)
    throw InvalidArgument("compute_eigenbasis: L is " + std::to_string(L.rows()) + "x" + std::to_string(L.cols()) +
                          " and M has " + std::to_string(M.size()) + " entries; L must be square and match M");
  if (nK < 1 || nK >= n)
    throw InvalidArgument("compute_eigenbasis: nK = " + std::to_string(nK) + " must satisfy 1 <= nK < nP = " +
                          std::to_string(n));
  for (Index i = 0; i < n; ++i)
    if (!(M[i] > Scalar(0)) || !std::isfinite(static_cast<double>(M[i])))
      throw InvalidArgument("compute_eigenbasis: mass M[" + std::to_string(i) + "] = " +
                            std::to_string(double(M[i])) + " is not positive and finite");
  {
    const Eigen::SparseMatrix<Scalar> Lt = L.transpose();
    const Scalar asym = (L - Lt).norm(), size = L.norm();
    if (!(asym <= Scalar(100) * Eigen::NumTraits<Scalar>::epsilon() * size))
      throw InvalidArgument("compute_eigenbasis: L is not symmetric (|L - L^T| = " + std::to_string(double(asym)) +
                            ", |L| = " + std::to_string(double(size)) + "), or contains NaN/Inf");
  }
  if (options.max_iterations < 1)
    throw InvalidArgument("compute_eigenbasis: max_iterations must be positive");
  if (options.method == EigenMethod::subspace)
    throw InvalidArgument("compute_eigenbasis: method = subspace is compute_subspace_eigenbasis's "
                          "(<tec/spectral/subspace_eigenbasis.hpp>); compute_eigenbasis is exact");
  if constexpr (std::is_same_v<Scalar, float>) {
    // float: solved and verified in double (L symmetrised; the checks above are not run
    // again), the pairs rounded to float; Spectra's solver and the slicing are then
    // instantiated once per program (docs/build-time.md). The options' 0 defaults are
    // double's; `info` is the double solve's.
    const Eigen::SparseMatrix<Scalar> Lt = L.transpose();
    const Eigen::SparseMatrix<double> Ld = (L.template cast<double>() + Lt.template cast<double>()) * 0.5;
    const Eigen::VectorXd Md = M.template cast<double>();
    Eigenbasis<double> d = detail::solve_eigenbasis<double>(Ld, Md, nK, options);
    return Eigenbasis<Scalar>(typename Eigenbasis<Scalar>::Matrix(d.phi().template cast<Scalar>()),
                              Eigen::Matrix<Scalar, Eigen::Dynamic, 1>(d.eigenvalues().template cast<Scalar>()), M, d.info());
  } else {
    return detail::solve_eigenbasis<Scalar>(L, M, nK, options);
  }
}

/// Overload for a Laplacian bundle with members `L` and `M` (e.g. `tec::LaplacianMatrices`
/// from <tec/spectral/laplacian.hpp>).
template <class Matrices>
  requires requires(const Matrices& m) {
    m.L.rows();
    m.M.size();
  }
auto compute_eigenbasis(const Matrices& matrices, Index nK, const EigenbasisOptions& options = {}) {
  using Scalar = typename std::decay_t<decltype(matrices.L)>::Scalar;
  return compute_eigenbasis<Scalar>(matrices.L, matrices.M, nK, options);
}

}  // namespace tec
