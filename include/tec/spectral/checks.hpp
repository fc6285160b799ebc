#pragma once
/// \file
/// Checks on an eigenbasis before exploring: a Laplacian with near-zero eigenvalues beyond
/// the first belongs to a cloud in several disconnected parts (λ's multiplicity at 0 is the
/// number of parts), and heat started on one part never reaches another. Measured: two parts
/// with the target on the other one from the start gave λ₁ = 6e-13 and ε = 1.0 for 500 ticks.
///
/// The zero eigenspace needs no graph: its projector P₀ = Σ_{λ_k≈0} φ_k φ_kᵀ M maps a
/// function to its mass-weighted mean on each part, and 1/Σ_k φ_k(i)² is the area (total
/// mass M) of point i's part. `check_target_reachable` uses that to find the share of the
/// target on parts no agent starts on. <tec/cloud/checks.hpp> has the kNN-graph version,
/// which runs before the Laplacian is built.
///
/// \code
/// if (auto m = tec::check_target_reachable(basis, target, start_points); !m.empty()) std::cerr << m << '\n';
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/spectral/eigenbasis.hpp>

#include <Eigen/Core>

#include <cmath>
#include <span>
#include <sstream>
#include <string>
#include <vector>

namespace tec {

/// The number of eigenvalues with |λ_k| <= rel_tol × max|λ| (the first is ≈ 0 for any
/// cloud: 1 means connected, as far as the basis sees). A basis whose nK is not above the
/// number of parts cannot tell: all its eigenvalues are then ≈ 0.
template <RealScalar Scalar>
[[nodiscard]] Index near_zero_eigenvalues(const Eigenbasis<Scalar>& basis, double rel_tol = 1e-6) {
  const auto& lambda = basis.eigenvalues();
  if (lambda.size() == 0) return 0;
  const double top = static_cast<double>(lambda.cwiseAbs().maxCoeff());
  Index z = 0;
  for (Index k = 0; k < lambda.size(); ++k)
    if (std::abs(static_cast<double>(lambda[k])) <= rel_tol * top) ++z;
  return z;
}

/// "" when the basis shows one connected part, or when every part with target mass has an
/// agent start; else a message with the number of parts, the share of the target out of
/// reach and what to do. `target`: one value ≥ 0 per point; `start_points`: the agents'
/// start point indices. \throws InvalidArgument on a size mismatch or a bad start index.
template <RealScalar Scalar, class Derived>
[[nodiscard]] std::string check_target_reachable(const Eigenbasis<Scalar>& basis, const Eigen::MatrixBase<Derived>& target,
                                                 std::span<const Index> start_points, double rel_tol = 1e-6) {
  const Index n = basis.n_points();
  if (target.size() != n)
    throw InvalidArgument("check_target_reachable: " + std::to_string(target.size()) + " target values for " +
                          std::to_string(n) + " points");
  for (const Index s : start_points)
    if (s < 0 || s >= n)
      throw InvalidArgument("check_target_reachable: start point " + std::to_string(s) + " is not one of the " +
                            std::to_string(n) + " points");
  const Index z = near_zero_eigenvalues(basis, rel_tol);
  if (z <= 1) return {};
  const auto& phi = basis.phi();
  const auto& mass = basis.mass();
  // Coefficients of the target in the zero eigenspace: c_k = φ_kᵀ M p.
  Eigen::VectorXd c = Eigen::VectorXd::Zero(z);
  double total = 0;
  for (Index i = 0; i < n; ++i) {
    const double mp = static_cast<double>(mass[i]) * static_cast<double>(target[i]);
    total += mp;
    for (Index k = 0; k < z; ++k) c[k] += static_cast<double>(phi(i, k)) * mp;
  }
  if (!(total > 0)) return {};
  // Per distinct part of a start: its target mass = (P₀ p)(s) × area(s). Starts on the same
  // part have the same zero-mode signature φ_{0..z-1}(s).
  std::vector<Eigen::VectorXd> seen;
  double reached = 0;
  for (const Index s : start_points) {
    Eigen::VectorXd sig(z);
    for (Index k = 0; k < z; ++k) sig[k] = static_cast<double>(phi(s, k));
    bool known = false;
    for (const auto& v : seen)
      if ((v - sig).norm() <= 1e-3 * sig.norm()) known = true;
    if (known) continue;
    seen.push_back(sig);
    const double area = 1.0 / sig.squaredNorm();
    reached += sig.dot(c) * area;
  }
  const double out_of_reach = std::max(0.0, 1.0 - reached / total);
  if (out_of_reach < 1e-3) return {};
  std::ostringstream os;
  os.precision(3);
  os << "the Laplacian has " << z << " eigenvalues near 0 (λ1 = " << static_cast<double>(basis.eigenvalues()[1])
     << "): the cloud falls into at least " << z << " disconnected parts, and " << 100.0 * out_of_reach
     << " % of the target lies on parts no agent starts on; heat does not cross between parts, so the coverage "
        "there stays 0. Start an agent on each part that holds target, or keep only the part with the target "
        "(crop the cloud, or tec::knn_components to find the parts)";
  return os.str();
}

}  // namespace tec
