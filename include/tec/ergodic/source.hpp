#pragma once
/// \file
/// The exploration source (paper Eq. 1, normalised as the authors do) and its exact
/// incremental spectral coefficients.
///
/// **Maths.** With p̂ = p/Σp, ĉ = c̃/C, C = Σc̃ (Eq. 2):
///   g_i = max(p̂_i − ĉ_i, 0)²,  s = g / G,  G = Σ_i g_i   (Eq. 1; s = 0 when G = 0).
/// Both normalisations change every tick at *every* covered point, because C grows; a
/// literal implementation rebuilds s and Φᵀ M s over all points. `IncrementalSource` does
/// not. Let A = {i : p̂_i > 0, c̃_i < C p̂_i} (the under-covered support; all of the support
/// while C = 0). On A, g_i = p̂_i² − (2/C) p̂_i c̃_i + (1/C²) c̃_i², so with
///   b_0 = Σ_A M_i p̂_i² Φ_iᵀ,  b_1 = Σ_A M_i p̂_i c̃_i Φ_iᵀ,  b_2 = Σ_A M_i c̃_i² Φ_iᵀ  (nK each)
///   g_0 = Σ_A p̂_i²,           g_1 = Σ_A p̂_i c̃_i,           g_2 = Σ_A c̃_i²
/// one has exactly G = g_0 − 2 g_1/C + g_2/C² and β = Φᵀ M s = (b_0 − 2 b_1/C + b_2/C²)/G.
/// These six sums change only where c̃ changed (the agents' footprints) or where a point
/// enters or leaves A. Since c̃ only grows (footprints are ≥ 0), C only grows, so a point
/// not under a footprint can only *enter* A (when C passes c̃_i/p̂_i); those points wait in
/// an indexed min-heap keyed by c̃_i/p̂_i. A tick therefore costs O(nK) per changed or
/// entering point plus O(log nP) per heap operation, independent of nP. s_i itself is
/// (p̂_i − c̃_i/C)²/G on A, 0 elsewhere, O(1) at any point. Also G = ‖max(p̂ − ĉ, 0)‖², so
/// the metric ε (Eq. 48, method.md §4) is √G/‖p̂‖, O(1).
///
/// Round-off: the sums are updated by differences; their error grows like the number of
/// updates times ε·(their size), and G, β lose digits by cancellation when G ≪ g_0 (the
/// target almost covered). `rebuild()` recomputes all sums exactly from scratch
/// (O(|support| nK)); the tests show agreement with the dense formulation to ~1e-12
/// relative over hundreds of ticks.
///
/// Free functions give the dense formulation (`dense_source`), the reference.
///
/// Allocation-free after construction; not thread-safe for writes.
///
/// \code
/// tec::IncrementalSource<double> src(basis);
/// src.reset(p_hat, coverage.values(), coverage.total());
/// // per tick, after adding footprints to `coverage`:
/// src.update(coverage.changed(), coverage.values(), coverage.total());
/// coverage.clear_changes();
/// src.coefficients(beta);            // Φᵀ M s, nK
/// double s_i = src.value(i, coverage[i]);
/// \endcode

#include <tec/core/types.hpp>
#include <tec/spectral/eigenbasis.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace tec {

/// Dense Eq. 1: s = max(p̂ − c̃/C, 0)², s ← s/Σs (s = 0 if Σs = 0; ĉ = 0 if C = 0).
/// `p_hat` normalised. O(nP). Returns Σ g = ‖max(p̂ − ĉ, 0)‖².
template <class P, class C, class S>
typename P::Scalar dense_source(const Eigen::MatrixBase<P>& p_hat, const Eigen::MatrixBase<C>& c_tilde,
                                typename P::Scalar c_total, Eigen::MatrixBase<S>& s) noexcept {
  using Scalar = typename P::Scalar;
  const Scalar ic = c_total > Scalar(0) ? Scalar(1) / c_total : Scalar(0);
  Scalar sum = 0;
  for (Index i = 0; i < p_hat.size(); ++i) {
    const Scalar d = p_hat[i] - c_tilde[i] * ic;
    const Scalar g = d > Scalar(0) ? d * d : Scalar(0);
    s[i] = g;
    sum += g;
  }
  if (sum > Scalar(0)) s /= sum;
  else s.setZero();
  return sum;
}

