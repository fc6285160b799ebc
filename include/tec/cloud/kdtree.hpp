#pragma once
/// \file
/// A static 3-D kd-tree over a point cloud (nanoflann underneath) with the three queries the
/// method needs, and the point spacing h.
///
/// Queries (paper §IV-A, Table II):
/// - `knn(q, k)`: the k nearest points (the nN = 20 neighbours of the tangent-space fit,
///   Eqs. 22-29, and of the gradient fit, Eqs. 32-33);
/// - `radius(q, r, max_count)`: the points with |p − q| <= r, at most the max_count nearest;
/// - `hybrid(q, r, max_count, min_count)`: the coverage query of Eqs. 30-31: the points
///   within r_a (at most nJ = 500), or, when fewer than nN = 20 lie within r_a, the nN nearest.
///
/// Conventions, exact and tested against brute force:
/// - Distances are Euclidean; results carry *squared* distances
///   d² = (px−qx)² + (py−qy)² + (pz−qz)², evaluated left to right in `Scalar`.
/// - The radius test is inclusive: d² <= r·r (r·r rounded in `Scalar`).
/// - Order: ascending d², ties by ascending point index. Whenever a count limit (k,
///   max_count) cuts through a group of tied points, the tied points with the *smallest
///   indices* are kept. nanoflann alone does not guarantee this (it drops a point whose
///   distance equals the current k-th distance); tec's own result collector does: it sees
///   tied candidates and keeps the smallest (d², index) pairs.
/// - Indices are column indices into `positions()` (= the cloud's point order).
///
/// Threads and memory: a KdTree is immutable after construction; its const queries may run
/// concurrently from several threads, each with its own `Neighbors`. Copies share the
/// immutable index (cheap, safe); a moved-from tree is empty (size() == 0, queries return
/// nothing). `Neighbors` is both the result and the workspace: once it has held a result of
/// a given size (or after `reserve(n)`), queries of at most that size allocate nothing.
/// Queries do not throw for valid arguments; invalid ones (negative counts, negative or NaN
/// radius, non-finite query) throw InvalidArgument.
///
/// Complexity: construction O(n log n); a query about O(log n + m log m) for m results.
///
/// \code
/// tec::KdTree<double> tree(cloud);                // or tec::KdTree tree(cloud);
/// tec::Neighbors<double> nb;                       // reuse across ticks
/// nb.reserve(500);
/// tree.hybrid(agent, 7.5e-3, 500, 20, nb);         // r_a, nJ, nN
/// for (tec::Index j = 0; j < nb.size(); ++j) use(nb.indices[j], std::sqrt(nb.sq_distances[j]));
/// const double h = tec::point_spacing(tree);       // mean distance to the 3 nearest (outliers left out)
/// \endcode

#include <tec/cloud/detail/kdtree_nanoflann.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <nanoflann.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>
#include <vector>

namespace tec {

template <RealScalar Scalar>
class KdTree;

/// Result of a kd-tree query and the reusable workspace of the next one.
/// `indices[j]` is the j-th neighbour (a column of the tree's positions), `sq_distances[j]`
/// its squared distance to the query; ascending distance, ties by ascending index.
template <RealScalar Scalar>
struct Neighbors {
  std::vector<Index> indices;
  std::vector<Scalar> sq_distances;

  [[nodiscard]] Index size() const noexcept { return static_cast<Index>(indices.size()); }
  [[nodiscard]] bool empty() const noexcept { return indices.empty(); }

  /// Pre-allocates for results of up to n points, so that such queries never allocate.
  void reserve(Index n) {
    const auto m = static_cast<std::size_t>(std::max<Index>(n, 0));
    indices.reserve(m);
    sq_distances.reserve(m);
    scratch_.reserve(m);
  }

  void clear() noexcept {
    indices.clear();
    sq_distances.clear();
  }

 private:
  friend class KdTree<Scalar>;
  std::vector<detail::Candidate<Scalar>> scratch_;  // the collector's heap
};

/// Static kd-tree over 3-D points. See the file documentation for the exact conventions.
template <RealScalar Scalar>
class KdTree {
  static_assert(std::floating_point<Scalar>, "tec::KdTree needs a built-in floating-point Scalar");

 public:
  using Positions = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;

  /// Builds the tree over its own copy of `positions` (3 × n, one point per column).
  /// \param leaf_size nanoflann's maximum leaf size (>= 1; 10 is a good default).
  /// \throws InvalidArgument on an empty input, a non-finite coordinate (naming the point
  ///         index) or leaf_size < 1.
  explicit KdTree(Positions positions, Index leaf_size = 10);

