#pragma once
/// \file
/// The coverage field shared by N agents (paper Eqs. 2-3, 30-31).
///
/// c̃_j accumulates the footprint of every agent at every tick (Eq. 3 without its 1/(N t)
/// factor, which the normalisation ĉ = c̃/Σc̃ of Eq. 2 cancels). For one agent at one tick:
/// the points within r_a of the projected agent x'_a (at most nJ; if fewer than nN lie
/// within r_a, the nN nearest: `KdTree::hybrid`) are projected onto the tangent plane
/// E_a,t; r_j² is their squared in-plane distance to x'_a (Eq. 31) and c̃_j += φ(r_j)
/// (Eq. 30 for the Gaussian footprint).
///
/// `CoverageField` records which points changed since `clear_changes()` (no duplicates),
/// so that incremental consumers (the explorer's source) touch only those. Σc̃ is kept as a
/// running sum. Allocation-free after construction; O(#points under the footprint) per add.
///
/// \code
/// tec::CoverageField<double> cov(n_points);
/// tree.hybrid(frame.origin, phi.support_radius(), 500, 20, nb);
/// cov.add_footprint(frame, tree.positions(), nb.indices, phi);
/// double c_hat_j = cov.normalized(j);
/// \endcode

#include <tec/core/types.hpp>
#include <tec/ergodic/concepts.hpp>
#include <tec/ergodic/tangent.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <vector>

namespace tec {

template <RealScalar Scalar>
class CoverageField {
 public:
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  explicit CoverageField(Index n_points = 0)
      : c_(Vector::Zero(n_points)), flag_(static_cast<std::size_t>(n_points), 0) {
    changed_.reserve(static_cast<std::size_t>(n_points));
  }

  [[nodiscard]] Index size() const noexcept { return c_.size(); }
  /// c̃ (raw, unnormalised).
  [[nodiscard]] const Vector& values() const noexcept { return c_; }
  [[nodiscard]] Scalar operator[](Index i) const noexcept { return c_[i]; }
  /// Σ c̃.
  [[nodiscard]] Scalar total() const noexcept { return total_; }
  /// ĉ_i = c̃_i / Σc̃ (0 while Σc̃ = 0), Eq. 2.
  [[nodiscard]] Scalar normalized(Index i) const noexcept { return total_ > Scalar(0) ? c_[i] / total_ : Scalar(0); }

  /// c̃_i += w (w ≥ 0). O(1), no allocation.
  void add(Index i, Scalar w) noexcept {
    if (!(w > Scalar(0))) return;
    c_[i] += w;
    total_ += w;
    auto& f = flag_[static_cast<std::size_t>(i)];
    if (!f) {
      f = 1;
      changed_.push_back(i);  // capacity n reserved
    }
  }

  /// Eqs. 30-31: c̃_j += φ(r_j) for the given points (e.g. a hybrid query around x'_a),
  /// r_j the in-plane distance to frame.origin. Returns Σ φ added.
  template <class Indices, Footprint<Scalar> F>
  Scalar add_footprint(const TangentFrame<Scalar>& frame, const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& positions,
                       const Indices& indices, const F& footprint) noexcept {
    Scalar sum = 0;
    for (const auto j : indices) {
      const auto c = frame.coordinates(positions.col(j));
      const Scalar w = static_cast<Scalar>(footprint.weight(c[0] * c[0] + c[1] * c[1]));
      add(static_cast<Index>(j), w);
      if (w > Scalar(0)) sum += w;
    }
    return sum;
  }

  /// Points whose c̃ changed since the last `clear_changes()`.
  [[nodiscard]] std::span<const Index> changed() const noexcept { return changed_; }
  void clear_changes() noexcept {
    for (const Index i : changed_) flag_[static_cast<std::size_t>(i)] = 0;
    changed_.clear();
  }
  /// c̃ ← 0 (O(n)).
  void reset() noexcept {
    clear_changes();
    c_.setZero();
    total_ = Scalar(0);
  }

 private:
  Vector c_;
  Scalar total_ = Scalar(0);
  std::vector<Index> changed_;
  std::vector<std::uint8_t> flag_;
};

using CoverageFieldd = CoverageField<double>;
using CoverageFieldf = CoverageField<float>;

}  // namespace tec