/// The exact incremental Φᵀ M s of the normalised source (see the file comment).
template <RealScalar Scalar>
class IncrementalSource {
 public:
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Basis = Eigenbasis<Scalar>;

  /// Keeps a reference to `basis` (must outlive this). Allocates its workspaces (O(nP + nK)).
  explicit IncrementalSource(const Basis& basis);
  /// A temporary eigenbasis would dangle: does not compile.
  explicit IncrementalSource(const Basis&& basis) = delete;

  [[nodiscard]] Index size() const noexcept { return p_.size(); }

  /// New normalised target p̂ and the current coverage (c̃, C = Σc̃). Rebuilds everything:
  /// O(nP + |support| nK). Allocation-free.
  void reset(const Eigen::Ref<const Vector>& p_hat, const Eigen::Ref<const Vector>& c_tilde, Scalar c_total) noexcept;

  /// Recomputes the six sums, A and the heap exactly from the stored p̂, c̃ and C.
  /// O(|support| nK). Allocation-free.
  void rebuild() noexcept;

  /// Coverage changed at the points `changed` (new values in `c_tilde`), total now
  /// `c_total` (≥ the previous one). O(nK) per changed/entering point. Allocation-free.
  void update(std::span<const Index> changed, const Eigen::Ref<const Vector>& c_tilde, Scalar c_total) noexcept;

  /// G = Σ g = ‖max(p̂ − ĉ, 0)‖² (clamped at 0).
  [[nodiscard]] Scalar residual_squared() const noexcept {
    Scalar g = g0_;
    if (total_ > Scalar(0)) {
      const Scalar ic = Scalar(1) / total_;
      g += ic * (ic * g2_ - Scalar(2) * g1_);
    }
    return g > Scalar(0) ? g : Scalar(0);
  }
  /// ε = √G / ‖p̂‖ (Eq. 48 as method.md §4 defines it). O(1).
  [[nodiscard]] Scalar metric() const noexcept {
    return p_norm2_ > Scalar(0) ? std::sqrt(residual_squared() / p_norm2_) : Scalar(0);
  }

  /// β = Φᵀ M s (nK). O(nK). Allocation-free.
  void coefficients(Eigen::Ref<Vector> beta) const noexcept;

  /// s_i for the coverage value c̃_i at that point (as last passed to update/reset). O(1).
  [[nodiscard]] Scalar value(Index i) const noexcept {
    if (!active_[static_cast<std::size_t>(i)]) return Scalar(0);
    const Scalar G = residual_squared();
    if (!(G > Scalar(0))) return Scalar(0);
    const Scalar d = total_ > Scalar(0) ? p_[i] - acc_[i] / total_ : p_[i];
    return d > Scalar(0) ? d * d / G : Scalar(0);
  }

  /// Rows of Φ read by the last update (or rebuild).
  [[nodiscard]] Index rows_read() const noexcept { return rows_; }
  /// Number of points in A (under-covered target points).
  [[nodiscard]] Index active_count() const noexcept { return static_cast<Index>(support_.size()) - heap_size_; }
  /// The target's support (p̂ > 0), ascending.
  [[nodiscard]] std::span<const Index> support() const noexcept { return support_; }
  [[nodiscard]] const Vector& target() const noexcept { return p_; }