  /// Builds the tree over the cloud's positions (copied).
  explicit KdTree(const PointCloud<Scalar>& cloud, Index leaf_size = 10) : KdTree(cloud.positions, leaf_size) {}

  /// Number of points (0 only for a moved-from tree).
  [[nodiscard]] Index size() const noexcept { return impl_ ? impl_->positions.cols() : 0; }

  /// The indexed points, 3 × size().
  [[nodiscard]] const Positions& positions() const noexcept {
    static const Positions empty_positions(3, 0);
    return impl_ ? impl_->positions : empty_positions;
  }

  /// The min(k, size()) nearest points to `query`. k = 0 gives an empty result.
  void knn(const Eigen::Ref<const Vector3<Scalar>>& query, Index k, Neighbors<Scalar>& out) const;

  /// The points p with |p − q| <= r (d² <= r·r), the max_count nearest of them.
  /// \throws InvalidArgument if r is negative or NaN or max_count < 0.
  void radius(const Eigen::Ref<const Vector3<Scalar>>& query, Scalar r, Index max_count,
              Neighbors<Scalar>& out) const;

  /// The coverage query (Eqs. 30-31): `radius(q, r, max_count)`; if that finds fewer than
  /// min_count points, the min(min_count, size()) nearest instead. Paper: r = r_a,
  /// max_count = nJ = 500, min_count = nN = 20.
  /// \throws InvalidArgument if r is negative or NaN, or not 0 <= min_count <= max_count.
  void hybrid(const Eigen::Ref<const Vector3<Scalar>>& query, Scalar r, Index max_count, Index min_count,
              Neighbors<Scalar>& out) const;

 private:
  using Adaptor = detail::ColumnPointsAdaptor<Scalar>;
  using Metric = detail::SquaredL2Metric<Scalar, Adaptor, std::size_t>;
  using Index3 = nanoflann::KDTreeSingleIndexAdaptor<Metric, Adaptor, 3, std::size_t>;

  // Immutable once built; never copied or moved (the nanoflann index refers to `adaptor`).
  struct Impl {
    Positions positions;
    Adaptor adaptor;
    Index3 index;

    Impl(Positions p, Index leaf_size)
        : positions(validated(std::move(p), leaf_size)),
          adaptor(make_adaptor(positions)),
          index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<std::size_t>(leaf_size))) {}
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;
  };

  static Positions validated(Positions p, Index leaf_size) {
    if (leaf_size < 1)
      throw InvalidArgument("KdTree: leaf_size = " + std::to_string(leaf_size) + " must be >= 1");
    if (p.cols() == 0) throw InvalidArgument("KdTree: the point set is empty");
    for (Index i = 0; i < p.cols(); ++i)
      if (!p.col(i).allFinite()) {
        std::ostringstream os;
        os << "KdTree: point " << i << " has a non-finite coordinate (" << p(0, i) << ", " << p(1, i) << ", "
           << p(2, i) << ")";
        throw InvalidArgument(os.str());
      }
    return p;
  }

  static Adaptor make_adaptor(const Positions& p) {
    Adaptor a;
    a.data = p.data();
    a.count = static_cast<std::size_t>(p.cols());
    for (int d = 0; d < 3; ++d) {
      a.low[static_cast<std::size_t>(d)] = p.row(d).minCoeff();
      a.high[static_cast<std::size_t>(d)] = p.row(d).maxCoeff();
    }
    return a;
  }

  static void check_query(const Eigen::Ref<const Vector3<Scalar>>& query, const char* what) {
    if (!query.allFinite()) {
      std::ostringstream os;
      os << "KdTree::" << what << ": the query point (" << query(0) << ", " << query(1) << ", " << query(2)
         << ") is not finite";
      throw InvalidArgument(os.str());
    }
  }

  static void check_radius(Scalar r, Index max_count, const char* what) {
    if (!(r >= Scalar(0))) {
      std::ostringstream os;
      os << "KdTree::" << what << ": radius r = " << r << " must be >= 0";
      throw InvalidArgument(os.str());
    }
    if (max_count < 0)
      throw InvalidArgument(std::string("KdTree::") + what + ": max_count = " + std::to_string(max_count) +
                            " is negative");
  }

  // The `capacity` smallest (d², index) with d² <= limit, sorted, into `out`.
  void search(const Scalar* q, std::size_t capacity, Scalar limit, Neighbors<Scalar>& out) const;

  std::shared_ptr<const Impl> impl_;
};

