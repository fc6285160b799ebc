#pragma once
/// \file
/// Plug-in contracts of the exploration (paper §III-A, §IV-A).
///
/// `Footprint<F, Scalar>`: the agent's footprint φ(r) (Eq. 3's kernel, Eq. 30's RBF), a
/// function of the *squared* distance r² between a point projected onto the agent's tangent
/// plane and the projected agent (Eq. 31). It weighs both the coverage (Eqs. 2-3) and the
/// gradient fit (Eq. 33).
///
/// Semantic rules (not checkable by the compiler):
/// - `weight(r2)` is finite, ≥ 0 for every r2 ≥ 0 (the coverage must never decrease; the
///   explorer's incremental source relies on it), noexcept, allocation-free, thread-safe;
/// - `support_radius()` > 0 is the radius r_a (metres) within which the kernel is
///   evaluated (the coverage query of Eqs. 30-31 asks the kd-tree for the points within it).
///
/// Reference models: `GaussianFootprint` (Eq. 30, the default), `DiskFootprint`,
/// `FunctionFootprint` (wraps any callable), in <tec/ergodic/footprint.hpp>.
///
/// \code
/// struct Cone { double r; double weight(double r2) const noexcept { return std::max(0.0, 1 - std::sqrt(r2) / r); }
///               double support_radius() const noexcept { return r; } };
/// static_assert(tec::Footprint<Cone, double>);
/// \endcode

#include <tec/core/types.hpp>

#include <concepts>

namespace tec {

template <class F, class Scalar>
concept Footprint = RealScalar<Scalar> && requires(const F& f, Scalar r2) {
  { f.weight(r2) } -> std::convertible_to<Scalar>;
  { f.support_radius() } -> std::convertible_to<Scalar>;
};

}  // namespace tec