 private:
  [[nodiscard]] bool member(Index i, Scalar c) const noexcept {
    return total_ > Scalar(0) ? c < total_ * p_[i] : true;
  }
  void accumulate(Index i, Scalar sign, Scalar c) noexcept {
    const Scalar m = sign * basis_->mass()[i];
    const Scalar p = p_[i];
    const auto row = basis_->phi().row(i).transpose();
    b0_.noalias() += (m * p * p) * row;
    b1_.noalias() += (m * p * c) * row;
    b2_.noalias() += (m * c * c) * row;
    g0_ += sign * p * p;
    g1_ += sign * p * c;
    g2_ += sign * c * c;
  }
  // Indexed binary min-heap of the over-covered support points, key c̃_i / p̂_i.
  [[nodiscard]] Scalar key(Index i) const noexcept { return acc_[i] / p_[i]; }
  [[nodiscard]] bool less(Index a, Index b) const noexcept {
    const Scalar ka = key(a), kb = key(b);
    return ka < kb || (ka == kb && a < b);
  }
  void place(Index slot, Index i) noexcept {
    heap_[static_cast<std::size_t>(slot)] = i;
    pos_[static_cast<std::size_t>(i)] = slot;
  }
  void sift_up(Index slot) noexcept {
    const Index i = heap_[static_cast<std::size_t>(slot)];
    while (slot > 0) {
      const Index parent = (slot - 1) / 2;
      const Index pi = heap_[static_cast<std::size_t>(parent)];
      if (!less(i, pi)) break;
      place(slot, pi);
      slot = parent;
    }
    place(slot, i);
  }
  void sift_down(Index slot) noexcept {
    const Index i = heap_[static_cast<std::size_t>(slot)];
    for (;;) {
      Index child = 2 * slot + 1;
      if (child >= heap_size_) break;
      if (child + 1 < heap_size_ && less(heap_[static_cast<std::size_t>(child + 1)], heap_[static_cast<std::size_t>(child)]))
        ++child;
      const Index ci = heap_[static_cast<std::size_t>(child)];
      if (!less(ci, i)) break;
      place(slot, ci);
      slot = child;
    }
    place(slot, i);
  }
  void heap_push(Index i) noexcept {
    place(heap_size_, i);
    ++heap_size_;
    sift_up(heap_size_ - 1);
  }
  void heap_update(Index i) noexcept {
    const Index slot = pos_[static_cast<std::size_t>(i)];
    if (slot < 0) return;
    sift_down(slot);  // keys only grow
    sift_up(pos_[static_cast<std::size_t>(i)]);
  }
  void heap_remove(Index i) noexcept {
    const Index slot = pos_[static_cast<std::size_t>(i)];
    if (slot < 0) return;
    pos_[static_cast<std::size_t>(i)] = -1;
    --heap_size_;
    if (slot == heap_size_) return;
    const Index moved = heap_[static_cast<std::size_t>(heap_size_)];
    place(slot, moved);
    sift_down(slot);
    sift_up(pos_[static_cast<std::size_t>(moved)]);
  }

  const Basis* basis_;
  Vector p_, acc_, b0_, b1_, b2_;
  Scalar g0_ = 0, g1_ = 0, g2_ = 0, total_ = 0, p_norm2_ = 0;
  std::vector<Index> support_;
  std::vector<std::uint8_t> active_;
  std::vector<Index> heap_, pos_;
  Index heap_size_ = 0;
  Index rows_ = 0;
};

// The heavy members, defined outside the class (not implicitly inline): with tec::compiled
// linked, `extern template class` in <tec/compiled/> then keeps them out of the user's
// translation unit (docs/build-time.md). Header-only, they instantiate as before.
template <RealScalar Scalar>
IncrementalSource<Scalar>::IncrementalSource(const Basis& basis)
    : basis_(&basis),
      p_(Vector::Zero(basis.n_points())),
      acc_(Vector::Zero(basis.n_points())),
      b0_(Vector::Zero(basis.n_eigen())),
      b1_(Vector::Zero(basis.n_eigen())),
      b2_(Vector::Zero(basis.n_eigen())),
      active_(static_cast<std::size_t>(basis.n_points()), 0),
      heap_(static_cast<std::size_t>(basis.n_points()), 0),
      pos_(static_cast<std::size_t>(basis.n_points()), -1) {
  support_.reserve(static_cast<std::size_t>(basis.n_points()));
}