// The heavy members, defined outside the class (not implicitly inline): with tec::compiled
// linked, `extern template class` in <tec/compiled/> then keeps them out of the user's
// translation unit (docs/build-time.md). Header-only, they instantiate as before.
template <RealScalar Scalar>
KdTree<Scalar>::KdTree(Positions positions, Index leaf_size)
    : impl_(std::make_shared<const Impl>(std::move(positions), leaf_size)) {}

template <RealScalar Scalar>
void KdTree<Scalar>::knn(const Eigen::Ref<const Vector3<Scalar>>& query, Index k, Neighbors<Scalar>& out) const {
  check_query(query, "knn");
  if (k < 0) throw InvalidArgument("KdTree::knn: k = " + std::to_string(k) + " is negative");
  search(query.data(), static_cast<std::size_t>(std::min(k, size())), std::numeric_limits<Scalar>::infinity(), out);
}

template <RealScalar Scalar>
void KdTree<Scalar>::radius(const Eigen::Ref<const Vector3<Scalar>>& query, Scalar r, Index max_count,
                            Neighbors<Scalar>& out) const {
  check_query(query, "radius");
  check_radius(r, max_count, "radius");
  search(query.data(), static_cast<std::size_t>(std::min(max_count, size())), r * r, out);
}

template <RealScalar Scalar>
void KdTree<Scalar>::hybrid(const Eigen::Ref<const Vector3<Scalar>>& query, Scalar r, Index max_count, Index min_count,
                            Neighbors<Scalar>& out) const {
  check_query(query, "hybrid");
  check_radius(r, max_count, "hybrid");
  if (min_count < 0 || min_count > max_count)
    throw InvalidArgument("KdTree::hybrid: need 0 <= min_count <= max_count, got min_count = " +
                          std::to_string(min_count) + ", max_count = " + std::to_string(max_count));
  const auto cap = static_cast<std::size_t>(std::min(max_count, size()));
  search(query.data(), cap, r * r, out);
  if (out.size() < min_count && out.size() < size())
    search(query.data(), static_cast<std::size_t>(std::min(min_count, size())),
           std::numeric_limits<Scalar>::infinity(), out);
}

template <RealScalar Scalar>
void KdTree<Scalar>::search(const Scalar* q, std::size_t capacity, Scalar limit, Neighbors<Scalar>& out) const {
  out.clear();
  out.scratch_.clear();
  if (capacity == 0 || !impl_) return;
  detail::BoundedCollector<Scalar> collector(out.scratch_, capacity, limit);
#if NANOFLANN_VERSION >= 0x150
  impl_->index.findNeighbors(collector, q, nanoflann::SearchParameters(0.0f, false));
#else
  impl_->index.findNeighbors(collector, q, nanoflann::SearchParams(32, 0.0f, false));
#endif
  collector.finish();
  out.indices.resize(out.scratch_.size());
  out.sq_distances.resize(out.scratch_.size());
  for (std::size_t j = 0; j < out.scratch_.size(); ++j) {
    out.indices[j] = out.scratch_[j].index;
    out.sq_distances[j] = out.scratch_[j].sq_distance;
  }
}

template <class Scalar>
KdTree(Eigen::Matrix<Scalar, 3, Eigen::Dynamic>) -> KdTree<Scalar>;
template <class Scalar>
KdTree(Eigen::Matrix<Scalar, 3, Eigen::Dynamic>, Index) -> KdTree<Scalar>;

using KdTreef = KdTree<float>;
using KdTreed = KdTree<double>;
using Neighborsf = Neighbors<float>;
using Neighborsd = Neighbors<double>;

/// The point spacing h with the points that would distort it (see `spacing_report`).
template <RealScalar Scalar>
struct SpacingReport {
  Scalar spacing = 0;   ///< h: the mean local spacing over the points that are not outliers
  Scalar median = 0;    ///< the median local spacing
  Scalar mean_all = 0;  ///< the mean over all points, outliers included (the plain definition)
  Scalar largest = 0;   ///< the largest local spacing (inf if a distance overflowed)
  Scalar outlier_factor = 10;  ///< an outlier's local spacing exceeds outlier_factor × median
  Index points = 0;
  Index k = 3;
  std::vector<Index> outliers;  ///< the isolated points (ascending index), left out of h

  /// One sentence for the user when there are outliers (else ""): how many, how far, what
  /// h is without them and what to do.
  [[nodiscard]] std::string message() const {
    if (outliers.empty()) return {};
    std::ostringstream os;
    os << outliers.size() << " of " << points << " points are isolated (their mean distance to the " << k
       << " nearest others is above " << outlier_factor << " x the median " << median << ", up to " << largest
       << "); the spacing h = " << spacing << " leaves them out (with them it would be " << mean_all
       << "). Remove them from the cloud (a crop, or tec::statistical_outlier_removal): "
          "they are not part of the surface";
    if (outliers.size() <= 5) {
      os << " (points";
      for (const Index i : outliers) os << ' ' << i;
      os << ')';
    }
    return os.str();
  }
};

