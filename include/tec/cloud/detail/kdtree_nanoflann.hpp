#pragma once
/// \file
/// Private plumbing of tec::KdTree: the nanoflann dataset adaptor, the metric and the
/// result collector. Not part of the public API.

#include <tec/core/types.hpp>

#include <nanoflann.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

namespace tec::detail {

/// Squared Euclidean distance as tec defines it everywhere in the kd-tree: the three
/// squared coordinate differences summed left to right in `Scalar` arithmetic. Brute-force
/// references that use this formula reproduce the tree's distances bit for bit.
template <class Scalar>
inline Scalar squared_distance3(const Scalar* a, const Scalar* b) noexcept {
  const Scalar d0 = a[0] - b[0];
  const Scalar d1 = a[1] - b[1];
  const Scalar d2 = a[2] - b[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

/// nanoflann dataset adaptor over a 3 × n column-major matrix (one point per column).
template <class Scalar>
struct ColumnPointsAdaptor {
  const Scalar* data = nullptr;
  std::size_t count = 0;
  std::array<Scalar, 3> low{};
  std::array<Scalar, 3> high{};

  [[nodiscard]] std::size_t kdtree_get_point_count() const noexcept { return count; }
  [[nodiscard]] Scalar kdtree_get_pt(std::size_t idx, std::size_t dim) const noexcept {
    return data[3 * idx + dim];
  }
  /// The bounding box is computed once while the input is validated.
  template <class BBox>
  bool kdtree_get_bbox(BBox& bb) const {
    for (std::size_t d = 0; d < 3; ++d) {
      bb[d].low = low[d];
      bb[d].high = high[d];
    }
    return true;
  }
};

/// Squared L2 metric for nanoflann that evaluates `squared_distance3` (so the distances a
/// query returns are exactly those of the documented formula). Same contract as
/// nanoflann::L2_Simple_Adaptor in 1.4 and 1.5+.
template <class Scalar, class DataSource, class AccessorType>
struct SquaredL2Metric {
  using ElementType = Scalar;
  using DistanceType = Scalar;

  const DataSource& data_source;

  explicit SquaredL2Metric(const DataSource& source) : data_source(source) {}

  [[nodiscard]] DistanceType evalMetric(const Scalar* a, const AccessorType b_idx, std::size_t /*size*/) const {
    return squared_distance3(a, data_source.data + 3 * static_cast<std::size_t>(b_idx));
  }

  template <class U, class V>
  [[nodiscard]] DistanceType accum_dist(const U a, const V b, const std::size_t /*dim*/) const {
    const DistanceType d = static_cast<DistanceType>(a - b);
    return d * d;
  }
};

/// One candidate neighbour; ordered by (squared distance, index).
template <class Scalar>
struct Candidate {
  Scalar sq_distance;
  Index index;
  friend bool operator<(const Candidate& x, const Candidate& y) noexcept {
    return x.sq_distance < y.sq_distance || (x.sq_distance == y.sq_distance && x.index < y.index);
  }
};

/// nanoflann result set that keeps the `capacity` smallest (squared distance, index) pairs
/// with squared distance <= `limit` (inclusive), so a tie on the boundary is decided for the
/// smaller index. Small capacities (kNN-sized, <= 64) keep a sorted array with insertion;
/// larger ones (capped radius queries) append until full, then keep a max-heap on
/// (distance, index), and sort at the end. Allocates only if `items` must grow.
///
/// nanoflann rejects a point before calling addPoint() unless its distance is *strictly*
/// below worstDist(), and prunes a subtree unless its (rounded) lower bound is <=
/// worstDist(). worstDist() therefore returns the current limit inflated by 128 ulps
/// (relative) plus the smallest normal number, so that tied points and points exactly on the
/// radius reach addPoint(), which applies the exact inclusive rule. nanoflann updates a
/// subtree's lower bound incrementally (two roundings per tree level, so about 2·depth ulps
/// of error, depth ~ log2(n / leaf) < 40); 128 ulps covers that with room, and costs nothing
/// measurable (only subtrees within 1e-14 (double) / 8e-6 (float) of the bound are visited
/// in addition).
template <class Scalar>
class BoundedCollector {
 public:
  BoundedCollector(std::vector<Candidate<Scalar>>& items, std::size_t capacity, Scalar limit)
      : items_(items), capacity_(capacity), sorted_(capacity <= kSortedMax), limit_(limit), bound_(inflate(limit)) {
    items_.clear();
  }

  [[nodiscard]] std::size_t size() const noexcept { return items_.size(); }
  [[nodiscard]] bool empty() const noexcept { return items_.empty(); }
  [[nodiscard]] bool full() const noexcept { return items_.size() == capacity_; }
  [[nodiscard]] Scalar worstDist() const noexcept { return bound_; }

  bool addPoint(Scalar sq_distance, std::size_t index) {
    if (!(sq_distance <= limit_)) return true;  // also rejects NaN
    const Candidate<Scalar> c{sq_distance, static_cast<Index>(index)};
    if (sorted_)
      insert_sorted(c);
    else
      insert_heap(c);
    return true;  // never stop the search early
  }

  /// Leaves the kept candidates sorted by (distance, index).
  void finish() {
    if (!sorted_) std::sort(items_.begin(), items_.end());
  }

 private:
  static constexpr std::size_t kSortedMax = 64;

  void insert_sorted(const Candidate<Scalar>& c) {
    std::size_t j;
    if (items_.size() < capacity_) {
      j = items_.size();
      items_.push_back(c);
    } else {
      if (!(c < items_.back())) return;
      j = items_.size() - 1;  // the current worst is dropped
    }
    for (; j > 0 && c < items_[j - 1]; --j) items_[j] = items_[j - 1];
    items_[j] = c;
    if (items_.size() == capacity_) tighten(items_.back().sq_distance);
  }

  void insert_heap(const Candidate<Scalar>& c) {
    if (items_.size() < capacity_) {
      items_.push_back(c);
      if (items_.size() == capacity_) {
        std::make_heap(items_.begin(), items_.end());
        tighten(items_.front().sq_distance);
      }
      return;
    }
    if (!(c < items_.front())) return;
    std::pop_heap(items_.begin(), items_.end());
    items_.back() = c;
    std::push_heap(items_.begin(), items_.end());
    tighten(items_.front().sq_distance);
  }

  void tighten(Scalar worst) noexcept {
    limit_ = worst;
    bound_ = inflate(worst);
  }

  static Scalar inflate(Scalar w) noexcept {
    if (!(w < std::numeric_limits<Scalar>::max())) return w;  // +inf stays +inf
    return w + w * (Scalar(128) * std::numeric_limits<Scalar>::epsilon()) +
           std::numeric_limits<Scalar>::min();
  }

  std::vector<Candidate<Scalar>>& items_;
  std::size_t capacity_;
  bool sorted_;
  Scalar limit_;
  Scalar bound_;
};

}  // namespace tec::detail
