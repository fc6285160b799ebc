#pragma once
// Private: the voxel grid shared by `voxel_grid` / `voxel_grid_labels` (filters.hpp) and the
// voxel-count search of `voxel_grid_to_count` (sampling.hpp), so that both assign every point
// to the same voxel by construction.
//
// The grid (PCL's VoxelGrid convention): anchored at the minimum corner lo of the finite
// points, edge `leaf`, n_d = floor((hi_d − lo_d) / leaf) + 1 cells along axis d; a point p is
// in cell v_d = floor((p_d − lo_d) / leaf), clamped to n_d − 1 (rounding at the upper end),
// and its key is v_x + n_x (v_y + n_y v_z).

#include <tec/core/types.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace tec::detail {

/// Cells along an axis of extent hi − lo ≥ 0: floor(extent / leaf) + 1, as a Scalar so that
/// the caller can check it against its overflow bound before converting.
template <class Scalar>
Scalar voxel_cells(Scalar extent, Scalar leaf) {
  using std::floor;
  return floor(extent / leaf) + Scalar(1);
}

/// The cell index floor(offset / leaf) of an offset = p − lo ≥ 0, computed with the
/// reciprocal and, when the quotient is within rounding of an integer, with the division
/// itself: always equal to floor(offset / leaf) (the product's error, ≤ ~ε q, is inside the
/// guard band, outside it truncation and the rounded division floor to the same integer),
/// at the cost of a multiplication in almost every call.
template <class Scalar>
inline std::uint64_t voxel_index(Scalar offset, Scalar leaf, Scalar inverse_leaf) noexcept {
  using std::floor;
  const Scalar q = offset * inverse_leaf;
  const auto k = static_cast<std::uint64_t>(q);  // truncation = floor for q >= 0
  const Scalar frac = q - static_cast<Scalar>(k);
  const Scalar guard = Scalar(16) * std::numeric_limits<Scalar>::epsilon() * (q + Scalar(1));
  if (frac > guard && frac < Scalar(1) - guard) return k;
  const Scalar exact = floor(offset / leaf);
  return exact > Scalar(0) ? static_cast<std::uint64_t>(exact) : std::uint64_t(0);
}

/// A voxel grid: lo, leaf, its reciprocal and the cells per axis (all checked by the caller:
/// finite leaf > 0, cells small enough for 64-bit keys).
template <class Scalar>
struct VoxelGrid {
  Vector3<Scalar> lo;
  Scalar leaf;
  Scalar inverse_leaf;
  std::uint64_t cells[3];

  VoxelGrid(const Vector3<Scalar>& lo_, Scalar leaf_, const std::uint64_t (&cells_)[3])
      : lo(lo_), leaf(leaf_), inverse_leaf(Scalar(1) / leaf_), cells{cells_[0], cells_[1], cells_[2]} {}

  /// The key of the point p (any 3-vector expression, e.g. a matrix column).
  template <class Point>
  std::uint64_t key(const Point& p) const noexcept {
    std::uint64_t v[3];
    for (int d = 0; d < 3; ++d)
      v[d] = std::min(voxel_index(Scalar(p(d) - lo(d)), leaf, inverse_leaf), cells[d] - 1);
    return v[0] + cells[0] * (v[1] + cells[1] * v[2]);
  }
};

}  // namespace tec::detail