/// Point spacing h (method step 3) with outliers left out: each point's local spacing is
/// the mean Euclidean distance to its k nearest *other* points (the point itself excluded by
/// index, so duplicates count as distance 0; all other points if there are fewer than k);
/// points whose local spacing exceeds `outlier_factor` × the median local spacing are
/// outliers (isolated points: one stray point 10 m away would otherwise move h from 3.9 to
/// 8.9 mm, one at 3e38 to 2.6e35), and h is the mean over the others. For a cloud without
/// outliers h is exactly the plain mean of the authors' definition (k = 3). A median of 0
/// (mostly duplicates) flags nothing.
/// \throws InvalidArgument if k < 1, outlier_factor is not > 1, or the tree has fewer than 2 points.
/// Complexity: n kNN queries, O(n log n); O(n) memory.
template <RealScalar Scalar>
[[nodiscard]] SpacingReport<Scalar> spacing_report(const KdTree<Scalar>& tree, Index k = 3, Scalar outlier_factor = 10) {
  if (k < 1) throw InvalidArgument("point_spacing: k = " + std::to_string(k) + " must be >= 1");
  if (!(outlier_factor > Scalar(1)))
    throw InvalidArgument("point_spacing: outlier_factor = " + std::to_string(double(outlier_factor)) + " must be > 1");
  const Index n = tree.size();
  if (n < 2) throw InvalidArgument("point_spacing: needs at least 2 points, the tree has " + std::to_string(n));
  const Index others = std::min(k, n - 1);
  Neighbors<Scalar> nb;
  nb.reserve(others + 1);
  std::vector<Scalar> local(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    tree.knn(tree.positions().col(i), others + 1, nb);
    Scalar sum(0);
    Index used = 0;
    for (Index j = 0; j < nb.size() && used < others; ++j) {
      if (nb.indices[static_cast<std::size_t>(j)] == i) continue;
      sum += std::sqrt(nb.sq_distances[static_cast<std::size_t>(j)]);
      ++used;
    }
    // Fewer neighbours than asked: their squared distances overflowed to inf (coordinates
    // near the type's limit), so the point is as isolated as can be.
    local[static_cast<std::size_t>(i)] =
        used < others ? std::numeric_limits<Scalar>::infinity() : sum / static_cast<Scalar>(others);
  }
  SpacingReport<Scalar> r;
  r.points = n;
  r.k = k;
  r.outlier_factor = outlier_factor;
  {
    std::vector<Scalar> sorted = local;
    const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(n / 2);
    std::nth_element(sorted.begin(), mid, sorted.end());
    r.median = *mid;
    if (n % 2 == 0) r.median = (r.median + *std::max_element(sorted.begin(), mid)) / Scalar(2);
  }
  const Scalar limit = r.median > Scalar(0) ? outlier_factor * r.median : std::numeric_limits<Scalar>::infinity();
  // Kahan sums in point order (the value for a clean cloud is the plain mean's, bit for bit).
  auto kahan = [](Scalar& sum, Scalar& c, Scalar x) {
    const Scalar y = x - c;
    const Scalar t = sum + y;
    c = (t - sum) - y;
    sum = t;
  };
  Scalar kept(0), kept_c(0), all(0), all_c(0);
  Index n_kept = 0;
  for (Index i = 0; i < n; ++i) {
    const Scalar l = local[static_cast<std::size_t>(i)];
    r.largest = std::max(r.largest, l);
    kahan(all, all_c, l);
    if (l > limit) {
      r.outliers.push_back(i);
      continue;
    }
    kahan(kept, kept_c, l);
    ++n_kept;
  }
  r.mean_all = all / static_cast<Scalar>(n);
  r.spacing = kept / static_cast<Scalar>(n_kept);  // n_kept >= n/2: the median point is kept
  return r;
}

/// Point spacing h (method step 3): `spacing_report(tree, k).spacing`, the mean distance of
/// each point to its k nearest other points, isolated outliers left out (see there).
/// Authors: k = 3. \throws InvalidArgument if k < 1 or the tree has fewer than 2 points.
template <RealScalar Scalar>
[[nodiscard]] Scalar point_spacing(const KdTree<Scalar>& tree, Index k = 3) {
  return spacing_report(tree, k).spacing;
}

}  // namespace tec