template <RealScalar Scalar>
void IncrementalSource<Scalar>::reset(const Eigen::Ref<const Vector>& p_hat, const Eigen::Ref<const Vector>& c_tilde, Scalar c_total) noexcept {
  p_ = p_hat;
  acc_ = c_tilde;
  support_.clear();
  for (Index i = 0; i < p_.size(); ++i)
    if (p_[i] > Scalar(0)) support_.push_back(i);
  p_norm2_ = 0;
  for (const Index i : support_) p_norm2_ += p_[i] * p_[i];
  total_ = c_total;
  rebuild();
}

template <RealScalar Scalar>
void IncrementalSource<Scalar>::rebuild() noexcept {
  b0_.setZero();
  b1_.setZero();
  b2_.setZero();
  g0_ = g1_ = g2_ = Scalar(0);
  heap_size_ = 0;
  for (const Index i : support_) {
    pos_[static_cast<std::size_t>(i)] = -1;
    active_[static_cast<std::size_t>(i)] = 0;
  }
  for (const Index i : support_) {
    if (member(i, acc_[i])) {
      active_[static_cast<std::size_t>(i)] = 1;
      accumulate(i, Scalar(1), acc_[i]);
    } else {
      heap_push(i);
    }
  }
  rows_ = static_cast<Index>(support_.size());
}

template <RealScalar Scalar>
void IncrementalSource<Scalar>::update(std::span<const Index> changed, const Eigen::Ref<const Vector>& c_tilde, Scalar c_total) noexcept {
  rows_ = 0;
  total_ = c_total;
  for (const Index i : changed) {
    const Scalar cn = c_tilde[i];
    if (!(p_[i] > Scalar(0))) {
      acc_[i] = cn;
      continue;
    }
    const Scalar co = acc_[i];
    const bool was = active_[static_cast<std::size_t>(i)] != 0;
    const bool is = member(i, cn);
    acc_[i] = cn;
    if (was && is) {
      const Scalar m = basis_->mass()[i];
      const auto row = basis_->phi().row(i).transpose();
      const Scalar d1 = p_[i] * (cn - co), d2 = (cn - co) * (cn + co);
      b1_.noalias() += (m * d1) * row;
      b2_.noalias() += (m * d2) * row;
      g1_ += d1;
      g2_ += d2;
      ++rows_;
    } else if (was && !is) {
      accumulate(i, Scalar(-1), co);
      active_[static_cast<std::size_t>(i)] = 0;
      heap_push(i);
      ++rows_;
    } else if (!was && is) {
      heap_remove(i);
      active_[static_cast<std::size_t>(i)] = 1;
      accumulate(i, Scalar(1), cn);
      ++rows_;
    } else {
      heap_update(i);  // key grew
    }
  }
  // C grew: over-covered points whose threshold c̃_i/p̂_i it passed are under-covered now.
  while (heap_size_ > 0) {
    const Index i = heap_[0];
    if (!member(i, acc_[i])) break;
    heap_remove(i);
    active_[static_cast<std::size_t>(i)] = 1;
    accumulate(i, Scalar(1), acc_[i]);
    ++rows_;
  }
}

template <RealScalar Scalar>
void IncrementalSource<Scalar>::coefficients(Eigen::Ref<Vector> beta) const noexcept {
  const Scalar G = residual_squared();
  if (!(G > Scalar(0))) {
    beta.setZero();
    return;
  }
  const Scalar iG = Scalar(1) / G;
  if (total_ > Scalar(0)) {
    const Scalar ic = Scalar(1) / total_;
    beta = iG * b0_ - (Scalar(2) * ic * iG) * b1_ + (ic * ic * iG) * b2_;
  } else {
    beta = iG * b0_;
  }
}

using IncrementalSourced = IncrementalSource<double>;
using IncrementalSourcef = IncrementalSource<float>;

}  // namespace tec
